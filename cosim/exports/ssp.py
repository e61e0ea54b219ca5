"""SSP 1.0 export of the closed loop (mission -> controller -> plant -> controller) for a
scenario: SystemStructure.ssd with the connections and the scenario's start values, and the
FMUs under resources/ (docs/platforms.md#other-importers, docs/link.md#ssp).

The start values are written twice from the same table, because importers read different
places: each component's inline binding (libcosim applies a component's first set, Ecos the
set it is told by name: all are named after the scenario), and the system's binding to
resources/scenario.ssv, the whole scenario with names `component.variable` (what
fmpy.ssp.simulate_ssp takes as its parameter_set)."""
import os
from pathlib import Path
import tempfile
import zipfile
from xml.sax.saxutils import quoteattr

from ..artifacts import mission_fmu
from ..loop.connections import element_connections
from ..run import controller_start_values, flown_fmus, plant_start_values
from ..time_grid import is_whole
from ..laws.registry import NAMES as CONTROLLERS
from .ssv import SSV_NAMESPACE, parameter_set, ssv_document

NS = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
      'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
      f'xmlns:ssv="{SSV_NAMESPACE}" '
      # libcosim reads the fixed step from this annotation (its namespace must be declared here)
      'xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"')
SCENARIO_SSV = "resources/scenario.ssv"


class SspExportError(ValueError):
    pass


def _indexed(name, n):
    return [f"{name}[{i}]" for i in range(1, n + 1)]


def loop_connections(controller):
    """(from component, from variable, to component, to variable) of the loop, element by
    element: the wiring the master flies (cosim/loop/connections.py)."""
    return element_connections(controller)


def loop_parameters(scenario, controller):
    """{component: {variable base name: value or list}}: initial state, model and tuning."""
    return {"mission": {}, "plant": plant_start_values(scenario),
            controller: controller_start_values(scenario, controller)}


def scalar_parameters(values, variable_names):
    """Base names to the FMU's scalar names: a name the FMU has as such is a scalar, else the
    values go to name[1], name[2], ..."""
    out = {}
    for name, value in values.items():
        if name in variable_names:
            out[name] = value[0] if isinstance(value, (list, tuple)) else value
        else:
            out.update(dict(zip(_indexed(name, len(value)), value)))
    return out


def check_expressible(scenario, h):
    """The SSP loop is a fixed-step loop with direct connections: no transport delay, no
    float32 framing, no faults. Refuse what it cannot say, and say why."""
    link = scenario.link
    if link.mode == "free-running":
        from ..loop.link import SerialLink
        delay = SerialLink(link).nominal_delay()
        steps = delay / h
        detail = (f"{delay * 1e3:.3f} ms = {steps:.3f} steps of {h * 1e3:g} ms, not a whole number"
                  if not is_whole(steps) else
                  f"{delay * 1e3:.3f} ms, a transport delay that SSP connections cannot carry")
        raise SspExportError(f"export-ssp: scenario {scenario.name} uses a free-running link (delay {detail}); "
                             "the SSP loop is fixed-step with direct connections: export it with link.mode = "
                             "\"lock-step\"")
    if link.bit_error_rate > 0 or link.drop_rate > 0:
        raise SspExportError(f"export-ssp: scenario {scenario.name} injects link faults, which SSP connections "
                             "cannot carry; set link.bit_error_rate and link.drop_rate to 0")
    if not is_whole(scenario.Ts / h):
        raise SspExportError(f"export-ssp: Ts = {scenario.Ts} s is not a whole number of {h} s steps")


def _connector(name, kind, vtype="Real"):
    return f'        <ssd:Connector name={quoteattr(name)} kind="{kind}"><ssc:{vtype}/></ssd:Connector>'


def bound_parameters(scenario, controller, fmus):
    """{component: {scalar name: value}}: the values every binding of the export carries."""
    from fmpy import read_model_description
    return {comp: scalar_parameters(values, {v.name for v in read_model_description(str(fmus[comp])).modelVariables})
            for comp, values in loop_parameters(scenario, controller).items()}


