"""The FMUs, built if needed: the runtime's door into cosim.fmubuild (which loads CasADi),
entered only when a function here is called, never at import time. The scenario a mission
FMU plays is handed to the builder from here. (The codec's door is codec_library.py.)"""
from .laws.registry import NAMES as CONTROLLERS
from .laws.solves import DEFAULT_SOLVE, variant_name

FMU_NAMES = ("plant", *CONTROLLERS, "mission")
DEFAULT_SCENARIO = "paper"   # the mission the build home's mission.fmu plays


def build_all(out_dir=None, force=False, names=FMU_NAMES, log=print, solve=DEFAULT_SOLVE, prebuilt=False):
    """Build (or find up to date) each named FMU; [BuildResult]. Default folder: the build home.
    solve: the controllers' computed-torque solve (cosim/laws/solves.py; another than the
    default builds the variants of the laws that have one, into the build home's subfolder).
    prebuilt: an FMU the build home lacks is taken from the wheel's prebuilt ones (cosim/prebuilt.py)
    when it has it, and without the tools to build, the build home's own FMU is used unchecked."""
    from .fmubuild.builder import build_fmu
    from .fmubuild.tools import missing_build_tools
    results = []
    for name in names:
        found = _without_a_build(name, out_dir, force, solve) if prebuilt else None
        if found is None:
            why = missing_build_tools()
            if why:
                raise _build_error(why)
            found = build_fmu(name, out_dir, force, scenario=_default_scenario() if name == "mission" else None,
                              started=log, **({} if solve == DEFAULT_SOLVE else {"solve": solve}))
        log(f"{name}: {_state(found)} {found.path}{_missing_note(found.missing)}")
        results.append(found)
    return results


def _without_a_build(name, out_dir, force, solve):
    """The FMU to fly without building: the build home's own when the tools to check it are
    missing and this version made it, else the prebuilt one where the build home has none or
    cannot be checked; None: build (or check) it. The build home is never written here."""
    from .build_paths import build_home
    from .fmubuild.builder import BuildResult
    from .fmubuild.tools import missing_build_tools
    from .prebuilt import generated_by_version, prebuilt_fmu
    if force or out_dir is not None or solve != DEFAULT_SOLVE:
        return None
    home = build_home() / f"{name}.fmu"
    if home.exists():
        if not missing_build_tools():
            return None
        if generated_by_version(home):
            return BuildResult(name, home, False)
    ready = prebuilt_fmu(name)
    return BuildResult(name, ready, False) if ready else None


def _state(result):
    if result.rebuilt:
        return "built"
    from .prebuilt import PREBUILT_DIR
    return "prebuilt" if PREBUILT_DIR in result.path.parents else "up to date"


def _build_error(why):
    from .fmubuild.definitions import BuildError
    return BuildError(why)


def fmu_paths(out_dir=None, force=False, names=None, log=None, solve=DEFAULT_SOLVE, prebuilt=True):
    """{name: path} of the named FMUs (default: all), built if needed (prebuilt: the wheel's
    FMUs are used where the build home has none); log: a line per FMU."""
    return {r.name: r.path for r in build_all(out_dir, force=force, names=names or FMU_NAMES,
                                               log=log or (lambda _: None), solve=solve, prebuilt=prebuilt)}


def solve_variant_fmus(solve, log=None):
    """{law: path} of the controller FMUs built with `solve` (nothing for the default's, whose
    FMUs are the project's); only laws with a computed-torque map have a variant."""
    from .laws.registry import law
    if solve == DEFAULT_SOLVE:
        return {}
    return fmu_paths(names=[n for n in CONTROLLERS if law(n).computed_torque], log=log, solve=solve)


def with_variants(fmus, solves, log=None):
    """fmus and, for each of `solves` other than the default, the laws' FMUs built with it
    under their variant names (cosim/laws/solves.py variant_name), built if needed: what a
    flight of those solves is given, so it picks its FMU by name alone (cosim/run.py fmu_name)."""
    from .laws.registry import law
    out = dict(fmus)
    for solve in sorted(set(solves) - {DEFAULT_SOLVE}):
        if any(law(n).computed_torque and variant_name(n, solve) not in out for n in CONTROLLERS):
            out.update({variant_name(n, solve): p for n, p in solve_variant_fmus(solve, log=log).items()})
    return out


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
    return {r.name: r.path for r in build_all(force=force, log=lambda *_: None, prebuilt=True)}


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
