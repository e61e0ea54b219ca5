"""Campaign files (TOML): a base scenario, the controllers, the factors and the design
(docs/campaigns.md). Every error names the file and the field, before anything is written.

A factor's target is a path into the base scenario's complete table (scenario.to_table):
`plant.m_l[0]`, `controller.model.I_l` (the controllers' model only: model mismatch),
`controller.hinf.gamma`, `controller.winf.L0[4]`, `controller.Ts`, `link.drop_rate`,
`disturbance[0].z`, ... Each value a factor takes is checked by flying nothing: the base
scenario with that value must pass the scenario checker, so a factor's range is held to the
same limits as a scenario file (the FMUs' own)."""
from dataclasses import dataclass, field
import copy
import math
from pathlib import Path
import re

from .. import scenario as scenario_module
from ..scenario import SAFE_NAME, ScenarioError, _Reader, find_file, read_toml
from ..laws.registry import NAMES as CONTROLLERS

BUILT_IN = Path(__file__).resolve().parent.parent / "campaigns"
DISTRIBUTIONS = ("uniform", "normal", "loguniform", "choice")
DESIGNS = ("random", "lhs", "grid", "oat")
LEVELED = ("grid", "oat")         # designs that fly levels, not distributions
MAX_RUNS = 1_000_000      # samples x controllers: a campaign file is read in well under a second
MAX_FACTORS = 64
MAX_FILE_BYTES = 1_000_000
SOLVE = "controller.solve"     # the factor target that picks the FMUs flown
_STEP = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?")


class CampaignError(ScenarioError):
    """A campaign file is wrong; the message names the file and the field (exit 2)."""


@dataclass
class Factor:
    target: str                       # its name: the runs.parquet column (the path, if one)
    distribution: str                 # uniform, normal, loguniform, choice
    low: float = math.nan             # uniform, loguniform; normal: truncation (optional)
    high: float = math.nan
    mean: float = math.nan            # normal
    std: float = math.nan
    values: list = field(default_factory=list)   # choice
    levels: int = 0                   # grid design: points on low..high (uniform, loguniform)
    scale: bool = False               # the value multiplies the base scenario's value
    paths: list = None                # the targets it moves together (default: [target])

    def __post_init__(self):
        self.paths = self.paths or [self.target]

    @property
    def categorical(self):
        return self.distribution == "choice"


@dataclass
class Campaign:
    name: str
    scenario: str                     # as written in the file
    base: dict                        # the base scenario's complete table
    controllers: list
    factors: list
    design: str
    runs: int                         # samples; each is flown by every controller
    seed: int
    stop_time: float
    source: str
    table: dict                       # the file's own table (what a resume must match)
    maps: list = field(default_factory=list)   # [{"x": axis, "y": axis}] (stability_map.parse_axis)
    baseline: str = None              # the controller the others are paired with (None: summary's default)

    @property
    def solves(self):
        """The computed-torque solves its runs fly (cosim/laws/solves.py): the base scenario's,
        and each value a factor gives controller.solve."""
        given = [v for f in self.factors if SOLVE in f.paths for v in f.values]
        return sorted({self.base["controller"]["solve"], *given})

    def fmu_names(self):
        """The names of the FMUs its runs fly among a flight's FMUs (cosim/run.py fmu_name)."""
        from ..run import fmu_name
        return ["plant", *dict.fromkeys(fmu_name(c, s) for s in self.solves for c in self.controllers)]


def resolve(name_or_path):
    """A built-in campaign name ('robustness') or a path to a TOML file."""
    return find_file(name_or_path, BUILT_IN, "campaign", CampaignError)


def load(name_or_path):
    path = resolve(name_or_path)
    return parse(read_toml(path, "campaign", CampaignError, MAX_FILE_BYTES), str(path), base_dir=path.parent)


class _CampaignReader(_Reader):
    """kind: the file's kind its errors name (a calibration file is parsed as a campaign)."""

    def __init__(self, table, where, source, kind="campaign"):
        self.kind = kind
        super().__init__(table, where, source)

    def fail(self, name, why):
        raise CampaignError(f"{self.kind} {self.source}: {name}: {why}")


