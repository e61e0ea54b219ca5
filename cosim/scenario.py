"""Scenario files (TOML): loading, checking every field, and the built-in scenarios.

Every error names the file, the field and what was wrong, so a user can fix it in one go.
What the FMUs would refuse is refused here first, with their own limits: the bounds come from
the FMUs' variable definitions (fmu/*/definition.py), not from copies of their numbers."""
from dataclasses import dataclass, field
import functools
import math
import os
from pathlib import Path
import re
import tomllib

from .columns import Q_NAMES
from .laws.registry import DEFAULT as DEFAULT_LAW, LAWS, NAMES as CONTROLLERS
from .laws.solves import DEFAULT_SOLVE, SOLVES
from .loop.link import MODES, LinkSettings
from .loop.sensor import (FIELDS as SENSOR_FIELDS, MAX_MAGNITUDE as SENSOR_MAX, MIN_RESOLUTION as SENSOR_MIN_RESOLUTION,
                          SensorSettings)
from .parameters import MODEL_PARAMETERS, PARAMETER_SETS
from .time_grid import ticks

BUILT_IN = Path(__file__).resolve().parent / "scenarios"
MODEL_PARAMETER_SIZES = {p.name: p.size for p in MODEL_PARAMETERS}
# Plant FMU parameters outside the model vector, which the controllers' models do not carry.
PLANT_ONLY = ("k_ground", "c_ground", "joint_friction")
SEGMENT_KINDS = ("hold", "path", "move", "arm", "yaw")
PLANNERS = ("rrt", "straight")
# Input size caps: far above any real mission, low enough that a run starts in about a second.
MAX_FILE_BYTES = 1_000_000
MAX_SEGMENTS = 1000
MAX_OBSTACLES = 100
MAX_DISTURBANCES = 1000
MAX_RRT_ITERATIONS = 10_000        # per path segment: about 2.4 s when no path exists (benchmarks/)
MAX_RRT_TOTAL = 100_000            # over all path segments
DEFAULT_TS = 0.004                 # s, the controllers' period where [controller] sets none
# The name becomes part of a folder name: letters, digits, '.', '_', '-', not starting with '.'.
SAFE_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,63}")


class ScenarioError(ValueError):
    pass


@dataclass
class Segment:
    kind: str
    start: float
    end: float
    target: list = None


@dataclass
class Disturbance:
    start: float
    end: float
    delta: list          # 9 values, order of q


@dataclass
class Planner:
    kind: str = "rrt"
    seed: int = 1
    workspace_min: list = field(default_factory=lambda: [-0.5, -0.5, 0.0])
    workspace_max: list = field(default_factory=lambda: [3.5, 3.5, 2.5])
    step: float = 0.25
    goal_bias: float = 0.1
    max_iterations: int = 5000
    clearance: float = 0.2
    obstacles: list = field(default_factory=list)   # [(min, max)]


@dataclass
class Scenario:
    name: str
    stop_time: float
    q0: list
    Ts: float
    tuning: dict                 # {law: {entry: value}}: overrides of each law's defaults
    parameter_set: str
    plant_overrides: dict
    ground_contact: bool
    link: LinkSettings
    planner: Planner
    segments: list
    disturbances: list
    source: str = ""
    controller: str = DEFAULT_LAW
    # Model parameters the controllers' models take differently from the plant's (model
    # mismatch, [controller.model]), and the plant-only terms set in [plant] (floor, friction).
    controller_model: dict = field(default_factory=dict)
    plant_only: dict = field(default_factory=dict)
    sensor: SensorSettings = field(default_factory=SensorSettings)   # [sensor]: noise on q, qd before the link
    solve: str = DEFAULT_SOLVE     # the laws' computed-torque solve (cosim/laws/solves.py)


