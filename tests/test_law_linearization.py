"""The laws' FMU derivatives at hover against cosim/analysis/stability.py's CasADi linearization, and
the Outputs dependencies of ModelStructure against the derivatives' sparsity."""
import numpy as np
import pytest

from cosim.analysis import stability
from cosim.analysis.equilibrium import hover_equilibrium
from cosim.loop.fmu_instance import FmuInstance
from cosim.analysis.fmu_jacobian import DirectionalJacobian, causality_names
from cosim.laws.structure import C as CTRL

TS = 0.004
STATE = [f"q[{i}]" for i in range(1, 10)] + [f"qd[{i}]" for i in range(1, 10)]
Q_R = [f"q_r[{i}]" for i in range(1, 8)]
GAMMA = [f"Gamma[{i}]" for i in range(1, 8)]
E = [f"e[{i}]" for i in range(1, 8)]


def _relative(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


@pytest.mark.parametrize("law", ["hinf", "winf"])
def test_hover_feedthrough_is_the_linearized_law(fmus, law):
    """First sample (int_0 = 0): dGamma/dx = Kx. Later samples: Kx + Ki Ts/2 Ce, the sampled
    loop's G_x. Ki itself is no input; the two samples' dGamma/dq_r differ by -Ki Ts/2, so the
    continuous loop assembled from the FMU's Kx, Ki, Ce has stability.py's eigenvalues."""
    lin = stability.linearize(law)
    q_eq, _ = hover_equilibrium()
    with FmuInstance(fmus[law]) as ctrl:
        ctrl.initialize(q=q_eq, q_r=q_eq[CTRL], Ts=TS)
        first = DirectionalJacobian(ctrl, GAMMA + E, STATE + Q_R)()
        for k in range(3):
            ctrl.do_step(k * TS, TS)
        later = DirectionalJacobian(ctrl, GAMMA + E, STATE + Q_R)()
    Kx, Ce = first[:7, :18], first[7:, :18]
    assert _relative(Kx, lin.Kx) < 1e-8
    assert _relative(Ce, lin.Ce) < 1e-12
    assert _relative(later[:7, :18], lin.Kx + lin.Ki @ (TS / 2 * lin.Ce)) < 1e-8
    Ki = -(later[:7, 18:] - first[:7, 18:]) * 2 / TS
    assert _relative(Ki, lin.Ki) < 1e-8
    from_fmu = stability.Linearization(lin.A, lin.B, Kx, Ki, Ce, lin.q, lin.gamma)
    expected = np.sort_complex(stability.continuous_eigenvalues(lin))
    got = stability.continuous_eigenvalues(from_fmu)
    matched = np.array([got[np.argmin(np.abs(got - ev))] for ev in expected])
    assert np.abs(matched - expected).max() <= 1e-8 * np.abs(expected).max()


@pytest.mark.parametrize("law", ["hinf", "winf"])
def test_outputs_dependencies_are_the_nonzero_derivatives(fmus, law):
    """Each output's <Unknown dependencies> are exactly the inputs its derivative is nonzero
    for (at a generic point, after a sample so that the integral counts): Gamma on all 39,
    e[i] on q_c[i] and q_r[i] alone."""
    rng = np.random.default_rng(3)
    with FmuInstance(fmus[law]) as ctrl:
        md = ctrl.model_description
        inputs, outputs = causality_names(ctrl, "input"), causality_names(ctrl, "output")
        declared = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
        assert set(declared) == set(outputs)
        q_eq, _ = hover_equilibrium()
        ctrl.initialize(q=q_eq + rng.normal(0, 0.05, 9), qd=rng.normal(0, 0.3, 9),
                        q_r=q_eq[CTRL] + rng.normal(0, 0.1, 7), qd_r=rng.normal(0, 0.3, 7),
                        qdd_r=rng.normal(0, 0.5, 7))
        ctrl.do_step(0.0, TS)
        J = DirectionalJacobian(ctrl, outputs, inputs)()
    for i, out in enumerate(outputs):
        used = {inputs[j] for j in np.nonzero(J[i])[0]}
        assert used == declared[out], (out, used ^ declared[out])


def test_the_controlled_coordinates_named_in_the_dependencies_are_the_models():
    from cosim import model
    from cosim.fmubuild.controller_variables import CONTROLLED_Q
    assert CONTROLLED_Q == [f"q[{k + 1}]" for k in model.CONTROLLED]