def parse(table, source="<campaign>", base_dir=Path("."), base=None, kind="campaign"):
    """A Campaign from a campaign file's table. base: the base scenario's complete table, when
    it is known already (a campaign folder's), instead of loading the scenario the file names.
    kind: the file's kind that errors name ('calibration' for a calibration file)."""
    r = _CampaignReader(table, "", source, kind)
    r.unknown({"name", "scenario", "controllers", "baseline", "stop_time", "seed", "design", "runs", "factor", "map",
               "base"})
    name = r.get("name", "str", Path(source).stem)
    if not SAFE_NAME.fullmatch(name):
        r.fail("name", f"{name!r} is used in folder names: at most 64 letters, digits, '.', '_' or '-'")
    scenario_name = r.get("scenario", "str")
    base = copy.deepcopy(base) if base is not None else _base_table(r, scenario_name, base_dir)
    controllers = _controllers(r, base_dir) if "controllers" in table else list(CONTROLLERS)
    baseline = r.get("baseline", "str", None, choices=tuple(controllers)) if "baseline" in table else None
    stop_time = r.get("stop_time", "number", base["stop_time"], positive=True)
    if stop_time > base["stop_time"]:
        r.fail("stop_time", f"= {stop_time:g} s is beyond the scenario's stop_time = {base['stop_time']:g} s")
    base["stop_time"] = stop_time
    _check_scenario(r, "stop_time", base)
    seed = r.get("seed", "int", 0, minimum=0)
    design = r.get("design", "str", "random", choices=DESIGNS)
    _add_sensor_if_named(r, base)
    _set_base(r, base)
    factors = []
    for i, t in enumerate(r.get("factor", "tables", [], maximum=MAX_FACTORS)):
        factors.append(_factor(_CampaignReader(t, f"factor[{i}]", source, kind), base, design))
    paths = [(i, p) for i, f in enumerate(factors) for p in f.paths]
    _refuse_unreached(r, controllers, paths, base)
    _refuse_replaced_base(r, factors)
    for k, (i, p) in enumerate(paths):
        earlier = [j for j, q in paths[:k] if q == p]
        if earlier:
            r.fail(f"factor[{i}].target", f"{p!r} is varied by factor[{earlier[0]}] already")
    names = [f.target for f in factors]
    for i, n in enumerate(names):
        if n in names[:i]:
            r.fail(f"factor[{i}].name", f"{n!r} names factor[{names.index(n)}] already")
    if design in LEVELED:
        if "runs" in table:
            r.fail("runs", f"a {design} design flies its factors' levels; give no runs")
        if not factors:
            r.fail("factor", f"a {design} design needs at least one factor")
        levels = [len(f.values) if f.categorical else f.levels for f in factors]
        runs = math.prod(levels) if design == "grid" else 1 + sum(levels)   # oat: the base, then each level
    else:
        runs = r.get("runs", "int", positive=True)
    if runs * len(controllers) > MAX_RUNS:
        r.fail("runs", f"{runs:,} samples x {len(controllers)} controllers is more than the {MAX_RUNS:,} "
                       "runs a campaign may have")
    maps = []
    for i, t in enumerate(r.get("map", "tables", [], maximum=16)):
        m = _CampaignReader(t, f"map[{i}]", source, kind)
        m.unknown({"x", "y"})
        maps.append({"x": m.get("x", "str"), "y": m.get("y", "str")})
    return Campaign(name=name, scenario=scenario_name, base=base, controllers=controllers, factors=factors,
                    design=design, runs=runs, seed=seed, stop_time=stop_time, source=source,
                    table=copy.deepcopy(table), maps=maps, baseline=baseline)