def scenario_ssv(scenario, params):
    """resources/scenario.ssv: every component's values, named component.variable."""
    return ssv_document(scenario.name, {f"{comp}.{k}": v for comp, values in params.items() for k, v in values.items()})


def system_structure(scenario, controller, h, params):
    connections = loop_connections(controller)
    comps = []
    for comp in ("mission", controller, "plant"):
        conns = [_connector(tv, "input") for fc, fv, tc, tv in connections if tc == comp]
        conns += [_connector(fv, "output") for fc, fv, tc, tv in connections if fc == comp]
        seen, unique = set(), []
        for line in conns:
            if line not in seen:
                seen.add(line)
                unique.append(line)
        bindings = ""
        if params[comp]:
            bindings = f"""
      <ssd:ParameterBindings>
        <ssd:ParameterBinding>
          <ssd:ParameterValues>
{parameter_set(scenario.name, params[comp], indent=" " * 12)}
          </ssd:ParameterValues>
        </ssd:ParameterBinding>
      </ssd:ParameterBindings>"""
        comps.append(f"""    <ssd:Component name="{comp}" type="application/x-fmu-sharedlibrary" source="resources/{comp}.fmu">
      <ssd:Connectors>
{chr(10).join(unique)}
      </ssd:Connectors>{bindings}
    </ssd:Component>""")
    links = "\n".join(f'      <ssd:Connection startElement="{fc}" startConnector={quoteattr(fv)} '
                      f'endElement="{tc}" endConnector={quoteattr(tv)}/>' for fc, fv, tc, tv in connections)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription {NS} version="1.0" name={quoteattr(f"uam-{scenario.name}-{controller}")}>
  <ssd:System name="uam" description={quoteattr(f"scenario {scenario.name}, controller {controller}, lock-step loop")}>
    <ssd:ParameterBindings>
      <ssd:ParameterBinding source="{SCENARIO_SSV}"/>
    </ssd:ParameterBindings>
    <ssd:Elements>
{chr(10).join(comps)}
    </ssd:Elements>
    <ssd:Connections>
{links}
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="{float(scenario.stop_time)!r}">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm>
          <osp:FixedStepAlgorithm baseStepSize="{float(h)!r}"/>
        </osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""


def export_ssp(scenario, controller, path, fmus, h=None):
    """Write the .ssp archive; the mission FMU is built for this scenario. h: the system's
    communication step (default the plant's own, as our master's)."""
    from ..scenario import communication_step
    h = h or communication_step()
    if controller not in CONTROLLERS:
        raise SspExportError(f"export-ssp: unknown controller {controller!r}; known: {', '.join(CONTROLLERS)}")
    check_expressible(scenario, h)
    path = Path(path)
    if path.is_dir():
        raise SspExportError(f"export-ssp: {path} is a folder; give the name of the .ssp file to write")
    with tempfile.TemporaryDirectory() as tmp:
        # the controller's FMU is the variant of the scenario's solve, under the law's own name
        fmus = {**fmus, controller: flown_fmus(scenario, controller, fmus)["controller"],
                "mission": mission_fmu(scenario, tmp)}
        # A hidden file of our own beside the target, so the rename is atomic and no file of
        # the user's (say paper.ssp.tmp) is ever overwritten; removed on any failure.
        handle, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(handle)
        tmp_ssp = Path(tmp_name)
        try:
            with zipfile.ZipFile(tmp_ssp, "w", zipfile.ZIP_DEFLATED) as z:
                params = bound_parameters(scenario, controller, fmus)
                z.writestr("SystemStructure.ssd", system_structure(scenario, controller, h, params))
                z.writestr(SCENARIO_SSV, scenario_ssv(scenario, params))
                z.write(fmus["mission"], "resources/mission.fmu")
                z.write(fmus["plant"], "resources/plant.fmu")
                z.write(fmus[controller], f"resources/{controller}.fmu")
            os.chmod(tmp_ssp, 0o666 & ~_umask())    # mkstemp makes 0600; an export is for sharing
            tmp_ssp.replace(path)
        finally:
            tmp_ssp.unlink(missing_ok=True)
    return path


def _umask():
    mask = os.umask(0)
    os.umask(mask)
    return mask
