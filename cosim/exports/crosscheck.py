"""`uam-cosim export-crosscheck OUT`: the four FMUs in the FMI Cross-Check layout,

    OUT/fmus/2.0/<cs|me>/<platform>/uam-cosim/<version>/<model>/
        <model>.fmu  <model>_ref.csv  <model>_ref.opt  [<model>_in.csv]  README.md

each FMU simulated standalone by FMPy from the short stimulus of its _in.csv (the mission FMU
has no inputs) with the FMU's own start values, the reference being FMPy's result: every FMU
as co-simulation at the laws' sampling period, and the plant also as Model Exchange,
integrated by FMPy's CVODE. The rules
(modelica/fmi-cross-check, FMI-CROSS-CHECK-RULES.md): CSV names quoted and exactly the
model description's, first column time, at most about 10 variables, files under 1 MB, FMUs
under 10 MB; the .opt's StartTime, StopTime, StepSize and RelTol (fmpy.util.read_ref_opt_file
reads it back before the folder is kept).

A reference is placed only under the platform whose binary produced it: the host's (linux64 on
an x86_64 Linux), and win64 where mingw-w64 and wine are installed, by replaying FMPy's very
calls on the win64 DLL (crosscheck_replay.py; only co-simulation: the Model Exchange result is
CVODE's, inside FMPy). The cross-check has no folder name for ARM Linux; the folder's README
says which platforms are there and why."""
from dataclasses import dataclass
from pathlib import Path
import platform
import shutil

import numpy as np

from .. import __version__
from ..laws.registry import NAMES

TOOL = "uam-cosim"
STEP = 0.004            # the controllers' sampling period Ts, a multiple of the plant's 1 ms
CROSS_CHECK_PLATFORMS = ("c-code", "darwin64", "linux32", "linux64", "win32", "win64")


class CrossCheckError(ValueError):
    """OUT cannot be written; the message names it."""


@dataclass
class Case:
    model: str
    stop_time: float
    output_interval: float
    outputs: list           # at most ~10 of the important outputs, as the rules recommend
    description: str
    inputs: np.ndarray = None   # structured: time + every input of the FMU
    interface: str = "cs"       # the cross-check's folder: cs (co-simulation) or me (Model Exchange)
    rel_tol: float = 1e-4       # CVODE's relative tolerance for Model Exchange (the rules' default RelTol)


def host_platform():
    """The cross-check platform name of the machine the references are computed on."""
    system, machine = platform.system(), platform.machine().lower()
    if system == "Linux" and machine in ("x86_64", "amd64"):
        return "linux64"
    if system == "Windows" and machine in ("amd64", "x86_64"):
        return "win64"
    if system == "Darwin" and machine == "x86_64":
        return "darwin64"
    raise CrossCheckError(f"export-crosscheck: the FMI cross-check has no platform folder for {system} {machine}")


def _table(names, rows):
    """A structured array (time first, then names) from rows of numbers; repeated times are steps."""
    dtype = [("time", float)] + [(n, float) for n in names]
    return np.array([tuple(r) for r in rows], dtype=dtype)


def _hover():
    from ..analysis.equilibrium import hover_equilibrium
    q, gamma = hover_equilibrium(position=(0.0, 0.0, 1.0))
    return np.asarray(q, float), np.asarray(gamma, float)


def plant_case():
    """From rest on the floor (the FMU's start), the rotors at 5 % above the hover thrust, and
    rotor 1 stepped up by 0.05 N at 1 s: lift-off, then a roll and pitch."""
    _, gamma = _hover()
    names = [f"Gamma[{k}]" for k in range(1, 8)] + [f"delta[{k}]" for k in range(1, 10)]
    lift = np.concatenate([gamma[:4] * 1.05, gamma[4:]])
    stepped = lift + np.eye(7)[0] * 0.05
    rows = [[t, *g, *np.zeros(9)] for t, g in ((0.0, lift), (1.0, lift), (1.0, stepped), (2.0, stepped))]
    outputs = [f"q[{k}]" for k in (1, 2, 4, 5, 6, 7, 8, 9)] + ["qd[6]", "p_ee[3]"]
    return Case("plant", 2.0, STEP, outputs, plant_case.__doc__, _table(names, rows))