def _refuse_unreached(r, controllers, paths, base):
    """A factor, [base] value or base scenario's setting a user's controller FMU among the
    controllers would not see (laws/external_settings.py: the check of every command that flies)."""
    from ..laws.external_settings import first_unseen, unseen
    targets = [(f"factor[{i}].target", p) for i, p in paths]
    targets += [(f"base.{t}", t) for t in _base_changes(r)]
    for where, target in targets:
        why = unseen(controllers, target, in_campaign=True)
        if why:
            r.fail(where, f"{target}: {why}" if where.startswith("factor") else why)
    problem = first_unseen(scenario_module.parse(base, "<the base scenario>"), controllers)
    if problem:
        r.fail("scenario", f"{r.table['scenario']}: {problem}")


def _base_changes(r):
    """[base] as {target: value}: a target as a factor names it ("sensor.qd_noise" = 0.01), or
    a table of them (sensor = {qd_noise = 0.01}, or [base.sensor]), which names each of its own."""
    out = {}

    def add(prefix, table):
        for key, value in table.items():
            target = f"{prefix}.{key}" if prefix else key
            if isinstance(value, dict):
                add(target, value)
            elif target in out:
                r.fail(f"base.{target}", "is set twice (as a target and inside a table)")
            else:
                out[target] = value
    add("", r.get("base", "table", {}))
    return out


def _refuse_replaced_base(r, factors):
    """A factor that sets (not scales) what [base] sets would replace that value in every run."""
    for i, f in enumerate(factors):
        for path in f.paths:
            for target in _base_changes(r):
                if f.scale or not any(a == b or a.startswith(b + ".") or a.startswith(b + "[")
                                      for a, b in ((path, target), (target, path))):
                    continue
                r.fail(f"factor[{i}].target", f"{path!r} would replace base.{target}'s value in every run: set "
                                              "it in one place, or give the factor scale = true to vary it around "
                                              "the base's value")


def _set_base(r, base):
    """[base]: values set in the base scenario before the factors vary it (_base_changes)."""
    changes = _base_changes(r)
    for target, value in changes.items():
        if target == "stop_time":
            r.fail("base.stop_time", "the campaign's own stop_time sets it")
        try:
            _model_copy(base, target)
            container, key = _walk(base, target)
        except KeyError as e:
            r.fail(f"base.{target}", e.args[0])
        current = container[key]
        if isinstance(current, (str, bool)) and type(value) is type(current):   # a setting of its own kind
            container[key] = value
            continue
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if isinstance(current, list) and number:   # a vector target takes one value in every element
            value = [value] * len(current)
        numbers = number or (isinstance(value, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                            for v in value))
        if isinstance(current, (dict, str, bool)) or not numbers or isinstance(value, list) != isinstance(current, list) \
                or (isinstance(value, list) and len(value) != len(current)):
            r.fail(f"base.{target}", f"expected a value like {current!r}, got {changes[target]!r}")
        container[key] = value
    if changes:
        _check_scenario(r, "base", base)


def _add_sensor_if_named(r, base):
    """A base scenario without [sensor] has none in its table (scenario.to_table writes it only
    when it does something): a factor or [base] that names it starts from the sensor's zero
    defaults."""
    from ..loop.sensor import SensorSettings
    targets = [t for f in r.table.get("factor", []) if isinstance(f, dict)
               for t in (f.get("target") if isinstance(f.get("target"), list) else [f.get("target")])]
    targets += list(_base_changes(r))
    if "sensor" not in base and any(isinstance(t, str) and t.startswith("sensor.") for t in targets):
        base["sensor"] = scenario_module.sensor_table(SensorSettings())


def _controllers(r, base_dir):
    """Registered laws by name and users' controller FMUs by path (from the campaign file's
    folder), each checked now."""
    from ..laws.external import ControllerInterfaceError, check, distinct, is_fmu_path
    v = r.table["controllers"]
    if (not isinstance(v, list) or not v or any(not is_fmu_path(c) and c not in CONTROLLERS for c in v)
            or len(set(v)) != len(v)):
        r.fail("controllers", f"expected a list of distinct controllers from {', '.join(CONTROLLERS)} or .fmu "
                              f"files, got {v!r}")
    out = []
    for c in v:
        try:
            out.append(check(Path(base_dir) / c) if is_fmu_path(c) else c)
        except ControllerInterfaceError as e:
            r.fail("controllers", str(e))
    try:
        return distinct(out)
    except ControllerInterfaceError as e:
        r.fail("controllers", str(e))


