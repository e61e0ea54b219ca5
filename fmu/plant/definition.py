"""The plant FMU: the 9-DOF aerial manipulator integrated by fixed-step RK4 in co-simulation, and
its equations of motion as a Model Exchange interface in the same archive (docs/model.md,
docs/interfaces.md#plant, docs/interfaces.md#plant-model-exchange). Declares the FMU's variables
and the functions CasADi generates for it."""

from cosim.parameters import N_MODEL_PARAMETERS
from cosim.fmubuild.model_parameters import (DELTA_UNITS, GAMMA_UNITS, Q_UNITS, QD_UNITS, QDD_UNITS,
                                             model_parameter_variables)
from cosim.fmubuild.variables import Variable

IDENTIFIER = "plant"
DESCRIPTION = ("Quadrotor with a 3-joint arm (9 DOF), M q'' + C q' + G = B Gamma + delta, "
               "fixed-step RK4 inside each communication step")
STOP_TIME = 10.0
STEP_SIZE = 1e-3
C_SOURCES = ["plant/plant_model.c"]
N_INTERNAL = 1  # Model Exchange: the floor's branch, held between events
# The smallest internal step, a thousandth of the default: below it the RK4 increments of q
# approach the round-off of q itself, and a communication step would need millions of steps
# (plant_model.c also bounds the steps one fmi2DoStep may take).
H_INT_MIN = 1e-6

VARIABLES = [
    Variable("Gamma", "input", "continuous", "control input: rotor forces f1..f4, joint torques tau1..tau3",
             start=[0.0] * 7, unit=GAMMA_UNITS, size=7),
    Variable("delta", "input", "continuous", "generalized disturbance, in the order of q",
             start=[0.0] * 9, unit=DELTA_UNITS, size=9),
    # q and qd are adjacent: together they are the state vector of the generated step.
    Variable("q", "output", "continuous", "generalized coordinates phi, theta, psi, x, y, z, b1, b2, b3",
             unit=Q_UNITS, size=9),
    # Model Exchange: the states are q and qd, and q' is qd itself (der(q) = qd: the model's
    # quasi-velocities stay inside the equations); qdd is der(qd).
    Variable("qd", "output", "continuous", "generalized velocities (rates of q)", unit=QD_UNITS, size=9,
             derivative_of="q"),
    Variable("p_ee", "output", "continuous", "end-effector position (origin of l3), inertial frame",
             unit="m", size=3),
    Variable("q0", "parameter", "fixed", "initial generalized coordinates", start=[0.0] * 9,
             unit=Q_UNITS, size=9),
    Variable("qd0", "parameter", "fixed", "initial generalized velocities", start=[0.0] * 9,
             unit=QD_UNITS, size=9),
    *model_parameter_variables(),
    Variable("h_int", "parameter", "fixed", "internal RK4 step; a communication step that is not a multiple ends with one shorter step",
             start=[1e-3], unit="s", positive=True, min=H_INT_MIN),
    Variable("ground_contact", "parameter", "fixed", "compliant floor at z = 0 on (spring-damper on z)",
             start=[True], type="Boolean"),
    Variable("k_ground", "parameter", "fixed", "floor stiffness", start=[5000.0], unit="N/m", min=0.0),
    Variable("c_ground", "parameter", "fixed", "floor damping", start=[200.0], unit="N.s/m", min=0.0),
    Variable("joint_friction", "parameter", "fixed", "viscous friction of joints 1..3 (torque -c b')",
             start=[0.0] * 3, unit="N.m.s/rad", min=0.0, size=3),
    # Last, so that adding it moved no other value reference.
    Variable("qdd", "local", "continuous", "generalized accelerations q'' at the current state and inputs "
             "(der(qd))", unit=QDD_UNITS, size=9, derivative_of="qd"),
]


# Model Exchange's event indicators: where the floor's force switches (model.ground_event_indicators).
# Its branch (internal[0]) is held between events and updated at them.
EVENT_INDICATORS = 2


