"""uam-cosim regress: a reference made by --update passes, a physical change fails naming its
signals, a results folder is an input too, and bad input exits 2 with nothing written."""
import errno
import json
import os
from pathlib import Path

import numpy as np
import pytest

from cosim.cli import EXIT_BAD_INPUT, EXIT_OK, EXIT_REGRESSION, EXIT_WRITE_FAILED, main
from cosim.regression.reference import MARK

PAPER = Path(__file__).resolve().parents[1] / "cosim" / "scenarios" / "paper.toml"
FLIGHT = ["--controller", "hinf", "--quiet"]


def run_cli(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    folder = tmp_path_factory.mktemp("reference")
    ref = folder / "paper-hinf.csv"
    assert main(["regress", "paper", "--reference", str(ref), "--update", "--stop-time", "1.5",
                 "--out", str(folder / "results"), *FLIGHT]) == EXIT_OK
    return ref


def heavier(tmp_path, factor=1.01):
    """The paper's scenario with the body mass (plant and controller models alike) times factor."""
    path = tmp_path / "heavier.toml"
    path.write_text(PAPER.read_text().replace("ground_contact = true", f"ground_contact = true\nm_q = {2.24 * factor!r}"))
    return str(path)


def nothing_in(folder):
    return not folder.exists() or not any(folder.iterdir())


def test_update_records_the_versions_and_the_tube(reference):
    lines = reference.read_text().splitlines()
    assert lines[0] == MARK
    versions = json.loads(next(line for line in lines if line.startswith("# versions:"))[len("# versions:"):])
    for tool in ("uam-cosim", "casadi", "compiler", "libc"):
        assert versions[tool] and "unknown" not in versions[tool], tool
    assert any(line.startswith("# rationale: ") for line in lines)
    assert "# tube q.z: absolute=1e-06 of_range=0.002 of_value=0" in lines


def test_the_same_flight_passes(reference, tmp_path, capsys):
    code, out, _ = run_cli(["regress", "paper", "--reference", str(reference), "--out", str(tmp_path), *FLIGHT], capsys)
    assert code == EXIT_OK, out
    assert "PASSED: 90 of 90 signals" in out
    report = json.loads(next(tmp_path.glob("*/regress.json")).read_text())
    assert report["passed"] and report["reference_end"] == 1.5 and report["run_end"] == 1.5
    assert not list(tmp_path.glob("*/figures"))


def test_one_percent_more_mass_fails_and_names_the_signals(reference, tmp_path, capsys):
    code, out, _ = run_cli(["regress", heavier(tmp_path), "--reference", str(reference),
                            "--out", str(tmp_path / "r"), *FLIGHT], capsys)
    assert code == EXIT_REGRESSION
    report = json.loads(next((tmp_path / "r").glob("*/regress.json")).read_text())
    failed = [s["name"] for s in report["signals"] if not s["passed"]]
    assert "Gamma_sent.1" in failed and "FAILED" in out
    worst = report["signals"][0]
    assert worst["worst"] > 1 and f"\n{worst['name']} " in out
    figures = next((tmp_path / "r").glob("*/figures"))
    assert sorted(p.name for p in figures.iterdir()) == sorted(f"tube-{n}.png" for n in failed)


def test_a_results_folder_is_checked_without_flying(reference, tmp_path, capsys):
    assert main(["run", "paper", "--stop-time", "1.5", "--out", str(tmp_path / "run"), "--no-figures", *FLIGHT]) == 0
    folder = next((tmp_path / "run").iterdir())
    code, out, _ = run_cli(["regress", str(folder), "--reference", str(reference), "--out", str(tmp_path / "r")], capsys)
    assert code == EXIT_OK, out
    written = next((tmp_path / "r").iterdir())
    assert written.name.startswith(folder.name + "-regress")
    assert sorted(p.name for p in written.iterdir()) == ["regress.json", "report.html"]


def test_a_results_folder_of_another_flight_fails(reference, tmp_path, capsys):
    assert main(["run", heavier(tmp_path), "--stop-time", "1.5", "--out", str(tmp_path / "run"), "--no-figures",
                 *FLIGHT]) == 0
    folder = next((tmp_path / "run").iterdir())
    code, _, _ = run_cli(["regress", str(folder), "--reference", str(reference), "--out", str(tmp_path / "r"),
                          "--no-figures"], capsys)
    assert code == EXIT_REGRESSION


def test_the_reference_names_its_controller_and_a_flight_of_the_other_is_bad_input(reference, tmp_path, capsys):
    assert "# controller: hinf" in reference.read_text().splitlines()
    # a scenario flown by the other law, named on the command line
    code, _, err = run_cli(["regress", "paper", "--reference", str(reference), "--controller", "winf",
                            "--out", str(tmp_path / "r"), "--quiet"], capsys)
    assert code == EXIT_BAD_INPUT and "made by hinf, --controller is winf" in err
    # a results folder of the other law
    assert main(["run", "paper", "--stop-time", "1.5", "--out", str(tmp_path / "run"), "--no-figures",
                 "--controller", "winf", "--quiet"]) == 0
    folder = next((tmp_path / "run").iterdir())
    code, _, err = run_cli(["regress", str(folder), "--reference", str(reference), "--out", str(tmp_path / "r")],
                           capsys)
    assert code == EXIT_BAD_INPUT and "made by hinf, the run in" in err and "is winf" in err
    assert nothing_in(tmp_path / "r")


def test_without_controller_the_reference_s_controller_flies(reference, tmp_path, capsys):
    """paper.toml names winf; its hinf reference is checked against an hinf flight."""
    code, out, _ = run_cli(["regress", "paper", "--reference", str(reference), "--out", str(tmp_path),
                            "--quiet"], capsys)
    assert code == EXIT_OK, out
    assert "flying hinf, the controller that made the reference" in out and "PASSED: 90 of 90" in out
    assert next(tmp_path.iterdir()).name.startswith("paper-hinf-regress")


def test_a_run_whose_signal_turns_nan_leaves_its_tube():
    """The sibling of a NaN in the reference (refused when read): a NaN in the run, where the
    reference holds a number, is outside the tube at that time (worst inf), and the other
    signal still passes. A run that ends early is NaN there too and fails the same way."""
    from cosim.regression.tube import MISSION_TUBE, compare
    t = np.linspace(0.0, 1.0, 11)
    ref = np.column_stack([np.sin(t), np.cos(t)])
    run = ref.copy()
    run[7, 1] = np.nan
    c = compare(t, run, t, ref, ["a", "b"], [MISSION_TUBE] * 2)
    assert not c.passed and c.covers
    assert [s.name for s in c.failed] == ["b"]
    b = c.failed[0]
    assert b.outside == 1 and b.worst == np.inf and b.time == pytest.approx(0.7)
    assert compare(t, ref, t, ref, ["a", "b"], [MISSION_TUBE] * 2).passed


def test_the_tube_is_absolute_plus_range_plus_value_and_the_worst_ratio_is_to_it():
    """Each term of the half-width by hand on a signal that goes negative: absolute, of_range
    times max - min of the whole reference, of_value times |y_ref(t)|; each signal its own
    tube. The worst ratio |y - y_ref| / width, its time and the samples outside follow."""
    from cosim.regression.tube import Tube, compare, widths
    t = np.linspace(0.0, 1.0, 5)
    ref = np.column_stack([[-2.0, -1.0, 0.0, 1.0, 3.0], [1.0, 1.0, 1.0, 1.0, 1.0]])
    tubes = [Tube(absolute=0.1, of_range=0.01, of_value=0.02), Tube(absolute=0.5)]
    expected = np.column_stack([0.1 + 0.01 * 5.0 + 0.02 * np.abs(ref[:, 0]), np.full(5, 0.5)])
    assert widths(ref, tubes) == pytest.approx(expected, rel=1e-15)
    run = ref.copy()
    run[0, 0] += 0.5 * expected[0, 0]           # inside, half the tube
    run[4, 0] -= 1.5 * expected[4, 0]           # outside, 1.5 tubes
    run[2, 1] += 0.75                           # outside, 1.5 of its own tube
    run[3, 1] -= 0.25                           # inside
    c = compare(t, run, t, ref, ["a", "b"], tubes)
    by = {s.name: s for s in c.signals}
    assert by["a"].worst == pytest.approx(1.5) and by["a"].time == 1.0 and by["a"].outside == 1
    assert by["b"].worst == pytest.approx(1.5) and by["b"].time == 0.5 and by["b"].outside == 1
    assert not c.passed and c.covers


def test_a_run_that_ends_before_the_reference_fails_though_inside_its_tube():
    """The sibling of a run outside its tube: a run, exact where it exists, that stops one
    sample before the reference ends does not cover it and fails; to the last sample, it passes."""
    from cosim.regression.tube import MISSION_TUBE, compare
    t = np.linspace(0.0, 1.0, 11)
    ref = np.column_stack([np.sin(t)])
    short = compare(t[:-1], ref[:-1], t, ref, ["a"], [MISSION_TUBE])
    assert not short.covers and not short.passed and short.run_end == pytest.approx(0.9)
    assert short.signals[0].worst == np.inf and short.signals[0].time == 1.0
    whole = compare(t, ref, t, ref, ["a"], [MISSION_TUBE])
    assert whole.covers and whole.passed


def test_update_of_a_run_that_diverges_writes_nothing_and_exits_1(tmp_path, capsys):
    """--update makes a reference from a complete run only: a push of -1e6 N from 0.1 s (it
    overflows float32 on the link, tests/test_divergence.py) diverges, no reference is
    written, and the exit code is the divergence's (1), not a regression's (5)."""
    from cosim.cli import EXIT_DIVERGED
    path = tmp_path / "pushed.toml"
    path.write_text(PAPER.read_text().replace("start = 40.0\nend = 60.0\nz = 3.0", "start = 0.1\nend = 60.0\nz = -1e6"))
    assert "z = -1e6" in path.read_text()
    ref = tmp_path / "pushed.csv"
    code, out, err = run_cli(["regress", str(path), "--reference", str(ref), "--update", "--stop-time", "0.5",
                              "--out", str(tmp_path / "r"), *FLIGHT], capsys)
    assert code == EXIT_DIVERGED, out + err
    assert "no reference written: the run diverged" in out and not ref.exists()


def test_update_replaces_the_reference_atomically(reference, tmp_path, capsys, monkeypatch):
    """A write that fails half-way leaves the earlier reference whole and no temporary file."""
    ref = tmp_path / reference.name
    ref.write_text(reference.read_text())
    before = ref.read_text()
    real = np.savetxt

    def half_then_full(f, rows, **k):       # the disk fills half-way through the reference only
        if Path(getattr(f, "name", "")).parent != tmp_path:
            return real(f, rows, **k)
        real(f, rows[: len(rows) // 2], **k)
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(ref))
    monkeypatch.setattr(np, "savetxt", half_then_full)
    code, _, err = run_cli(["regress", "paper", "--reference", str(ref), "--update", "--stop-time", "0.2",
                            "--out", str(tmp_path / "r"), *FLIGHT], capsys)
    assert code == EXIT_WRITE_FAILED and "No space left on device" in err
    assert ref.read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir() if p.name != "r") == [ref.name]


@pytest.mark.parametrize("text", ["time,q.z\n0,0\n", "# my own reference\ntime,q.z\n0,0\n",
                                  MARK + " of mine\ntime,q.z\n0,0\n"])
def test_update_refuses_to_replace_a_file_it_did_not_make(tmp_path, capsys, text):
    other = tmp_path / "mine.csv"
    other.write_text(text)
    code, _, err = run_cli(["regress", "paper", "--reference", str(other), "--update", "--stop-time", "0.1",
                            "--out", str(tmp_path / "r"), *FLIGHT], capsys)
    assert code == EXIT_BAD_INPUT and "not made by `uam-cosim regress --update`" in err
    assert other.read_text() == text and nothing_in(tmp_path / "r")


def _edit_rows(reference, tmp_path, edit, name="edited.csv"):
    """A copy of the reference with its data rows (lists of strings) changed by edit(rows)."""
    lines = reference.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("time,")) + 1
    rows = edit([line.split(",") for line in lines[start:]], lines[start - 1].split(","))
    path = tmp_path / name
    path.write_text("\n".join(lines[:start] + [",".join(r) for r in rows]) + "\n")
    return path


