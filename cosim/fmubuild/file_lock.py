"""An exclusive lock between processes that build into the same place."""
from contextlib import contextmanager
import fcntl
import hashlib
from pathlib import Path


def lock_file_for(target, lock_dir):
    """One lock file per build target, kept in the build folder (never next to a user's file)."""
    key = hashlib.sha256(str(Path(target).resolve()).encode()).hexdigest()[:16]
    return Path(lock_dir) / "locks" / f"{Path(target).name}-{key}.lock"


@contextmanager
def exclusive(lock_path):
    """Hold flock(LOCK_EX) on lock_path; the kernel releases it if the process dies. The file
    itself is left in place: removing a lock file races with another process opening it."""
    lock_path = Path(lock_path)
    lock_path.parent.mkdir(parents=True, exist_ok=True)
    with open(lock_path, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)
