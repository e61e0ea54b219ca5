"""Stability maps without flying: the sampled-data spectral radius of each closed loop,
linearized at hover, over two factors (docs/campaigns.md#stability-maps).

An axis is a target of the scenario table as in a campaign (controller.Ts,
controller.hinf.gamma, start.q[6] for the arm pose b1, plant.I_l, link.baud, ...). At each point
the scenario with both values is checked as a scenario file is, then linearized as `uam-cosim
stability` does: at the hover of the start pose q0[6:9], with the controller's Ts and tuning, the
plant's model parameters and joint friction, and the command delay the link applies (none in
lock-step; free-running: both frames at the baud rate plus the computation, rounded up to whole
1-ms ticks as the master applies it)."""
from dataclasses import dataclass
import copy
import math

import numpy as np

from .. import scenario as scenario_module
from ..loop.link import SerialLink
from ..parameters import parameter_vector
from ..run import controller_tuning
from ..scenario import ScenarioError, communication_step
from .definition import CampaignError, Factor, _walk, apply



@dataclass
class Axis:
    target: str
    values: list
    log: bool = False


@dataclass
class StabilityMap:
    x: Axis
    y: Axis
    radius: dict          # {controller: array (len(y), len(x))}


def axis(target, low, high, points, log=False):
    space = np.geomspace if log else np.linspace
    return Axis(target, [float(v) for v in space(low, high, points)], log)


def parse_axis(text):
    """'TARGET=LOW:HIGH:POINTS' (':log' at the end for log spacing), as the CLI takes it."""
    try:
        target, rng = text.split("=", 1)
        parts = rng.split(":")
        log = parts[-1] == "log"
        low, high, points = float(parts[0]), float(parts[1]), int(parts[2])
        if len(parts) != (4 if log else 3):
            raise ValueError
    except (ValueError, IndexError):
        raise CampaignError(f"axis {text!r}: expected TARGET=LOW:HIGH:POINTS[:log], "
                            "e.g. controller.Ts=0.001:0.02:20") from None
    if not (math.isfinite(low) and math.isfinite(high) and low < high) or not 2 <= points <= 200 or \
            (log and low <= 0):
        raise CampaignError(f"axis {text!r}: needs LOW < HIGH (both positive for :log) and 2 to 200 points")
    return axis(target, low, high, points, log)


def link_delay_samples(scenario):
    """The command delay (in samples of Ts) the master applies for the scenario's link."""
    link = SerialLink(scenario.link)
    if scenario.link.mode != "free-running":
        return 0.0
    tick = communication_step()     # the master applies the free-running delay in whole ticks
    ticks = math.ceil(round(link.nominal_delay() / tick, 9))
    return ticks * tick / scenario.Ts


def point_scenario(base, x_target, x, y_target, y):
    table = copy.deepcopy(base)
    for target, value in ((x_target, x), (y_target, y)):
        apply(table, Factor(target, "uniform"), value)
    try:
        return scenario_module.parse(table, "<map point>")
    except ScenarioError as e:
        raise CampaignError(f"stability map at {x_target} = {x:g}, {y_target} = {y:g}: "
                            f"{str(e).split(': ', 1)[1]}") from None


def linearization_inputs(s, law):
    """(linearize's keyword arguments, Ts, delay in samples) of a scenario for one law."""
    if s.controller_model:
        raise CampaignError("a stability map linearizes the loop with the controllers' model equal to the "
                            "plant's: drop [controller.model] from the base scenario")
    kwargs = dict(b=tuple(s.q0[6:9]), p=parameter_vector(s.parameter_set, **s.plant_overrides),
                  joint_friction=tuple(s.plant_only.get("joint_friction", (0.0, 0.0, 0.0))),
                  **controller_tuning(s, law))
    return kwargs, s.Ts, link_delay_samples(s)


def radius_at(s, law):
    from ..analysis.stability import linearize, spectral_radius
    kwargs, Ts, delay = linearization_inputs(s, law)
    return spectral_radius(linearize(law, **kwargs), Ts, delay)


def check_axis(base, ax):
    try:
        _walk(base, ax.target)
    except KeyError as e:
        raise CampaignError(f"axis {ax.target!r}: {e.args[0]}") from None


def check_axes(base, x_axis, y_axis):
    for ax in (x_axis, y_axis):
        check_axis(base, ax)
    if x_axis.target == y_axis.target:
        raise CampaignError(f"both axes are {x_axis.target!r}: a map needs two different targets")


def constant_axes(m):
    """The axes along which no controller's radius changes: targets the linearization does not
    read (it reads Ts, the tuning, the plant's parameters, the arm pose and the link's delay)."""
    along_x = all(np.all(R == R[:, :1]) for R in m.radius.values())
    along_y = all(np.all(R == R[:1, :]) for R in m.radius.values())
    return [ax.target for ax, constant in ((m.x, along_x), (m.y, along_y)) if constant]


