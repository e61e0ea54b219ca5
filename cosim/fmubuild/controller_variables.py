"""Variables every sampled controller FMU has (docs/interfaces.md#hinf-and-winf), and a law's tuning
from its registry record."""
from .model_parameters import (GAMMA_UNITS, QC_ACC_UNITS, QC_RATE_UNITS, QC_UNITS, Q_UNITS, QD_UNITS,
                               model_parameter_variables)
from .variables import Variable

# The variables the link carries as float32 (docs/link.md#frame-format: the state frame q, q', the
# command frame Gamma): Float32 in the FMI 3.0 controller FMUs, Float64 everywhere else.
WIRE_FLOAT32 = ("q", "qd", "Gamma")
MEASURED = ["q", "qd", "q_r", "qd_r", "qdd_r"]
# q_c, the controlled coordinates psi, x, y, z, b1, b2, b3 (cosim.model.CONTROLLED, which needs
# CasADi to import): e[i] = q_c[i] - q_r[i] depends on these two inputs alone.
CONTROLLED_Q = [f"q[{k}]" for k in range(3, 10)]
# The shortest sampling period, the plant's smallest h_int: a thousandth of the default 4 ms
# and far below what the link can carry; below it a communication step would span millions of
# samples (sampled_controller.c also bounds the samples one fmi2DoStep may take).
TS_MIN = 1e-6


def controller_io_variables():
    """Inputs (adjacent, in this order), outputs, Ts and the model copy; the law's tuning follows."""
    return [
        Variable("q", "input", "continuous", "measured generalized coordinates", start=[0.0] * 9, unit=Q_UNITS, size=9),
        Variable("qd", "input", "continuous", "measured generalized velocities", start=[0.0] * 9, unit=QD_UNITS, size=9),
        Variable("q_r", "input", "continuous", "reference of q_c = psi, x, y, z, b1, b2, b3", start=[0.0] * 7,
                 unit=QC_UNITS, size=7),
        Variable("qd_r", "input", "continuous", "reference rate of q_c", start=[0.0] * 7, unit=QC_RATE_UNITS, size=7),
        Variable("qdd_r", "input", "continuous", "reference acceleration of q_c", start=[0.0] * 7,
                 unit=QC_ACC_UNITS, size=7),
        Variable("Gamma", "output", "discrete", "control input held between samples: f1..f4, tau1..tau3",
                 unit=GAMMA_UNITS, size=7, depends_on=MEASURED),
        Variable("e", "output", "discrete", "tracking error q_c - q_cr at the last sample (yaw wrapped)",
                 unit=QC_UNITS, size=7,
                 element_depends_on=[[q_c, f"q_r[{i + 1}]"] for i, q_c in enumerate(CONTROLLED_Q)]),
        Variable("Ts", "parameter", "fixed", "sampling period; a whole multiple of the communication step",
                 start=[0.004], unit="s", positive=True, min=TS_MIN),
        *model_parameter_variables(),
    ]


def _unit(unit):
    return list(unit) if isinstance(unit, tuple) else unit


def tuning_variables(law):
    """A law's tuning entries (its registry record) as FMU parameters, in their order."""
    return [Variable(t.name, "calculatedParameter" if t.calculated else "parameter", "fixed", t.description,
                     start=None if t.calculated else list(t.default), unit=_unit(t.unit), size=t.size,
                     positive=t.positive, min=t.minimum, max=t.maximum)
            for t in law.tuning]


def controller_variables(law):
    """Every variable of the law's controller FMU."""
    return controller_io_variables() + tuning_variables(law)
