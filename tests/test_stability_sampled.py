"""The sampled-data loop of cosim.analysis.stability against a step-by-step simulation of the same
linearized loop: the plant's continuous linearization integrated over each period by a fine
RK4 with the input held (zero-order hold), the law sampled with its trapezoidal integral, and
the command delayed by whole samples through a queue.

The simulation is written here from the loop's definition, not from the module's matrix: one
sample from each unit vector of the state gives the one-sample map column by column, which
must equal sampled_closed_loop; its spectral radius gives the delay margin by simulation.
"""
import numpy as np
import pytest

from cosim.analysis import stability

TS = 0.004
RK4_SUBSTEPS = 20


@pytest.fixture(scope="module", params=["hinf", "winf"])
def lin(request):
    return stability.linearize(request.param)


def held_input_rk4(A, B, x, u, T, n):
    """x(T) of x' = A x + B u, u held, by n classical RK4 steps."""
    h = T / n
    Bu = B @ u
    for _ in range(n):
        k1 = A @ x + Bu
        k2 = A @ (x + h / 2 * k1) + Bu
        k3 = A @ (x + h / 2 * k2) + Bu
        k4 = A @ (x + h * k3) + Bu
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def simulate_one_sample(lin, z, d):
    """One period of the loop. z = [dx_k; int_{k-1}; e_{k-1}; Gamma_{k-1}, ..., Gamma_{k-d}]
    (the layout sampled_closed_loop documents). At sample k: e_k = Ce x_k, int_k = int_{k-1}
    + Ts/2 (e_k + e_{k-1}), Gamma_k = Kx x_k + Ki int_k; the plant receives Gamma_{k-d}."""
    x, int_prev, e_prev = z[:18], z[18:25], z[25:32]
    queue = [z[32 + 7 * j:39 + 7 * j] for j in range(d)]
    e = lin.Ce @ x
    integral = int_prev + TS / 2 * (e + e_prev)
    gamma = lin.Kx @ x + lin.Ki @ integral
    applied = queue[-1] if d else gamma
    x_next = held_input_rk4(lin.A, lin.B, x, applied, TS, RK4_SUBSTEPS)
    return np.concatenate([x_next, integral, e, *([gamma] + queue[:-1] if d else [])])


def simulated_map(lin, d):
    size = 32 + 7 * d
    return np.column_stack([simulate_one_sample(lin, np.eye(size)[:, j], d) for j in range(size)])


@pytest.mark.parametrize("d", [0, 1, 3])
def test_sampled_closed_loop_is_the_simulated_one_sample_map(lin, d):
    """Entry by entry, to 1e-9 of the largest entry: RK4 with Ts/20 steps on a plant whose
    eigenvalues are below 6 1/s errs by about (6 Ts/20)^5 / 120, far below that."""
    Phi = lin.sampled_closed_loop(TS, d)
    sim = simulated_map(lin, d)
    assert Phi.shape == sim.shape
    assert np.max(np.abs(Phi - sim)) < 1e-9 * np.max(np.abs(sim))


def test_trajectory_of_the_matrix_is_the_simulated_trajectory(lin):
    """50 samples from a random state with one sample of delay: the same path to 1e-9."""
    rng = np.random.default_rng(3)
    z_sim = z_mat = rng.normal(size=39) * 1e-3
    Phi = lin.sampled_closed_loop(TS, 1)
    for _ in range(50):
        z_sim, z_mat = simulate_one_sample(lin, z_sim, 1), Phi @ z_mat
    assert np.max(np.abs(z_sim - z_mat)) < 1e-9 * np.max(np.abs(z_sim))


def simulated_delay_margin(lin, max_samples=6):
    margin = -1
    for d in range(max_samples + 1):
        if np.max(np.abs(np.linalg.eigvals(simulated_map(lin, d)))) >= 1:
            break
        margin = d
    return margin


def test_delay_margin_equals_the_simulated_one():
    """H-infinity tolerates 2 samples (8 ms) at Ts = 4 ms, W-infinity none (docs/link.md#free-running)."""
    for law, expected in (("hinf", 2), ("winf", 0)):
        lin = stability.linearize(law)
        assert stability.delay_margin(lin, TS) == simulated_delay_margin(lin) == expected, law


def envelope_growth(lin, d, samples=3000):
    """Simulated sample by sample from a random state: the response's envelope (largest norm
    over 100 samples, more than the slowest oscillation's period) at the end over the same
    from sample 1000 on, when the fast transients are gone."""
    z = np.random.default_rng(8).normal(size=32 + 7 * d) * 1e-3
    norms = []
    for _ in range(samples):
        z = simulate_one_sample(lin, z, d)
        norms.append(np.linalg.norm(z))
    return max(norms[-100:]) / max(norms[1000:1100])