class _Reader:
    """Typed access to a TOML table with errors that name the field."""

    def __init__(self, table, where, source):
        self.table, self.where, self.source = table, where, source
        if not isinstance(table, dict):
            self.fail(where, f"expected a table, got {table!r}")

    def fail(self, name, why):
        raise ScenarioError(f"scenario {self.source}: {name}: {why}")

    def path(self, key):
        return f"{self.where}.{key}" if self.where else key

    def get(self, key, kind, default=..., size=None, choices=None, positive=False, minimum=None, maximum=None):
        if key not in self.table:
            if default is ...:
                self.fail(self.path(key), "missing")
            return default
        v = self.table[key]
        name = self.path(key)
        if kind == "number":
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                self.fail(name, f"expected a number, got {v!r}")
            v = float(v)
            if positive and v <= 0:
                self.fail(name, f"must be positive, got {v!r}")
            if minimum is not None and v < minimum:
                self.fail(name, f"must be at least {minimum}, got {v!r}")
            if maximum is not None and v > maximum:
                self.fail(name, f"must be at most {maximum}, got {v!r}")
        elif kind == "int":
            if isinstance(v, bool) or not isinstance(v, int):
                self.fail(name, f"expected an integer, got {v!r}")
            if positive and v <= 0:
                self.fail(name, f"must be positive, got {v!r}")
            if minimum is not None and v < minimum:
                self.fail(name, f"must be at least {minimum}, got {v!r}")
            if maximum is not None and v > maximum:
                self.fail(name, f"must be at most {maximum:,}, got {v!r}")
        elif kind == "str":
            if not isinstance(v, str):
                self.fail(name, f"expected a string, got {v!r}")
            if choices and v not in choices:
                self.fail(name, f"{v!r} is not one of {', '.join(choices)}")
        elif kind == "bool":
            if not isinstance(v, bool):
                self.fail(name, f"expected true or false, got {v!r}")
        elif kind == "numbers":
            if not isinstance(v, list) or (size is not None and len(v) != size) or \
                    any(isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) for x in v):
                self.fail(name, f"expected a list of {size if size is not None else 'some'} numbers, got {v!r}")
            v = [float(x) for x in v]
            if positive and any(x <= 0 for x in v):
                self.fail(name, f"every value must be positive, got {v!r}")
        elif kind == "table":
            if not isinstance(v, dict):
                self.fail(name, f"expected a table, got {v!r}")
        elif kind == "tables":
            if not isinstance(v, list) or any(not isinstance(x, dict) for x in v):
                self.fail(name, f"expected a list of tables ([[{key}]]), got {v!r}")
            if maximum is not None and len(v) > maximum:
                self.fail(name, f"{len(v):,} entries, more than the {maximum:,} allowed")
        return v

    def sub(self, key, default=...):
        return _Reader(self.get(key, "table", {} if default is ... else default), self.path(key), self.source)

    def unknown(self, allowed):
        extra = sorted(set(self.table) - set(allowed))
        if extra:
            self.fail(self.path(extra[0]), f"unknown field (known: {', '.join(sorted(allowed))})")


def find_file(name_or_path, built_in, kind, error):
    """A built-in file's name ('paper') or a path to a TOML file; `error` (an exception class)
    names what is wrong."""
    p = Path(name_or_path)
    if p.suffix != ".toml" and (built_in / f"{name_or_path}.toml").exists():
        return built_in / f"{name_or_path}.toml"
    if not p.exists():
        known = ", ".join(sorted(f.stem for f in built_in.glob("*.toml")))
        raise error(f"{kind} {name_or_path}: no such file, and not a built-in {kind} ({known})")
    if not p.is_file():
        raise error(f"{kind} {name_or_path}: is a directory, not a {kind} file")
    return p


def read_toml(path, kind, error, max_bytes=MAX_FILE_BYTES):
    """A TOML file's table: refused (as `error`) when too large, not UTF-8, not TOML or unreadable."""
    try:
        size = path.stat().st_size
        if size > max_bytes:
            raise error(f"{kind} {path}: {size:,} bytes, more than the {max_bytes:,} a {kind} file may have")
        text = path.read_bytes().decode("utf-8")
        if text.startswith("\ufeff"):
            raise error(f"{kind} {path}: starts with a UTF-8 byte-order mark (an editor added it); "
                        "save it as UTF-8 without BOM")
        return tomllib.loads(text)
    except UnicodeDecodeError as e:
        raise error(f"{kind} {path}: not a UTF-8 text file (byte {e.start}: {e.reason})") from None
    except tomllib.TOMLDecodeError as e:
        raise error(f"{kind} {path}: not valid TOML: {e}") from None
    except OSError as e:
        raise error(f"{kind} {path}: cannot read it: {e.strerror or e}") from None