def functions():
    """plant_rk4_step(x, Gamma, delta, p, env, h) -> x_next; plant_end_effector(q, p) -> p_ee;
    for Model Exchange plant_derivatives(x, Gamma, delta, p, env, contact) -> xdot (the function
    the RK4 step evaluates, with the floor's branch held: equal to it on the branch's side of the
    floor), its forward derivative and the end effector's, plant_event_indicators(x, env) -> z and
    plant_contact_branch(x, Gamma, delta, p, env) -> contact, the branch an event takes."""
    import casadi as ca       # here, not at the top: reading the variables needs no CasADi

    from cosim import model
    x = ca.SX.sym("x", model.N_STATE)
    gamma = ca.SX.sym("Gamma", model.N_INPUTS)
    delta = ca.SX.sym("delta", model.N_DOF)
    p = ca.SX.sym("p", N_MODEL_PARAMETERS)
    env = ca.SX.sym("env", model.N_ENVIRONMENT)
    h = ca.SX.sym("h")
    q = ca.SX.sym("q", model.N_DOF)
    contact = ca.SX.sym("contact")
    derivatives = ca.Function("plant_derivatives", [x, gamma, delta, p, env, contact],
                              [model.state_derivative(held_contact=True)(x, gamma, delta, p, env, contact)],
                              ["x", "Gamma", "delta", "p", "env", "contact"], ["xdot"], {"cse": True})
    end_effector = ca.Function("plant_end_effector", [q, p], [model.end_effector_position(q, p)],
                               ["q", "p"], ["p_ee"], {"cse": True})
    free_zdd = derivatives(x, gamma, delta, p, env, 0)[model.N_DOF + 5]    # z'' with no floor force
    return [
        ca.Function("plant_rk4_step", [x, gamma, delta, p, env, h],
                    [model.rk4_state_step(x, gamma, delta, p, env, h)],
                    ["x", "Gamma", "delta", "p", "env", "h"], ["x_next"], {"cse": True}),
        end_effector,
        derivatives,
        model.forward_function(derivatives),
        model.forward_function(end_effector),
        ca.Function("plant_event_indicators", [x, env], [model.ground_event_indicators(x, env)],
                    ["x", "env"], ["z"], {"cse": True}),
        ca.Function("plant_contact_branch", [x, gamma, delta, p, env],
                    [model.ground_contact_branch(x, free_zdd, env)],
                    ["x", "Gamma", "delta", "p", "env"], ["contact"], {"cse": True}),
    ]


def dependencies():
    """ModelStructure's dependencies of each output and derivative on the knowns (inputs and, for
    Model Exchange, states), from the structural sparsity of the generated functions."""
    import casadi as ca

    from cosim import model
    x = ca.SX.sym("x", model.N_STATE)
    gamma = ca.SX.sym("Gamma", model.N_INPUTS)
    delta = ca.SX.sym("delta", model.N_DOF)
    p = ca.SX.sym("p", N_MODEL_PARAMETERS)
    env = ca.SX.sym("env", model.N_ENVIRONMENT)
    knowns = [f"q[{i}]" for i in range(1, 10)] + [f"qd[{i}]" for i in range(1, 10)] + \
        [f"Gamma[{i}]" for i in range(1, 8)] + [f"delta[{i}]" for i in range(1, 10)]
    xdot = model.state_derivative()(x, gamma, delta, p, env)
    p_ee = model.end_effector_position(x[:model.N_DOF], p)
    unknowns = [f"qd[{i}]" for i in range(1, 10)] + [f"qdd[{i}]" for i in range(1, 10)] + \
        [f"p_ee[{i}]" for i in range(1, 4)]
    jac = ca.jacobian(ca.vertcat(xdot, p_ee), ca.vertcat(x, gamma, delta)).sparsity()
    out = {name: [knowns[j] for j in range(len(knowns)) if jac.has_nz(i, j)] for i, name in enumerate(unknowns)}
    # The states as outputs are themselves; qd's entry above is qd's as der(q), the same.
    out.update({f"q[{i}]": [f"q[{i}]"] for i in range(1, 10)})
    return out
