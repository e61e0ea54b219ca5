"""The paper mission in PIL: both laws as float32 firmware on QEMU's STM32F405, against the
float64 FMUs (docs/pil.md#how-close-float32-flies). Prints, per law: whether it completes, the PIL
mission's wall time and time per exchange, Table 2 from PIL next to Table 2 from the FMUs,
the largest command difference per sample (firmware against the float64 law on the same
inputs), the stack used, and the instructions per sample under -icount shift=0 with the
cycle estimate and its share of a 4-ms sample at 168 MHz; then the firmware's flash and RAM.

    python3 benchmarks/pil.py [--stop-time S] [--icount-time S]
"""
import argparse
import time

from cosim import scenario
from cosim.artifacts import firmware, fmus
from cosim.fmubuild.firmware import size_report
from cosim.pil.target import CYCLES_PER_INSTRUCTION
from cosim.run import run_scenario
from cosim.laws.registry import NAMES as CONTROLLERS, law as registered
from cosim.results.table2 import table2


def fly(law, stop_time, target, mode="lock-step", baud=None):
    """(result, wall time of the run: FMU instances, QEMU's start and the board's setup included)."""
    s = scenario.load("paper")
    s.stop_time = stop_time
    s.link.mode = mode
    if baud:
        s.link.baud = baud
    built = fmus()                      # built (or found) before the clock starts
    start = time.perf_counter()
    result, _ = run_scenario(s, law, built, target=target)
    return result, time.perf_counter() - start


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--stop-time", type=float, default=120.0, help="mission seconds flown (default: all 120)")
    ap.add_argument("--icount-time", type=float, default=2.0,
                    help="seconds flown free-running under -icount to count instructions (default 2)")
    args = ap.parse_args()
    elf = firmware()
    fmus()
    results = {}
    for law in CONTROLLERS:
        pil, wall = fly(law, args.stop_time, "qemu")
        host, host_wall = fly(law, args.stop_time, "host")
        counted, _ = fly(law, args.icount_time, "qemu", mode="free-running", baud=921600.0)
        t = pil.target
        ips = counted.target["instructions_per_sample"]
        results[law] = (pil, host)
        outcome = f"FAILED {pil.failure}" if pil.failure else f"DIVERGED {pil.divergence}" if pil.diverged \
            else "completed"
        print(f"{law}: PIL {outcome} "
              f"{pil.stop_time:g} s in {wall:.1f} s wall (FMUs: {host_wall:.1f} s); "
              f"{t['exchange_time_mean'] * 1e3:.2f} ms per exchange over {t['samples']} samples")
        print(f"  largest command difference per sample: {max(t['command_difference_max']):.3g} N "
              f"({t['command_difference_relative_max']:.3g} of |Gamma|); per input "
              + ", ".join(f"{v:.2g}" for v in t["command_difference_max"]))
        print(f"  board: {t['board']['frames_good']} frames, {t['board']['frames_rejected']} rejected, "
              f"stack {t['board']['stack_used_bytes']} of {t['board']['stack_bytes']} bytes")
        cycles = ips["max"] * CYCLES_PER_INSTRUCTION
        print(f"  instructions per sample (-icount shift=0, {counted.target['samples']} samples): mean "
              f"{ips['mean']:.0f}, max {ips['max']:.0f}; at {CYCLES_PER_INSTRUCTION} cycles each "
              f"{cycles:.0f} cycles = {cycles / 168e6 * 1e6:.1f} us, {cycles / 168e6 / 0.004:.2%} of a 4-ms sample "
              f"at 168 MHz (1 to 2 cycles each: {ips['max'] / 168e6 / 0.004:.2%} to "
              f"{2 * ips['max'] / 168e6 / 0.004:.2%})")
    if all(not (p.diverged or p.failure) and not h.diverged for p, h in results.values()):
        labels = {c: registered(c).label for c in CONTROLLERS}
        host = table2({c: results[c][1].indexes for c in CONTROLLERS}, labels)
        pil = table2({c: results[c][0].indexes for c in CONTROLLERS}, labels)
        print("\nTable 2 from the FMUs (float64):\n" + host.markdown())
        print("Table 2 on the board (float32):\n" + pil.markdown())
    size = size_report(elf)
    print(f"\nfirmware {elf}: flash {size['flash_bytes']} bytes ({size['flash_bytes'] / size['flash_total']:.1%} of 1 MB), "
          f"static RAM {size['static_ram_bytes']} bytes + stack reserve {size['stack_bytes']} "
          f"({(size['static_ram_bytes'] + size['stack_bytes']) / size['ram_total']:.1%} of 128 KB)")


if __name__ == "__main__":
    main()
