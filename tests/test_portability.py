"""The FMUs outside our build: other masters run them standalone, the sources rebuild them,
and the binaries need nothing but libc and libm."""
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu

from other_masters import libcosim_execution

ALL = ["plant", "hinf", "winf", "mission"]
# Start values that make each FMU do something visible in one second.
START = {"plant": {"q0[6]": 2.0, "ground_contact": False}, "hinf": {"q[6]": 0.9, "q_r[4]": 1.0},
         "winf": {"q[6]": 0.9, "q_r[4]": 1.0}, "mission": {}}
WATCH = {"plant": "q[6]", "hinf": "Gamma[1]", "winf": "Gamma[1]", "mission": "q_r[4]"}


def binary(fmus, name):
    return Path(extract(str(fmus[name]))) / "binaries" / "linux64" / f"{name}.so"


@pytest.mark.parametrize("name", ALL)
def test_binary_needs_only_libc_and_libm(fmus, name):
    out = subprocess.run(["ldd", str(binary(fmus, name))], capture_output=True, text=True, check=True).stdout
    libs = {line.split()[0] for line in out.splitlines() if line.strip()}
    libs = {lib for lib in libs if not lib.startswith(("linux-vdso", "/lib64/ld-linux"))}
    assert libs <= {"libc.so.6", "libm.so.6"}, libs


@pytest.mark.parametrize("name", ALL)
def test_binary_needs_old_glibc_only_and_exports_only_fmi2(fmus, name):
    """GLIBC symbol versions up to 2.17 (2012): loads on any Linux of the last decade."""
    table = subprocess.run(["objdump", "-T", str(binary(fmus, name))], capture_output=True, text=True,
                           check=True).stdout
    versions = {tuple(int(x) for x in v.split(".")) for v in re.findall(r"GLIBC_([0-9.]+)", table)}
    assert versions and max(versions) <= (2, 17), sorted(versions)
    exported = subprocess.run(["nm", "-D", "--defined-only", str(binary(fmus, name))], capture_output=True,
                              text=True, check=True).stdout.split()
    symbols = [s for s in exported[2::3]]
    assert symbols and all(s.startswith("fmi2") for s in symbols), [s for s in symbols if not s.startswith("fmi2")]
    # Every FMU carries the whole FMI 2.0 API: the shared wrapper's Model Exchange functions are
    # in each binary, and refuse a co-simulation instance.
    assert sorted(symbols) == sorted(FMI2_FUNCTIONS), set(symbols) ^ set(FMI2_FUNCTIONS)


FMI2_FUNCTIONS = [f"fmi2{f}" for f in (
    "GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment "
    "EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger GetBoolean GetString "
    "SetReal SetInteger SetBoolean SetString GetFMUstate SetFMUstate FreeFMUstate SerializedFMUstateSize "
    "SerializeFMUstate DeSerializeFMUstate GetDirectionalDerivative "
    # co-simulation
    "SetRealInputDerivatives GetRealOutputDerivatives DoStep CancelStep GetStatus GetRealStatus "
    "GetIntegerStatus GetBooleanStatus GetStringStatus "
    # Model Exchange
    "EnterEventMode NewDiscreteStates EnterContinuousTimeMode CompletedIntegratorStep SetTime "
    "SetContinuousStates GetDerivatives GetEventIndicators GetContinuousStates GetNominalsOfContinuousStates").split()]


@pytest.mark.parametrize("name", ALL)
def test_simulates_standalone_in_fmpy(fmus, name):
    # the output interval is also fmpy's communication step: 1 ms divides the controllers' Ts
    result = simulate_fmu(str(fmus[name]), stop_time=1.0, output_interval=1e-3,
                          start_values=START[name], output=[WATCH[name]])
    y = result[WATCH[name]]
    assert np.all(np.isfinite(y)) and len(y) == 1001
    if name == "plant":
        assert y[-1] == pytest.approx(2.0 - 0.5 * 9.81, rel=1e-9)
    elif name == "mission":
        assert y[-1] == pytest.approx(1.0)          # the paper's first hold at z = 1
    else:
        assert y[0] > 6.0                            # lifting towards the reference


@pytest.mark.parametrize("name", ALL)
def test_simulates_standalone_in_libcosim(fmus, name):
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    md = read_model_description(str(fmus[name]))
    vr = {v.name: (v.valueReference, v.type) for v in md.modelVariables}
    ex = libcosim_execution()
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    index = ex.add_local_slave(CosimLocalSlave(str(fmus[name]), name))
    for var, value in START[name].items():
        ref, vtype = vr[var]
        if vtype == "Boolean":
            ex.boolean_initial_value(index, ref, bool(value))
        else:
            ex.real_initial_value(index, ref, float(value))
    assert ex.simulate_until(int(1e9))
    y = obs.last_real_values(index, [vr[WATCH[name]][0]])[0]
    reference = simulate_fmu(str(fmus[name]), stop_time=1.0, output_interval=1e-3, start_values=START[name],
                             output=[WATCH[name]])[WATCH[name]][-1]
    assert y == pytest.approx(reference, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("name", ["plant", "winf", "mission"])
def test_source_fmu_rebuilds_with_fmpy_and_gives_the_same_outputs(fmus, name, tmp_path):
    """Binaries removed, fmpy compiles sources/ with its own CMake project: same outputs."""
    from fmpy.build import build_platform_binary
    from fmpy.util import create_zip_archive
    unzipped = Path(extract(str(fmus[name]), str(tmp_path / name)))
    shutil.rmtree(unzipped / "binaries")
    build_platform_binary(unzipped)
    rebuilt = tmp_path / f"{name}-rebuilt.fmu"
    create_zip_archive(rebuilt, unzipped)
    original = simulate_fmu(str(fmus[name]), stop_time=1.0, output_interval=1e-3, start_values=START[name])
    again = simulate_fmu(str(rebuilt), stop_time=1.0, output_interval=1e-3, start_values=START[name])
    for column in original.dtype.names:
        assert np.allclose(again[column], original[column], rtol=1e-12, atol=1e-14), column


def test_rebuilt_binary_really_is_new(fmus, tmp_path):
    """Guard of the test above: the rebuild happened (the file is there and was compiled here)."""
    from fmpy.build import build_platform_binary
    unzipped = Path(extract(str(fmus["plant"]), str(tmp_path / "p")))
    shutil.rmtree(unzipped / "binaries")
    build_platform_binary(unzipped)
    assert (unzipped / "binaries" / "linux64" / "plant.so").stat().st_size > 10000
