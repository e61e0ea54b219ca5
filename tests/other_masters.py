"""Running FMUs and SSP files in the two other masters: fmpy.ssp and libcosim."""
import numpy as np


def fmpy_ssp(ssp_path, stop_time, h, record):
    """fmpy.ssp.simulate_ssp with the SSP's own parameter bindings (simulate_ssp reads the
    bindings but applies only the parameter_set it is given, so we hand them over)."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssd

    class Entry:
        def __init__(self, name, value):
            self.name, self.value = name, value

    class ParameterSet:
        parameters = []

    ps = ParameterSet()
    ps.parameters = []
    for comp in read_ssd(str(ssp_path)).system.elements:
        for binding in comp.parameterBindings:
            for values in binding.parameterValues:
                for p in values.parameters:
                    # simulate_ssp turns Boolean values with value != 0.0: give it numbers
                    value = {"true": 1.0, "false": 0.0}.get(str(p.value).lower(), p.value)
                    ps.parameters.append(Entry(f"{comp.name}.{p.name}", value))
    result = simulate_ssp(str(ssp_path), stop_time=stop_time, step_size=h, parameter_set=ps)
    n = int(round(stop_time / h))      # simulate_ssp's accumulated time can add a last step
    comp, base = record
    names = [n_ for n_ in result.dtype.names if n_.startswith(f"{comp}.{base}[")]
    names.sort(key=lambda s: int(s.split("[")[1][:-1]))
    # a row holds the values after the step that starts at its time
    return np.column_stack([result["time"][:n] + h] + [result[c][:n] for c in names])


def libcosim_execution(ssp_path=None, h=1e-3):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)
    if ssp_path is not None:
        return CosimExecution.from_ssp_file(str(ssp_path), step_size=int(round(h * 1e9)))
    return CosimExecution.from_step_size(int(round(h * 1e9)))


def libcosim_ssp(ssp_path, stop_time, h, record):
    """Rows [t, record values] at every step of libcosim's fixed-step run of the SSP file."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimObserver import CosimObserver
    ex = libcosim_execution(ssp_path, h)
    n = int(round(stop_time / h))
    obs = CosimObserver.create_time_series(buffer_size=n + 10)
    ex.add_observer(obs)
    index = {i.name.decode(): i.index for i in ex.slave_infos()}
    comp, base = record
    refs = {v.name.decode(): v.reference for v in ex.slave_variables(index[comp])}
    names = sorted((k for k in refs if k.startswith(base + "[")), key=lambda s: int(s.split("[")[1][:-1]))
    for name in names:
        obs.start_time_series(index[comp], refs[name], CosimVariableType.REAL)
    assert ex.simulate_until(int(round(stop_time * 1e9)))
    columns = []
    for name in names:
        _, steps, values = obs.time_series_real_samples(index[comp], refs[name], 1, n)
        columns.append(values)
    return np.column_stack([np.arange(1, n + 1) * h] + columns)
