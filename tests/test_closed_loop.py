"""Closed loops of the FMUs through the master: a climb to hover, and the paper's mission."""
import numpy as np
import pytest

from cosim import scenario
from cosim.columns import STATE
from cosim.run import run_scenario
from scenarios import CLIMB, make


@pytest.mark.parametrize("controller", ["hinf", "winf"])
def test_from_the_ground_to_a_one_metre_hover_in_ten_seconds(fmus, controller):
    result, _ = run_scenario(make(CLIMB), controller, fmus)
    assert not result.diverged
    final = result.data[-1]
    assert result.data[-1, 0] == pytest.approx(10.0)
    assert np.linalg.norm(final[STATE][3:6] - [0.5, 2.7, 1.0]) < 0.01
    assert result.data[0, STATE.start + 5] == 0.0        # it did start on the ground


@pytest.mark.parametrize("controller", ["hinf", "winf"])
def test_paper_mission_completes_at_the_defaults(fmus, controller):
    result, _ = run_scenario(scenario.load("paper"), controller, fmus)
    assert not result.diverged, result.divergence
    assert result.stop_time == pytest.approx(120.0)
    x = result.data[:, STATE]
    assert np.abs(x[:, 0:2]).max() < 0.2                 # roll and pitch stay small
    at_target = result.data[np.searchsorted(result.data[:, 0], 55.0)]
    assert np.linalg.norm(at_target[STATE][3:6] - [2.5, 2.7, 1.0]) < 0.3
    assert x[-1, 5] < 0.02                               # landed
