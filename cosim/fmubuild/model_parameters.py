"""The model's physical parameters as FMU variables, shared by the plant and the controllers
(a controller carries its own copy, so plant and model can differ by one parameter)."""
from ..parameters import MODEL_PARAMETERS, parameter_values
from .variables import Variable


def model_parameter_variables(set_name="default"):
    values = parameter_values(set_name)
    return [Variable(p.name, "parameter", "fixed", p.description, start=list(values[p.name]),
                     unit=p.unit, size=p.size, positive=p.positive)
            for p in MODEL_PARAMETERS]


Q_UNITS = ["rad"] * 3 + ["m"] * 3 + ["rad"] * 3
QD_UNITS = ["rad/s"] * 3 + ["m/s"] * 3 + ["rad/s"] * 3
QDD_UNITS = ["rad/s2"] * 3 + ["m/s2"] * 3 + ["rad/s2"] * 3
GAMMA_UNITS = ["N"] * 4 + ["N.m"] * 3
DELTA_UNITS = ["N.m"] * 3 + ["N"] * 3 + ["N.m"] * 3
QC_UNITS = ["rad"] + ["m"] * 3 + ["rad"] * 3
QC_RATE_UNITS = ["rad/s"] + ["m/s"] * 3 + ["rad/s"] * 3
QC_ACC_UNITS = ["rad/s2"] + ["m/s2"] * 3 + ["rad/s2"] * 3
