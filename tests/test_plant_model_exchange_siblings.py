"""Model Exchange paths beside those tested elsewhere: both event indicators against their
formula (floor on and off), p_ee following the states set, derivatives recomputed after an FMU
state is restored. Each fails if its path is broken: a damper term of the wrong sign in the
second indicator, p_ee left at its initial value, a restored state's stale derivatives."""
import casadi as ca
import numpy as np
import pytest

from cosim import model
from cosim.parameters import parameter_vector
from me_states import C_GROUND, K_GROUND, Z, ZD, close as _close, derivatives_at, me, state


def indicators_formula(x, floor=True):
    """model.ground_event_indicators written out: z, and max(z, -k z - c z'); 1, 1 with the floor off."""
    if not floor:
        return np.array([1.0, 1.0])
    z, zd = x[Z], x[ZD]
    return np.array([z, max(z, -K_GROUND * z - C_GROUND * zd)])


@pytest.mark.parametrize("floor", [True, False])
def test_both_event_indicators_against_their_formula(fmus, floor):
    """At states where the spring-damper's term is the larger (z < 0) and its damper part
    dominates with either sign of z', and above the floor; exact: the same few operations."""
    rng = np.random.default_rng(7)
    points = [state(-3e-3, -0.5), state(-3e-3, 0.5), state(-1e-3, 0.02), state(2e-3, -0.5), state(0.3, 0.1)]
    points += [state(rng.uniform(-5e-3, 5e-3), rng.uniform(-1, 1)) for _ in range(20)]
    with me(fmus, points[0], ground_contact=floor) as plant:
        for x in points:
            plant.set_states(x)
            z = plant.event_indicators()
            # Round-off of -k z - c z' in another order at most; a wrong term moves it by 1e-3 or more.
            assert np.allclose(z, indicators_formula(x, floor), rtol=1e-12, atol=1e-15), (x[Z], x[ZD], z)


def test_p_ee_follows_the_states_set(fmus):
    """After fmi2SetContinuousStates, p_ee is the end effector's position of the new q
    (cosim/model.py's kinematics, evaluated by CasADi here)."""
    q = ca.SX.sym("q", 9)
    kinematics = ca.Function("p_ee", [q], [model.end_effector_position(q, parameter_vector())])
    rng = np.random.default_rng(3)
    x0 = state(1.0, 0.0)
    with me(fmus, x0) as plant:
        first = plant.get("p_ee").copy()
        for _ in range(5):
            x = x0 + np.concatenate([rng.normal(0, 0.3, 9), np.zeros(9)])
            plant.set_states(x)
            got = plant.get("p_ee")
            assert np.allclose(got, np.array(kinematics(x[:9])).ravel(), rtol=1e-12, atol=1e-12)
            assert np.max(np.abs(got - first)) > 1e-3


def test_derivatives_recomputed_for_a_restored_state(fmus):
    """A state saved before its derivatives were read holds derivative variables of an earlier
    state; restored, fmi2GetDerivatives gives those of the restored state, not the stale ones
    nor those read last."""
    a, b, c = state(0.5, 0.1), state(0.8, -0.3), state(1.2, 0.4)
    a[6:9] = [0.6, -1.0, 0.9]                                   # other joint angles: other qdd
    with me(fmus, b) as plant:
        plant.derivatives()                                     # computed at b
        plant.set_states(a)
        saved = plant.slave.getFMUstate()                       # at a, its qdd still b's
        plant.set_states(c)
        at_c = plant.derivatives()
        plant.slave.setFMUstate(saved)
        restored = plant.derivatives()
        plant.slave.freeFMUstate(saved)
    expected = derivatives_at(fmus, a)
    assert _close(restored, expected)
    assert not _close(restored, at_c) and not _close(restored, derivatives_at(fmus, b))
