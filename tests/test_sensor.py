"""The sensor model between the plant and the link ([sensor], cosim/loop/sensor.py): what it adds
to what the controller receives, per channel, seeded, the same on both masters and in any block
size; nothing at all by default; and a campaign factor can vary it."""
import numpy as np
import pytest

from cosim import scenario
from cosim.columns import MEASURED, STATE
from cosim.loop import record
from cosim.run import run_scenario
from scenarios import HOVER, make

F32 = np.finfo(np.float32).eps      # the link rounds every value to float32


def hover(sensor, stop_time=4.0):
    return make(dict(HOVER, stop_time=stop_time, sensor=sensor))


def reading_error(result):
    """What the controller received minus the true q, qd, per sample and channel."""
    return result.data[:, MEASURED] - result.data[:, STATE]


def test_white_noise_has_the_asked_spread_on_every_channel_and_nothing_else_moves(fmus):
    sigma_q, sigma_qd = 2e-3, [0.01 * (k + 1) for k in range(9)]
    result, _ = run_scenario(hover({"q_noise": sigma_q, "qd_noise": sigma_qd, "seed": 7}), "winf", fmus)
    e = reading_error(result)
    n = len(e)                                                   # 1001 samples
    spread = np.std(e, axis=0) / np.array([sigma_q] * 9 + sigma_qd)
    assert np.all(np.abs(spread - 1) < 4 / np.sqrt(2 * n) + 0.01), spread   # 4 sigma of a std's estimate
    assert np.all(np.abs(np.mean(e, axis=0)) < 4 * np.array([sigma_q] * 9 + sigma_qd) / np.sqrt(n))
    assert not result.diverged


def test_a_bias_shifts_the_reading_and_a_resolution_rounds_it(fmus):
    result, _ = run_scenario(hover({"q_bias": [0.0, 0.0, 0.0, 0.01, -0.02, 0.03, 0.0, 0.0, 0.0],
                                    "qd_resolution": 0.05}), "winf", fmus, )
    e = reading_error(result)
    assert np.allclose(e[:, 3:6], [0.01, -0.02, 0.03], atol=4 * F32 * 3)
    assert np.allclose(e[:, [0, 1, 2, 6, 7, 8]], 0.0, atol=4 * F32 * 3)
    qd = result.data[:, MEASURED][:, 9:]
    steps = qd / 0.05
    assert np.allclose(steps, np.round(steps), atol=1e-5)        # multiples of 0.05, up to float32
    assert np.abs(qd - result.data[:, STATE][:, 9:]).max() <= 0.025 + 1e-6


def test_a_random_walk_spreads_as_the_square_root_of_time(fmus):
    """Over 40 channels-seeds, the walk's spread at t grows as sigma sqrt(t): at 1 s and 4 s
    its ratio is 2 (within what 40 samples allow)."""
    ends = []
    for seed in range(5):
        result, _ = run_scenario(hover({"q_random_walk": 0.01, "seed": seed}), "winf", fmus)
        e = reading_error(result)[:, :8]
        ends.append((e[250], e[1000]))                           # t = 1 s and 4 s
    at_1, at_4 = (np.concatenate([x[k] for x in ends]) for k in (0, 1))
    assert np.std(at_4) / np.std(at_1) == pytest.approx(2.0, rel=0.35)
    assert np.std(at_4) == pytest.approx(0.01 * np.sqrt(4.0), rel=0.35)


def test_the_same_seed_reads_the_same_and_another_seed_otherwise(fmus):
    a, _ = run_scenario(hover({"q_noise": 1e-3, "seed": 1}, 1.0), "winf", fmus)
    b, _ = run_scenario(hover({"q_noise": 1e-3, "seed": 1}, 1.0), "winf", fmus)
    c, _ = run_scenario(hover({"q_noise": 1e-3, "seed": 2}, 1.0), "winf", fmus)
    assert np.array_equal(a.data, b.data) and not np.array_equal(a.data, c.data)


def test_the_noise_does_not_depend_on_the_record_s_block_size(fmus, monkeypatch):
    s = hover({"q_noise": 1e-3, "qd_random_walk": 0.01, "q_resolution": 1e-4, "seed": 3}, 2.0)
    whole, _ = run_scenario(s, "winf", fmus)
    monkeypatch.setattr(record, "CHUNK", 37)
    for master in ("native", "fmpy"):
        blocks, _ = run_scenario(s, "winf", fmus, master=master)
        assert np.array_equal(whole.data, blocks.data)


@pytest.mark.parametrize("controller", ["hinf", "winf"])
def test_both_masters_read_the_same_noise(fmus, controller):
    table = scenario.to_table(scenario.load("paper"))
    table["stop_time"] = 6.0
    table["sensor"] = {"q_noise": 1e-3, "qd_noise": 0.01, "q_bias": 1e-3, "qd_random_walk": 2e-3,
                       "q_resolution": 1e-4, "seed": 4}
    s = scenario.parse(table, "noisy")
    native, _ = run_scenario(s, controller, fmus, master="native")
    reference, _ = run_scenario(s, controller, fmus, master="fmpy")
    assert native.master == "native" and np.array_equal(native.data, reference.data)
    assert native.indexes == reference.indexes