def resolve(name_or_path):
    """A built-in scenario name ('paper') or a path to a TOML file."""
    return find_file(name_or_path, BUILT_IN, "scenario", ScenarioError)


def load(name_or_path):
    path = resolve(name_or_path)
    return parse(read_toml(path, "scenario", ScenarioError), str(path))


@functools.cache
def fmu_variables(fmu):
    """{name: Variable} of an FMU's definition: the one source of the limits it enforces."""
    from .fmubuild.definitions import load_definition
    return {v.name: v for v in load_definition(fmu).VARIABLES}


def _check_limits(reader, key, values, fmu, variable=None):
    """Refuse what the FMU refuses for this variable (its positive, min and max)."""
    var = fmu_variables(fmu)[variable or key]
    for x in values:
        if var.positive and not x > 0:
            reader.fail(reader.path(key), f"must be positive (the {fmu} FMU refuses {x!r})")
        if not var.min <= x <= var.max:
            reader.fail(reader.path(key), f"must be within [{var.min}, {var.max}] (the {fmu} FMU refuses {x!r})")


def communication_step():
    """The master's grid: the plant's internal step, which every exchange must be a multiple of."""
    return fmu_variables("plant")["h_int"].start[0]


def check_on_grid(value, name, source):
    """Raise ScenarioError unless value (s) is a whole number of communication steps (the
    master's own test, so the two cannot disagree)."""
    h = communication_step()
    try:
        ticks(value, h)
    except ValueError:
        raise ScenarioError(f"scenario {source}: {name}: {value!r} s is not a whole number of "
                            f"{h * 1e3:g} ms communication steps") from None


