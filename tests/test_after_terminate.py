"""After fmi2Terminate (FMI 2.0, 4.2.4, state "terminated"): every call that would change the
model or restart initialization is refused with fmi2Error and one log line; the getters, the
status functions, FMU state and fmi2Reset stay allowed."""
import ctypes

import numpy as np
import pytest

from cosim.loop.fmu_instance import FmuInstance
from fmu_errors import ERROR, raw

FMUS = ["plant", "hinf", "winf", "mission"]
V = ctypes.c_void_p


def _refused_calls(inst):
    """(function, call) for each call FMI 2.0 does not allow in the terminated state."""
    c = inst.component
    one_vr = (ctypes.c_uint * 1)(0)
    one_real = (ctypes.c_double * 1)(0.0)
    one_bool = (ctypes.c_int * 1)(1)
    return [
        ("fmi2DoStep", lambda: raw(inst, "fmi2DoStep", argtypes=[V, ctypes.c_double, ctypes.c_double, ctypes.c_int])(
            c, inst.slave.getRealStatus(2), 1e-3, 1)),
        ("fmi2SetReal", lambda: raw(inst, "fmi2SetReal", argtypes=[V, V, ctypes.c_size_t, V])(c, one_vr, 1, one_real)),
        ("fmi2SetBoolean", lambda: raw(inst, "fmi2SetBoolean", argtypes=[V, V, ctypes.c_size_t, V])(c, one_vr, 1,
                                                                                                    one_bool)),
        ("fmi2SetupExperiment", lambda: raw(inst, "fmi2SetupExperiment",
                                            argtypes=[V, ctypes.c_int, ctypes.c_double, ctypes.c_double, ctypes.c_int,
                                                      ctypes.c_double])(c, 0, 0.0, 0.0, 0, 0.0)),
        ("fmi2EnterInitializationMode", lambda: raw(inst, "fmi2EnterInitializationMode", argtypes=[V])(c)),
        ("fmi2ExitInitializationMode", lambda: raw(inst, "fmi2ExitInitializationMode", argtypes=[V])(c)),
        ("fmi2Terminate", lambda: raw(inst, "fmi2Terminate", argtypes=[V])(c)),
    ]


def _terminated(inst):
    inst.slave.reset()
    inst.initialize()
    inst.do_step(0.0, 4e-3)
    inst.terminate()


@pytest.mark.parametrize("name", FMUS)
def test_calls_that_change_the_model_are_refused_after_terminate(fmus, name):
    with FmuInstance(fmus[name]) as inst:
        for function, call in _refused_calls(inst):
            _terminated(inst)
            before = len(inst.messages)
            assert call() == ERROR, function
            assert inst.messages[before:] == [f"{function}: illegal call sequence in state 'terminated'"]


@pytest.mark.parametrize("name", FMUS)
def test_getters_status_state_and_reset_allowed_after_terminate(fmus, name):
    with FmuInstance(fmus[name]) as inst:
        inst.initialize()
        inst.do_step(0.0, 4e-3)
        outputs = [v.name for v in inst.model_description.modelVariables if v.causality == "output"]
        values = inst.port(*outputs).get().copy()
        inst.terminate()
        assert np.array_equal(inst.port(*outputs).get(), values)
        assert inst.slave.getRealStatus(2) == pytest.approx(4e-3, abs=1e-15)    # fmi2LastSuccessfulTime
        assert not inst.slave.getBooleanStatus(3)          # fmi2Terminated: not ended by the model
        state = inst.slave.getFMUstate()
        data = inst.slave.serializeFMUstate(state)
        inst.slave.setFMUstate(state)
        inst.slave.freeFMUstate(state)
        assert len(data) > 120
        assert inst.messages == []
        inst.slave.reset()
        inst.initialize()          # a new run after reset
        inst.do_step(0.0, 4e-3)


@pytest.mark.parametrize("name", ["plant", "hinf"])
def test_fmi3_twin_after_terminate_refuses_changes_and_answers_getters(fmi3_fmus, name):
    """The same rule through the FMI 3.0 layer: each refusal is fmi3Error with the FMI 2.0
    layer's line, prefixed with the FMI 3.0 function called; getters and FMU state still work."""
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi3 import FMU3Slave
    md = read_model_description(str(fmi3_fmus[name]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(fmi3_fmus[name]))
    output, n_out, inp, n_in = ("q", 9, "delta", 9) if name == "plant" else ("e", 7, "q_r", 7)
    refused = [("fmi3DoStep", "fmi2DoStep", lambda fmu: fmu.doStep(4e-3, 4e-3)),
               ("fmi3SetFloat64", "fmi2SetReal", lambda fmu: fmu.setFloat64([vr[inp]], [0.0] * n_in)),
               ("fmi3EnterInitializationMode", "fmi2SetupExperiment", lambda fmu: fmu.enterInitializationMode()),
               ("fmi3Terminate", "fmi2Terminate", lambda fmu: fmu.terminate())]
    for fmi3_name, fmi2_name, call in refused:
        messages = []
        fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                        instanceName="t")
        fmu.instantiate(logMessage=lambda env, status, category, message: messages.append(message.decode()))
        try:
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            fmu.doStep(0.0, 4e-3)
            outputs = fmu.getFloat64([vr[output]], n_out)
            fmu.terminate()
            assert fmu.getFloat64([vr[output]], n_out) == outputs
            fmu.freeFMUState(fmu.getFMUState())
            assert messages == []
            with pytest.raises(FMICallException):
                call(fmu)
            assert messages == [f"{fmi3_name}: {fmi2_name}: illegal call sequence in state 'terminated'"]
        finally:
            fmu.freeInstance()
