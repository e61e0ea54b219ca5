"""A faulty link never flatters a flight: receivers hold defined values until a first good
frame, the link counts how long each side waited, and a dead link ends the run."""
from pathlib import Path

import numpy as np
import pytest

from cosim.loop.link import COMMAND_FRAME, STATE_FRAME, Channel, LinkSettings, SerialLink
from fault_ladder import fly_ladder, format_ladder


class ScriptedDrops:
    """An rng whose random() draws come from a script: 0.0 drops the frame, 1.0 lets it pass."""

    def __init__(self, draws):
        self.draws = list(draws)

    def random(self):
        return self.draws.pop(0)

    def binomial(self, n, p):
        return 0


def test_a_receiver_without_a_good_frame_holds_its_initial_value_not_the_sent_one():
    link = SerialLink(LinkSettings(drop_rate=1.0))
    link.begin(0.004, np.full(18, 0.25), np.zeros(7))
    got, _ = link.downlink.send(np.full(7, 3.0))
    assert np.array_equal(got, np.zeros(7))
    got, _ = link.uplink.send(np.arange(18.0))
    assert np.array_equal(got, np.full(18, 0.25))


def test_waiting_times_first_good_frame_and_longest_run_without_one():
    Ts = 0.004
    # drops: 3 at the start, then good, 5 dropped, good, 2 dropped
    script = [0.0] * 3 + [1.0] + [0.0] * 5 + [1.0] + [0.0] * 2
    channel = Channel(LinkSettings(drop_rate=0.5), COMMAND_FRAME, 7, ScriptedDrops(script))
    channel.period = Ts
    channel.set_initial(np.zeros(7))
    received = [channel.send(np.full(7, float(k)))[0][0] for k in range(len(script))]
    assert received == [0.0] * 3 + [3.0] * 6 + [9.0] * 3        # initial, then the last good value
    stats = channel.stats
    assert stats.first_good_time == pytest.approx(3 * Ts)
    assert stats.longest_without_good == pytest.approx(5 * Ts)
    assert (stats.frames, stats.rejected, stats.dropped) == (12, 10, 10)


def test_a_fault_free_link_has_its_first_good_frame_at_once_in_either_direction():
    """The sibling of the scripted drops, on the fault-free path (frames encoded and decoded
    in one C call): the first frame each way is good, so the wait is 0, not one period."""
    Ts = 0.004
    link = SerialLink(LinkSettings())
    assert not link.uplink.faulty and not link.downlink.faulty
    link.begin(Ts, np.zeros(18), np.zeros(7))
    for k in range(3):
        link.uplink.send(np.full(18, float(k)))
        link.downlink.send(np.full(7, float(k)))
    for channel in (link.uplink, link.downlink):
        stats = channel.stats
        assert stats.first_good_time == 0.0 and stats.longest_without_good == 0.0
        assert (stats.frames, stats.rejected) == (3, 0)
        assert np.array_equal(channel.received, np.full(channel.n_values, 2.0))


def test_the_link_is_lost_after_lost_after_seconds_without_a_good_frame_either_way():
    Ts = 0.01
    settings = LinkSettings(drop_rate=0.5, lost_after=0.05)
    link = SerialLink(settings)
    link.uplink = Channel(settings, STATE_FRAME, 18, ScriptedDrops([1.0] + [0.0] * 5))
    link.downlink = Channel(settings, COMMAND_FRAME, 7, ScriptedDrops([1.0] * 6))
    link.begin(Ts, np.zeros(18), np.zeros(7))
    reasons = []
    for k in range(6):
        link.uplink.send(np.ones(18))
        link.downlink.send(np.ones(7))
        reasons.append(link.lost(Ts))
    assert reasons[:5] == [""] * 5                  # 40 ms since the good frame at t = 0
    assert reasons[5] == "link lost: no good state frame for 0.050 s (since the last good one)"


@pytest.mark.parametrize("controller", ["hinf", "winf"])
def test_more_faults_never_track_better_and_a_dead_link_never_completes(fmus, controller):
    """The paper's first 20 s (the climb, the first path leg) over the fault ladder.

    Tolerance 2 % of the fault-free ISE of x + y + z + psi: a rejected frame makes its
    receiver hold the previous value one period longer, an extra sample of delay, and during
    the climb from the ground (z's 1-m error is 99 % of this ISE) a little delay speeds the
    rise: bit errors of 1e-3 give 0.9 % less ISE with either controller. A run that diverged
    is judged by its status (its ISE covers less time)."""
    rows = fly_ladder(fmus, controller)
    print("\n" + format_ladder(controller, rows))
    clean = rows[0]
    assert clean[0] is None and not clean[3].diverged
    for kind, rate, ise, result in rows[1:]:
        if result.diverged:
            assert result.divergence.startswith("t = ")
        else:
            assert ise >= 0.98 * clean[2], (kind, rate, ise, clean[2])
            assert result.stop_time == pytest.approx(20.0)
        if rate == 1.0:   # a dead link: lost after 0.5 s with no good command frame
            assert result.diverged and "link lost: no good command frame for 0.500 s" in result.divergence
            assert result.stop_time == pytest.approx(0.5)
            assert result.link["downlink"]["first_good_time"] is None
            assert result.link["downlink"]["longest_without_good"] == pytest.approx(0.504)


def test_lost_after_is_read_from_the_scenario_and_must_be_positive(tmp_path):
    from cosim.scenario import ScenarioError, load
    paper = Path(__file__).resolve().parents[1] / "cosim" / "scenarios" / "paper.toml"
    for value, ok in (("0.25", True), ("0", False), ("-1", False)):
        path = tmp_path / "s.toml"
        path.write_text(paper.read_text().replace("lost_after = 0.5", f"lost_after = {value}"))
        if ok:
            assert load(str(path)).link.lost_after == 0.25
        else:
            with pytest.raises(ScenarioError, match="link.lost_after: must be positive"):
                load(str(path))
