"""The mission FMU plays the same reference polynomial and disturbances as the Python side."""
from pathlib import Path
import sys

import numpy as np
import pytest
from fmpy import extract

from cosim import scenario
from cosim.loop.fmu_instance import FmuError, FmuInstance
from cosim.mission import Mission


def test_mission_fmu_agrees_with_the_python_side_to_round_off(fmus):
    mission = Mission(scenario.load("paper"))
    times = np.arange(0, 120000 + 1, 7) * 1e-3          # every 7 ms: all kinds of pieces and breaks
    expected = mission.sample(times)
    got = [np.zeros((len(times), 7)) for _ in range(3)]
    delta = np.zeros((len(times), 9))
    with FmuInstance(fmus["mission"]) as m:
        m.initialize()
        out = m.port("q_r", "qd_r", "qdd_r", "delta")
        for k, t in enumerate(times):
            if k:
                m.do_step(times[k - 1], t - times[k - 1])
            v = out.get()
            got[0][k], got[1][k], got[2][k], delta[k] = v[:7], v[7:14], v[14:21], v[21:]
    for g, e in zip(got, expected):
        assert np.max(np.abs(g - e)) < 1e-12 * max(1.0, np.max(np.abs(e)))
    assert np.array_equal(delta, np.array([mission.disturbance(t) for t in times]))
    assert np.abs(expected[1]).max() > 0.1            # a moving reference, not a trivial one


def broken_copy(fmus, tmp_path, edit):
    folder = Path(extract(str(fmus["mission"]), str(tmp_path / "m")))
    table = folder / "resources" / "mission_table.txt"
    edit(table)
    return folder


def instantiate(fmus, folder):
    with pytest.raises(FmuError) as info:
        FmuInstance(fmus["mission"], unzip_dir=str(folder))
    return info.value


def test_missing_table_is_refused_at_instantiation(fmus, tmp_path):
    folder = broken_copy(fmus, tmp_path, lambda table: table.unlink())
    error = instantiate(fmus, folder)
    assert "fmi2Instantiate" in error.messages[-1] and "missing from resources/" in error.messages[-1]
    assert "mission_table.txt" in error.messages[-1]


def test_non_increasing_time_is_refused_at_instantiation(fmus, tmp_path):
    def swap_two_breaks(table):
        lines = table.read_text().splitlines()
        lines[5], lines[6] = lines[6], lines[5]     # breaks start on line 3
        table.write_text("\n".join(lines) + "\n")
    error = instantiate(fmus, broken_copy(fmus, tmp_path, swap_two_breaks))
    assert "time is not increasing at break 3" in error.messages[-1]


def test_truncated_table_is_refused(fmus, tmp_path):
    def truncate(table):
        table.write_text(table.read_text()[:5000])
    error = instantiate(fmus, broken_copy(fmus, tmp_path, truncate))
    assert "is truncated" in error.messages[-1]


def test_mission_fmu_for_another_scenario(tmp_path, capsys):
    from cosim.cli import main
    toml = tmp_path / "short.toml"
    toml.write_text((scenario.BUILT_IN / "paper.toml").read_text().replace("stop_time = 120.0", "stop_time = 50.0"))
    assert main(["export-mission", str(toml), "--out", str(tmp_path / "short.fmu")]) == 0
    with FmuInstance(tmp_path / "short.fmu") as m:
        m.initialize()
        m.do_step(0.0, 45.0)
        assert m.get("q_r")[1] == pytest.approx(2.5)   # on the target at (2.5, 2.7, 1)


@pytest.mark.parametrize("uri", ["file:///tmp/resources%4", "file:///tmp/resources%", "file:///tmp/%zz/resources",
                                 "file:///tmp/%4g/resources", "file:///tmp/%00/resources"])
