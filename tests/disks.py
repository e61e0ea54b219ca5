"""A command run on a disk that refuses it as a real one does, for any user, root included
(whom chmod does not stop): in a user and mount namespace of its own (unshare -rm), a folder
bind-mounted read-only over itself, or a tmpfs of a few KB mounted on it."""
import shutil
import subprocess
import sys

import pytest

MOUNTS = {
    "read-only": "mount --bind {f} {f} && mount -o remount,bind,ro {f}",
    # 4 KB, filled: a new folder is still made (tmpfs counts inodes), a file's bytes are refused
    "full": "mount -t tmpfs -o size=4k none {f} && (head -c 8192 /dev/zero > {f}/fill 2>/dev/null; true)",
    "small": "mount -t tmpfs -o size=64k none {f}",     # room for a probe, not for the FMUs
}


MARK = "--- what the disk holds:"


def namespaces_or_skip():
    if shutil.which("unshare") is None or subprocess.run(["unshare", "-rm", "true"], capture_output=True).returncode:
        pytest.skip("needs unshare -rm (user and mount namespaces)")


def run_on(disk, folder, argv):
    """`uam-cosim ARGV` with `folder` (which exists) made a `disk` of MOUNTS for that command
    alone; (returncode, stdout, stderr, the names in folder as the command left it)."""
    namespaces_or_skip()
    script = MOUNTS[disk].format(f=folder) + f' && "$@"; code=$?; echo {MARK} >&2; ls -A {folder} >&2; exit $code'
    p = subprocess.run(["unshare", "-rm", "sh", "-c", script, "sh", sys.executable, "-m", "cosim.cli", *argv],
                       capture_output=True, text=True, timeout=300)
    err, _, listing = p.stderr.partition(MARK + "\n")
    return p.returncode, p.stdout, err, sorted(listing.split())