def controller_case(law):
    """The measured state held at the hover at 1 m; the height reference stepped to 1.2 m at
    0.5 s (its rate and acceleration zero): the commands and the tracking errors as the law,
    its integral included, answers."""
    q, _ = _hover()
    names = ([f"q[{k}]" for k in range(1, 10)] + [f"qd[{k}]" for k in range(1, 10)]
             + [f"q_r[{k}]" for k in range(1, 8)] + [f"qd_r[{k}]" for k in range(1, 8)]
             + [f"qdd_r[{k}]" for k in range(1, 8)])
    ref = q[2:].copy()
    stepped = ref + np.eye(7)[3] * 0.2
    rows = [[t, *q, *np.zeros(9), *r, *np.zeros(14)] for t, r in ((0.0, ref), (0.5, ref), (0.5, stepped), (2.0, stepped))]
    outputs = [f"Gamma[{k}]" for k in range(1, 8)] + ["e[2]", "e[3]", "e[4]"]
    return Case(law, 2.0, STEP, outputs, controller_case.__doc__, _table(names, rows))


def mission_case():
    """No inputs: the paper's reference (resources/) over its climb to 1 m and the start of
    the first path leg at 10 s."""
    outputs = [f"q_r[{k}]" for k in range(1, 8)] + ["qd_r[2]", "qd_r[3]", "qd_r[4]"]
    return Case("mission", 12.0, 0.02, outputs, mission_case.__doc__)


def plant_model_exchange_case():
    """The plant's stimulus as in co-simulation, its equations integrated by CVODE at a
    relative tolerance of 1e-6 (it then stays within 3e-5 of the co-simulation's RK4)."""
    case = plant_case()
    case.interface, case.rel_tol, case.description = "me", 1e-6, plant_case.__doc__ + plant_model_exchange_case.__doc__
    return case


def cases():
    return [plant_case(), *(controller_case(law) for law in NAMES), mission_case(), plant_model_exchange_case()]


def simulate(fmu, case, instance=None):
    """FMPy's result for the case; instance: an FMU2Slave already instantiated on the FMU
    unzipped in the folder `fmu` (the cross-check replay's recorder)."""
    import fmpy
    if instance is not None:
        return fmpy.simulate_fmu(str(fmu), fmi_type="CoSimulation", fmu_instance=instance, step_size=STEP,
                                 stop_time=case.stop_time, output_interval=case.output_interval,
                                 input=case.inputs, output=case.outputs, validate=True)
    if case.interface == "me":
        return fmpy.simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode", relative_tolerance=case.rel_tol,
                                 stop_time=case.stop_time, output_interval=case.output_interval,
                                 input=case.inputs, output=case.outputs, validate=True)
    return fmpy.simulate_fmu(str(fmu), step_size=STEP, stop_time=case.stop_time, output_interval=case.output_interval,
                             input=case.inputs, output=case.outputs, validate=True)


def _write_opt(path, case):
    path.write_text(f"StartTime, 0.0\nStopTime, {case.stop_time!r}\nStepSize, {STEP!r}\nRelTol, {case.rel_tol!r}\n"
                    f"OutputIntervalLength, {case.output_interval!r}\n")


def _carries(fmu, folder):
    import zipfile
    with zipfile.ZipFile(fmu) as z:
        return any(n.startswith(f"binaries/{folder}/") for n in z.namelist())


def _binaries(fmu):
    import zipfile
    with zipfile.ZipFile(fmu) as z:
        return sorted({n.split("/")[1] for n in z.namelist() if n.startswith("binaries/") and n.count("/") >= 2})


def _model_readme(case, fmu, platform, recorded_on=None):
    """recorded_on: the platform whose FMPy run's calls were replayed on `platform`'s binary."""
    inputs = f"`{case.model}_in.csv` (linear between rows, a repeated time is a step)" if case.inputs is not None \
        else "none (the FMU has no inputs)"
    how = f"as Model Exchange by CVODE, relative tolerance {case.rel_tol:g}" if case.interface == "me" \
        else f"as co-simulation, fixed communication step {STEP:g} s"
    computed = f"computed by this FMU's {platform} binary" + (
        f" under wine, making the very FMI calls FMPy made with the {recorded_on} binary" if recorded_on else "")
    return (f"# {case.model}\n\n{' '.join(case.description.split())}\n\n"
            f"- Simulated by FMPy standalone {how}, 0 .. {case.stop_time:g} s, "
            f"outputs every {case.output_interval:g} s, every parameter at its start value.\n"
            f"- Inputs: {inputs}.\n"
            f"- Reference: `{case.model}_ref.csv`, {computed}.\n"
            f"- Binaries in the FMU: {', '.join(_binaries(fmu))}; the FMU carries its C sources too.\n")


