"""The replay's content: every run's poses on one timeline of frames (downsampled from the
time series), its flown and reference paths, the object it picks up, and the scene's
obstacles, floor and events, as the page's script reads them."""
import base64

import numpy as np

from ..columns import EE, REF, STATE
from ..parameters import parameter_vector
from ..time_grid import is_whole, tolerance
from .folder_data import events, pick_up_time
from .kinematics import poses
from .style import style

FRAME_STEP = 0.05     # s between the replay's frames (20 per simulated second): smooth, and small


def packed(a):
    """An array as the page receives it: little-endian float32, base64 (a third of JSON's size)."""
    return base64.b64encode(np.ascontiguousarray(a, dtype="<f4").tobytes()).decode("ascii")


def frame_times(runs, step=FRAME_STEP):
    end = max(r.data[-1, 0] for r in runs)
    frames = end / step       # "on the grid" as the time grid says it, not a copy of its tolerance
    n = (round(frames) if is_whole(frames) else int(np.floor(frames))) + 1
    t = np.arange(n) * step
    return t if t[-1] >= end - tolerance(end, step) else np.append(t, end)


def samples_at(t_run, times):
    """Each frame's sample: the last one at or before the frame's time (a run that diverged
    holds its last pose)."""
    return np.clip(np.searchsorted(t_run, times + tolerance(float(times[-1]) if len(times) else 0.0),
                                   side="right") - 1, 0, len(t_run) - 1)


def frames(folder, step=FRAME_STEP):
    """(times, [per run: its Run, pose arrays at those times, the object's place or None]) of a
    Folder's runs that have a time series; None when none has."""
    runs = [r for r in folder.runs if r.data is not None]
    if not runs:
        return None
    s = folder.scenario
    p = parameter_vector(s.parameter_set, **s.plant_overrides)
    times = frame_times(runs, step)
    pick = pick_up_time(s)
    out = []
    for r in runs:
        k = samples_at(r.data[:, 0], times)
        pose = poses(r.data[k][:, STATE][:, :9], p)
        pose["ee_plant"], pose["reference"] = r.data[k][:, EE], r.data[k][:, REF][:, 1:4]
        obj = None
        if pick is not None and r.data[-1, 0] >= pick:
            j = samples_at(r.data[:, 0], np.array([pick]))[0]
            obj = poses(r.data[j, STATE][:9], p)["arm"][0, 3]   # where the end effector takes it
        out.append((r, pose, obj))
    return times, out


def scene(folder):
    """The replay of a Folder's runs (those with a time series) as a JSON-able dict; None when
    no run can be drawn."""
    made = frames(folder)
    if made is None:
        return None
    times, runs = made
    s = folder.scenario
    lo = np.array(s.planner.workspace_min, dtype=float)
    hi = np.array(s.planner.workspace_max, dtype=float)
    out_runs = []
    for r, pose, obj in runs:
        lo = np.minimum(lo, pose["origin"].min(axis=0) - 0.3)   # the view holds every path, even one that
        hi = np.maximum(hi, pose["origin"].max(axis=0) + 0.3)   # left the workspace
        st = style(r.name)
        out_runs.append({
            "name": r.name, "label": st["label"], "colour": st["color"], "status": r.status, "reason": r.reason,
            "until": float(r.data[-1, 0]), **{k: packed(pose[k]) for k in ("origin", "arm", "hubs", "axes", "reference")},
            "object": None if obj is None else obj.tolist()})
    return {"times": packed(times), "frames": len(times), "step": FRAME_STEP, "runs": out_runs,
            "rotor_radius": rotor_radius(s), "pick_up": pick_up_time(s),
            "events": [{"time": e.time, "label": e.label} for e in events(s)],
            "obstacles": [[list(map(float, a)), list(map(float, b))] for a, b in s.planner.obstacles],
            "bounds": [lo.tolist(), hi.tolist()]}


def rotor_radius(s):
    """The drawn rotor discs' radius: a third of the rotors' distance to the centre (the model
    has no propeller size; this keeps the discs apart)."""
    from ..parameters import parameter_values
    return float(parameter_values(s.parameter_set, **s.plant_overrides)["l"][0]) / 3
