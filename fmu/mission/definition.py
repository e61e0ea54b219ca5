"""The mission FMU: a scenario's reference and disturbance as outputs, so the whole loop runs
in any FMI master (docs/interfaces.md#mission). Built for one scenario: the table in its
resources/ comes from cosim/mission.py."""
from cosim.fmubuild.model_parameters import DELTA_UNITS, QC_ACC_UNITS, QC_RATE_UNITS, QC_UNITS
from cosim.fmubuild.variables import Variable

IDENTIFIER = "mission"
DESCRIPTION = "Reference q_cr, q_cr', q_cr'' of psi, x, y, z, b1, b2, b3 and the disturbance delta of one scenario"
STOP_TIME = 120.0
STEP_SIZE = 1e-3
C_SOURCES = ["mission/mission_model.c"]

VARIABLES = [
    Variable("q_r", "output", "continuous", "reference of q_c = psi, x, y, z, b1, b2, b3", unit=QC_UNITS, size=7),
    Variable("qd_r", "output", "continuous", "reference rate of q_c", unit=QC_RATE_UNITS, size=7),
    Variable("qdd_r", "output", "continuous", "reference acceleration of q_c", unit=QC_ACC_UNITS, size=7),
    Variable("delta", "output", "discrete", "generalized disturbance, in the order of q", unit=DELTA_UNITS, size=9),
]


def functions():
    return []


def resources(scenario, folder):
    """Write the scenario's table into the FMU's resources/ folder."""
    from cosim.mission import Mission
    Mission(scenario).write_table(folder / "mission_table.txt")
