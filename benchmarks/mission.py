#!/usr/bin/env python3
"""Wall time of the paper's 120-s mission per controller on both masters, against its compute
floor (what the generated C alone costs: per sample, Ts / h_int RK4 steps of the plant and one
sample of the law, timed in a C loop by benchmarks/generated_code.py), and libcosim flying the
exported SSP of the same loop. Goals: the native master at most 1.3x the floor, at least 4x
ahead of libcosim. The masters' runs alternate in one process, the fastest of --repeat is
reported; a profiled fmpy run splits its time into the FMU calls and the master's own work.

python benchmarks/mission.py [--repeat N] [--no-libcosim]
"""
import argparse
from pathlib import Path
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from cosim import scenario  # noqa: E402
from cosim.artifacts import build_all  # noqa: E402
from cosim.laws.registry import LAWS  # noqa: E402
from cosim.mission import Mission  # noqa: E402
from cosim.run import run_scenario  # noqa: E402
from generated_code import generated_costs  # noqa: E402

H_INT = 1e-3        # the plant's internal RK4 step (its h_int's default)


def floor_seconds(s, costs, law):
    samples = round(s.stop_time / s.Ts)
    return samples * (round(s.Ts / H_INT) * costs["plant_rk4_step"] + costs[law.sample_name]) * 1e-6


def libcosim_seconds(s, controller, fmus):
    """libcosim's wall time for the exported loop (1-ms steps), or None without libcosimpy."""
    try:
        import libcosimpy  # noqa: F401
    except ImportError:
        return None
    from cosim.exports.ssp import export_ssp
    sys.path.insert(0, str(ROOT / "tests"))
    from other_masters import libcosim_execution
    with tempfile.TemporaryDirectory() as tmp:
        ex = libcosim_execution(export_ssp(s, controller, Path(tmp) / "loop.ssp", fmus), 1e-3)
        t0 = time.perf_counter()
        assert ex.simulate_until(round(s.stop_time * 1e9))
        return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per controller and master; the fastest is reported")
    ap.add_argument("--no-libcosim", action="store_true", help="leave out libcosim's run of the exported loop")
    args = ap.parse_args()
    fmus = {r.name: r.path for r in build_all(log=lambda *_: None)}
    costs = {name: us for name, _, us in generated_costs(fmus)}
    s = scenario.load("paper")
    mission = Mission(s)
    print(f"{'controller':<11}{'floor (s)':>10}{'native (s)':>11}{'x floor':>8}{'fmpy (s)':>10}{'x floor':>8}"
          f"{'fmpy/native':>12}{'libcosim (s)':>13}{'/native':>8}{'fmpy master share':>18}")
    for law in LAWS:
        walls = {"native": [], "fmpy": []}
        for _ in range(args.repeat):
            for master in walls:
                result = run_scenario(s, law.name, fmus, mission=mission, master=master)[0]
                assert result.master == master and not result.diverged
                walls[master].append(result.wall_time)
        native, fmpy = min(walls["native"]), min(walls["fmpy"])
        profiled = min((run_scenario(s, law.name, fmus, mission=mission, profile=True)[0] for _ in range(args.repeat)),
                       key=lambda r: r.wall_time)
        share = 1 - profiled.fmu_time / profiled.wall_time
        floor = floor_seconds(s, costs, law)
        peer = None if args.no_libcosim else libcosim_seconds(s, law.name, fmus)
        peer_text = f"{peer:>13.3f}{peer / native:>8.1f}" if peer else f"{'-':>13}{'-':>8}"
        print(f"{law.name:<11}{floor:>10.3f}{native:>11.3f}{native / floor:>8.2f}{fmpy:>10.3f}{fmpy / floor:>8.2f}"
              f"{fmpy / native:>12.2f}{peer_text}{100 * share:>17.0f}%")


if __name__ == "__main__":
    main()