def test_malformed_percent_escape_in_the_resource_uri_is_refused(fmus, uri):
    """A '%' not followed by two hex digits (or encoding NUL): refused, nothing read past the string."""
    import ctypes
    from fmu_errors import raw
    with FmuInstance(fmus["mission"]) as m:
        instantiate = raw(m, "fmi2Instantiate", restype=ctypes.c_void_p,
                          argtypes=[ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_void_p,
                                    ctypes.c_int, ctypes.c_int])
        before = len(m.messages)
        assert instantiate(b"bad-uri", 1, m.model_description.guid.encode(), uri.encode(),
                           ctypes.byref(m._callbacks), 0, 0) is None
        assert len(m.messages) == before + 1
        assert "is not a file URI" in m.messages[-1] and uri in m.messages[-1]


def test_percent_escapes_in_the_resource_uri_are_decoded(fmus, tmp_path):
    """A folder whose name needs escapes (space, '%', non-ASCII) still loads its table."""
    folder = tmp_path / "a b%c-é"
    extract(str(fmus["mission"]), str(folder))
    assert "%25" in (folder / "resources").as_uri() and "%20" in (folder / "resources").as_uri()
    with FmuInstance(fmus["mission"], unzip_dir=str(folder)) as m:
        m.initialize()
        assert m.get("q_r")[3] == pytest.approx(Mission(scenario.load("paper")).sample([0.0])[0][0][3])


@pytest.mark.parametrize("form", ["file://localhost{}", "file:{}", "file://{}", "FILE:{}", "File://{}",
                                  "FILE://LocalHost{}"])
def test_every_file_uri_form_of_the_resources_loads_the_table(fmus, tmp_path, form):
    """file://localhost/a/b, file:/a/b and file:///a/b name the same folder (RFC 8089), the scheme
    and host in any case (RFC 3986): an importer may pass any of them, and the table must be
    found from any working folder (the path keeps its own case: Unpacked is not unpacked)."""
    import ctypes
    import os
    from fmu_errors import raw
    folder = tmp_path / "Unpacked"
    extract(str(fmus["mission"]), str(folder))
    uri = form.format((folder / "resources").as_posix())
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    cwd = os.getcwd()
    os.chdir(elsewhere)    # a path that lost its leading slash would be looked up here
    try:
        with FmuInstance(fmus["mission"], unzip_dir=str(folder)) as m:
            instantiate = raw(m, "fmi2Instantiate", restype=ctypes.c_void_p,
                              argtypes=[ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                                        ctypes.c_void_p, ctypes.c_int, ctypes.c_int])
            free = raw(m, "fmi2FreeInstance", restype=None, argtypes=[ctypes.c_void_p])
            component = instantiate(b"uri-form", 1, m.model_description.guid.encode(), uri.encode(),
                                    ctypes.byref(m._callbacks), 0, 0)
            assert component is not None, f"{uri}: {m.messages[-1:]}"
            free(component)
    finally:
        os.chdir(cwd)


@pytest.mark.parametrize("h", [1e300, 1e11, sys.float_info.max])
def test_a_step_beyond_the_time_the_fmu_steps_to_is_refused_with_its_reason(fmus, h):
    """A step to 1e300 s would leave an instance no later step can move (as DBL_MAX would)."""
    from fmu_errors import expect_refusal
    with FmuInstance(fmus["mission"]) as m:
        m.initialize()
        expect_refusal(m, lambda: m.do_step(0.0, h), "fmi2DoStep", f"communicationStepSize = {h:g}")


def test_a_step_whose_end_would_pass_the_bound_from_a_late_start_is_refused(fmus):
    from fmu_errors import expect_refusal
    with FmuInstance(fmus["mission"]) as m:
        m.initialize(start_time=9e9)
        expect_refusal(m, lambda: m.do_step(9e9, 2e9), "fmi2DoStep", "ends at t = 11000000000,", "beyond the 1e+10 s")


def test_a_step_to_the_bound_is_taken_and_the_mission_holds_its_end(fmus):
    with FmuInstance(fmus["mission"]) as m:
        m.initialize()
        assert m.do_step(0.0, 1e10) == 0
        end = Mission(scenario.load("paper")).sample([scenario.load("paper").stop_time])[0][0]
        assert np.allclose(m.get("q_r"), end, atol=1e-9)
