"""The linear LQR baseline controller FMU (docs/baseline.md; law in cosim/laws/lqr.py)."""
from cosim.fmubuild.controller_variables import controller_variables
from cosim.laws.registry import law

LAW = law("lqr")
IDENTIFIER = LAW.name
DESCRIPTION = LAW.description
STOP_TIME = 10.0
STEP_SIZE = 1e-3
C_SOURCES = ["common/sampled_controller.c", "lqr/lqr_law.c"]
SAMPLE_FUNCTION = LAW.sample_name   # the generated function the controller core calls
VARIABLES = controller_variables(LAW)


def functions():
    # Imported here, by name, so the build's digest follows it: the law itself needs CasADi,
    # the variables do not.
    from cosim.laws import lqr
    return [lqr.sample()]
