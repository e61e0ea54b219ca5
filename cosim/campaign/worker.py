"""A campaign run inside a worker process: the FMUs are unpacked and instantiated once per
process and reset between runs (fmi2Reset, then the run's parameters), as a parameter sweep on
FMPy does, and missions already planned are reused (docs/campaigns.md#the-engine)."""
from collections import OrderedDict
import logging
import multiprocessing.util
import os
from pathlib import Path
import shutil
import signal
import socket
import tempfile

from fmpy import extract

from ..laws.external import ExternalController
from ..loop.external_instance import ExternalControllerInstance
from ..loop.fmu_instance import FmuError, FmuInstance
from ..mission import Mission
from ..run import fly_instances, fmu_name

_FILES = {}                 # FMU digest -> its file in this process
_UNPACKED = {}              # FMU digest -> the folder it is unpacked in
_INSTANCES = {}             # (FMU digest, role) -> FmuInstance
_MISSIONS = OrderedDict()   # the mission's inputs -> Mission, the last few
MISSIONS_KEPT = 8
_TMP = None
TMP_PREFIX = "uam-cosim-worker-"


class RunFailed(RuntimeError):
    """The run failed, as run_loop ended it (an FMU that failed): no result, flown again by --resume."""


def scratch():
    """This process's folder for the FMUs it receives and unpacks: TMP_PREFIX<pid>-..., removed
    when the process ends (by multiprocessing's exit hooks: a worker process runs no atexit),
    and, when a worker was killed before it could remove its own, by the next worker to start
    on this machine."""
    global _TMP
    if _TMP is None:
        remove_orphans()
        _TMP = Path(tempfile.mkdtemp(prefix=f"{TMP_PREFIX}{os.getpid()}-"))
        multiprocessing.util.Finalize(None, shutil.rmtree, args=(_TMP, True), exitpriority=0)
    return _TMP


def remove_orphans(parent=None):
    """Remove the scratch folders of worker processes that are no longer alive."""
    for folder in Path(parent or tempfile.gettempdir()).glob(f"{TMP_PREFIX}*-*"):
        pid = folder.name[len(TMP_PREFIX):].split("-", 1)[0]
        if pid.isdigit() and not _alive(int(pid)):
            shutil.rmtree(folder, ignore_errors=True)


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:      # another user's process: alive, and not ours to judge
        return True
    return True


def leave_interrupt_to_the_driver():
    """Ctrl-C reaches every process of the terminal's group; a worker leaves it to the driver,
    which stops the campaign, keeps its runs and closes the workers with one line (exit 130),
    instead of each worker printing its KeyboardInterrupt traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def dask_setup(worker):
    """Dask's preload hook, run as a worker of the campaign's own cluster starts."""
    leave_interrupt_to_the_driver()
    logging.getLogger("distributed.worker").addFilter(_no_lost_heartbeat)


def _no_lost_heartbeat(record):
    """Our own cluster's scheduler lives in the driver: when it is gone the driver has ended or is
    closing the campaign (Ctrl-C) and says so itself; a worker's traceback would only repeat it."""
    return not record.getMessage().startswith("Failed to communicate with scheduler during heartbeat")


def fmu_file(digest, payload):
    """The FMU as a file here: payload is its path (same machine) or its bytes (any machine)."""
    if digest not in _FILES:
        if isinstance(payload, (bytes, bytearray)):
            path = scratch() / f"{digest}.fmu"
            path.write_bytes(payload)
            _FILES[digest] = path
        else:
            _FILES[digest] = Path(payload)
    return _FILES[digest]


def instance(digest, payload, role, external=False):
    """A reusable instance of an FMU, reset to its start values; external: a user's controller
    FMU (role is its ExternalController), flown through its adapter."""
    key = (digest, role)
    inst = _INSTANCES.get(key)
    if inst is not None and inst.fatal:   # no call after fmi2Fatal, not even fmi2Reset: a new instance
        inst.free()
        inst = None
    if inst is not None:
        try:
            inst._call("reset")
            inst.messages.clear()
            return inst
        except FmuError:     # an instance that cannot be reset is replaced
            inst.free()
    if external:    # the checked FMU, from this worker's copy of its file
        here = ExternalController(fmu_file(digest, payload), role.optional, role.declares_Ts, role.model_identifier)
        inst = _INSTANCES[key] = ExternalControllerInstance(here, str(role))
        return inst
    inst = _INSTANCES[key] = FmuInstance(fmu_file(digest, payload), role, unzip_dir=unpacked(digest, payload))
    return inst


def unpacked(digest, payload):
    """The FMU unpacked once in this process's scratch folder (fmpy's own would be left behind)."""
    if digest not in _UNPACKED:
        _UNPACKED[digest] = extract(str(fmu_file(digest, payload)), unzipdir=str(scratch() / digest))
    return _UNPACKED[digest]


def mission(scenario):
    """The scenario's mission; its reference planned once for every run of the same start,
    planner, segments and stop time (the disturbances alone do not change it)."""
    key = repr((scenario.q0, scenario.planner, scenario.segments, scenario.stop_time))
    if key not in _MISSIONS:
        _MISSIONS[key] = Mission(scenario)
        while len(_MISSIONS) > MISSIONS_KEPT:
            _MISSIONS.popitem(last=False)
    _MISSIONS.move_to_end(key)
    planned = _MISSIONS[key]
    return planned if planned.scenario.disturbances == scenario.disturbances else planned.disturbed_by(scenario)


def fly(scenario, controller, fmus, keep_series=False):
    """Fly one run. fmus: {name: (digest, path or bytes)}, the names a flight's FMUs go by
    (cosim/run.py fmu_name: the scenario's solve picks the variant). Returns a dict: indexes,
    diverged, divergence, simulated_until, wall_time, worker, link counters, the GUIDs of the
    FMUs flown, and the time series when asked. A divergence is a result; any other failure
    raises (RunFailed where the loop ended the run as failed: an FMU that failed,
    docs/faults.md#divergence)."""
    plant = instance(*fmus["plant"], "plant")
    ctrl = instance(*fmus[fmu_name(controller, scenario.solve)], controller,
                    external=isinstance(controller, ExternalController))
    # A run whose series is not kept holds no rows: run_loop computes the indexes as they go by,
    # so a worker's memory does not grow with the stop time (a whole 1e5-s series is 18 GB).
    result = fly_instances(plant, ctrl, scenario, controller, mission(scenario), keep_rows=keep_series)
    if result.failure:
        raise RunFailed(result.failure)
    return {"indexes": result.indexes, "diverged": result.diverged, "divergence": result.divergence,
            "simulated_until": result.stop_time, "wall_time": result.wall_time,
            "worker": f"{socket.gethostname()}:{os.getpid()}",
            "frames_rejected": sum(ch["rejected"] for ch in result.link.values() if isinstance(ch, dict)
                                   and "rejected" in ch),
            "fmu_guids": result.guids,
            "series": result.data if keep_series else None}
