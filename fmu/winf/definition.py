"""The nonlinear W-infinity controller FMU (docs/controllers.md#winf; law in cosim/laws/winf.py)."""
from cosim.fmubuild.controller_variables import controller_variables
from cosim.laws.registry import law

LAW = law("winf")
IDENTIFIER = LAW.name
DESCRIPTION = LAW.description
STOP_TIME = 10.0
STEP_SIZE = 1e-3
C_SOURCES = ["common/sampled_controller.c", "winf/winf_law.c"]
SAMPLE_FUNCTION = LAW.sample_name   # the generated function the controller core calls
# Y0, Y1, L3, Qw, Kw, F are adjacent (the registry checks it): together the law's tuning vector.
VARIABLES = controller_variables(LAW)
# The computed-torque solve (cosim/laws/solves.py); the build sets another for a variant.
SOLVE = "normal-equations"


def functions():
    # Imported here, by name, so the build's digest follows it: the law itself needs CasADi,
    # the variables do not.
    from cosim import model
    from cosim.laws import winf
    riccati = winf.riccati_function()
    # Its forward derivative carries seeds on L0..L3 into Qw, Kw, F (fmi2GetDirectionalDerivative
    # in initialization mode, where the weights are knowns).
    return [winf.sample(SOLVE), riccati, model.forward_function(riccati)]
