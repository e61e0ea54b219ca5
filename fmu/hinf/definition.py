"""The nonlinear H-infinity controller FMU (docs/controllers.md#hinf; law in cosim/hinf.py)."""
from cosim.tuning import hinf
from cosim.fmubuild.controller_variables import controller_io_variables
from cosim.fmubuild.variables import Variable

IDENTIFIER = "hinf"
DESCRIPTION = "Sampled nonlinear H-infinity trajectory-tracking controller of the aerial manipulator"
STOP_TIME = 10.0
STEP_SIZE = 1e-3
C_SOURCES = ["common/sampled_controller.c", "hinf/hinf_law.c"]
SAMPLE_FUNCTION = "hinf_sample"   # the generated function the controller core calls

_DESCRIPTIONS = {
    "w_us": "weight of the stabilized DOF's input", "w_uc": "weight of the controlled DOF's input",
    "w_1s": "state weight w1 of the stabilized DOF", "w_1c": "state weight w1 of the controlled DOF",
    "w_2c": "state weight w2 of the controlled DOF", "w_3c": "state weight w3 of the controlled DOF",
    "gamma": "attenuation level; must exceed max(w_us, w_uc)",
}

VARIABLES = controller_io_variables() + [
    Variable(name, "parameter", "fixed", _DESCRIPTIONS[name], start=[hinf.DEFAULT_TUNING[name]], unit="1",
             positive=True)
    for name in hinf.TUNING
]


def functions():
    from cosim import hinf as law     # the law itself needs CasADi; the variables do not
    return [law.sample()]
