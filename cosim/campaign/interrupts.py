"""Ctrl-C while a campaign starts its worker processes. A terminal sends SIGINT to the whole
process group: a worker that gets it before it can ignore it (worker.dask_setup runs once it
has imported Dask) dies with a traceback, and its nanny with more. While workers start, the
driver holds SIGINT blocked, so the processes it starts inherit it blocked (a signal mask
survives fork and exec) and never see it; an interrupt that comes meanwhile is recorded and
raised once what was started can be closed."""
from contextlib import contextmanager
from multiprocessing import resource_tracker
import signal
import threading


class Held:
    interrupted = False


@contextmanager
def interrupts_held():
    """Yields a Held whose `interrupted` says, after the block, whether Ctrl-C came during it
    (the caller closes what it started, then raises KeyboardInterrupt). Off the main thread,
    or where SIGINT is ignored, nothing is changed."""
    held = Held()
    previous = signal.getsignal(signal.SIGINT)
    if threading.current_thread() is not threading.main_thread() or previous in (signal.SIG_IGN, None):
        yield held
        return

    def record(signum, frame):     # a thread that does not block SIGINT may take it meanwhile
        held.interrupted = True
    # multiprocessing's resource tracker, started by the first worker, blocks SIGINT while it
    # starts and then unblocks it in that thread, which would start the next workers unblocked
    resource_tracker.ensure_running()
    signal.signal(signal.SIGINT, record)
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield held
    finally:
        if signal.SIGINT not in blocked:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})   # one pending runs record() now
        signal.signal(signal.SIGINT, previous)
