"""Each FMU instance's log messages reach that instance, however many are alive."""
import pytest

from cosim.loop.fmu_instance import FmuError, FmuInstance


def refuse_nan(instance, name):
    with pytest.raises(FmuError) as info:
        instance.set(**{name: [float("nan")] * len(instance.names(name))})
    return info.value


def test_each_of_two_live_instances_gets_its_own_log_messages(fmus):
    with FmuInstance(fmus["plant"], "plant") as plant, FmuInstance(fmus["hinf"], "hinf") as ctrl:
        error = refuse_nan(plant, "Gamma")
        assert plant.messages == ["fmi2SetReal: Gamma[1] = nan refused: not a finite number"]
        assert ctrl.messages == []
        assert "Gamma[1] = nan refused" in str(error) and "no log message" not in str(error)
        refuse_nan(ctrl, "Ts")
        assert ctrl.messages == ["fmi2SetReal: Ts = nan refused: not a finite number"]
        assert len(plant.messages) == 1
