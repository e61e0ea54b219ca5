"""Children that get SIGINT as a terminal delivers it, even when the suite itself runs in the
background: there the shell starts it with SIGINT ignored, and an ignored signal stays ignored
in every child it starts (across exec), so a Ctrl-C test would see a command that never heard it."""
import signal


def sigint_as_in_a_terminal():
    """Popen's preexec_fn: SIGINT back to its default in the child."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
