"""The nonlinear W-infinity controller FMU (docs/controllers.md#winf; law in cosim/winf.py)."""
from cosim.tuning import winf
from cosim.fmubuild.controller_variables import controller_io_variables
from cosim.fmubuild.variables import Variable

IDENTIFIER = "winf"
DESCRIPTION = "Sampled nonlinear W-infinity trajectory-tracking controller of the aerial manipulator"
STOP_TIME = 10.0
STEP_SIZE = 1e-3
C_SOURCES = ["common/sampled_controller.c", "winf/winf_law.c"]
SAMPLE_FUNCTION = "winf_sample"   # the generated function the controller core calls


def _weight(name, description):
    values = winf.DEFAULT_TUNING[name]
    return Variable(name, "parameter", "fixed", description, start=list(values), unit="1", size=len(values),
                    positive=True)


def _riccati(name, description):
    return Variable(name, "calculatedParameter", "fixed", description, unit="1", size=winf.N)


# Y0, Y1, L3, Qw, Kw, F are adjacent: together they are the law's tuning vector.
VARIABLES = controller_io_variables() + [
    _weight("Y0", "weight Upsilon_0 of the stabilized DOF (phi, theta)"),
    _weight("Y1", "weight Upsilon_1 of the stabilized DOF"),
    _weight("L3", "weight Lambda_3 (input) of the controlled DOF"),
    _riccati("Qw", "Riccati solution Q (eqs. 42-43), per controlled DOF"),
    _riccati("Kw", "Riccati solution K (eqs. 42-43), per controlled DOF"),
    _riccati("F", "integral gain sqrt(L0 L3), per controlled DOF"),
    _weight("L0", "weight Lambda_0 (integral of the error) of the controlled DOF"),
    _weight("L1", "weight Lambda_1 (error) of the controlled DOF"),
    _weight("L2", "weight Lambda_2 (error rate) of the controlled DOF"),
]


def functions():
    from cosim import model, winf as law   # the law itself needs CasADi; the variables do not
    riccati = law.riccati_function()
    # Its forward derivative carries seeds on L0..L3 into Qw, Kw, F (fmi2GetDirectionalDerivative
    # in initialization mode, where the weights are knowns).
    return [law.sample(), riccati, model.forward_function(riccati)]
