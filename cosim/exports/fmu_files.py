"""The FMUs as plain files in a folder, for tools that import FMUs (Dymola, Simulink,
OpenModelica): copies of the build home's (or the wheel's prebuilt) archives, byte for byte.
Each file is created exclusively, so nothing that was there is ever replaced, and a copy that
fails takes back every file this call made."""
from pathlib import Path

from ..new_file import copy_to_new_file


class ExportClash(ValueError):
    """The folder holds a file the export would overwrite; nothing was written."""


def fmu_targets(out, names):
    """{name: the file <out>/<name>.fmu} the export writes."""
    return {name: Path(out) / f"{name}.fmu" for name in names}


def refuse_clashes(out, names):
    """ExportClash when `out` is not a folder or holds one of the files the export writes."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ExportClash(f"export-fmus: {out} is a file, not a folder")
    taken = [str(t) for t in fmu_targets(out, names).values() if t.exists() or t.is_symlink()]
    if taken:
        raise ExportClash(f"export-fmus: {', '.join(taken)} already exist{'s' if len(taken) == 1 else ''}; nothing "
                          "was written (remove them or choose another folder)")


def check_folder(out):
    """OutputError (bad input) when `out` cannot be made or written in (under a file, on a
    read-only or full disk): probed with the folders it needs and a file, all removed again."""
    from ..results.folders import OutputError, check_writable
    out = Path(out)
    made = _missing_folders(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        check_writable(out)
    except OSError as e:
        raise OutputError(f"export-fmus: {out}: cannot write there ({e.strerror or e}); nothing was written") from None
    finally:
        _remove(made)


def check_room(out, fmus):
    """OutputError (bad input) when the file system of `out` has no room for the FMUs' copies."""
    from ..results.folders import check_free_space
    need = sum(Path(p).stat().st_size for p in fmus.values())
    check_free_space(out, need, f"export-fmus: {out}: {len(fmus)} FMUs of {need / 1e6:.1f} MB", "nothing was written")


def write_fmu_files(out, fmus, arm=False):
    """Copy each FMU {name: path} to <out>/<name>.fmu (out created); the paths written.
    arm: the ARM-only copies instead (arm_archive.py: the aarch64 binary in binaries/linux64)."""
    from .arm_archive import arm_only_archive
    refuse_clashes(out, fmus)
    made = _missing_folders(Path(out))
    Path(out).mkdir(parents=True, exist_ok=True)
    written = []
    try:
        for name, target in fmu_targets(out, fmus).items():
            if arm:
                written.append(arm_only_archive(fmus[name], target))
                continue
            written.append(copy_to_new_file(fmus[name], target))
    except BaseException:
        for path in written:
            path.unlink(missing_ok=True)
        _remove(made)
        raise
    return written


def _remove(made):
    """Remove the folders this call created (innermost first), as long as they are empty."""
    for folder in made:
        try:
            folder.rmdir()
        except OSError:
            break


def _missing_folders(out):
    """The folders mkdir(parents=True) will create for `out`, innermost first."""
    missing = []
    while not out.exists() and not out.is_symlink() and out != out.parent:
        missing.append(out)
        out = out.parent
    return missing