@pytest.mark.parametrize("law, margin", [("hinf", 2), ("winf", 0)])
def test_simulated_response_decays_at_the_margin_and_grows_one_sample_beyond(law, margin):
    """Over 1900 samples (7.6 s): at the margin the envelope shrinks (to 0.17 for H-infinity,
    0.09 for W-infinity), one sample beyond it grows (W-infinity by 12, about 1.0014^1900;
    H-infinity by 1e28). The bounds 0.5 and 5 leave room for the initial state's mix."""
    lin = stability.linearize(law)
    assert envelope_growth(lin, margin) < 0.5
    assert envelope_growth(lin, margin + 1) > 5


def simulate_one_sample_fractional(lin, z, m, f):
    """One period with the command delayed by (m + f) Ts, 0 < f < 1: the plant holds
    Gamma_{k-m-1} for f Ts, then Gamma_{k-m} (queue Gamma_{k-1} .. Gamma_{k-m-1})."""
    x, int_prev, e_prev = z[:18], z[18:25], z[25:32]
    queue = [z[32 + 7 * j:39 + 7 * j] for j in range(m + 1)]
    e = lin.Ce @ x
    integral = int_prev + TS / 2 * (e + e_prev)
    gamma = lin.Kx @ x + lin.Ki @ integral
    commands = [gamma] + queue            # Gamma_k, Gamma_{k-1}, ...
    x_mid = held_input_rk4(lin.A, lin.B, x, commands[m + 1], f * TS, RK4_SUBSTEPS)
    x_next = held_input_rk4(lin.A, lin.B, x_mid, commands[m], (1 - f) * TS, RK4_SUBSTEPS)
    return np.concatenate([x_next, integral, e, *commands[:m + 1]])


@pytest.mark.parametrize("m, f", [(0, 0.25), (1, 0.5), (2, 0.625)])
def test_a_delay_inside_a_sample_is_the_simulated_map(lin, m, f):
    """The free-running link's command arrives inside a sample: the matrix for a delay of
    (m + f) samples equals the loop simulated with the command switching at f Ts."""
    Phi = lin.sampled_closed_loop(TS, m + f)
    size = 32 + 7 * (m + 1)
    sim = np.column_stack([simulate_one_sample_fractional(lin, np.eye(size)[:, j], m, f) for j in range(size)])
    assert Phi.shape == sim.shape
    assert np.max(np.abs(Phi - sim)) < 1e-9 * np.max(np.abs(sim))


def test_the_spectral_radius_is_continuous_in_the_delay(lin):
    """Just below a whole number of samples the fractional model meets the whole-sample one."""
    for d in (1, 2):
        assert stability.spectral_radius(lin, TS, d - 1e-7) == pytest.approx(stability.spectral_radius(lin, TS, d),
                                                                             abs=1e-6)


def simulated_fractional_radius(lin, delay):
    m = int(np.floor(delay))
    f = delay - m
    size = 32 + 7 * (m + 1)
    sim = np.column_stack([simulate_one_sample_fractional(lin, np.eye(size)[:, j], m, f) for j in range(size)])
    return np.max(np.abs(np.linalg.eigvals(sim)))


@pytest.mark.parametrize("law, whole, fractional", [("hinf", 2, 2.546), ("winf", 0, 0.479)])
def test_the_fractional_delay_margin_lies_between_the_whole_ones_where_the_simulated_loop_turns_unstable(
        law, whole, fractional):
    """At Ts = 4 ms W-infinity tolerates 0.479 of a sample and H-infinity 2.546 samples
    (docs/link.md#free-running): within the whole-sample margin and the next sample, and at the
    crossing of the loop simulated with the command switching inside the sample (independent of
    the matrix): stable 1e-3 of a sample below, unstable 1e-3 above."""
    lin = stability.linearize(law)
    margin = stability.fractional_delay_margin(lin, TS)
    assert stability.delay_margin(lin, TS) == whole == int(np.floor(margin))
    assert margin == pytest.approx(fractional, abs=1e-3)
    assert simulated_fractional_radius(lin, margin - 1e-3) < 1 < simulated_fractional_radius(lin, margin + 1e-3)


def test_the_fractional_margin_finds_an_unstable_loop_and_no_crossing():
    lin = stability.linearize("winf")
    assert stability.fractional_delay_margin(lin, 0.04) == -1.0       # W-infinity unstable at 40 ms
    assert stability.fractional_delay_margin(lin, TS, max_samples=0) == 0.0
