"""Every bad input to the plant FMU: refused with fmi2Error (fmi2Discard where FMI 2.0 says
so), one log line naming the function, the variable and the value, and no crash."""
import ctypes
import math

import numpy as np
import pytest

from cosim.loop.fmu_instance import FmuInstance
from fmu_errors import DISCARD, ERROR, expect_refusal, raw


@pytest.fixture
def plant(fmus):
    with FmuInstance(fmus["plant"]) as instance:
        yield instance


@pytest.fixture
def running(plant):
    plant.initialize(q0=[0, 0, 0, 0, 0, 1.0, 0, 0, 0])
    return plant


def test_do_step_before_initialization(plant):
    expect_refusal(plant, lambda: plant.do_step(0.0, 1e-3), "fmi2DoStep", "illegal call sequence",
                   "instantiated")


def test_exit_initialization_without_entering(plant):
    expect_refusal(plant, lambda: plant._call("exitInitializationMode"), "fmi2ExitInitializationMode",
                   "illegal call sequence")


def test_setup_experiment_after_initialization(running):
    expect_refusal(running, lambda: running._call("setupExperiment", None, 0.0), "fmi2SetupExperiment",
                   "step complete")


def test_get_in_instantiated_state(plant):
    expect_refusal(plant, lambda: plant.get("q"), "fmi2GetReal", "illegal call sequence")


def test_error_state_then_only_reset_leads_on(running):
    expect_refusal(running, lambda: running.do_step(0.5, 1e-3), "fmi2DoStep")
    expect_refusal(running, lambda: running.do_step(0.0, 1e-3), "illegal call sequence", "error")
    running._call("reset")
    running.initialize()
    running.do_step(0.0, 1e-3)


def test_unknown_value_reference(running):
    expect_refusal(running, lambda: running._call("getReal", [99999]), "fmi2GetReal", "99999")
    running.slave.reset()
    expect_refusal(running, lambda: running._call("setReal", [99999], [1.0]), "fmi2SetReal", "99999")
    running.slave.reset()
    expect_refusal(running, lambda: running._call("setBoolean", [7], [True]), "fmi2SetBoolean", "7")


def test_wrong_array_length_is_refused_before_any_call(running):
    with pytest.raises(ValueError, match="Gamma: 7 values expected, got 3"):
        running.set(Gamma=[1.0, 2.0, 3.0])


def test_null_pointers(running):
    set_real = raw(running, "fmi2SetReal", argtypes=[ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p])
    before = len(running.messages)
    assert set_real(running.component, None, 1, None) == ERROR
    assert "fmi2SetReal: argument vr is NULL" in running.messages[before]
    running.slave.reset()
    get_state = raw(running, "fmi2GetFMUstate", argtypes=[ctypes.c_void_p, ctypes.c_void_p])
    assert get_state(running.component, None) == ERROR
    assert "fmi2GetFMUstate: argument FMUstate is NULL" in running.messages[-1]
    # a NULL instance is refused without a crash (there is nowhere to log)
    assert raw(running, "fmi2DoStep", argtypes=[ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
                                                 ctypes.c_int])(None, 0.0, 1e-3, 1) == ERROR


@pytest.mark.parametrize("name, value", [("Gamma[2]", math.nan), ("delta[6]", math.inf), ("q0[4]", -math.inf)])
def test_non_finite_inputs_and_parameters(plant, name, value):
    plant.setup()
    line = expect_refusal(plant, lambda: plant.set(**{name.split("[")[0]: _with(plant, name, value)}),
                          "fmi2SetReal", name, "not a finite number")
    assert ("nan" in line) or ("inf" in line)


def _with(instance, name, value):
    base = name.split("[")[0]
    values = np.zeros(len(instance.names(base)))
    values[int(name.split("[")[1][:-1]) - 1] = value
    return values


@pytest.mark.parametrize("name, value", [("m_q", 0.0), ("I_q[2]", -0.01), ("m_l[3]", -1.0),
                                         ("I_l[1]", 0.0), ("h_int", 0.0), ("h_int", -1e-3)])
def test_non_positive_masses_inertias_and_step(plant, name, value):
    vr = plant.variable(name).valueReference
    line = expect_refusal(plant, lambda: plant._call("setReal", [vr], [value]), "fmi2SetReal", name,
                          "must be positive")
    assert f"= {value:g}" in line


def test_negative_ground_stiffness(plant):
    vr = plant.variable("k_ground").valueReference
    expect_refusal(plant, lambda: plant._call("setReal", [vr], [-5.0]), "fmi2SetReal", "k_ground = -5",
                   "below its minimum")


def test_refused_set_changes_nothing(plant):
    """A call with one bad value among good ones stores none of them."""
    plant.setup()
    vrs = [plant.variable(n).valueReference for n in ("Gamma[1]", "Gamma[2]")]
    expect_refusal(plant, lambda: plant._call("setReal", vrs, [5.0, math.nan]), "Gamma[2]")
    assert plant.get("Gamma")[0] == 0.0


