"""[sensor] values the link cannot carry are bad input (exit 2, the field named), not a law
that diverged: every field on both channel groups, as one number or as a list of nine.
Bounds: cosim/loop/sensor.py MAX_MAGNITUDE and MIN_RESOLUTION (docs/faults.md#bad-input)."""
import numpy as np
import pytest

from cosim import scenario
from cosim.cli import main
from cosim.loop.sensor import FIELDS, MAX_MAGNITUDE, MIN_RESOLUTION
from scenarios import HOVER, make

FIELD_KEYS = [f"{group}_{name}" for name in FIELDS for group in ("q", "qd")]


def hover(sensor):
    return make(dict(HOVER, stop_time=0.1, sensor=sensor))


@pytest.mark.parametrize("key", FIELD_KEYS)
@pytest.mark.parametrize("value", [1e300, 1e7])
def test_a_value_beyond_the_bound_is_refused_naming_its_field_as_a_number_or_in_a_list(key, value):
    with pytest.raises(scenario.ScenarioError, match=f"sensor.{key}: must be at most 1e\\+06 in magnitude"):
        hover({key: value})
    with pytest.raises(scenario.ScenarioError, match=f"sensor.{key}: must be at most"):
        hover({key: [0.0] * 8 + [value]})


@pytest.mark.parametrize("group", ["q", "qd"])
def test_a_negative_bias_beyond_the_bound_is_refused_and_one_within_it_accepted(group):
    with pytest.raises(scenario.ScenarioError, match=f"sensor.{group}_bias: must be at most"):
        hover({f"{group}_bias": -1e300})
    assert hover({f"{group}_bias": -MAX_MAGNITUDE}).sensor.bias.count(-MAX_MAGNITUDE) == 9


@pytest.mark.parametrize("group", ["q", "qd"])
@pytest.mark.parametrize("value", [1e-320, 5e-324, 1e-39, MIN_RESOLUTION / 2])
def test_a_resolution_finer_than_float32_carries_is_refused(group, value):
    with pytest.raises(scenario.ScenarioError, match=f"sensor.{group}_resolution: must be 0 or at least 1.175494e-38"):
        hover({f"{group}_resolution": value})
    with pytest.raises(scenario.ScenarioError, match=f"sensor.{group}_resolution: must be 0 or at least"):
        hover({f"{group}_resolution": [0.01] * 8 + [value]})


@pytest.mark.parametrize("key", FIELD_KEYS)
def test_the_bounds_themselves_are_accepted(key):
    value = MIN_RESOLUTION if key.endswith("resolution") else MAX_MAGNITUDE
    s = hover({key: value})
    name = key.split("_", 1)[1]
    assert value in getattr(s.sensor, name)
    assert hover({"q_resolution": 0.0, "qd_resolution": 0.0}).sensor.resolution == [0.0] * 18


@pytest.mark.parametrize("line", ["q_resolution = 1e-320", "q_noise = 1e300", "qd_random_walk = 1e300",
                                  "qd_bias = -1e300"])
def test_the_cli_refuses_such_a_scenario_with_exit_2_before_anything_flies(tmp_path, capsys, line):
    path = tmp_path / "noisy.toml"
    path.write_text(scenario.resolve("paper").read_text() + f"\n[sensor]\n{line}\n")
    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out), "--stop-time", "0.1", "--quiet"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert f"sensor.{line.split(' =')[0]}" in err and "diverged" not in err.lower()
    assert not out.exists() or list(out.iterdir()) == []


def test_within_the_bounds_every_reading_stays_finite_in_float32(fmus):
    """The largest noise, bias and walk allowed, on every channel: the readings are huge but
    finite on the wire (what the law does with them is its result)."""
    from cosim.columns import MEASURED
    from cosim.run import run_scenario
    s = hover({"q_noise": MAX_MAGNITUDE, "qd_bias": -MAX_MAGNITUDE, "q_random_walk": MAX_MAGNITUDE,
               "qd_resolution": MIN_RESOLUTION})
    result, _ = run_scenario(s, "winf", fmus)
    assert np.all(np.isfinite(result.data[:, MEASURED]))
