"""fmi2DoStep from a currentCommunicationPoint that is not the FMU's time is refused (FMI 2.0:
the master steps from where the FMU is), while a difference of round-off size is accepted,
since masters form the time differently (fmpy adds steps up, libcosim counts nanoseconds).

At t = 1 s, one ulp is 2.2e-16 s and the step sums a master makes stay within 1e-12 s over a
mission, so 1e-13 s is round-off; 1e-8 s and 1e-6 s are not: they are a wrong time."""
import pytest

from cosim.loop.fmu_instance import FmuInstance
from fmu_errors import expect_refusal

T = 1.0
STEP = {"plant": 1e-3, "hinf": 4e-3, "winf": 4e-3}   # one internal step, one sample period
WRONG = [1e-6, -1e-6, 1e-8, -1e-8]
ROUND_OFF = [1e-13, -1e-13]
LAST_SUCCESSFUL_TIME = 2    # fmi2StatusKind fmi2LastSuccessfulTime


@pytest.fixture(params=["plant", "hinf", "winf"])
def at_one_second(request, fmus):
    """An instance that has stepped from 0 to exactly T in one call."""
    with FmuInstance(fmus[request.param]) as instance:
        instance.initialize(**({"q0": [0, 0, 0, 0, 0, 1.0, 0, 0, 0]} if request.param == "plant" else {}))
        instance.do_step(0.0, T)
        assert instance.slave.getRealStatus(LAST_SUCCESSFUL_TIME) == T
        yield instance, STEP[request.param]


@pytest.mark.parametrize("offset", WRONG)
def test_a_step_from_a_wrong_time_is_refused_with_a_log_line(at_one_second, offset):
    instance, h = at_one_second
    expect_refusal(instance, lambda: instance.do_step(T + offset, h), "fmi2DoStep", "currentCommunicationPoint")


@pytest.mark.parametrize("offset", ROUND_OFF)
def test_a_step_from_the_time_within_round_off_is_accepted(at_one_second, offset):
    instance, h = at_one_second
    before = len(instance.messages)
    assert instance.do_step(T + offset, h) == 0                        # fmi2OK
    assert instance.messages[before:] == []
    assert instance.slave.getRealStatus(LAST_SUCCESSFUL_TIME) == pytest.approx(T + h, abs=1e-12)


@pytest.mark.parametrize("h", [0.0, -1e-3])
def test_a_step_of_zero_or_negative_size_is_refused(at_one_second, h):
    """FMI 2.0 asks for communicationStepSize > 0; a zero step is not a no-op to accept."""
    instance, _ = at_one_second
    expect_refusal(instance, lambda: instance.do_step(T, h), "fmi2DoStep", "communicationStepSize")