def parse(table, source="<scenario>"):
    r = _Reader(table, "", source)
    r.unknown({"name", "stop_time", "start", "controller", "plant", "link", "sensor", "planner", "segment",
               "disturbance"})
    stop_time = r.get("stop_time", "number", positive=True)
    check_on_grid(stop_time, "stop_time", source)
    start = r.sub("start")
    start.unknown({"q"})
    q0 = start.get("q", "numbers", size=9)
    _check_limits(start, "q", q0, "plant", variable="q0")

    ctrl = r.sub("controller", {})
    ctrl.unknown({"Ts", "name", "model", "solve", *CONTROLLERS})
    tuning = {law.name: _tuning(ctrl.sub(law.name, {}), law) for law in LAWS}
    Ts = ctrl.get("Ts", "number", DEFAULT_TS)
    for law in CONTROLLERS:
        _check_limits(ctrl, "Ts", [Ts], law)
    check_on_grid(Ts, "controller.Ts", source)
    if Ts > stop_time:
        ctrl.fail(ctrl.path("Ts"), f"= {Ts} s is longer than stop_time = {stop_time} s: not one sample would fly")
    for law in LAWS:
        _check_law(ctrl.sub(law.name, {}), law, tuning[law.name])
    if str(ctrl.table.get("name", "")).lower().endswith(".fmu"):   # the user's own FMU, beside this file
        controller = _external_controller(ctrl, Path(source).parent / ctrl.table["name"])
    else:
        controller = ctrl.get("name", "str", DEFAULT_LAW, choices=CONTROLLERS)
    solve = ctrl.get("solve", "str", DEFAULT_SOLVE, choices=SOLVES)

    plant = r.sub("plant", {})
    plant.unknown({"parameter_set", "ground_contact", *MODEL_PARAMETER_SIZES, *PLANT_ONLY})
    parameter_set = plant.get("parameter_set", "str", "default", choices=tuple(PARAMETER_SETS))
    ground = plant.get("ground_contact", "bool", True)
    overrides = _model_overrides(plant, ("plant", *CONTROLLERS))   # each controller carries a copy
    plant_only = {}
    for k in PLANT_ONLY:
        if k in plant.table:
            plant_only[k] = _numbers(plant, k, fmu_variables("plant")[k].size)
            _check_limits(plant, k, plant_only[k], "plant")
    model = ctrl.sub("model", {})
    model.unknown(set(MODEL_PARAMETER_SIZES))
    controller_model = _model_overrides(model, CONTROLLERS)

    lk = r.sub("link", {})
    d = LinkSettings()     # the defaults, in one place
    lk.unknown({"mode", "baud", "bits_per_byte", "compute_time", "bit_error_rate", "drop_rate", "seed", "lost_after"})
    link = LinkSettings(mode=lk.get("mode", "str", d.mode, choices=MODES),
                        baud=lk.get("baud", "number", d.baud, positive=True),
                        bits_per_byte=lk.get("bits_per_byte", "int", d.bits_per_byte, positive=True),
                        compute_time=lk.get("compute_time", "number", d.compute_time, minimum=0.0),
                        bit_error_rate=lk.get("bit_error_rate", "number", d.bit_error_rate, minimum=0.0),
                        drop_rate=lk.get("drop_rate", "number", d.drop_rate, minimum=0.0),
                        seed=lk.get("seed", "int", d.seed, minimum=0),
                        lost_after=lk.get("lost_after", "number", d.lost_after, positive=True))
    for k in ("bit_error_rate", "drop_rate"):
        if getattr(link, k) > 1:
            lk.fail(lk.path(k), f"is a probability, got {getattr(link, k)!r}")

    sensor = _sensor(r.sub("sensor", {}))

    pl = r.sub("planner", {})
    pl.unknown({"kind", "seed", "workspace_min", "workspace_max", "step", "goal_bias", "max_iterations",
                "clearance", "obstacles"})
    planner = Planner(kind=pl.get("kind", "str", "rrt", choices=PLANNERS), seed=pl.get("seed", "int", 1),
                      workspace_min=pl.get("workspace_min", "numbers", [-0.5, -0.5, 0.0], size=3),
                      workspace_max=pl.get("workspace_max", "numbers", [3.5, 3.5, 2.5], size=3),
                      step=pl.get("step", "number", 0.25, positive=True),
                      goal_bias=pl.get("goal_bias", "number", 0.1, minimum=0.0, maximum=1.0),
                      max_iterations=pl.get("max_iterations", "int", 5000, positive=True,
                                            maximum=MAX_RRT_ITERATIONS),
                      clearance=pl.get("clearance", "number", 0.2, minimum=0.0))
    if any(lo >= hi for lo, hi in zip(planner.workspace_min, planner.workspace_max)):
        pl.fail(pl.path("workspace_min"), f"must be below workspace_max {planner.workspace_max} in every axis")
    for i, ob in enumerate(pl.get("obstacles", "tables", [], maximum=MAX_OBSTACLES)):
        o = _Reader(ob, pl.path(f"obstacles[{i}]"), source)
        o.unknown({"min", "max"})
        lo, hi = o.get("min", "numbers", size=3), o.get("max", "numbers", size=3)
        if any(a >= b for a, b in zip(lo, hi)):
            o.fail(o.path("min"), f"must be below max {hi} in every axis")
        planner.obstacles.append((lo, hi))

    segments = []
    for i, seg in enumerate(r.get("segment", "tables", maximum=MAX_SEGMENTS)):
        s = _Reader(seg, f"segment[{i}]", source)
        s.unknown({"kind", "start", "end", "target"})
        kind = s.get("kind", "str", choices=SEGMENT_KINDS)
        t0, t1 = s.get("start", "number", minimum=0.0), s.get("end", "number")
        if t1 <= t0:
            s.fail(s.path("end"), f"must be after start = {t0}, got {t1}")
        if segments and t0 < segments[-1].end - 1e-12:
            s.fail(s.path("start"), f"= {t0} overlaps the previous segment, which ends at {segments[-1].end}")
        size = {"path": 3, "move": 3, "arm": 3, "yaw": 1, "hold": 3}[kind]
        target = s.get("target", "numbers", None if kind == "hold" else ..., size=size)
        if kind in ("path", "move", "hold") and target is not None:
            _check_inside(s, target, planner)
        segments.append(Segment(kind, t0, t1, target))
    _check_inside(start, q0[3:6], planner, key="q[4:6]")
    n_paths = sum(seg.kind == "path" for seg in segments)
    if planner.kind == "rrt" and n_paths * planner.max_iterations > MAX_RRT_TOTAL:
        pl.fail(pl.path("max_iterations"), f"{n_paths} path segments x {planner.max_iterations:,} iterations "
                f"exceeds the planning budget of {MAX_RRT_TOTAL:,} iterations in all")

    disturbances = []
    for i, dist in enumerate(r.get("disturbance", "tables", [], maximum=MAX_DISTURBANCES)):
        d = _Reader(dist, f"disturbance[{i}]", source)
        d.unknown({"start", "end", *Q_NAMES})
        t0 = d.get("start", "number", minimum=0.0)
        t1 = d.get("end", "number", math.inf)
        if t1 <= t0:
            d.fail(d.path("end"), f"must be after start = {t0}, got {t1}")
        disturbances.append(Disturbance(t0, t1, [d.get(n, "number", 0.0) for n in Q_NAMES]))
    name = r.get("name", "str", Path(source).stem)
    if not SAFE_NAME.fullmatch(name):
        r.fail("name" if "name" in table else "name (taken from the file name)",
               f"{name!r} is used in folder names: at most 64 letters, digits, '.', '_' or '-', "
               "not starting with '.'")
    return Scenario(name=name, stop_time=stop_time, q0=q0, Ts=Ts, tuning=tuning,
                    parameter_set=parameter_set, plant_overrides=overrides, ground_contact=ground, link=link,
                    planner=planner, segments=segments, disturbances=disturbances, source=source,
                    controller=controller, controller_model=controller_model, plant_only=plant_only,
                    solve=solve, sensor=sensor)


