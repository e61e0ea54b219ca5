"""fmi2GetDirectionalDerivative in initialization mode takes parameters as knowns: the
InitialUnknowns declare no dependencies, so (FMI 2.0, 2.2.8) they depend on all knowns, and
parameters are knowns there. Each derivative against a central difference of the FMU's own
outputs in initialization mode (tolerance from tests/fd_tolerance.py: truncation and rounding
measured at the point); outside initialization a parameter is still refused."""
import numpy as np
import pytest

from cosim.loop.fmu_instance import FmuInstance
from controller_inputs import hover_inputs
from fd_tolerance import EPS, central_difference_tolerance
from fmu_errors import expect_refusal

STEP = EPS ** (1 / 3)          # balances truncation against rounding (fd_tolerance.py)
WIDE_STEP = 30 * STEP


def directional(instance, unknowns, known):
    vr_u = [instance.variable(n).valueReference for n in unknowns]
    vr_k = [instance.variable(known).valueReference]
    return np.array(instance._call("getDirectionalDerivative", vr_u, vr_k, [1.0]))


def central(instance, unknowns, known, h):
    vr = instance.variable(known).valueReference
    x = instance.slave.getReal([vr])[0]
    get = [instance.variable(n).valueReference for n in unknowns]
    values = []
    for v in (x + h, x - h):
        instance.slave.setReal([vr], [v])
        values.append(np.array(instance.slave.getReal(get)))
    instance.slave.setReal([vr], [x])
    return (values[0] - values[1]) / (2 * h)


def check(instance, unknowns, known):
    x = instance.slave.getReal([instance.variable(known).valueReference])[0]
    h, wide = STEP * max(1.0, abs(x)), WIDE_STEP * max(1.0, abs(x))
    exact = directional(instance, unknowns, known)
    fd = central(instance, unknowns, known, h)
    tol = central_difference_tolerance(instance, unknowns, [known], [h], [wide])[:, 0]
    assert np.all(np.abs(exact - fd) <= tol), (known, exact, fd, tol)
    assert np.max(np.abs(exact)) > 1e-6, known          # the parameter does move them
    return exact


QDD = [f"qdd[{i}]" for i in range(1, 10)]
P_EE = [f"p_ee[{i}]" for i in range(1, 4)]


@pytest.mark.parametrize("known", ["m_q", "q0[6]", "qd0[6]", "k_ground", "c_ground", "m_l[2]", "dh_a[2]",
                                   "joint_friction[1]"])
def test_plant_model_exchange_derivatives_by_a_parameter_in_initialization_mode(fmus, known):
    """The vehicle 5 mm into the floor, falling, its arm moving: every parameter here moves qdd."""
    with FmuInstance(fmus["plant"], interface="ModelExchange") as plant:
        plant.setup(q0=[0.05, -0.03, 0.2, 0.5, 2.7, -5e-3, 0.3, -0.5, 0.4],
                    qd0=[0.1, 0.2, -0.1, 0.0, 0.3, -0.05, 1.0, -0.5, 0.7], joint_friction=[0.03, 0.05, 0.02])
        check(plant, QDD + (P_EE if known in ("q0[6]", "dh_a[2]") else []), known)


def test_plant_state_output_by_its_initial_value_is_one(fmus):
    with FmuInstance(fmus["plant"], interface="ModelExchange") as plant:
        plant.setup(q0=[0, 0, 0, 0, 0, 1.0, 0, 0, 0])
        assert list(directional(plant, ["q[6]", "q[5]", "qd[6]"], "q0[6]")) == [1.0, 0.0, 0.0]


CONTROLLER_PARAMETERS = {"hinf": ["m_q", "w_1c", "w_uc", "w_1s", "l"], "winf": ["m_q", "L0[4]", "L1[4]", "L3[4]", "Y0[1]"]}


@pytest.mark.parametrize("kind, known", [(k, p) for k, ps in CONTROLLER_PARAMETERS.items() for p in ps])
def test_controller_derivatives_by_a_parameter_in_initialization_mode(fmus, kind, known):
    """Gamma at the first sample, 0.1 m below the reference and tilted, so that the tuning and the
    model copy act; winf's L weights act through the Riccati solution Qw, Kw, F."""
    inputs = hover_inputs(dz=-0.1)
    inputs["q"][0], inputs["q"][1] = 0.05, -0.04
    inputs["qd"] = [0.2, -0.1, 0, 0, 0, 0, 0, 0, 0]     # the stabilized DOF's rates, where Y0, Y1 act
    with FmuInstance(fmus[kind]) as ctrl:
        ctrl.setup(**inputs)
        check(ctrl, [f"Gamma[{i}]" for i in range(1, 8)], known)


@pytest.mark.parametrize("kind, known", [("plant", "m_q"), ("hinf", "m_q"), ("winf", "L0[1]")])
def test_a_parameter_is_not_a_known_after_initialization(fmus, kind, known):
    interface = "ModelExchange" if kind == "plant" else "CoSimulation"
    with FmuInstance(fmus[kind], interface=interface) as inst:
        inst.initialize(**({"q0": [0, 0, 0, 0, 0, 1.0, 0, 0, 0]} if kind == "plant" else hover_inputs()))
        unknown = "qdd[6]" if kind == "plant" else "Gamma[1]"
        expect_refusal(inst, lambda: directional(inst, [unknown], known), "fmi2GetDirectionalDerivative",
                       known, "in initialization mode a parameter")
