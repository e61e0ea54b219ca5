"""build(): the FMUs (and the PIL firmware) built from source, as `uam-cosim build` does."""
from dataclasses import dataclass, field
from pathlib import Path

from ..laws.solves import DEFAULT_SOLVE, SOLVES
from .errors import UsageError
from .inputs import stderr_log


@dataclass
class Built:
    fmus: dict = field(default_factory=dict)   # {name: path}
    firmware: Path = None                      # the firmware's ELF, when asked for
    size: dict = None                          # its size report (flash, RAM, stack used)


FMI_VERSIONS = (2, 3)


def build(names=None, *, force=False, out=None, firmware=False, log=stderr_log, solve=DEFAULT_SOLVE,
          fmi_version=2):
    """Build the named FMUs (default all; up-to-date ones are skipped unless force) into `out`
    (default the build home), and with firmware the PIL firmware. solve: the laws' computed-torque
    solve (cosim/laws/solves.py); another than the default builds the variants of the laws that
    have the map (default: all of those) into the build home's subfolder. log(line): one per FMU,
    and the firmware's size (None: nothing). fmi_version 3: also each FMU's FMI 3.0 twin, into
    the fmi3/ folder beside it (docs/platforms.md#fmi-3); Built.fmus then holds the twins."""
    from ..artifacts import FMU_NAMES, fmi3_twins, fmu_paths
    from ..laws.registry import LAWS
    names = list(names or [])
    unknown = [n for n in names if n not in FMU_NAMES]
    if unknown:
        raise UsageError(f"build: no FMU named {unknown[0]!r} (known: {', '.join(FMU_NAMES)})")
    if solve not in SOLVES:
        raise UsageError(f"build: --solve {solve!r}: expected one of {', '.join(SOLVES)}")
    if fmi_version not in FMI_VERSIONS:
        raise UsageError(f"build: --fmi-version {fmi_version!r}: expected 2 or 3")
    if fmi_version == 3 and solve != DEFAULT_SOLVE:
        raise UsageError(f"build: --fmi-version 3 builds the default solve's FMUs only, not --solve {solve}")
    if solve != DEFAULT_SOLVE:
        variants = [law.name for law in LAWS if law.computed_torque]
        others = [n for n in names if n not in variants]
        if others:
            raise UsageError(f"build: --solve {solve}: {others[0]} has no computed-torque map (those that do: "
                             f"{', '.join(variants)})")
        names = names or variants
    out = Path(out) if out else None
    if out is not None and out.exists() and not out.is_dir():
        raise UsageError(f"build: --out {out} is a file, not a folder")
    built = Built(fmu_paths(out, force=force, names=names, log=log, solve=solve, prebuilt=False))
    if fmi_version == 3:
        built.fmus = fmi3_twins(built.fmus, force=force, log=log)
    if firmware:
        built.firmware, built.size = build_firmware(force, solve)
        if log:
            log(firmware_line(built.size))
    return built


def build_firmware(force=False, solve=DEFAULT_SOLVE):
    """(the ELF, its size report): with QEMU, the report also holds the stack each law used in
    a short flight (the stack is painted at reset; the board reports its high-water mark)."""
    from ..fmubuild.firmware import build_firmware as build_elf, size_report, write_size_report
    from ..pil import qemu
    elf = build_elf(force=force, log=lambda *_: None, solve=solve)
    size = size_report(elf)
    if qemu.available():
        size["stack_used_bytes"] = stack_used(solve)
        write_size_report(elf, size)
    return elf, size


def firmware_line(size):
    used = ", ".join(f"{law} {n} bytes" for law, n in size.get("stack_used_bytes", {}).items())
    return (f"firmware: flash {size['flash_bytes']} of {size['flash_total']} bytes, static RAM "
            f"{size['static_ram_bytes']} + stack {size['stack_bytes']} of {size['ram_total']} bytes"
            + (f"; stack used in 1 s of the paper mission: {used}" if used else
               " (qemu-system-arm not found: stack use not measured)"))


def stack_used(solve=DEFAULT_SOLVE):
    """The stack each law used (painted, reported by the board) in 1 s of the paper mission on QEMU."""
    from .. import scenario
    from ..artifacts import fmu_paths
    from ..laws.registry import NAMES
    from ..run import run_scenario
    s = scenario.load("paper")
    s.stop_time = 1.0
    s.solve = solve
    used, fmus = {}, fmu_paths()
    for law in NAMES:
        result, _ = run_scenario(s, law, fmus, target="qemu")
        used[law] = result.target["board"]["stack_used_bytes"] if result.target.get("board") else None
    return used