def _sensor(reader):
    """[sensor]: q_<field> and qd_<field> for each of sensor.FIELDS, a number for all nine
    channels or a list of nine (only a bias may be negative), and the seed."""
    keys = {f"{v}_{name}" for name in SENSOR_FIELDS for v in ("q", "qd")}
    reader.unknown(keys | {"seed"})
    values = {}
    for name in SENSOR_FIELDS:
        values[name] = []
        for v in ("q", "qd"):
            key = f"{v}_{name}"
            raw = reader.table.get(key, 0.0)
            x = reader.get(key, "numbers", size=len(Q_NAMES)) if isinstance(raw, list) else \
                [reader.get(key, "number", 0.0)] * len(Q_NAMES)
            if name != "bias" and any(e < 0 for e in x):
                reader.fail(reader.path(key), f"must not be negative, got {raw!r}")
            if any(abs(e) > SENSOR_MAX for e in x):
                reader.fail(reader.path(key), f"must be at most {SENSOR_MAX:g} in magnitude (a reading beyond "
                                              f"float32's range would reach the controller as inf), got {raw!r}")
            if name == "resolution" and any(0 < e < SENSOR_MIN_RESOLUTION for e in x):
                reader.fail(reader.path(key), f"must be 0 or at least {SENSOR_MIN_RESOLUTION:.7g} (float32's smallest "
                                              f"normal number: the link carries float32), got {raw!r}")
            values[name] += x
    return SensorSettings(**values, seed=reader.get("seed", "int", 0, minimum=0))


def _numbers(reader, key, size):
    """A parameter's values as a list: a number for a scalar, a list of `size` numbers else."""
    return reader.get(key, "numbers", size=size) if size > 1 else [reader.get(key, "number")]


def _model_overrides(reader, fmus):
    """The model parameters a table sets, each within the limits of every FMU in `fmus`."""
    overrides = {}
    for k, size in MODEL_PARAMETER_SIZES.items():
        if k in reader.table:
            overrides[k] = _numbers(reader, k, size)
            for fmu in fmus:
                _check_limits(reader, k, overrides[k], fmu)
    return overrides


