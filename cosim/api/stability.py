"""hover_stability() and stability_map(): the linearized hover loops, without flying."""
from dataclasses import dataclass, field
import math
from pathlib import Path

from .inputs import load_scenario


def hover_stability(controllers, *, pose=(0.0, 0.0, 0.0), Ts=0.004, parameter_set="default"):
    """The lines `uam-cosim stability` prints: for each law its slowest eigenvalue, spectral
    radius at Ts, the command delay it tolerates and the baud rate that delay needs."""
    from ..parameters import parameter_vector
    from ..analysis.stability import (continuous_eigenvalues, delay_margin, fractional_delay_margin, linearize,
                                      spectral_radius)
    p = parameter_vector(parameter_set)
    lines = []
    for law in controllers:
        lin = linearize(law, b=tuple(pose), p=p)
        ev = continuous_eigenvalues(lin)
        rho = spectral_radius(lin, Ts)
        margin = delay_margin(lin, Ts)
        fraction = fractional_delay_margin(lin, Ts)
        lines.append(f"{law}: slowest continuous eigenvalue {ev[ev.real.argmax()].real:+.4f} 1/s; "
                     f"sampled at Ts = {Ts * 1e3:g} ms: spectral radius {rho:.6f} "
                     f"({'stable' if rho < 1 else 'UNSTABLE'}); tolerates a command delay of {margin} sample(s) "
                     f"({margin * Ts * 1e3:g} ms)")
        if fraction >= 0:
            lines.append(f"      a delay ending inside a sample: stable below {fraction:.3f} sample(s) "
                         f"({fraction * Ts * 1e3:.2f} ms); {margin + 1} whole sample(s): spectral radius "
                         f"{spectral_radius(lin, Ts, margin + 1):.4f}")
        lines.append(f"      free-running link: {baud_needed(max(fraction, 0) * Ts)}")
    return lines


def baud_needed(tolerated, step=None):
    """The baud rate at which state frame + computation + command frame, rounded up to whole
    steps as the master applies them (its communication step, the plant's own by default),
    stay below the tolerated delay (s)."""
    from ..scenario import communication_step
    step = step or communication_step()
    from ..loop.link import LinkSettings, SerialLink
    link = SerialLink(LinkSettings(mode="free-running"))
    up, down = link.nominal_frame_bytes()
    max_delay = _whole_steps(tolerated / step) * step     # the longest delay on the step grid
    budget = max_delay - link.settings.compute_time
    if budget <= 0:
        return (f"no baud rate suffices: the {link.settings.compute_time * 1e3:g} ms computation alone "
                f"leaves nothing of the {max_delay * 1e3:g} ms (on the {step * 1e3:g}-ms grid) of the "
                f"{tolerated * 1e3:.2f} ms the law tolerates (lock-step only)")
    baud = link.settings.bits_per_byte * (up + down) / budget
    return (f"needs at least {baud:,.0f} baud ({up} + {down} bytes, {link.settings.compute_time * 1e3:g} ms "
            f"computation, within {max_delay * 1e3:g} ms); {link.settings.baud:g} baud gives "
            f"{link.nominal_delay() * 1e3:.1f} ms")


@dataclass
class StabilityMap:
    folder: Path = None                           # OUT/<scenario>-stability-map-<time>/
    written: list = field(default_factory=list)   # map.json, map.png
    lines: list = field(default_factory=list)     # per law: where it is stable
    notes: list = field(default_factory=list)     # an axis that does not change the loops


def stability_map(scenario, x, y, controllers, out="results", *, progress=False):
    """Each law's hover spectral radius over the grid of axes x and y ('TARGET=LOW:HIGH:N[:log]'),
    written as map.json and map.png in a new folder."""
    from ..results import folders as results
    from .. import scenario as scenarios
    from ..campaign import stability_map as maps
    from ..loop.observers import Progress
    base = scenarios.to_table(load_scenario(scenario))
    x_axis, y_axis = maps.parse_axis(x), maps.parse_axis(y)
    maps.check_axes(base, x_axis, y_axis)
    bar = Progress(len(controllers) * len(x_axis.values) * len(y_axis.values), "stability map", enabled=progress)
    m = maps.stability_map(base, x_axis, y_axis, controllers, progress=lambda d, t: bar.update(d))
    bar.close(0)
    result = StabilityMap()
    with results.results_folder(out, f"{base['name']}-stability-map") as folder:
        result.folder, result.written = folder, list(maps.save(m, folder, "map"))
    for law, R in m.radius.items():
        result.lines.append(f"{law}: stable at {int((R < 1).sum())} of {R.size} points; spectral radius "
                            f"{R.min():.6f} .. {R.max():.6f}")
    result.notes = [f"{target} does not change the linearized loops (the map is constant along it); the "
                    "linearization reads Ts, the tuning, the plant's parameters, the arm pose and the link's delay"
                    for target in maps.constant_axes(m)]
    return result


def _whole_steps(ratio):
    """The whole steps in a ratio of times, a whole ratio up to the time grid's round-off kept."""
    from ..time_grid import is_whole
    return round(ratio) if is_whole(ratio) else math.floor(ratio)
