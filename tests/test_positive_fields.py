"""Every variable an FMU declares positive (fmu/*/definition.py, positive=True) refuses 0 and a
negative value through fmi2SetReal, element by element, and keeps its value. The cases come from
the definitions, so a field declared positive later is covered without editing this file."""
import pytest

from cosim.loop.fmu_instance import FmuInstance
from cosim.artifacts import FMU_NAMES
from cosim.fmubuild.definitions import load_definition
from fmu_errors import expect_refusal


def positive_elements():
    cases = []
    for fmu in FMU_NAMES:
        for var in load_definition(fmu).VARIABLES:
            if var.positive:
                cases += [(fmu, name, var.start[k]) for k, name in enumerate(var.element_names())]
    return cases


CASES = positive_elements()


def test_the_definitions_declare_positive_fields_in_every_model_fmu():
    """The parametrization below is not empty by accident: masses, inertias, Ts, h_int, weights."""
    names = {(fmu, name) for fmu, name, _ in CASES}
    for expected in [("plant", "m_q"), ("plant", "I_l[3]"), ("plant", "h_int"), ("hinf", "Ts"),
                     ("hinf", "gamma"), ("winf", "L3[7]"), ("winf", "m_l[2]")]:
        assert expected in names


@pytest.mark.parametrize("fmu, name, start", CASES, ids=[f"{f}-{n}" for f, n, _ in CASES])
@pytest.mark.parametrize("value", [0.0, -0.5])
def test_positive_field_refuses_zero_and_negative(fmus, fmu, name, start, value):
    with FmuInstance(fmus[fmu]) as instance:
        vr = instance.variable(name).valueReference
        instance._call("setReal", [vr], [2.0 * start])      # a positive value is accepted
        line = expect_refusal(instance, lambda: instance._call("setReal", [vr], [value]), "fmi2SetReal",
                              f"{name} = {value:g}", "must be positive")
        assert "refused" in line
        assert instance._call("getReal", [vr]) == [2.0 * start]   # the refused call changed nothing
