"""Children that get SIGINT as a terminal delivers it, even when the suite itself runs in the
background: there the shell starts it with SIGINT ignored, and an ignored signal stays ignored
in every child it starts (across exec), so a Ctrl-C test would see a command that never heard
it. And whether a process group outlived the signal."""
import os
import signal
import time


def sigint_as_in_a_terminal():
    """Popen's preexec_fn: SIGINT back to its default in the child."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def group_alive(pgid, within):
    """Is a process of the group still there after `within` seconds? (An exited worker is a
    zombie until init, its new parent, reaps it: 2 s measured.)"""
    deadline = time.monotonic() + within
    while time.monotonic() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return False
        time.sleep(0.1)
    return True