def test_fixed_parameter_after_initialization(running):
    vr = running.variable("m_q").valueReference
    expect_refusal(running, lambda: running._call("setReal", [vr], [3.0]), "fmi2SetReal", "m_q = 3",
                   "fixed parameter")


def test_output_cannot_be_set(running):
    vr = running.variable("q[1]").valueReference
    expect_refusal(running, lambda: running._call("setReal", [vr], [0.1]), "fmi2SetReal", "q[1] = 0.1",
                   "is an output")


def test_step_from_the_wrong_time(running):
    expect_refusal(running, lambda: running.do_step(0.5, 1e-3), "fmi2DoStep",
                   "currentCommunicationPoint = 0.5")


def test_non_positive_step(running):
    expect_refusal(running, lambda: running.do_step(0.0, 0.0), "fmi2DoStep", "communicationStepSize = 0")


def test_state_becoming_non_finite_is_discarded_and_the_last_state_kept(running):
    running.set(Gamma=[1e300, 0, 0, 0, 0, 0, 0])
    line = expect_refusal(running, lambda: running.do_step(0.0, 5e-3), "fmi2DoStep", "state", "discarded",
                          status=DISCARD)
    assert "t = 0.001" in line
    assert running.slave.getRealStatus(2) == 0.0          # fmi2LastSuccessfulTime
    assert np.all(np.isfinite(running.get("q")))
    assert running.get("q")[5] == 1.0
    running.terminate()                                  # allowed after a discarded step


def test_bad_serialized_state_is_refused(running):
    state = running.slave.getFMUstate()
    data = bytearray(running.slave.serializeFMUstate(state))
    running.slave.freeFMUstate(state)
    data[0] ^= 0xFF
    expect_refusal(running, lambda: running._call("deSerializeFMUstate", bytes(data)),
                   "fmi2DeSerializeFMUstate", "bad magic")
    running.slave.reset()
    expect_refusal(running, lambda: running._call("deSerializeFMUstate", bytes(data[:40])),
                   "fmi2DeSerializeFMUstate", "shorter than its header")


def test_instantiate_with_wrong_guid_returns_null(fmus):
    """A GUID that differs from the FMU's own in its last hex digit only is refused (NULL) with
    one log line naming the cause and the right GUID, while the right GUID on the same unpacked
    FMU instantiates: the GUID alone makes the difference. (The refused instance uses a live
    instance's callbacks, so its log line is routed to that instance.)"""
    import shutil
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave
    unzip_dir = extract(str(fmus["plant"]))
    try:
        with FmuInstance(fmus["plant"], unzip_dir=unzip_dir) as plant:
            assert plant.component is not None
            right = plant.slave.guid
            wrong = right[:-2] + ("1" if right[-2] == "0" else "0") + right[-1]
            other = FMU2Slave(guid=wrong, unzipDirectory=unzip_dir, modelIdentifier="plant", instanceName="wrong")
            before = len(plant.messages)
            with pytest.raises(Exception, match="Failed to instantiate"):
                other.instantiate(callbacks=plant._callbacks)
            assert other.component is None
            new = plant.messages[before:]
            assert len(new) == 1 and "fmi2Instantiate: fmuGUID does not match" in new[0] and right in new[0], new
    finally:
        shutil.rmtree(unzip_dir, ignore_errors=True)


def test_h_int_below_its_minimum_is_refused(plant):
    vr = plant.variable("h_int").valueReference
    expect_refusal(plant, lambda: plant._call("setReal", [vr], [1e-15]), "fmi2SetReal", "h_int = 1e-15",
                   "below its minimum 1e-06")


def test_model_description_carries_the_h_int_minimum(plant):
    assert float(plant.variable("h_int").min) == 1e-6


STEP_TOO_LONG = """
import sys
sys.path[:0] = {paths!r}
from cosim.loop.fmu_instance import FmuInstance, FmuError
with FmuInstance({fmu!r}) as plant:
    plant.initialize(h_int=1e-6)
    try:
        plant.do_step(0.0, 20.0)
        print("accepted")
    except FmuError as e:
        print(e.status, e.messages[-1])
"""


def test_step_needing_too_many_rk4_steps_is_refused(fmus):
    """20 s at h_int = 1 us is 2e7 RK4 steps (minutes of CPU): refused at once, with the numbers.
    In a child process with a timeout, so the unbounded loop it replaces shows as a failure."""
    import subprocess
    import sys
    from pathlib import Path
    paths = [str(Path(__file__).resolve().parents[1])]
    proc = subprocess.run([sys.executable, "-c", STEP_TOO_LONG.format(paths=paths, fmu=str(fmus["plant"]))],
                          capture_output=True, text=True, timeout=30)
    assert proc.stdout.startswith("3 fmi2DoStep: communicationStepSize = 20 needs 20000000 RK4 steps"), proc.stdout
    assert "h_int = 1e-06" in proc.stdout and "more than the 100000 one call may take" in proc.stdout
