"""The nonlinear H-infinity controller FMU (docs/controllers.md#hinf; law in cosim/laws/hinf.py)."""
from cosim.fmubuild.controller_variables import controller_variables
from cosim.laws.registry import law

LAW = law("hinf")
IDENTIFIER = LAW.name
DESCRIPTION = LAW.description
STOP_TIME = 10.0
STEP_SIZE = 1e-3
C_SOURCES = ["common/sampled_controller.c", "hinf/hinf_law.c"]
SAMPLE_FUNCTION = LAW.sample_name   # the generated function the controller core calls
VARIABLES = controller_variables(LAW)
# The computed-torque solve (cosim/laws/solves.py); the build sets another for a variant.
SOLVE = "normal-equations"


def functions():
    # Imported here, by name, so the build's digest follows it: the law itself needs CasADi,
    # the variables do not.
    from cosim.laws import hinf
    return [hinf.sample(SOLVE)]
