"""A user's observers on the library's flights (docs/api.md#watch-a-flight): appended to the
built-in ones, each sees every sample of a run once, in order and read-only, the very values of
the run's series (timeseries.csv holds them to 10 digits), with either master; in a compare each is told the controller before its
run (start()), and a run with observers flies the same bits as one without."""
import numpy as np
import pytest

from cosim import api
from cosim.columns import COLUMNS
from cosim.results.folders import read_timeseries

STOP = 0.5


class Recorder:
    """Every block it is handed, by controller, and whether it could write into one."""

    def __init__(self):
        self.runs, self.current, self.could_write = {}, None, False

    def start(self, controller):
        self.current = controller
        self.runs[controller] = []

    def add(self, rows, first):
        try:
            rows[0, 0] = rows[0, 0]
            self.could_write = True
        except ValueError:
            pass
        self.runs[self.current].append((first, rows.copy()))


def seen(blocks):
    """The samples an observer saw, checked to come once each and in order."""
    firsts = [first for first, _ in blocks]
    sizes = [len(rows) for _, rows in blocks]
    assert firsts == [sum(sizes[:i]) for i in range(len(blocks))]
    return np.vstack([rows for _, rows in blocks])


@pytest.mark.parametrize("master", ["native", "fmpy"])
def test_a_flights_observer_sees_every_sample_of_its_series(tmp_path, fmus, master):
    mine = Recorder()
    with_it = api.fly("paper", "hinf", tmp_path / "with", stop_time=STOP, figures=False, report=False, master=master,
                      observers=[mine], log=lambda line: None)
    without = api.fly("paper", "hinf", tmp_path / "without", stop_time=STOP, figures=False, report=False,
                      master=master, log=lambda line: None)
    assert list(mine.runs) == ["hinf"] and not mine.could_write
    assert np.array_equal(seen(mine.runs["hinf"]), with_it.result.data)
    assert (with_it.folder / "timeseries.csv").read_bytes() == (without.folder / "timeseries.csv").read_bytes()
    assert with_it.indexes == without.indexes


def test_in_a_compare_each_run_is_announced_and_seen_whole(tmp_path, fmus):
    mine = Recorder()
    c = api.compare("paper", ["hinf", "winf"], out=tmp_path, stop_time=STOP, figures=False, report=False,
                    observers=[mine], log=lambda line: None)
    assert list(mine.runs) == ["hinf", "winf"]
    for name in ("hinf", "winf"):
        assert np.array_equal(seen(mine.runs[name]), c.runs[name].result.data)


def test_the_docs_example_prints_each_runs_largest_roll_or_pitch(tmp_path, fmus, monkeypatch, capsys):
    """docs/api.md's example, run as written (a shorter flight): its figure is the largest
    |phi| or |theta| of each run's series."""
    import re
    from pathlib import Path
    text = (Path(__file__).resolve().parents[1] / "docs" / "api.md").read_text()
    section = text[text.index('<a id="watch-a-flight"></a>'):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    monkeypatch.chdir(tmp_path)
    exec(compile(code.replace("stop_time=20.0", f"stop_time={STOP}"), "docs/api.md", "exec"), {})
    printed = capsys.readouterr().out
    peaks = eval(printed.strip().splitlines()[-1])
    for name in ("hinf", "winf"):
        (folder,) = (tmp_path / "results").glob("paper-compare-*")
        series, _ = read_timeseries(folder / name / "timeseries.csv")
        angles = series[:, [COLUMNS.index("q.phi"), COLUMNS.index("q.theta")]]
        # timeseries.csv's 10 digits
        assert peaks[name] == pytest.approx(float(np.abs(angles).max()), rel=1e-9)
