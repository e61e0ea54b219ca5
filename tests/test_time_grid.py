"""One tolerance for "on the time grid": cosim/time_grid.py, written into each FMU's C as
time_grid.h, and no copy of its value anywhere else."""
import math
from pathlib import Path
import re
import zipfile

import pytest

from cosim import time_grid

ROOT = Path(__file__).resolve().parents[1]
# 1e-9 literals that are other quantities than the time tolerance.
NOT_THE_TIME_TOLERANCE = {
    "cosim/api/flight.py": "max(result.wall_time, 1e-9)",        # a floor against dividing by zero
    "cosim/analysis/stability.py": "tolerance = 1e-9 * max(1.0",                   # an equilibrium check on forces
    "fmu/winf/winf_law.c": "#define RICCATI_RELATIVE_RESIDUAL 1e-9",  # a solver residual
}
TINY = re.compile(r"(?<![\w.])1(?:\.0*)?e-0*9\b")


@pytest.mark.parametrize("name", ["plant", "hinf", "winf", "mission"])
def test_every_fmu_compiles_the_python_tolerance(fmus, name):
    with zipfile.ZipFile(fmus[name]) as z:
        header = z.read("sources/time_grid.h").decode()
    for constant in ("TIME_TOLERANCE", "STEP_FRACTION", "ROUND_OFF_ULPS"):
        value = re.search(rf"#define {constant} (\S+)", header).group(1)
        assert float(value) == getattr(time_grid, constant), constant


def test_tolerance_is_relative_at_normal_times_and_a_fraction_of_the_spacing_at_large_ones():
    """Up to 1e3 s and for 1-ms steps the relative bound (1e-9 t) is the smaller, as it always was;
    at 1.7e9 s it would be 1.7 s, more than any step, and 1 % of the spacing is the bound."""
    assert time_grid.tolerance(10.0, 1e-3) == time_grid.tolerance(10.0) == 1e-8
    assert time_grid.tolerance(1.7e9) == pytest.approx(1.7)
    assert time_grid.tolerance(1.7e9, 1e-3) == pytest.approx(1e-5)
    assert time_grid.ticks(1.7e9 + 0.004, 1e-3) == 1_700_000_000_004
    with pytest.raises(ValueError):
        time_grid.ticks(1.7e9 + 0.0042, 1e-3)             # 0.2 ms off: on the grid for 1e-9 t


def test_no_other_copy_of_the_value():
    files = [*ROOT.glob("cosim/**/*.py"), *ROOT.glob("cosim/*.c"), *ROOT.glob("fmu/**/*.[ch]")]
    for f in files:
        rel = f.relative_to(ROOT).as_posix()
        if rel == "cosim/time_grid.py":
            continue
        for line in f.read_text().splitlines():
            if TINY.search(line):
                assert NOT_THE_TIME_TOLERANCE.get(rel, "\0") in line, f"{rel}: {line.strip()}"


def test_ticks_accepts_round_off_and_refuses_a_real_offset():
    h = 1e-3
    assert time_grid.ticks(4 * h, h) == 4
    assert time_grid.ticks(1000 * h * (1 + time_grid.TIME_TOLERANCE / 2), h) == 1000
    with pytest.raises(ValueError):
        time_grid.ticks(1000 * h * (1 + 2 * time_grid.TIME_TOLERANCE), h)
    assert time_grid.is_whole(0.004 / 0.001) and not time_grid.is_whole(0.0045 / 0.001)


def test_a_time_exactly_at_the_tolerance_is_on_the_grid_as_in_the_fmus_c():
    """The bound is inclusive, as the FMUs' C compares (sampled_controller.c's sample_due, <=):
    Python and C must call the same instants the same. At 1e10 s with 100-s steps the bound is
    1 % of the step (1.0 s), so t = 1e10 + 1 s is exactly on its edge; near 0 it is 1e-9 itself."""
    assert time_grid.tolerance(1e10 + 1.0, 100.0) == 1.0
    assert time_grid.ticks(1e10 + 1.0, 100.0) == 100_000_000
    assert time_grid.ticks(1e-9, 1.0) == 0 and time_grid.ticks(-1e-9, 1.0) == 0
    assert time_grid.is_whole(1e-9) and time_grid.is_whole(-1e-9)
    assert not time_grid.is_whole(math.nextafter(1e-9, 1.0))
    with pytest.raises(ValueError, match=r"^time 10000000001\.5 s is not on the communication grid h = 100\.0 s$"):
        time_grid.ticks(1e10 + 1.5, 100.0)
