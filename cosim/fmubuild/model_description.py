"""modelDescription.xml (FMI 2.0 co-simulation, and Model Exchange for an FMU whose variables
declare continuous states) from an FMU definition."""
import uuid
from xml.sax.saxutils import quoteattr

from .function_indexes import provides_directional_derivative
from .variables import UNITS, continuous_states, expand

SOURCE_NAMESPACE = uuid.UUID("6f1d2b4e-0c1a-4d6e-9a55-2b7c9f6e8a10")


def _fmt(value):
    return repr(float(value)) if not isinstance(value, bool) else ("true" if value else "false")


def _scalar_xml(s, derivative_of):
    """derivative_of: the index of the state this scalar is the derivative of, or None."""
    v = s.var
    attrs = f'name={quoteattr(s.name)} valueReference="{s.vr}" causality="{v.causality}" ' \
            f'variability="{v.variability}"'
    if v.causality in ("output", "calculatedParameter", "local"):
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
        if derivative_of is not None:
            inner.append(f'derivative="{derivative_of}"')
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
    states, derivatives = continuous_states(definition.VARIABLES)
    state_of = {d.name: x.index for x, d in zip(states, derivatives)}
    # Dependencies on the knowns: inputs, and for Model Exchange the states. A definition with
    # states computes them from its model (definition.dependencies()); else each Variable says.
    declared = declared_dependencies(definition)

    def unknown(s):
        deps = [index_of[n] for n in dependency_names(definition, s, declared)]
        return f'      <Unknown index="{s.index}" dependencies="{" ".join(map(str, sorted(deps)))}"/>'
    outputs = [unknown(s) for s in scalars if s.var.causality == "output"]
    # The states and their derivatives are computed at initialization (FMI 2.0, 2.2.8): q and qd
    # are outputs already, qdd is added.
    initial = [f'      <Unknown index="{s.index}"/>' for s in scalars
               if s.var.causality in ("output", "calculatedParameter") or s.name in state_of]
    derivatives_xml = ""
    if states:
        derivatives_xml = "    <Derivatives>\n" + "\n".join(unknown(d) for d in derivatives) + "\n    </Derivatives>\n"
    cs_derivatives = "true" if provides_directional_derivative(definition, "CoSimulation") else "false"
    sources = "\n".join(f'        <File name="{f}"/>' for f in source_files)
    model_exchange = ""
    if states:
        me_derivatives = "true" if provides_directional_derivative(definition, "ModelExchange") else "false"
        model_exchange = f"""  <ModelExchange modelIdentifier="{definition.IDENTIFIER}" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="false" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="{me_derivatives}">
    <SourceFiles>
{sources}
    </SourceFiles>
  </ModelExchange>
"""
    body = f"""{model_exchange}  <CoSimulation modelIdentifier="{definition.IDENTIFIER}" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="false" providesDirectionalDerivative="{cs_derivatives}" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false">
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
{chr(10).join(_scalar_xml(s, state_of.get(s.name)) for s in scalars)}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{chr(10).join(outputs)}
    </Outputs>
{derivatives_xml}    <InitialUnknowns>
{chr(10).join(initial)}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""
    guid = "{" + str(uuid.uuid5(SOURCE_NAMESPACE, definition.IDENTIFIER + getattr(definition, 'VARIANT', '') + body)) + "}"
    head = f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{definition.IDENTIFIER}" guid="{guid}" description={quoteattr(definition.DESCRIPTION)} generationTool="{generation_tool}" variableNamingConvention="structured" numberOfEventIndicators="{getattr(definition, 'EVENT_INDICATORS', 0)}">
"""
    return head + body, guid


def declared_dependencies(definition):
    """A definition with states computes its dependencies from its model; else None (each
    Variable says)."""
    return definition.dependencies() if hasattr(definition, "dependencies") else None


def dependency_names(definition, s, declared):
    """The scalars (by name) the unknown scalar s depends on directly; declared: as
    declared_dependencies gives it."""
    if declared is not None:
        return list(declared[s.name])
    names = []
    if s.var.element_depends_on is not None:
        names += s.var.element_depends_on[s.element]
    for d in s.var.depends_on:
        names += _element_names_of(definition, d)
    return names


def _element_names_of(definition, name):
    for v in definition.VARIABLES:
        if v.name == name:
            return v.element_names()
    raise KeyError(f"{definition.IDENTIFIER}: depends_on names unknown variable {name!r}")