def _set_cell(row, column, value):
    def edit(rows, names):
        rows[row][names.index(column)] = value
        return rows
    return edit


def _shift_times(by):
    def edit(rows, names):
        return [[repr(float(r[0]) + by), *r[1:]] for r in rows]
    return edit


@pytest.mark.parametrize("edit, message", [
    (_set_cell(20, "Gamma_sent.1", "nan"), "data row 21, column Gamma_sent.1: nan is not a finite number"),
    (_set_cell(30, "q.z", "-inf"), "data row 31, column q.z: -inf"),
    (_set_cell(5, "time", "nan"), "data row 6, column time: nan"),
    (lambda rows, names: rows[:1], "1 sample; a reference needs at least two"),
    (_shift_times(-5.0), "starts at -5 s; a flight starts at 0 s"),
    (lambda rows, names: rows[:10] + rows[9:], "the times do not increase"),    # a row twice
])
def test_a_damaged_reference_is_bad_input_even_where_the_run_would_fail(reference, tmp_path, capsys, edit,
                                                                        message):
    """A NaN used to make its signal's tube NaN wide: a 1 % heavier flight (57 of 90 signals
    outside against the clean reference) passed. Every damage is named, nothing is flown."""
    damaged = _edit_rows(reference, tmp_path, edit)
    code, _, err = run_cli(["regress", heavier(tmp_path), "--reference", str(damaged), "--out",
                            str(tmp_path / "r"), *FLIGHT], capsys)
    assert code == EXIT_BAD_INPUT and message in err, err
    assert nothing_in(tmp_path / "r")