def _base_table(r, name, base_dir):
    path = Path(name)
    if not path.is_absolute() and path.suffix == ".toml":
        path = Path(base_dir) / path       # a scenario file beside the campaign file
    try:
        s = scenario_module.load(str(path) if path.suffix == ".toml" else name)
    except ScenarioError as e:
        r.fail("scenario", str(e))
    return scenario_module.to_table(s)


def _factor(r, base, design):
    r.unknown({"target", "name", "distribution", "low", "high", "mean", "std", "values", "levels", "scale"})
    raw = r.table.get("target")
    paths = [raw] if isinstance(raw, str) else raw
    if not isinstance(paths, list) or not paths or not all(isinstance(t, str) for t in paths):
        r.fail(r.path("target"), f"expected a target or a list of targets moved together, got {raw!r}")
    currents = []
    for path in paths:
        _model_copy(base, path)
        currents.append(_lookup(r, base, path))
    if len({isinstance(c, str) or isinstance(c, bool) for c in currents}) > 1:
        r.fail(r.path("target"), f"{paths!r} mix numbers and other values: one value cannot set them all")
    current, target = currents[0], r.get("name", "str", paths[0] if len(paths) == 1 else ",".join(paths))
    dist = r.get("distribution", "str", "choice" if "values" in r.table else ..., choices=DISTRIBUTIONS)
    scale = r.get("scale", "bool", False)
    f = Factor(target, dist, scale=scale, paths=paths)
    numeric = not isinstance(current, (str, bool))
    if (scale or dist != "choice") and not numeric:
        r.fail(r.path("distribution" if not scale else "scale"),
               f"{target} is {current!r}, not a number: only a choice of values can set it")
    if dist == "choice":
        f.values = r.table.get("values")
        if not isinstance(f.values, list) or not f.values:
            r.fail(r.path("values"), f"a choice needs a list of at least one value, got {f.values!r}")
        kind = type(current) if not numeric else (int, float)
        if any(isinstance(v, bool) != isinstance(current, bool) or not isinstance(v, kind) for v in f.values):
            r.fail(r.path("values"), f"{target} takes values like {current!r}, got {f.values!r}")
    elif dist in ("uniform", "loguniform"):
        f.low, f.high = r.get("low", "number"), r.get("high", "number")
        if not f.low < f.high:
            r.fail(r.path("high"), f"must exceed low = {f.low:g}, got {f.high:g}")
        if dist == "loguniform" and f.low <= 0:
            r.fail(r.path("low"), f"a log-uniform range must be positive, got {f.low:g}")
    else:
        f.mean, f.std = r.get("mean", "number"), r.get("std", "number", positive=True)
        f.low, f.high = r.get("low", "number", -math.inf), r.get("high", "number", math.inf)
        if not f.low < f.mean < f.high:
            r.fail(r.path("mean"), f"= {f.mean:g} must lie inside the truncation low .. high = {f.low:g} .. {f.high:g}")
    if design in LEVELED:
        if dist == "normal":
            r.fail(r.path("distribution"), f"a {design} design needs levels on a range (uniform, loguniform) "
                                           "or a choice")
        if dist != "choice":
            f.levels = r.get("levels", "int", positive=True, maximum=10_000)
    elif "levels" in r.table:
        r.fail(r.path("levels"), "levels belong to a grid or oat design")
    _check_values(r, base, f)
    return f


def _model_copy(base, target):
    """A factor on the controllers' model (controller.model.X) starts from the plant's X: the
    base table lists only what a scenario sets differently there, so X is copied in first."""
    head, _, rest = target.partition("controller.model.")
    name = _STEP.match(rest) if not head and rest else None
    if name and name.group(1) in base["plant"] and name.group(1) not in base["controller"]["model"]:
        base["controller"]["model"][name.group(1)] = copy.deepcopy(base["plant"][name.group(1)])


