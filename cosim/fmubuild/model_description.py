"""modelDescription.xml (FMI 2.0 co-simulation) from an FMU definition."""
import uuid
from xml.sax.saxutils import quoteattr

from .function_indexes import provides_directional_derivative
from .variables import UNITS, expand

SOURCE_NAMESPACE = uuid.UUID("6f1d2b4e-0c1a-4d6e-9a55-2b7c9f6e8a10")


def _fmt(value):
    return repr(float(value)) if not isinstance(value, bool) else ("true" if value else "false")


def _scalar_xml(s):
    v = s.var
    attrs = f'name={quoteattr(s.name)} valueReference="{s.vr}" causality="{v.causality}" ' \
            f'variability="{v.variability}"'
    if v.causality == "output" or v.causality == "calculatedParameter":
        attrs += ' initial="calculated"'
    attrs += f" description={quoteattr(v.description)}"
    inner = []
    if v.type == "Real":
        if s.unit:
            inner.append(f'unit="{s.unit}"')
        if v.min != float("-inf"):
            inner.append(f'min="{_fmt(v.min)}"')
        if v.max != float("inf"):
            inner.append(f'max="{_fmt(v.max)}"')
        if s.start is not None:
            inner.append(f'start="{_fmt(s.start)}"')
    elif s.start is not None:
        inner.append(f'start="{"true" if s.start else "false"}"')
    return f'    <ScalarVariable {attrs}>\n      <{v.type} {" ".join(inner)}/>\n    </ScalarVariable>'


def model_description(definition, source_files, generation_tool):
    """The XML text; the GUID is a hash of everything else, so equal builds agree."""
    scalars = expand(definition.VARIABLES)
    index_of = {s.name: s.index for s in scalars}
    used_units = sorted({s.unit for s in scalars if s.var.type == "Real" and s.unit})
    units = []
    for u in used_units:
        exps = " ".join(f'{k}="{e}"' for k, e in UNITS[u].items())
        units.append(f'    <Unit name="{u}"><BaseUnit {exps}/></Unit>')
    outputs, initial = [], []
    for s in scalars:
        if s.var.causality == "output":
            deps = []
            if s.var.element_depends_on is not None:
                deps = [index_of[n] for n in s.var.element_depends_on[s.element]]
            for d in s.var.depends_on:
                deps += [index_of[n] for n in _element_names_of(definition, d)]
            outputs.append(f'      <Unknown index="{s.index}" dependencies="{" ".join(map(str, deps))}"/>')
        if s.var.causality in ("output", "calculatedParameter"):
            initial.append(f'      <Unknown index="{s.index}"/>')
    derivatives = "true" if provides_directional_derivative(definition) else "false"
    sources = "\n".join(f'        <File name="{f}"/>' for f in source_files)
    body = f"""  <CoSimulation modelIdentifier="{definition.IDENTIFIER}" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="false" providesDirectionalDerivative="{derivatives}" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false">
    <SourceFiles>
{sources}
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
{chr(10).join(units)}
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="events: instantiation, one-time notices (several controller samples in one step)"/>
    <Category name="logStatusError" description="errors: every refused call, with the variable and value; reported whatever the setting"/>
    <Category name="logAll" description="all of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="{_fmt(definition.STOP_TIME)}" stepSize="{_fmt(definition.STEP_SIZE)}"/>
  <ModelVariables>
{chr(10).join(_scalar_xml(s) for s in scalars)}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{chr(10).join(outputs)}
    </Outputs>
    <InitialUnknowns>
{chr(10).join(initial)}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""
    guid = "{" + str(uuid.uuid5(SOURCE_NAMESPACE, definition.IDENTIFIER + body)) + "}"
    head = f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{definition.IDENTIFIER}" guid="{guid}" description={quoteattr(definition.DESCRIPTION)} generationTool="{generation_tool}" variableNamingConvention="structured" numberOfEventIndicators="0">
"""
    return head + body, guid


def _element_names_of(definition, name):
    for v in definition.VARIABLES:
        if v.name == name:
            return v.element_names()
    raise KeyError(f"{definition.IDENTIFIER}: depends_on names unknown variable {name!r}")
