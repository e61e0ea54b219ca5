"""Copy a file to a name that must not exist yet. The name is created exclusively (never over a
file, nor through a symlink, already there), and a copy that fails (a full disk, an interrupt)
takes its half-written file back, so no partial copy is left under a name a user would take for
a finished one. (No temporary name and hard link: FAT and some network shares have no links.)"""
from pathlib import Path
import shutil


def copy_to_new_file(src, target):
    """Copy `src` to `target`; FileExistsError if `target` exists, and any error of the copy
    with nothing left behind. Returns target."""
    target = Path(target)
    with open(src, "rb") as s:
        d = open(target, "xb")
        try:
            with d:
                shutil.copyfileobj(s, d)
        except BaseException:
            target.unlink(missing_ok=True)   # ours: created exclusively above
            raise
    return target
