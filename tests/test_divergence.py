"""Every divergence ends as a divergence: however the flight is lost (a tilt, a state that
overflows float32 on the link, an FMU refusing what the flight made of its inputs), run_loop
returns a diverged result that names the time and the cause, with the time series up to the
last good sample."""
import tomllib

import numpy as np
import pytest

from cosim import scenario
from cosim.columns import MEASURED, STATE
from cosim.run import run_scenario
from scenarios import HOVER, make

F32_MAX = float(np.finfo(np.float32).max)


def paper_with_gust(force, stop_time):
    """The paper's mission up to stop_time, its 40-s gust made `force` newtons upward."""
    table = tomllib.loads(scenario.resolve("paper").read_text())
    table["stop_time"] = stop_time
    table["disturbance"][0]["z"] = force
    return scenario.parse(table, "paper")


def assert_kept_up_to_the_last_good_sample(result, Ts=0.004):
    d = result.data
    assert len(d) == round(result.stop_time / Ts) + 1
    assert np.all(np.isfinite(d[:, STATE]))
    assert np.all(np.abs(d[:, MEASURED]) <= F32_MAX)      # every kept sample crossed the link


def test_a_100_N_gust_on_hinf_overflowing_the_link_ends_as_a_divergence(fmus):
    result, _ = run_scenario(paper_with_gust(100.0, 42.0), "hinf", fmus)
    assert result.diverged
    assert result.divergence.startswith("t = 40.")
    assert "overflowed float32 on the link" in result.divergence and "hinf: fmi2SetReal" in result.divergence
    assert 40.0 < result.stop_time < 42.0
    assert_kept_up_to_the_last_good_sample(result)
    assert result.data[-1, 0] > 40.0                      # the 40 s before the gust are kept


@pytest.mark.parametrize("controller", ["hinf", "winf"])
def test_a_minus_1e6_N_push_ends_as_a_divergence_naming_time_and_cause(fmus, controller):
    table = dict(HOVER, disturbance=[{"start": 0.2, "z": -1e6}])
    result, _ = run_scenario(make(table), controller, fmus)
    assert result.diverged
    assert result.divergence.startswith("t = 0.2")
    assert "overflowed float32 on the link" in result.divergence
    assert f"{controller}: fmi2SetReal returned ERROR" in result.divergence
    assert 0.2 <= result.stop_time < 0.3
    assert_kept_up_to_the_last_good_sample(result)