def test_no_sensor_table_means_no_noise_and_the_scenario_s_table_is_as_before():
    s = scenario.load("paper")
    assert not s.sensor.active() and "sensor" not in scenario.to_table(s)
    noisy = scenario.parse({**scenario.to_table(s), "sensor": {"qd_noise": 0.1, "seed": 2}}, "noisy")
    again = scenario.parse(scenario.to_table(noisy), "again")
    assert again.sensor == noisy.sensor and again.sensor.noise[9:] == [0.1] * 9 and again.sensor.noise[:9] == [0.0] * 9


@pytest.mark.parametrize("sensor, message", [
    ({"q_noise": -1e-3}, "sensor.q_noise: must not be negative"),
    ({"qd_resolution": [0.1] * 8}, "sensor.qd_resolution: expected a list of 9 numbers"),
    ({"q_jitter": 0.1}, "sensor.q_jitter: unknown field"),
    ({"seed": -1}, "sensor.seed: must be at least 0"),
    ({"q_noise": "high"}, "sensor.q_noise: expected a number"),
])
def test_a_bad_sensor_table_names_its_field(sensor, message):
    with pytest.raises(scenario.ScenarioError, match=message):
        hover(sensor)


def test_a_campaign_varies_the_noise_of_a_scenario_without_a_sensor_table(tmp_path):
    from cosim.campaign import definition, sampling
    path = tmp_path / "noise.toml"
    path.write_text('name = "noise"\nscenario = "paper"\nstop_time = 1.0\ndesign = "grid"\n'
                    '[[factor]]\ntarget = "sensor.qd_noise"\nvalues = [0.0, 0.05]\n')
    c = definition.load(path)
    levels = [s.scenario.sensor.noise[9:] for s in sampling.samples(c)]
    assert levels == [[0.0] * 9, [0.05] * 9]


def _campaign(tmp_path, text):
    from cosim.campaign import definition
    path = tmp_path / "c.toml"
    path.write_text('name = "c"\nscenario = "paper"\nstop_time = 1.0\n' + text)
    return definition.load(path)


def test_a_campaign_s_base_table_sets_the_noise_that_its_factors_scale_and_each_sample_draws_anew(tmp_path):
    from cosim.campaign import sampling
    c = _campaign(tmp_path, 'runs = 3\n[base]\n"sensor.qd_noise" = 0.01\n"sensor.q_bias" = [0, 0, 0, 0.1, 0, 0, 0, 0, 0]\n'
                            '[[factor]]\ntarget = "sensor.qd_noise"\nscale = true\ndistribution = "uniform"\n'
                            'low = 1.0\nhigh = 2.0\n')
    samples = sampling.samples(c)
    for s in samples:
        assert 0.01 <= s.scenario.sensor.noise[9] <= 0.02 and s.scenario.sensor.noise[:9] == [0.0] * 9
        assert s.scenario.sensor.bias[3] == 0.1 and s.scenario.sensor.seed == s.scenario.link.seed
    assert len({s.scenario.sensor.seed for s in samples}) == 3


@pytest.mark.parametrize("base, message", [
    ('"sensor.q_nois" = 0.1', "base.sensor.q_nois: sensor has no 'q_nois'"),
    ('"sensor.q_noise" = [0.1, 0.2]', r"base.sensor.q_noise: expected a value like \[0.0"),
    ('"link.mode" = 2.0', "base.link.mode: expected a value like 'lock-step'"),
    ('"sensor.q_noise" = -0.1', "base: .*must not be negative"),
])
def test_a_bad_base_table_names_its_entry(tmp_path, base, message):
    from cosim.campaign.definition import CampaignError
    with pytest.raises(CampaignError, match=message):
        _campaign(tmp_path, f'runs = 1\n[base]\n{base}\n')


def test_the_sensor_draws_the_same_numbers_in_any_blocks():
    from cosim.loop.sensor import Sensor, SensorSettings
    settings = SensorSettings(noise=[1e-3] * 18, random_walk=[0.01] * 18, seed=9)
    whole = Sensor(settings, 0.004).draw(0, 5000).copy()
    for sizes in ((2500, 2500), (1000, 4000), (37,) * 135 + (5,)):
        s, parts, first = Sensor(settings, 0.004), [], 0
        for n in sizes:
            parts.append(s.draw(first, n).copy())
            first += n
        assert np.array_equal(np.vstack(parts), whole)


def test_a_campaign_s_base_table_takes_the_controllers_model_and_settings_of_their_kind(tmp_path):
    from cosim.campaign.definition import CampaignError
    c = _campaign(tmp_path, 'runs = 1\n[base]\n"controller.model.m_l" = 0.1\n"link.mode" = "free-running"\n'
                            '"link.baud" = 921600\n')
    assert c.base["controller"]["model"]["m_l"] == [0.1] * 3 and c.base["link"]["mode"] == "free-running"
    with pytest.raises(CampaignError, match="base.stop_time: the campaign's own stop_time sets it"):
        _campaign(tmp_path, 'runs = 1\n[base]\nstop_time = 5.0\n')
    with pytest.raises(CampaignError, match="base.link.mode: expected a value like 'lock-step', got 2"):
        _campaign(tmp_path, 'runs = 1\n[base]\n"link.mode" = 2\n')