def _tuning(reader, law):
    """A law's [controller.<law>] overrides, each within its FMU's limits."""
    reader.unknown({t.name for t in law.settable()})
    values = {}
    for k in reader.table:
        entry = law.entry(k)
        values[k] = reader.get(k, "number") if entry.scalar else reader.get(k, "numbers", size=entry.size)
        _check_limits(reader, k, [values[k]] if entry.scalar else values[k], law.name)
    return values


def _check_law(reader, law, tuning):
    """What the law's FMU refuses at initialization beyond each value's limits (H-infinity's
    attenuation level above both input weights)."""
    problem = law.check(law.with_defaults(tuning)) if law.check else None
    if problem:
        reader.fail(reader.path(problem[0]), problem[1])


def _external_controller(reader, path):
    from .laws.external import ControllerInterfaceError, check
    try:
        return check(path)
    except ControllerInterfaceError as e:
        reader.fail(reader.path("name"), str(e))


def _check_inside(reader, point, planner, key="target"):
    lo, hi = planner.workspace_min, planner.workspace_max
    if any(p < a - 1e-12 or p > b + 1e-12 for p, a, b in zip(point, lo, hi)):
        reader.fail(reader.path(key), f"{point} is outside the workspace {lo} .. {hi}")


def to_table(s):
    """The scenario as a complete TOML table, every default written out: parse(to_table(s))
    flies as s does. (A campaign varies a scenario by editing this table.)"""
    from .parameters import parameter_values
    def entry(values, size):   # a scalar parameter is written as a number, a vector as a list
        return values[0] if size == 1 else list(values)
    plant = {"parameter_set": s.parameter_set, "ground_contact": s.ground_contact}
    for name, value in parameter_values(s.parameter_set, **s.plant_overrides).items():
        plant[name] = entry(value, MODEL_PARAMETER_SIZES[name])
    for name in PLANT_ONLY:
        var = fmu_variables("plant")[name]
        plant[name] = entry(s.plant_only.get(name, var.start), var.size)
    # a user's FMU by its absolute path (as run.json's controller_fmu): the table reads from any working folder
    controller_name = os.path.abspath(s.controller.path) if hasattr(s.controller, "path") else str(s.controller)
    controller = {"Ts": s.Ts, "name": controller_name,
                  **{law.name: law.with_defaults(s.tuning.get(law.name, {})) for law in LAWS},
                  "model": {k: entry(v, MODEL_PARAMETER_SIZES[k]) for k, v in s.controller_model.items()},
                  "solve": s.solve}
    p = s.planner
    planner = {"kind": p.kind, "seed": p.seed, "workspace_min": list(p.workspace_min),
               "workspace_max": list(p.workspace_max), "step": p.step, "goal_bias": p.goal_bias,
               "max_iterations": p.max_iterations, "clearance": p.clearance,
               "obstacles": [{"min": list(lo), "max": list(hi)} for lo, hi in p.obstacles]}
    segments = [{"kind": g.kind, "start": g.start, "end": g.end, **({} if g.target is None else
                                                                    {"target": list(g.target)})}
                for g in s.segments]
    disturbances = [{"start": d.start, **({} if math.isinf(d.end) else {"end": d.end}),
                     **dict(zip(Q_NAMES, d.delta))} for d in s.disturbances]
    table = {"name": s.name, "stop_time": s.stop_time, "start": {"q": list(s.q0)}, "controller": controller,
             "plant": plant, "link": dict(vars(s.link)), "planner": planner, "segment": segments,
             "disturbance": disturbances}
    if s.sensor.active() or s.sensor.seed:   # written when it does something (earlier tables stay as they were)
        table["sensor"] = sensor_table(s.sensor)
    return table


def sensor_table(sensor):
    """[sensor] as a complete table (a list of nine for each channel group)."""
    n = len(Q_NAMES)
    table = {f"{v}_{name}": list(getattr(sensor, name)[k * n:(k + 1) * n])
             for name in SENSOR_FIELDS for k, v in enumerate(("q", "qd"))}
    return {**table, "seed": sensor.seed}