def _top_readme(host, fmus, replayed, why_not):
    """replayed: the platforms whose references came from the replay; why_not: why win64 is not there."""
    written = [host, *replayed]
    others = sorted({b for f in fmus.values() for b in _binaries(f)} - set(written))
    replay = (f" Under {', '.join(replayed)}, each co-simulation reference was computed by that platform's binary, "
              f"run under wine by a small importer that makes the very FMI calls, with the same arguments, that FMPy "
              f"made with the {host} binary; the Model Exchange reference is {host}'s only (CVODE runs inside FMPy).") \
        if replayed else f" No win64 references: {why_not}."
    return (f"# uam-cosim {__version__}: FMI 2.0 FMUs for the FMI Cross-Check\n\n"
            f"`fmus/2.0/cs/<platform>/{TOOL}/{__version__}/` holds the plant, the control laws ({', '.join(NAMES)}) and the "
            f"mission as co-simulation, and `fmus/2.0/me/{host}/{TOOL}/{__version__}/` the plant as Model Exchange, "
            f"each with the stimulus it was simulated with (`_in.csv`), the result (`_ref.csv`) and the "
            f"options that reproduce it (`_ref.opt`).\n\n"
            f"Platforms: results for **{', '.join(written)}**, each produced by that platform's binary (FMPy "
            f"loading the {host} one).{replay} The FMUs also carry {', '.join(others) or 'no other'} binaries; "
            f"a reference is listed only under a platform whose binary produced it, and the cross-check has no "
            f"platform folder for ARM Linux (aarch64-linux) at all.\n\n"
            f"Check the folder with `python -m fmpy.cross_check.validate_vendor_repo OUT`.\n")


def _write_case(base, case, fmu_source, result, platform, recorded_on=None):
    from fmpy.util import read_ref_opt_file, write_csv
    folder = base / "fmus" / "2.0" / case.interface / platform / TOOL / __version__ / case.model
    folder.mkdir(parents=True)
    fmu = folder / f"{case.model}.fmu"
    shutil.copyfile(fmu_source, fmu)
    if case.inputs is not None:
        write_csv(folder / f"{case.model}_in.csv", case.inputs)
    write_csv(folder / f"{case.model}_ref.csv", result(fmu))
    _write_opt(folder / f"{case.model}_ref.opt", case)
    read_ref_opt_file(folder / f"{case.model}_ref.opt")
    (folder / "README.md").write_text(_model_readme(case, fmu, platform, recorded_on))


def _win64_references(fmus, host):
    """{model: the win64 binary's result} for the co-simulation cases, and why none if so."""
    from .crosscheck_replay import ReplayUnavailable, win64_replayer, win64_results
    if host == "win64":
        return {}, "the host is win64"
    try:
        replayer = win64_replayer()
    except ReplayUnavailable as e:
        return {}, str(e)
    chosen = [c for c in cases() if c.interface == "cs" and _carries(fmus[c.model], "win64")]
    if not chosen:
        return {}, "the FMUs carry no win64 binary"
    runs = [(fmus[c.model], lambda unzipped, instance, c=c: simulate(unzipped, c, instance)) for c in chosen]
    return {c.model: other for c, (_, other) in zip(chosen, win64_results(replayer, runs))}, ""


def export_crosscheck(out, fmus):
    """Write the folder OUT (which must not exist) from fmus {name: path}. Returns OUT."""
    from ..results.folders import atomic_folder
    out = Path(out)
    if out.exists():
        raise CrossCheckError(f"export-crosscheck: {out} already exists; remove it or choose another name")
    if not out.parent.is_dir():
        raise CrossCheckError(f"export-crosscheck: the folder {out.parent} does not exist")
    host = host_platform()
    for name, fmu in fmus.items():
        if not _carries(fmu, host):
            raise CrossCheckError(f"export-crosscheck: {fmu} carries no {host} binary")
    win64, why_not = _win64_references(fmus, host)
    with atomic_folder(out) as tmp:
        for case in cases():
            _write_case(tmp, case, fmus[case.model], lambda fmu, case=case: simulate(fmu, case), host)
            if case.interface == "cs" and case.model in win64:
                _write_case(tmp, case, fmus[case.model], lambda _, r=win64[case.model]: r, "win64", host)
        (tmp / "README.md").write_text(_top_readme(host, fmus, ["win64"] if win64 else [], why_not))
    return out
