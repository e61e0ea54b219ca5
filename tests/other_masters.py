"""Running FMUs and SSP files in other masters: fmpy.ssp, libcosim, Ecos and the FMU container
fmu-manipulation-toolbox builds from an SSP."""
from pathlib import Path

import numpy as np

from cosim.exports.ssp import SCENARIO_SSV


def _columns(ssp_path, record):
    """The scalar names of the record's port as the SSD declares them, in index order."""
    from fmpy.ssp.ssd import read_ssd
    comp, base = record
    element = next(e for e in read_ssd(str(ssp_path)).system.elements if e.name == comp)
    names = [c.name for c in element.connectors if c.name.startswith(base + "[")]
    return sorted(names, key=lambda s: int(s.split("[")[1][:-1]))


def fmpy_ssp(ssp_path, stop_time, h, record):
    """fmpy.ssp.simulate_ssp with the one argument it needs: the archive's scenario.ssv as its
    parameter_set (it applies no binding of the SSD itself)."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssv
    scenario = read_ssv(str(ssp_path), resource=SCENARIO_SSV)
    result = simulate_ssp(str(ssp_path), stop_time=stop_time, step_size=h, parameter_set=scenario)
    n = int(round(stop_time / h))      # simulate_ssp's accumulated time can add a last step
    names = [f"{record[0]}.{name}" for name in _columns(ssp_path, record)]
    # a row holds the values after the step that starts at its time
    return np.column_stack([result["time"][:n] + h] + [result[c][:n] for c in names])


def ecos_ssp(ssp_path, stop_time, h, record, parameter_set):
    """Rows [t, record values] after every step of Ecos's run of the SSP file, initialized with
    the named parameter set (Ecos applies none unless named)."""
    from ecospy import EcosLib, EcosSimulation
    EcosLib.set_log_level("warn")
    names = [f"{record[0]}::{name}" for name in _columns(ssp_path, record)]
    n = int(round(stop_time / h))
    rows = np.zeros((n, 1 + len(names)))
    with EcosSimulation(ssp_path=str(ssp_path), step_size=h) as sim:
        sim.init(parameter_set=parameter_set)
        for k in range(n):
            sim.step()
            rows[k] = [(k + 1) * h] + [sim.get_real(name) for name in names]
        sim.terminate()
    return rows


def fmu_container(ssp_path, h, record, folder):
    """The FMU container fmu-manipulation-toolbox builds from the SSP file, in `folder`, with
    the scenario's start values (its SSP reader takes none from the file: they are handed to it
    from the archive's scenario.ssv) and the record's port exposed as outputs."""
    import shutil
    from fmpy.ssp.ssd import read_ssv
    from fmu_manipulation_toolbox.assembly import Assembly
    folder = Path(folder)
    shutil.copy(ssp_path, folder / Path(ssp_path).name)
    assembly = Assembly(Path(ssp_path).name, fmu_directory=folder, default_step_size=str(h))
    embedded = f"{Path(ssp_path).stem}.dir"          # where read_ssp puts the archive's FMUs
    for p in read_ssv(str(ssp_path), resource=SCENARIO_SSV).parameters:
        comp, name = p.name.split(".", 1)
        assembly.root.add_start_value(f"{embedded}/{comp}.fmu", name, p.value)
    for name in _columns(ssp_path, record):
        assembly.root.add_output(f"{embedded}/{record[0]}.fmu", name, name)
    assembly.make_fmu()
    return folder / Path(ssp_path).with_suffix(".fmu").name


def container_run(container, stop_time, h, record_names):
    """Rows [t, values] of the container flown by fmpy at the communication step h."""
    from fmpy import simulate_fmu
    result = simulate_fmu(str(container), stop_time=stop_time, output_interval=h, output=record_names)
    return np.column_stack([result["time"][1:]] + [result[c][1:] for c in record_names])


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
