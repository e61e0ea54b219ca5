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


def test_free_running_on_qemu_counts_the_firmwares_instructions_and_applies_its_delay(fmus):
    """Under -icount the board's SysTick counts instructions: the same count on every run (a
    sample's computation is all instructions, no I/O inside) but for the counter's resolution
    (one tick, 1 / 0.168 instructions, in where the count starts), and the command's arrival
    is the frames' wire time plus that computation, in whole 1-ms ticks."""
    tools_or_skip()
    import math
    from cosim.pil.target import CORE_CLOCK, CYCLES_PER_INSTRUCTION, TICKS_PER_INSTRUCTION
    from cosim.run import run_scenario
    runs = []
    for _ in range(2):
        s = short_scenario(0.5, mode="free-running", baud=921600.0)
        result, _ = run_scenario(s, "winf", fmus, target="qemu")
        assert not result.diverged, result.divergence
        runs.append(result)
    counts = [r.target["instructions_per_sample"] for r in runs]
    for key in ("min", "mean", "max"):
        assert abs(counts[0][key] - counts[1][key]) <= 1 / TICKS_PER_INSTRUCTION + 1e-9, (key, counts)
    assert 1e3 < counts[0]["min"] <= counts[0]["max"] < 1e6
    compute = counts[0]["max"] * CYCLES_PER_INSTRUCTION / CORE_CLOCK
    up, down = (runs[0].link[d]["max_wire_time"] for d in ("uplink", "downlink"))
    assert runs[0].link["delay_applied"] <= math.ceil(round((up + down + compute) / 1e-3, 9)) * 1e-3 + 1e-12
    assert runs[0].link["delay_applied"] >= math.ceil(round(compute / 1e-3, 9)) * 1e-3


def _manoeuvre():
    """3 s in which every channel of the reference accelerates (the paper mission's first 10 s
    hold, qdd_r = 0): a move in x, y and z, an arm motion, a turn in yaw."""
    from cosim.scenario import Segment
    s = short_scenario(3.0)
    s.segments = [Segment("move", 0.0, 1.0, [0.8, 2.4, 0.4]), Segment("arm", 1.0, 2.0, [-0.4, -1.0, -0.5]),
                  Segment("yaw", 2.0, 3.0, [0.5])]
    return s


@pytest.mark.parametrize("law", ["hinf", "winf"])
def test_the_boards_reference_is_the_hosts_where_it_accelerates(fmus, law):
    """The board makes q_r, qd_r, qdd_r itself from the quintic's coefficients (firmware/
    reference.c); the float64 shadow gets them from the mission. Their commands agree within
    float32's per-sample bound only if the board's reference is the host's: an acceleration
    off by half changes the computed-torque command by about m * |qdd_r| / 2 (about 1 N here,
    the bound is about 0.01 N)."""
    tools_or_skip()
    from cosim.run import run_scenario
    s = _manoeuvre()
    pil, _ = run_scenario(s, law, fmus, target="qemu")
    assert not pil.diverged and not pil.failure, pil.divergence or pil.failure
    cols = _columns()
    qdd_r = pil.data[:, [i for i, c in enumerate(cols) if c.startswith("qdd_r.")]]
    assert np.all(np.max(np.abs(qdd_r), axis=0) > 1.0), "every channel's reference must accelerate"
    gamma = pil.data[:, [i for i, c in enumerate(cols) if c.startswith("Gamma_sent")]]
    bound = per_sample_bound(s, np.max(np.abs(gamma)))
    worst = max(pil.target["command_difference_max"])
    assert worst <= bound, (worst, bound)