def stability_map(base, x_axis, y_axis, controllers, progress=None):
    """The spectral radius of each controller's loop over the grid; every point checked first."""
    check_axes(base, x_axis, y_axis)
    points = [[point_scenario(base, x_axis.target, x, y_axis.target, y) for x in x_axis.values]
              for y in y_axis.values]
    radius = {}
    done, total = 0, len(controllers) * len(x_axis.values) * len(y_axis.values)
    for law in controllers:
        R = np.empty((len(y_axis.values), len(x_axis.values)))
        for i, row in enumerate(points):
            for j, s in enumerate(row):
                R[i, j] = radius_at(s, law)
                done += 1
                if progress:
                    progress(done, total)
        radius[law] = R
    return StabilityMap(x_axis, y_axis, radius)


def as_json(m):
    return {"x": {"target": m.x.target, "values": m.x.values}, "y": {"target": m.y.target, "values": m.y.values},
            "spectral_radius": {law: R.tolist() for law, R in m.radius.items()},
            "note": "radius[law][i][j] at y.values[i], x.values[j]; the loop is stable where it is below 1"}


def draw(m, path, flown=None):
    """Heatmaps of the radius per controller with the radius = 1 contour; flown: {controller:
    [(x, y, diverged)]} of runs at map coordinates, drawn on top (o completed, x diverged)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.colors
    import matplotlib.pyplot as plt
    from ..results.figures import _style
    laws = list(m.radius)
    fig, axes = plt.subplots(1, len(laws), figsize=(5.8 * len(laws), 4.6), squeeze=False)
    X, Y = np.meshgrid(m.x.values, m.y.values)
    for ax, law in zip(axes[0], laws):
        R = m.radius[law]
        # blue stable, red unstable, white at 1: the colours split where the loop's fate does
        norm = matplotlib.colors.TwoSlopeNorm(vcenter=1.0, vmin=min(R.min(), 1 - 1e-6), vmax=max(R.max(), 1 + 1e-6))
        mesh = ax.pcolormesh(X, Y, R, shading="nearest", cmap="coolwarm", norm=norm)
        if R.min() < 1 < R.max():
            ax.contour(X, Y, R, levels=[1.0], colors="k", linewidths=1.5)
        fig.colorbar(mesh, ax=ax, label="spectral radius (contour: 1)")
        for x, y, diverged in (flown or {}).get(law, []):
            ax.plot(x, y, "kx" if diverged else "ko", ms=6, mfc="none")
        if m.x.log:
            ax.set_xscale("log")
        if m.y.log:
            ax.set_yscale("log")
        ax.set_xlabel(m.x.target)
        ax.set_ylabel(m.y.target)
        ax.set_title(f"{_style(law)['label']}: sampled loop at hover")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def campaign_axes(campaign):
    """[(x Axis, y Axis)] of a campaign's [[map]] tables, each checked (CampaignError names it)."""
    out = []
    for i, m in enumerate(campaign.maps):
        try:
            axes = (parse_axis(m["x"]), parse_axis(m["y"]))
            for ax in axes:
                check_axis(campaign.base, ax)
        except CampaignError as e:
            raise CampaignError(f"campaign {campaign.source}: map[{i}]: {e}") from None
        out.append(axes)
    return out


def flown_points(rows, x_axis, y_axis):
    """{controller: [(x, y, diverged)]} of the runs whose factors are the map's axes."""
    out = {}
    for r in rows:
        if x_axis.target in r and y_axis.target in r:
            out.setdefault(r["controller"], []).append((r[x_axis.target], r[y_axis.target], r["diverged"]))
    return out


GROWTH_DECISIVE = 1e6    # a mode growing this much over a run takes any perturbation to divergence


def agreement(m, flown, stop_time, Ts):
    """Per controller: of the flown runs where the linear loop is decisive (stable, or its
    fastest mode growing more than GROWTH_DECISIVE-fold over the run), how many ended as it
    predicts; a radius just above 1 grows too slowly to show in a short run, so such runs are
    counted apart (undecided). Ts: the base scenario's, unless an axis varies it."""
    out = {}
    for law, points in flown.items():
        if law not in m.radius:
            continue
        counts = {"runs": len(points), "decisive": 0, "agree": 0, "undecided": 0}
        for x, y, diverged in points:
            j = int(np.argmin(np.abs(np.asarray(m.x.values) - x)))
            i = int(np.argmin(np.abs(np.asarray(m.y.values) - y)))
            ts = {m.x.target: m.x.values[j], m.y.target: m.y.values[i]}.get("controller.Ts", Ts)
            rho = m.radius[law][i, j]
            log_growth = stop_time / ts * math.log(rho) if rho > 1 else -math.inf
            if rho < 1 or log_growth > math.log(GROWTH_DECISIVE):
                counts["decisive"] += 1
                counts["agree"] += (rho > 1) == bool(diverged)
            else:
                counts["undecided"] += 1
        out[law] = counts
    return out


def save(m, folder, stem, flown=None):
    """map JSON and PNG into folder; their paths."""
    from ..results.folders import write_json
    folder.mkdir(parents=True, exist_ok=True)
    json_path, png_path = folder / f"{stem}.json", folder / f"{stem}.png"
    write_json(json_path, as_json(m))
    draw(m, png_path, flown)
    return [json_path, png_path]
