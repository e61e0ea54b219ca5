"""The native master (the loop in C, cosim/loop/native.py) against the fmpy master, its
reference: the same record, bit for bit, on every kind of run the suite flies (the shipped
scenarios, the tests' own, both link modes, a faulty link, every way a run ends), and a clear
word where it does not fly a run."""
import ctypes
import tomllib

import numpy as np
import pytest

from cosim import scenario
from cosim.columns import ERROR
from cosim.laws.registry import NAMES
from cosim.loop.master import MasterUnavailable
from cosim.run import run_scenario
from scenarios import CLIMB, HOVER, make


def shipped(name, **changes):
    table = tomllib.loads(scenario.resolve(name).read_text())
    for key, value in changes.items():
        section, _, field = key.rpartition(".")
        (table.setdefault(section, {}) if section else table)[field] = value
    return scenario.parse(table, name)


def fly_both(s, controller, fmus, **options):
    """(fmpy master's result, native master's result), each checked to be flown by that master."""
    reference, _ = run_scenario(s, controller, fmus, master="fmpy", **options)
    native, _ = run_scenario(s, controller, fmus, master="native", **options)
    assert (reference.master, native.master, native.master_reason) == ("fmpy", "native", "")
    return reference, native


def assert_same_flight(reference, native):
    """Everything a run's folder is made of, equal: exact, NaN where NaN."""
    assert reference.data.shape == native.data.shape
    assert np.array_equal(reference.data, native.data, equal_nan=True)
    assert reference.indexes == native.indexes
    assert reference.link == native.link
    assert (reference.diverged, reference.divergence, reference.stop_time, reference.delay, reference.keep_every) == \
        (native.diverged, native.divergence, native.stop_time, native.delay, native.keep_every)


@pytest.mark.parametrize("name", ["paper", "pillar"])
@pytest.mark.parametrize("controller", NAMES)
def test_every_shipped_mission_flies_the_same_record_on_both_masters(fmus, name, controller):
    reference, native = fly_both(shipped(name), controller, fmus)
    assert len(native.data) > 2500          # more than one of the record's blocks
    assert_same_flight(reference, native)


DISTURBED = dict(HOVER, disturbance=[{"start": 0.1, "end": 0.5, "z": 1.0, "theta": 0.01}])
CASES = {
    "hover": make(HOVER),
    "climb": make(CLIMB),
    "disturbance inside a period": make(dict(DISTURBED, disturbance=[{"start": 0.1013, "end": 0.4977, "z": 1.0}])),
    "free-running": make(DISTURBED, **{"link.mode": "free-running", "link.baud": 921600}),
    "free-running, delays of several samples": make(DISTURBED, **{"link.mode": "free-running", "link.baud": 460800,
                                                                  "link.compute_time": 0.009}),
    "stop time off the sampling grid": make(DISTURBED, stop_time=0.998),
    "bit errors": make(DISTURBED, **{"link.bit_error_rate": 2e-4, "link.seed": 3}),
    "bit errors, free-running": make(DISTURBED, **{"link.bit_error_rate": 2e-4, "link.drop_rate": 0.05,
                                                   "link.mode": "free-running", "link.baud": 921600}),
    "link lost": make(DISTURBED, **{"link.drop_rate": 1.0}),
    "tilt beyond the limit": make(dict(HOVER, disturbance=[{"start": 0.2, "phi": 40.0}])),
    "the controller refuses an overflowed measurement": make(dict(HOVER, disturbance=[{"start": 0.2, "z": -1e6}])),
    "sensor noise, bias, walk and resolution": make(dict(DISTURBED, sensor={
        "q_noise": 1e-3, "qd_noise": 0.01, "q_bias": 1e-3, "qd_random_walk": 0.01, "q_resolution": 1e-4, "seed": 5})),
}


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("controller", NAMES)
def test_the_tests_own_runs_fly_the_same_record_on_both_masters(fmus, case, controller):
    reference, native = fly_both(CASES[case], controller, fmus)
    assert_same_flight(reference, native)


def test_the_cases_reach_the_ends_they_are_named_for(fmus):
    """The divergence cases above do diverge, each for its own reason, so the equality holds
    on the paths the C takes to stop (a check, a lost link, an FMU's refusal)."""
    ends = {case: fly_both(CASES[case], "winf", fmus)[1] for case in
            ("link lost", "tilt beyond the limit", "the controller refuses an overflowed measurement", "bit errors")}
    assert "link lost" in ends["link lost"].divergence
    assert "exceeds 1.2 rad" in ends["tilt beyond the limit"].divergence
    assert "winf: fmi2SetReal returned ERROR" in ends["the controller refuses an overflowed measurement"].divergence
    assert not ends["bit errors"].diverged and ends["bit errors"].link["uplink"]["rejected"] > 0


def test_a_streamed_run_writes_the_same_file(fmus, tmp_path):
    s = shipped("paper", stop_time=12.0)
    run_scenario(s, "hinf", fmus, master="fmpy", series_path=tmp_path / "fmpy.csv")
    run_scenario(s, "hinf", fmus, master="native", series_path=tmp_path / "native.csv")
    assert (tmp_path / "fmpy.csv").read_bytes() == (tmp_path / "native.csv").read_bytes()


def test_a_controller_fmu_of_ones_own_with_every_variable_flies_natively(fmus):
    s = make(DISTURBED)
    reference, native = fly_both(s, str(fmus["winf"]), fmus)
    assert_same_flight(reference, native)


