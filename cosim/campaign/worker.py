"""A campaign run inside a worker process: the FMUs are unpacked and instantiated once per
process and reset between runs (fmi2Reset, then the run's parameters), as a parameter sweep on
FMPy does, and missions already planned are reused (docs/campaigns.md#the-engine)."""
from collections import OrderedDict
import os
from pathlib import Path
import signal
import socket
import tempfile

from ..fmu_instance import FmuError, FmuInstance
from ..link import SerialLink
from ..master import run_loop
from ..mission import Mission
from ..run import initialize

_FILES = {}                 # FMU digest -> its file in this process
_INSTANCES = {}             # (FMU digest, role) -> FmuInstance
_MISSIONS = OrderedDict()   # the mission's inputs -> Mission, the last few
MISSIONS_KEPT = 8
_TMP = None


def dask_setup(worker):
    """Dask's preload hook, run as a worker of the campaign's own cluster starts: Ctrl-C reaches
    every process of the terminal's group, and a worker leaves it to the driver, which stops
    the campaign, keeps its runs and closes the cluster with one line (exit 130), instead of
    each worker printing its KeyboardInterrupt traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def fmu_file(digest, payload):
    """The FMU as a file here: payload is its path (same machine) or its bytes (any machine)."""
    global _TMP
    if digest not in _FILES:
        if isinstance(payload, (bytes, bytearray)):
            _TMP = _TMP or tempfile.TemporaryDirectory(prefix="uam-cosim-worker-")
            path = Path(_TMP.name) / f"{digest}.fmu"
            path.write_bytes(payload)
            _FILES[digest] = path
        else:
            _FILES[digest] = Path(payload)
    return _FILES[digest]


def instance(digest, payload, role):
    """A reusable instance of an FMU, reset to its start values."""
    key = (digest, role)
    inst = _INSTANCES.get(key)
    if inst is not None:
        try:
            inst._call("reset")
            inst.messages.clear()
            return inst
        except FmuError:     # an instance that cannot be reset is replaced
            inst.free()
    inst = _INSTANCES[key] = FmuInstance(fmu_file(digest, payload), role)
    return inst


def mission(scenario):
    key = repr((scenario.q0, scenario.planner, scenario.segments, scenario.disturbances))
    if key not in _MISSIONS:
        _MISSIONS[key] = Mission(scenario)
        while len(_MISSIONS) > MISSIONS_KEPT:
            _MISSIONS.popitem(last=False)
    _MISSIONS.move_to_end(key)
    return _MISSIONS[key]


class _NotKept:
    """The time series of a run whose series is not kept: run_loop computes the indexes as the
    rows go by and holds at most master.MAX_KEPT_ROWS of them, so a worker's memory does not
    grow with the stop time (a whole 1e5-s series would be 18 GB)."""

    def write(self, block):
        pass


def fly(scenario, controller, fmus, keep_series=False):
    """Fly one run. fmus: {name: (digest, path or bytes)}. Returns a dict: indexes, diverged,
    divergence, simulated_until, wall_time, worker, link counters, and the time series when
    asked. A divergence is a result; any other failure raises."""
    plant = instance(*fmus["plant"], "plant")
    ctrl = instance(*fmus[controller], controller)
    initialize(plant, ctrl, scenario, controller)
    result = run_loop(plant, ctrl, mission(scenario), scenario.Ts, scenario.stop_time,
                      link=SerialLink(scenario.link), series=None if keep_series else _NotKept())
    return {"indexes": result.indexes, "diverged": result.diverged, "divergence": result.divergence,
            "simulated_until": result.stop_time, "wall_time": result.wall_time,
            "worker": f"{socket.gethostname()}:{os.getpid()}",
            "frames_rejected": sum(ch["rejected"] for ch in result.link.values() if isinstance(ch, dict)
                                   and "rejected" in ch),
            "series": result.data if keep_series else None}

