"""The FMUs, built if needed: the runtime's door into cosim.fmubuild (which loads CasADi),
entered only when a function here is called, never at import time. The scenario a mission
FMU plays is handed to the builder from here. (The codec's door is codec_library.py.)"""
from .laws.registry import NAMES as CONTROLLERS
from .laws.solves import DEFAULT_SOLVE

FMU_NAMES = ("plant", *CONTROLLERS, "mission")
DEFAULT_SCENARIO = "paper"   # the mission the build home's mission.fmu plays


def build_all(out_dir=None, force=False, names=FMU_NAMES, log=print, solve=DEFAULT_SOLVE):
    """Build (or find up to date) each named FMU; [BuildResult]. Default folder: the build home.
    solve: the controllers' computed-torque solve (cosim/laws/solves.py; another than the
    default builds the variants of the laws that have one, into the build home's subfolder)."""
    from .fmubuild.builder import build_fmu
    results = []
    for name in names:
        result = build_fmu(name, out_dir, force, scenario=_default_scenario() if name == "mission" else None,
                           **({} if solve == DEFAULT_SOLVE else {"solve": solve}))
        log(f"{name}: {'built' if result.rebuilt else 'up to date'} {result.path}{_missing_note(result.missing)}")
        results.append(result)
    return results


def fmu_paths(out_dir=None, force=False, names=None, log=None, solve=DEFAULT_SOLVE):
    """{name: path} of the named FMUs (default: all), built if needed; log: a line per FMU."""
    return {r.name: r.path for r in build_all(out_dir, force=force, names=names or FMU_NAMES,
                                               log=log or (lambda _: None), solve=solve)}


def solve_variant_fmus(solve, log=None):
    """{law: path} of the controller FMUs built with `solve` (nothing for the default's, whose
    FMUs are the project's); only laws with a computed-torque map have a variant."""
    from .laws.registry import law
    if solve == DEFAULT_SOLVE:
        return {}
    return fmu_paths(names=[n for n in CONTROLLERS if law(n).computed_torque], log=log, solve=solve)


def _missing_note(missing):
    """One clause for the platforms a build left out, each with why (for a compiler not
    installed, the package that brings it; for a broken one, its error)."""
    if not missing:
        return ""
    return "; without " + ", ".join(f"{p.folder} ({why})" for p, why in missing)


def fmi3_twins(fmi2_paths, force=False, log=None, host_only=False):
    """{name: path} of the FMI 3.0 twins of the given FMI 2.0 FMUs ({name: path}), each built
    beside its FMU, in fmi3/, if needed (docs/platforms.md#fmi-3); log: a line per FMU.
    host_only: with the host's binary alone, in fmi3-host/ (the tests')."""
    from .fmubuild.builder3 import build_fmu3
    out = {}
    for name, fmi2 in fmi2_paths.items():
        out[name], rebuilt = build_fmu3(fmi2, force=force, host_only=host_only)
        if log:
            log(f"{name} (FMI 3.0): {'built' if rebuilt else 'up to date'} {out[name]}")
    return out


def fmi3_fmus(names=None, force=False, log=None):
    """{name: path} of the FMI 3.0 twins of the build home's FMUs (default: all)."""
    return fmi3_twins(fmu_paths(names=names, force=force), force, log)


def fmus(force=False):
    """{name: path} of the project's FMUs in the build home, built if needed."""
    return {r.name: r.path for r in build_all(force=force, log=lambda *_: None)}


def firmware(force=False, solve=DEFAULT_SOLVE):
    """The PIL firmware ELF (cosim/fmubuild/firmware.py) with the computed-torque solve `solve`,
    built if needed."""
    from .fmubuild.firmware import build_firmware
    return build_firmware(force=force, log=lambda *_: None, solve=solve)


def mission_fmu(scenario, out_dir, fmu_name="mission"):
    """A mission FMU that plays `scenario`, built into out_dir; its path."""
    from .fmubuild.builder import build_fmu
    return build_fmu("mission", out_dir, scenario=scenario, fmu_name=fmu_name).path


def _default_scenario():
    from . import scenario
    return scenario.load(DEFAULT_SCENARIO)