def test_a_controller_fmu_lacking_optional_variables_flies_natively_through_its_ports(fmus, pd_fmu):
    """Another exporter's FMU (pythonfmu) without qdd_r and e: the C calls back for its exchange,
    where its ports supply what it lacks, and the record is the fmpy master's."""
    reference, native = fly_both(make(DISTURBED), str(pd_fmu), fmus)
    assert_same_flight(reference, native)
    assert np.abs(native.data[:, ERROR]).max() > 1e-3   # e, which the FMU lacks, is filled in


def test_a_board_is_left_to_the_fmpy_master_and_native_refuses_it_before_anything_is_written(tmp_path):
    from cosim.api import fly
    from cosim.api.errors import UsageError
    with pytest.raises(UsageError, match="--master native: a board's exchange"):
        fly("paper", "winf", tmp_path / "out", target="qemu", master="native")
    assert not (tmp_path / "out").exists()


def test_a_profiled_run_is_left_to_the_fmpy_master_and_auto_flies_natively(fmus):
    assert run_scenario(make(HOVER), "winf", fmus)[0].master == "native"
    profiled, _ = run_scenario(make(HOVER), "winf", fmus, profile=True)
    assert profiled.master == "fmpy" and "profiled" in profiled.master_reason and profiled.fmu_time > 0
    with pytest.raises(MasterUnavailable, match="profiled"):
        run_scenario(make(HOVER), "winf", fmus, profile=True, master="native")
    with pytest.raises(MasterUnavailable, match="expected one of auto, native, fmpy"):
        run_scenario(make(HOVER), "winf", fmus, master="c")


def _swapped(fields, a, b):
    i, j = [n for n, _ in fields].index(a), [n for n, _ in fields].index(b)
    fields[i], fields[j] = fields[j], fields[i]
    return fields


def _retyped(fields, name, ctype):
    return [(n, ctype if n == name else t) for n, t in fields]


_I64, _DBL = ctypes.c_int64, ctypes.c_double
MIRROR_SLIPS = {
    "a field on one side only": lambda f: f[:8] + [("extra", _I64)] + f[8:],
    "two fields of one type and size swapped": lambda f: _swapped(f, "n_delta", "n_ctrl_in"),
    "a double read as an int64": lambda f: _retyped(f, "Ts", _I64),
    "an int64 read as a double": lambda f: _retyped(f, "n_samples", _DBL),
    "a pointer read as an int64": lambda f: _retyped(f, "noise", _I64),
    "a field renamed": lambda f: [("max_roll" if n == "max_tilt" else n, t) for n, t in f],
    "an array of doubles read as int64s": lambda f: _retyped(f, "applied", _I64 * 7),
    "an array of int64s read as doubles": lambda f: _retyped(f, "in_flight_arrival", _DBL * 64),
    "a 2-d array of doubles read as int64s": lambda f: _retyped(f, "in_flight_gamma", (_I64 * 7) * 64),
}


@pytest.mark.parametrize("slip", list(MIRROR_SLIPS))
def test_the_python_mirror_of_the_flight_struct_is_checked_against_the_c(monkeypatch, slip):
    """Each slip keeps the field count (but the first) and, but for the rename, every offset and
    size: only names and kinds read from the C catch them."""
    from cosim.loop import native
    lib = native.library()
    native._check_layout(lib)           # as loaded
    changed = type("Changed", (native.ctypes.Structure,), {"_fields_": MIRROR_SLIPS[slip](list(native._Flight._fields_))})
    monkeypatch.setattr(native, "_Flight", changed)
    with pytest.raises(RuntimeError, match="does not match native_loop.h"):
        native._check_layout(lib)


def test_an_instance_wrapped_in_python_is_left_to_the_fmpy_master(fmus):
    """A wrapper whose calls the C would bypass (a test's spy) flies on the master that calls it."""
    from cosim.loop.link import SerialLink
    from cosim.loop.master import run_loop
    from cosim.mission import Mission
    from cosim.run import initialized_instances

    class Wrapped:
        def __init__(self, instance):
            self._instance = instance

        def __getattr__(self, name):
            return getattr(self._instance, name)
    s = make(HOVER)
    with initialized_instances(s, "winf", fmus) as (plant, ctrl):
        result = run_loop(Wrapped(plant), ctrl, Mission(s), s.Ts, s.stop_time, link=SerialLink(s.link))
    assert result.master == "fmpy" and "wrapped in Python" in result.master_reason and not result.diverged


def test_a_delay_longer_than_the_native_loop_holds_is_left_to_the_fmpy_master(fmus):
    """Free-running with 0.3 s of computation keeps about 75 commands on the wire at Ts = 4 ms:
    more than the native loop's 64, so auto flies it on the fmpy master and says why."""
    s = make(dict(HOVER, stop_time=0.5), **{"link.mode": "free-running", "link.baud": 921600,
                                            "link.compute_time": 0.3})
    result, _ = run_scenario(s, "winf", fmus)
    assert result.master == "fmpy" and "more than 64 commands on the wire" in result.master_reason
    assert len(result.data) == 126 and result.delay > 0.3
    with pytest.raises(MasterUnavailable, match="more than 64 commands"):
        run_scenario(s, "winf", fmus, master="native")


def test_native_refuses_a_too_long_delay_before_anything_is_written(tmp_path):
    from cosim.api import fly
    from cosim.api.errors import UsageError
    s = make(dict(HOVER, stop_time=0.5), **{"link.mode": "free-running", "link.baud": 921600,
                                            "link.compute_time": 0.3})
    with pytest.raises(UsageError, match="--master native: a free-running delay of 0.301 s keeps more than 64"):
        fly(s, "winf", tmp_path / "out", master="native")
    assert not (tmp_path / "out").exists()
