"""The laws as float32 firmware on the emulated STM32F405 fly the paper mission's first seconds
as the float64 FMUs do, within what float32 allows (tests/pil_harness.py derives it)."""
import numpy as np
import pytest

from pil_harness import per_sample_bound, short_scenario, state_bound, tools_or_skip

STOP = 2.0


@pytest.fixture(scope="module")
def flights(fmus):
    """{law: (PIL result, FMU result, scenario)} over the first STOP seconds."""
    tools_or_skip()
    from cosim.run import run_scenario
    out = {}
    for law in ("hinf", "winf"):
        s = short_scenario(STOP)
        pil, _ = run_scenario(s, law, fmus, target="qemu")
        host, _ = run_scenario(s, law, fmus)
        out[law] = (pil, host, s)
    return out


@pytest.mark.parametrize("law", ["hinf", "winf"])
def test_each_law_completes_on_the_board(flights, law):
    pil, host, _ = flights[law]
    assert not pil.diverged, pil.divergence
    assert len(pil.data) == len(host.data) == int(round(STOP / 0.004)) + 1
    board = pil.target["board"]
    assert board["law"] == (1 if law == "hinf" else 2)
    assert board["frames_rejected"] == 0 and pil.target["stale_replies"] == 0
    # every sample was a state frame answered (plus the setup, start and reference frames)
    assert board["frames_good"] >= len(pil.data)


@pytest.mark.parametrize("law", ["hinf", "winf"])
def test_the_command_per_sample_is_the_float64_law_within_float32_rounding(flights, law):
    """Against the FMU on the very inputs the board held: only float32 arithmetic differs."""
    pil, _, s = flights[law]
    gamma = pil.data[:, [i for i, c in enumerate(_columns()) if c.startswith("Gamma_sent")]]
    bound = per_sample_bound(s, np.max(np.abs(gamma)))
    worst = max(pil.target["command_difference_max"])
    assert worst <= bound, (worst, bound)
    # and float32 is really what runs there: a float64 board would agree to ~1e-12
    assert worst > 1e3 * np.finfo(np.float64).eps * np.max(np.abs(gamma))


@pytest.mark.parametrize("law", ["hinf", "winf"])
def test_the_flight_stays_within_the_float32_bound_of_the_float64_loop(flights, law):
    pil, host, s = flights[law]
    cols = _columns()
    states = [i for i, c in enumerate(cols) if c.startswith(("q.", "qd."))]
    diff = np.max(np.abs(pil.data[:, states] - host.data[:, states]), axis=0)
    bound = state_bound(law, s.Ts, len(pil.data), np.array(pil.target["command_difference_max"]))
    assert np.all(diff <= bound), [(cols[i], d, b) for i, d, b in zip(states, diff, bound) if d > b]
    # the bound is not vacuous: the flights differ, and both climbed off the floor
    assert np.max(diff) > 0
    z = cols.index("q.z")
    assert pil.data[-1, z] > 0.05 and host.data[-1, z] > 0.05


def _columns():
    from cosim.columns import COLUMNS
    return COLUMNS