def test_a_broken_versions_line_or_a_byte_order_mark_is_bad_input(reference, tmp_path, capsys):
    lines = reference.read_text().splitlines()
    n = next(i for i, line in enumerate(lines) if line.startswith("# versions:"))
    broken = tmp_path / "broken.csv"
    broken.write_text("\n".join(lines[:n] + ['# versions: {"casadi": '] + lines[n + 1:]) + "\n")
    bom = tmp_path / "bom.csv"
    bom.write_text(reference.read_text(), encoding="utf-8-sig")
    for path, message in ((broken, f"line {n + 1}: the versions line is not JSON"), (bom, "byte-order mark")):
        code, _, err = run_cli(["regress", "paper", "--reference", str(path), "--out", str(tmp_path / "r"),
                                *FLIGHT], capsys)
        assert code == EXIT_BAD_INPUT and message in err, err
    assert nothing_in(tmp_path / "r")


def _reference_with_a_foreign_column(tmp_path, reference):
    path = tmp_path / "renamed.csv"
    path.write_text(reference.read_text().replace("# tube q.z:", "# tube height:").replace(",q.z,", ",height,"))
    return path


def _folder_without_series(tmp_path, reference):
    folder = tmp_path / "paper-hinf-20260101-000000-000000"
    folder.mkdir()
    (folder / "run.json").write_text("{}")
    return folder


@pytest.mark.parametrize("case, message", [
    ("missing reference", "no such file"),
    ("foreign column", "height is not a column of timeseries.csv"),
    ("plain CSV", "not a regression reference"),
    ("no time series", "has no timeseries.csv"),
    ("reference longer than the flight", "the reference runs to 1.5 s"),
])
def test_bad_input_exits_2_and_writes_nothing(reference, tmp_path, capsys, case, message):
    scenario, ref, extra = "paper", reference, FLIGHT
    if case == "missing reference":
        ref = tmp_path / "absent.csv"
    elif case == "foreign column":
        ref = _reference_with_a_foreign_column(tmp_path, reference)
    elif case == "plain CSV":
        ref = tmp_path / "plain.csv"
        ref.write_text("time,q.z\n0,0\n")
    elif case == "no time series":
        scenario, extra = str(_folder_without_series(tmp_path, reference)), []
    else:
        extra = FLIGHT + ["--stop-time", "1"]
    out = tmp_path / "results"
    code, _, err = run_cli(["regress", scenario, "--reference", str(ref), "--out", str(out), *extra], capsys)
    assert code == EXIT_BAD_INPUT and message in err, err
    assert nothing_in(out)
