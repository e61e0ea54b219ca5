"""Table 2's paired ratio at each level of a grid design's factor (cosim/campaign/levels.py):
the level's own samples only, intervals over the seeds at that level, a seed factor not
reported as a level, and nothing for designs that have no levels."""
import numpy as np
import pytest

from cosim.campaign import definition, levels, sampling
from cosim.campaign.store import row

GRID = ('name = "g"\nscenario = "paper"\nstop_time = 1.0\ndesign = "grid"\ncontrollers = ["hinf", "winf"]\n'
        '[[factor]]\ntarget = "link.bit_error_rate"\ndistribution = "choice"\nvalues = [0.0, 1e-4, 1e-3]\n'
        '[[factor]]\ntarget = "sensor.seed"\ndistribution = "choice"\nvalues = [1, 2, 3, 4]\n')


def fake_rows(campaign, ratio_at):
    """Rows as workers give them: winf's IADU 10, hinf's 10 x ratio_at(level, seed)."""
    rows = []
    for s in sampling.samples(campaign):
        level, seed = s.values["link.bit_error_rate"], s.values["sensor.seed"]
        for controller, iadu in (("winf", 10.0), ("hinf", 10.0 * ratio_at(level, seed))):
            outcome = {"indexes": {"ISE": {n: 1.0 for n in ("psi", "x", "y", "z", "b1", "b2", "b3")}, "IADU": iadu},
                       "diverged": False, "divergence": "", "simulated_until": 1.0, "frames_rejected": 0,
                       "wall_time": 0.1, "worker": "w"}
            rows.append(row(s, controller, outcome))
    return rows


def test_each_level_pairs_its_own_samples_with_an_interval_over_the_seeds(tmp_path):
    (tmp_path / "g.toml").write_text(GRID)
    c = definition.load(tmp_path / "g.toml")
    by = levels.paired_by_level(fake_rows(c, lambda level, seed: 1 + 1000 * level + 0.01 * seed), c)
    assert by["ratio"] == ["hinf", "winf"] and list(by["factors"]) == ["link.bit_error_rate"]   # no seed level
    entries = by["factors"]["link.bit_error_rate"]
    assert [e["level"] for e in entries] == [0.0, 1e-4, 1e-3]
    for e in entries:
        iadu = e["paired"]["IADU"]
        expected = 1 + 1000 * e["level"] + 0.01 * np.array([1, 2, 3, 4])
        assert iadu["pairs"] == 4 and iadu["ratio_median"] == pytest.approx(np.median(expected))
        assert expected.min() <= iadu["ratio_ci95"][0] <= iadu["ratio_ci95"][1] <= expected.max()
        assert e["paired"]["ISE_x"]["ratio_median"] == 1.0
    text = levels.markdown(by)
    assert "at each level of link.bit_error_rate" in text and "| 0.001 |" in text and "2.02 (2.01 - 2.04)" in text


def test_a_random_design_has_no_levels(tmp_path):
    (tmp_path / "r.toml").write_text(GRID.replace('design = "grid"', 'design = "random"\nruns = 4'))
    c = definition.load(tmp_path / "r.toml")
    assert levels.paired_by_level(fake_rows(c, lambda level, seed: 2.0), c) is None
    assert levels.markdown(None) == "" and levels.save_figures(None, tmp_path) == []


def test_a_level_that_is_a_setting_is_written_as_it_is(tmp_path):
    from cosim.campaign.summary import _index_name  # noqa: F401 (the summary's own module loads)
    by = {"ratio": ["hinf", "winf"], "factors": {"link.mode": [
        {"level": "lock-step", "paired": {c: {"pairs": 1, "ratio_median": 2.0, "ratio_ci95": [2.0, 2.0]}
                                          for c in levels.INDEX_COLUMNS}},
        {"level": "free-running", "paired": {c: {"pairs": 0} for c in levels.INDEX_COLUMNS}}]}}
    text = levels.markdown(by)
    assert "| lock-step | 2 (2 - 2) |" in text and "| free-running | - |" in text
    assert [p.name for p in levels.save_figures(by, tmp_path)] == ["ratio-by-level0.png"]
