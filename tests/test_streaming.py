"""A run streamed to disk in blocks is the run held in memory: same rows, same indexes (to
round-off), the same CSV file; memory holds one record of record.CHUNK samples and a
decimated copy."""
import numpy as np
import pytest

from cosim.loop import master, observers, record
from cosim.results.indexes import ise, iadu, tracking_errors
from cosim.loop.link import SerialLink
from cosim.columns import APPLIED
from cosim.mission import Mission
from cosim.results.folders import read_timeseries, write_timeseries
from cosim.run import initialized_instances, run_scenario
from scenarios import HOVER, make
from test_master import disturbed


class Blocks:
    def __init__(self):
        self.blocks = []

    def write(self, block):
        self.blocks.append(block.copy())


def fly(fmus, s, series=None, series_path=None):
    if series_path is not None:
        return run_scenario(s, "hinf", fmus, series_path=series_path)[0]
    with initialized_instances(s, "hinf", fmus) as (plant, ctrl):
        return master.run_loop(plant, ctrl, Mission(s), s.Ts, s.stop_time, link=SerialLink(s.link), series=series)


def reference_indexes(data):
    """Table 2's definitions on the whole time series at once."""
    return ise(data[:, 0], tracking_errors(data)), iadu(data[:, APPLIED])


@pytest.mark.parametrize("changes", [{}, {"link.mode": "free-running", "controller.Ts": 0.01}])
def test_streamed_blocks_are_the_in_memory_run_and_give_its_indexes(fmus, monkeypatch, changes):
    s = disturbed(**changes)
    whole = fly(fmus, s)
    assert len(whole.data) > 100
    monkeypatch.setattr(record, "CHUNK", 7)            # many record boundaries, one at an odd place
    monkeypatch.setattr(observers, "MAX_KEPT_ROWS", 20)
    sink = Blocks()
    streamed = fly(fmus, s, series=sink)
    assert len(sink.blocks) == -(-len(whole.data) // 7)
    assert np.array_equal(np.vstack(sink.blocks), whole.data)
    k = streamed.keep_every
    assert k == -(-len(whole.data) // 20) and np.array_equal(streamed.data, whole.data[::k])
    assert streamed.stop_time == whole.stop_time
    ise_ref, iadu_ref = reference_indexes(whole.data)
    for r in (whole, streamed):    # summed in blocks vs at once: round-off only
        assert np.allclose(list(r.indexes["ISE"].values()), ise_ref, rtol=1e-12, atol=0)
        assert r.indexes["IADU"] == pytest.approx(iadu_ref, rel=1e-12)


def test_a_diverged_run_streams_up_to_its_last_good_sample(fmus, monkeypatch, tmp_path):
    s = make(dict(HOVER, disturbance=[{"start": 0.2, "z": -1e6}]))
    whole = fly(fmus, s)
    monkeypatch.setattr(record, "CHUNK", 16)
    streamed = fly(fmus, s, series_path=tmp_path / "streamed.csv")
    assert streamed.diverged and streamed.divergence == whole.divergence
    write_timeseries(tmp_path / "whole.csv", whole)
    assert (tmp_path / "streamed.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()
    assert not (tmp_path / "streamed.csv.part").exists()
    data, diverged = read_timeseries(tmp_path / "streamed.csv")
    assert diverged == whole.divergence and len(data) == len(whole.data)


def test_streaming_refuses_to_overwrite_a_file(fmus, tmp_path):
    path = tmp_path / "timeseries.csv"
    path.write_text("someone's data\n")
    with pytest.raises(FileExistsError):
        fly(fmus, disturbed(), series_path=path)
    assert path.read_text() == "someone's data\n"


def test_streaming_refuses_to_overwrite_a_part_file_it_did_not_make(fmus, tmp_path):
    part = tmp_path / "timeseries.csv.part"
    part.write_text("someone's half-written data\n")
    with pytest.raises(FileExistsError):
        fly(fmus, disturbed(), series_path=tmp_path / "timeseries.csv")
    assert part.read_text() == "someone's half-written data\n"
    assert not (tmp_path / "timeseries.csv").exists()


def test_a_written_series_reads_back_to_the_values_flown(tmp_path):
    """The CSV keeps 10 significant digits: 5e-11 relative, and a time of 1199.996 s exactly
    enough to tell samples 4 ms apart. (A 6-digit CSV would read 1200 for it.)"""
    from cosim.columns import COLUMNS
    from cosim.loop.master import LoopResult
    from cosim.results.folders import write_timeseries
    rng = np.random.default_rng(3)
    data = rng.normal(size=(50, len(COLUMNS))) * 10.0 ** rng.integers(-6, 4, size=(50, len(COLUMNS)))
    data[:, 0] = 1199.8 + 0.004 * np.arange(50)
    write_timeseries(tmp_path / "t.csv", LoopResult(data))
    back, _ = read_timeseries(tmp_path / "t.csv")
    assert np.allclose(back, data, rtol=1e-9, atol=0)
    assert len(np.unique(back[:, 0])) == 50