def _check_values(r, base, f):
    """The base scenario with each extreme value the factor can take must be a valid scenario."""
    if f.categorical:
        extremes = f.values
    elif math.isinf(f.low) or math.isinf(f.high):
        extremes = [x for x in (f.low, f.high) if math.isfinite(x)] or [f.mean]
        if _unbounded_limited(base, f):
            r.fail(r.path("low" if math.isinf(f.low) else "high"),
                   f"a normal distribution reaches any value, and {f.target} is limited: give low and high")
    else:
        extremes = [f.low, f.high]
    for value in extremes:
        table = copy.deepcopy(base)
        apply(table, f, value)
        _check_scenario(r, r.path("target"), table, f"with {f.target} {'x' if f.scale else '='} {value!r}: ")


def _unbounded_limited(base, f):
    """Would a value far out (either sign) be refused by the scenario checker?"""
    for value in (-1e300, 1e300):
        table = copy.deepcopy(base)
        apply(table, f, value)
        try:
            scenario_module.parse(table)
        except ScenarioError:
            return True
    return False


def _check_scenario(r, name, table, prefix=""):
    try:
        scenario_module.parse(table, "<the base scenario>")
    except ScenarioError as e:
        r.fail(name, prefix + str(e).replace("scenario <the base scenario>: ", "the scenario's "))


def _steps(target):
    steps = []
    for part in target.split("."):
        m = _STEP.fullmatch(part)
        if not m:
            raise KeyError(f"{part!r} is not a name or name[index]")
        steps.append((m.group(1), None if m.group(2) is None else int(m.group(2))))
    return steps


def _walk(table, target):
    """(container, key) of the value a target names; KeyError naming what is missing."""
    node, where = table, ""
    steps = _steps(target)
    for n, (name, index) in enumerate(steps):
        if not isinstance(node, dict) or name not in node:
            known = ", ".join(sorted(node)) if isinstance(node, dict) else ""
            raise KeyError(f"{where or 'the scenario'} has no {name!r}" + (f" (it has {known})" if known else ""))
        where = f"{where}.{name}" if where else name
        last = n == len(steps) - 1
        if index is None:
            if last:
                return node, name
            node = node[name]
            continue
        if not isinstance(node[name], list) or index >= len(node[name]):
            size = len(node[name]) if isinstance(node[name], list) else "no"
            raise KeyError(f"{where} has {size} elements, so no [{index}]")
        if last:
            return node[name], index
        node, where = node[name][index], f"{where}[{index}]"
    raise KeyError("empty target")


def _lookup(r, table, target):
    try:
        container, key = _walk(table, target)
    except KeyError as e:
        r.fail(r.path("target"), f"{target!r}: {e.args[0]}")
    value = container[key]
    if isinstance(value, dict) or (isinstance(value, list) and any(isinstance(v, (dict, list)) for v in value)):
        r.fail(r.path("target"), f"{target!r} is a table, not a value: name one of its fields")
    if isinstance(value, list) and any(isinstance(v, (str, bool)) for v in value):
        r.fail(r.path("target"), f"{target!r} is not numeric")
    return value


def apply(table, factor, value):
    """Set (or with scale, multiply) the factor's targets in a scenario table, in place. A
    vector target without an index takes the value in every element."""
    for path in factor.paths:
        container, key = _walk(table, path)
        old = container[key]
        if isinstance(old, list):
            container[key] = [x * value for x in old] if factor.scale else [value] * len(old)
        else:
            container[key] = old * value if factor.scale else value


def base_value(base, factor):
    """The factor's value in the base scenario: 1 for a scale, the target's own value where it
    is one number (or one setting), else NaN (the oat design's base run)."""
    if factor.scale:
        return 1.0
    container, key = _walk(base, factor.paths[0])
    v = container[key]
    if isinstance(v, list):
        return float(v[0]) if len(set(v)) == 1 else math.nan
    return v if isinstance(v, (str, bool)) else float(v)
