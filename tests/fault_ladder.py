"""The paper's mission, shortened, flown over a ladder of link fault rates (used by
tests/test_link_faults.py and benchmarks/link_faults.py)."""
import dataclasses

from cosim import scenario
from cosim.results.indexes import run_indexes
from cosim.run import run_scenario

# (field of LinkSettings, rate): none, then bit errors and dropped frames, up to a dead link
LADDER = [(None, 0.0)] + [("bit_error_rate", r) for r in (1e-5, 1e-4, 1e-3, 1e-2, 1.0)] \
    + [("drop_rate", r) for r in (0.01, 0.1, 0.5, 1.0)]
TRACKED = ("x", "y", "z", "psi")


def faulty_paper(kind, rate, stop_time):
    s = scenario.load("paper")
    s = dataclasses.replace(s, stop_time=stop_time)
    if kind:
        s = dataclasses.replace(s, link=dataclasses.replace(s.link, **{kind: rate}))
    return s


def fly_ladder(fmus, controller, stop_time=20.0):
    """One row per rung: (kind, rate, ISE of x + y + z + psi, LoopResult)."""
    rows = []
    for kind, rate in LADDER:
        result, _ = run_scenario(faulty_paper(kind, rate, stop_time), controller, fmus)
        ise = run_indexes(result.data)["ISE"] if len(result.data) > 1 else {k: 0.0 for k in TRACKED}
        rows.append((kind, rate, sum(ise[k] for k in TRACKED), result))
    return rows


def format_ladder(controller, rows):
    lines = [f"{controller}: {'fault':<22}{'ISE x+y+z+psi':>15}  outcome"]
    for kind, rate, ise, result in rows:
        fault = f"{kind} {rate:g}" if kind else "none"
        outcome = f"diverged: {result.divergence}" if result.diverged else f"completed {result.stop_time:g} s"
        lines.append(f"{controller}: {fault:<22}{ise:>15.6f}  {outcome}")
    return "\n".join(lines)
