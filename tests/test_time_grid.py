"""One tolerance for "on the time grid": cosim/time_grid.py, written into each FMU's C as
time_grid.h, and no copy of its value anywhere else."""
from pathlib import Path
import re
import zipfile

import pytest

from cosim import time_grid

ROOT = Path(__file__).resolve().parents[1]
# 1e-9 literals that are other quantities than the time tolerance.
NOT_THE_TIME_TOLERANCE = {
    "cosim/cli.py": "max(result.wall_time, 1e-9)",              # a floor against dividing by zero
    "cosim/stability.py": "gamma_eq)) > 1e-9",                   # an equilibrium check on forces
    "fmu/winf/winf_law.c": "#define RICCATI_RELATIVE_RESIDUAL 1e-9",  # a solver residual
}
TINY = re.compile(r"(?<![\w.])1(?:\.0*)?e-0*9\b")


@pytest.mark.parametrize("name", ["plant", "hinf", "winf", "mission"])
def test_every_fmu_compiles_the_python_tolerance(fmus, name):
    with zipfile.ZipFile(fmus[name]) as z:
        header = z.read("sources/time_grid.h").decode()
    value = re.search(r"#define TIME_TOLERANCE (\S+)", header).group(1)
    assert float(value) == time_grid.TIME_TOLERANCE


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
