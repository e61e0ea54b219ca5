"""export_ssp(), export_mission(), export_crosscheck(), export_fmus(): a scenario's loop, its
mission, the FMUs with reference results or the FMUs alone written as files other tools read
(docs/platforms.md)."""
from pathlib import Path

from .errors import UsageError
from .inputs import load_scenario


def export_path(command, out, default, suffix):
    """The file an export writes: never a folder, never a file that is there already."""
    out = Path(out or default)
    if out.suffix != suffix:
        raise UsageError(f"{command}: --out {out} must end in {suffix}")
    if out.is_dir():
        raise UsageError(f"{command}: --out {out} is a folder; give a file name ending in {suffix}")
    if out.exists():
        raise UsageError(f"{command}: --out {out} already exists; remove it or choose another name")
    if not out.parent.is_dir():
        raise UsageError(f"{command}: --out {out}: the folder {out.parent} does not exist")
    return out


def export_ssp(scenario, controller=None, out=None):
    """The closed loop as an SSP 1.0 archive (default SCENARIO-CONTROLLER.ssp); its path."""
    from ..artifacts import fmu_paths, with_variants
    from ..exports.ssp import export_ssp as write_ssp
    s = load_scenario(scenario)
    controller = controller or s.controller
    out = export_path("export-ssp", out, f"{s.name}-{controller}.ssp", ".ssp")
    return write_ssp(s, controller, out, with_variants(fmu_paths(), [s.solve]))


def export_mission(scenario, out=None):
    """The mission FMU that plays the scenario (default mission-SCENARIO.fmu); its path."""
    from ..artifacts import mission_fmu
    s = load_scenario(scenario)
    out = export_path("export-mission", out, f"mission-{s.name}.fmu", ".fmu")
    return mission_fmu(s, out.parent, fmu_name=out.stem)


def export_crosscheck(out):
    """The FMUs with reference results in the FMI Cross-Check layout, in the new folder `out`;
    OSError if it could not be written (nothing is kept then)."""
    from ..artifacts import fmu_paths
    from ..exports.crosscheck import CrossCheckError, export_crosscheck as write_crosscheck, host_platform
    out = Path(out)
    if out.exists():
        raise CrossCheckError(f"export-crosscheck: {out} already exists; remove it or choose another name")
    if not out.parent.is_dir():
        raise CrossCheckError(f"export-crosscheck: the folder {out.parent} does not exist")
    host_platform()          # an unsupported host is bad input, before the FMUs are built
    return write_crosscheck(out, fmu_paths())


def export_fmus(out, arm=False):
    """The project's FMUs (the build home's, else the wheel's prebuilt ones, built if neither is
    there) as <out>/<name>.fmu, out created; the paths written. ExportClash (bad input, before
    anything is built or written) if out holds one of those files; OutputError (bad input,
    nothing left written) if out cannot be written or has no room for them. arm: ARM-only copies, for
    FMI 2.0 importers on aarch64 Linux that look in binaries/linux64 (docs/platforms.md#aarch64-folder)."""
    from ..artifacts import FMU_NAMES, fmu_paths
    from ..exports.fmu_files import check_folder, check_room, refuse_clashes, write_fmu_files
    refuse_clashes(out, FMU_NAMES)
    check_folder(out)          # before the FMUs are built, if they must be
    fmus = fmu_paths()
    check_room(out, fmus)
    return write_fmu_files(out, fmus, arm=arm)
