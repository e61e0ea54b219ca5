"""What both control laws share (docs/controllers.md#common-structure and
docs/controllers.md#sampled-realization): the tracking error with yaw wrap, the trapezoidal integral, and the
computed-torque map Gamma = pinv(B) (M a + C q' + G)."""
import casadi as ca

from .. import model
from ..columns import QC_NAMES, Q_NAMES
from ..parameters import N_MODEL_PARAMETERS
from .angles import wrap_angle  # noqa: F401 (the laws' and the indexes' one wrap)
from .signature import SAMPLE_INPUTS, SAMPLE_OUTPUTS  # noqa: F401 (the sampled law's arguments)
from .solves import DEFAULT_SOLVE, SOLVES

S = list(model.STABILIZED)
C = list(model.CONTROLLED)


def tracking_error(q, qd, q_r, qd_r):
    """e = q_c - q_cr (yaw wrapped) and e' = q_c' - q_cr' (eq. 13)."""
    e = q[C] - q_r
    e = ca.vertcat(wrap_angle(e[0]), e[1:])
    return e, qd[C] - qd_r


def trapezoidal_integral(int_prev, e_prev, e, first, Ts):
    """int_0 = 0 at the first sample, then int_k = int_{k-1} + Ts/2 (e_k + e_{k-1})."""
    return ca.if_else(first, ca.DM.zeros(e.shape[0]), int_prev + Ts / 2 * (e + e_prev))


def computed_torque(q, qd, a, p, solve=DEFAULT_SOLVE):
    """Gamma = (B'B)^-1 B' (M a + C q' + G) (B has full column rank 7): by a linear solve of the
    normal equations, as the paper writes it, or by QR of B (solve "qr"; cosim/laws/solves.py)."""
    B = model.input_matrix(q, p)
    w = model.inverse_dynamics(q, qd, a, p)
    if solve == "qr":
        return model.least_squares_qr(B, w)
    if solve != DEFAULT_SOLVE:
        raise ValueError(f"solve {solve!r}: expected one of {', '.join(SOLVES)}")
    return model.spd_solve(ca.mtimes(B.T, B), ca.mtimes(B.T, w))


def computed_torque_law(desired_acceleration):
    """The command of a law written as a desired acceleration a(q, q', e, e', int e, q_cr'', p,
    tuning): Gamma = computed_torque(q, q', a, p, solve). A law may instead give Gamma itself."""
    def command(q, qd, e, e_dot, integral, qdd_r, p, tuning, solve=DEFAULT_SOLVE):
        return computed_torque(q, qd, desired_acceleration(q, qd, e, e_dot, integral, qdd_r, p, tuning), p, solve)
    return command


def sample_function(law, command, solve=DEFAULT_SOLVE):
    """The sampled controller of `law` (its registry record) as one Function with inputs
    SAMPLE_INPUTS and outputs SAMPLE_OUTPUTS: (q, qd, q_r, qd_r, qdd_r, int_prev, e_prev, first,
    Ts, p, tuning) -> (Gamma, e, int); command(q, qd, e, e', int e, q_cr'', p, tuning) -> Gamma."""
    n_q, n_c = len(Q_NAMES), len(QC_NAMES)
    sizes = {"q": n_q, "qd": n_q, "q_r": n_c, "qd_r": n_c, "qdd_r": n_c, "int_prev": n_c, "e_prev": n_c,
             "first": 1, "Ts": 1, "p": N_MODEL_PARAMETERS, "tuning": law.tuning_size()}
    x = {n: ca.SX.sym(n, sizes[n]) for n in SAMPLE_INPUTS}
    e, e_dot = tracking_error(x["q"], x["qd"], x["q_r"], x["qd_r"])
    integral = trapezoidal_integral(x["int_prev"], x["e_prev"], e, x["first"], x["Ts"])
    gamma = command(x["q"], x["qd"], e, e_dot, integral, x["qdd_r"], x["p"], x["tuning"],
                    **({} if solve == DEFAULT_SOLVE else {"solve": solve}))
    return ca.Function(law.sample_name, {**x, "Gamma": gamma, "e": e, "int": integral}, SAMPLE_INPUTS,
                       SAMPLE_OUTPUTS, {"cse": True})


def sample_forward(sample):
    """The forward-mode derivative of a law's sample function, generated beside it: inputs the
    sample's inputs, its outputs (out_<name>) and one seed per input (fwd_<name>), outputs one
    sensitivity per output (fwd_<name>). fmi2GetDirectionalDerivative hands the FMU one seed on
    the knowns (the inputs) per call and asks for J * seed on the unknowns (the outputs): importers
    build a Jacobian a column per call, with a unit seed on one input and every output requested.
    One forward sweep gives exactly that column for all outputs at a few times the cost of the
    law; reverse mode would need one sweep per requested output (14 for Gamma and e), and the full
    Jacobian (39 columns) per call would be 39 columns' work for the one asked for.

    Named <sample>_fwd (model.forward_function)."""
    return model.forward_function(sample)
