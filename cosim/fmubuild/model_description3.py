"""modelDescription.xml for FMI 3.0 (co-simulation, and Model Exchange for an FMU with
continuous states) from the same definition as the FMI 2.0 one (model_description.py): its
arrays as arrays, its law's sample period as a clock (docs/platforms.md#fmi-3)."""
from xml.sax.saxutils import quoteattr

from .function_indexes import provides_directional_derivative
from .model_description import _fmt, declared_dependencies, dependency_names
from .variables import UNITS, continuous_states, expand
from .variables3 import fmi3_variables

TAG = {"time": "Float64", "float64": "Float64", "float32": "Float32", "boolean": "Boolean",
       "event_indicators": "Float64", "clock": "Clock"}


def _start(var):
    if var.type == "Boolean":
        return " ".join("true" if x else "false" for x in var.start)
    return " ".join(_fmt(x) for x in var.start)


def _unit_and_description(var):
    """One unit for the array where its elements share it; else none, and the elements' units
    said in the description (FMI 3.0 gives an array a single unit)."""
    units = var.element_units()
    if var.type != "Real" or not any(units):
        return None, var.description
    if len(set(units)) == 1:
        return units[0], var.description
    return None, f"{var.description} (units by element: {', '.join(u or '1' for u in units)})"


def _variable_xml(v, derivative_of, clock_period):
    tag = TAG[v.kind]
    if v.kind == "time":
        return '    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" unit="s" description="simulation time"/>'
    if v.kind == "event_indicators":
        return (f'    <Float64 name="{v.name}" valueReference="{v.vr}" causality="local" variability="continuous" '
                f'initial="calculated" description="Model Exchange: where the floor&apos;s force switches '
                f'(z, and max(z, -k z - c z&apos;)); 1 with the floor off">\n'
                f'      <Dimension start="{v.count}"/>\n    </Float64>')
    if v.kind == "clock":
        return (f'    <Clock name="{v.name}" valueReference="{v.vr}" causality="input" variability="discrete" '
                f'intervalVariability="fixed" intervalDecimal="{_fmt(clock_period)}" description="the law&apos;s '
                f'sample instants, every Ts from the start time (its interval is Ts); sampled inside '
                f'fmi3DoStep, as the FMU has no event mode"/>')
    var = v.var
    unit, description = _unit_and_description(var)
    attrs = [f"name={quoteattr(var.name)}", f'valueReference="{v.vr}"', f'causality="{var.causality}"',
             f'variability="{var.variability}"']
    if var.causality in ("output", "calculatedParameter", "local"):
        attrs.append('initial="calculated"')
    attrs.append(f"description={quoteattr(description)}")
    if unit:
        attrs.append(f'unit="{unit}"')
    if var.type == "Real":
        if var.min != float("-inf"):
            attrs.append(f'min="{_fmt(var.min)}"')
        if var.max != float("inf"):
            attrs.append(f'max="{_fmt(var.max)}"')
    if var.start is not None:
        attrs.append(f'start="{_start(var)}"')
    if derivative_of is not None:
        attrs.append(f'derivative="{derivative_of}"')
    head = f"    <{tag} {' '.join(attrs)}"
    if var.size == 1 and not var.name.endswith("]"):
        return head + "/>"
    return f'{head}>\n      <Dimension start="{var.size}"/>\n    </{tag}>'


def model_description3(definition, token, generation_tool):
    """The XML text. token: the instantiation token, the FMI 2.0 FMU's GUID (the binaries
    check it, and both are built from the same generated C)."""
    variables = fmi3_variables(definition)
    declared_vars = [v for v in variables if v.var is not None]
    vr_of_var = {v.name: v.vr for v in declared_vars}
    scalars = expand(definition.VARIABLES)
    var_of_scalar = {s.name: s.var.name for s in scalars}
    states, derivatives = continuous_states(definition.VARIABLES)
    # der(x) = y, by variables: the states come as whole arrays (continuous_states checks the sizes).
    derivative_of = {d.var.name: vr_of_var[x.var.name] for x, d in zip(states, derivatives)}
    state_names = {x.var.name for x in states}
    declared = declared_dependencies(definition)

    def dependencies(name):
        deps = set()
        for s in scalars:
            if s.var.name == name:
                deps |= {vr_of_var[var_of_scalar[n]] for n in dependency_names(definition, s, declared)}
        return " ".join(map(str, sorted(deps)))

    structure = [f'    <Output valueReference="{v.vr}" dependencies="{dependencies(v.name)}"/>'
                 for v in declared_vars if v.var.causality == "output"]
    structure += [f'    <ContinuousStateDerivative valueReference="{vr_of_var[name]}" dependencies="{dependencies(name)}"/>'
                  for name in dict.fromkeys(d.var.name for d in derivatives)]
    structure += [f'    <InitialUnknown valueReference="{v.vr}"/>' for v in declared_vars
                  if v.var.causality in ("output", "calculatedParameter") or v.name in state_names
                  or v.name in derivative_of]
    structure += [f'    <EventIndicator valueReference="{v.vr}"/>' for v in variables if v.kind == "event_indicators"]
    used_units = sorted({u for s in scalars if s.var.type == "Real" for u in [s.unit] if u} | {"s"})
    units = [f'    <Unit name="{u}"><BaseUnit {" ".join(f"{k}={chr(34)}{e}{chr(34)}" for k, e in UNITS[u].items())}/></Unit>'
             for u in used_units]
    common = 'canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true"'
    interfaces = ""
    if states:
        me = "true" if provides_directional_derivative(definition, "ModelExchange") else "false"
        interfaces += (f'  <ModelExchange modelIdentifier="{definition.IDENTIFIER}" {common} '
                       f'providesDirectionalDerivatives="{me}" providesAdjointDerivatives="{me}" '
                       'needsCompletedIntegratorStep="false"/>\n')
    cs = "true" if provides_directional_derivative(definition, "CoSimulation") else "false"
    interfaces += (f'  <CoSimulation modelIdentifier="{definition.IDENTIFIER}" {common} '
                   f'providesDirectionalDerivatives="{cs}" providesAdjointDerivatives="{cs}" '
                   'canHandleVariableCommunicationStepSize="true" hasEventMode="false"/>\n')
    period = next((s.start for s in scalars if s.name == "Ts"), None)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="{definition.IDENTIFIER}" instantiationToken="{token}" description={quoteattr(definition.DESCRIPTION)} generationTool="{generation_tool}" variableNamingConvention="structured">
{interfaces}  <UnitDefinitions>
{chr(10).join(units)}
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="events: instantiation, one-time notices (several controller samples in one step)"/>
    <Category name="logStatusError" description="errors: every refused call, with the variable and value; reported whatever the setting"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="{_fmt(definition.STOP_TIME)}" stepSize="{_fmt(definition.STEP_SIZE)}"/>
  <ModelVariables>
{chr(10).join(_variable_xml(v, derivative_of.get(v.name), period) for v in variables)}
  </ModelVariables>
  <ModelStructure>
{chr(10).join(structure)}
  </ModelStructure>
</fmiModelDescription>
"""
