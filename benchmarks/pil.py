"""The paper mission in PIL: both laws as float32 firmware on QEMU's STM32F405, against the
float64 FMUs (docs/pil.md#how-close-float32-flies). Prints, per law: whether it completes, the PIL
mission's wall time and time per exchange, Table 2 from PIL next to Table 2 from the FMUs,
the largest command difference per sample (firmware against the float64 law on the same
inputs), the stack used, and the instructions per sample under -icount shift=0 with the
cycle estimate and its share of a 4-ms sample at 168 MHz; then the firmware's flash and RAM.
With --solve, for each computed-torque solve named (cosim/laws/solves.py: the FMUs and the
firmware built with it); --figure draws each run's command difference per sample.

    python3 benchmarks/pil.py [--stop-time S] [--icount-time S] [--solve normal-equations qr] [--figure PNG]
"""
import argparse
import time

from cosim import scenario
from cosim.artifacts import firmware, fmus
from cosim.fmubuild.firmware import size_report
from cosim.pil.target import CYCLES_PER_INSTRUCTION
from cosim.run import run_scenario
from cosim.laws.registry import NAMES as CONTROLLERS, law as registered
from cosim.laws.solves import DEFAULT_SOLVE, SOLVES
from cosim.results.table2 import table2


TS = scenario.load("paper").Ts


def fly(law, stop_time, target, mode="lock-step", baud=None, solve=DEFAULT_SOLVE, board_out=None):
    """(result, wall time of the run: FMU instances, QEMU's start and the board's setup included).
    board_out: a list that receives the PIL target (its per-sample command differences)."""
    s = scenario.load("paper")
    s.stop_time = stop_time
    s.solve = solve
    s.link.mode = mode
    if baud:
        s.link.baud = baud
    built = fmus()                      # built (or found) before the clock starts
    start = time.perf_counter()
    if board_out is not None:
        from cosim.pil import session
        opened = session.pil_target

        def keeping(*args, **kwargs):       # the PIL target the run flies, kept for its per-sample record
            from contextlib import contextmanager

            @contextmanager
            def kept():
                with opened(*args, **kwargs) as board:
                    board_out.append(board)
                    yield board
            return kept()
        session.pil_target = keeping
        try:
            result, _ = run_scenario(s, law, built, target=target)
        finally:
            session.pil_target = opened
    else:
        result, _ = run_scenario(s, law, built, target=target)
    return result, time.perf_counter() - start


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--stop-time", type=float, default=120.0, help="mission seconds flown (default: all 120)")
    ap.add_argument("--icount-time", type=float, default=2.0,
                    help="seconds flown free-running under -icount to count instructions (default 2)")
    ap.add_argument("--solve", nargs="+", choices=SOLVES, default=[DEFAULT_SOLVE],
                    help="the computed-torque solves to measure (default: the paper's normal equations)")
    ap.add_argument("--laws", nargs="+", choices=CONTROLLERS, default=list(CONTROLLERS))
    ap.add_argument("--figure", help="a PNG of the command difference per sample, each law and solve")
    args = ap.parse_args()
    series = {}
    for solve in args.solve:
        print(f"== computed-torque solve: {solve}")
        series[solve] = measure(args, solve)
    if args.figure:
        draw(series, args.figure)
        print(f"figure: {args.figure}")


def measure(args, solve):
    """Print one solve's figures; {law: the relative command difference per sample}."""
    elf = firmware(solve=solve)
    fmus()
    results, series = {}, {}
    for law in args.laws:
        boards = []
        pil, wall = fly(law, args.stop_time, "qemu", solve=solve, board_out=boards)
        host, host_wall = fly(law, args.stop_time, "host", solve=solve)
        counted, _ = fly(law, args.icount_time, "qemu", mode="free-running", baud=921600.0, solve=solve)
        t = pil.target
        ips = counted.target["instructions_per_sample"]
        results[law] = (pil, host)
        board = boards[0]
        series[law] = board.relative_difference[:board.samples].copy()
        outcome = f"FAILED {pil.failure}" if pil.failure else f"DIVERGED {pil.divergence}" if pil.diverged \
            else "completed"
        print(f"{law}: PIL {outcome} "
              f"{pil.stop_time:g} s in {wall:.1f} s wall (FMUs: {host_wall:.1f} s); "
              f"{t['exchange_time_mean'] * 1e3:.2f} ms per exchange over {t['samples']} samples")
        print(f"  largest command difference per sample: {max(t['command_difference_max']):.3g} N "
              f"({t['command_difference_relative_max']:.3g} of |Gamma|; median over the samples "
              f"{t['command_difference_relative_median']:.3g}); per input "
              + ", ".join(f"{v:.2g}" for v in t["command_difference_max"]))
        print(f"  board: {t['board']['frames_good']} frames, {t['board']['frames_rejected']} rejected, "
              f"stack {t['board']['stack_used_bytes']} of {t['board']['stack_bytes']} bytes")
        cycles = ips["max"] * CYCLES_PER_INSTRUCTION
        print(f"  instructions per sample (-icount shift=0, {counted.target['samples']} samples): mean "
              f"{ips['mean']:.0f}, max {ips['max']:.0f}; at {CYCLES_PER_INSTRUCTION} cycles each "
              f"{cycles:.0f} cycles = {cycles / 168e6 * 1e6:.1f} us, {cycles / 168e6 / 0.004:.2%} of a 4-ms sample "
              f"at 168 MHz (1 to 2 cycles each: {ips['max'] / 168e6 / 0.004:.2%} to "
              f"{2 * ips['max'] / 168e6 / 0.004:.2%})")
    laws = list(results)
    if all(not (p.diverged or p.failure) and not h.diverged for p, h in results.values()):
        labels = {c: registered(c).label for c in laws}
        host = table2({c: results[c][1].indexes for c in laws}, labels)
        pil = table2({c: results[c][0].indexes for c in laws}, labels)
        print("\nTable 2 from the FMUs (float64):\n" + host.markdown())
        print("Table 2 on the board (float32):\n" + pil.markdown())
    size = size_report(elf)
    print(f"\nfirmware {elf}: flash {size['flash_bytes']} bytes ({size['flash_bytes'] / size['flash_total']:.1%} of 1 MB), "
          f"static RAM {size['static_ram_bytes']} bytes + stack reserve {size['stack_bytes']} "
          f"({(size['static_ram_bytes'] + size['stack_bytes']) / size['ram_total']:.1%} of 128 KB)")
    return series


def draw(series, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    laws = list(next(iter(series.values())))
    fig, axes = plt.subplots(len(laws), 1, figsize=(8, 2.6 * len(laws)), sharex=True, squeeze=False)
    for ax, law in zip(axes[:, 0], laws):
        for solve, by_law in series.items():
            d = by_law[law]
            ax.semilogy([k * TS for k in range(len(d))], d, ".", ms=1,
                        label=f"{solve} (median {float(sorted(d)[len(d) // 2]):.2g})")
        ax.set_title(f"{registered(law).label}: float32 firmware against the float64 law, per sample")
        ax.set_ylabel("max |dGamma| / max |Gamma|")
        ax.legend(loc="upper right", markerscale=8)
    axes[-1, 0].set_xlabel("mission time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
