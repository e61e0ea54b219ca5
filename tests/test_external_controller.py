"""A user's own controller FMU flown in the loop: the interface check, the flight, bad FMUs.

The user's FMU is tests/fixtures/pd_controller.py built with pythonfmu (another tool's FMU,
which embeds the Python interpreter it is loaded into)."""
from pathlib import Path

import numpy as np
import pytest

from cosim import scenario
from cosim.cli import main
from cosim.columns import ERROR, MEASURED, REF, REF_ACC
from cosim.laws.external import ControllerInterfaceError, check
from cosim.results.indexes import tracking_error, tracking_errors
from cosim.run import run_scenario
from model_description_edits import remove, renamed, rewrite, set_attribute, variables

pythonfmu = pytest.importorskip("pythonfmu", reason="the test extra (pip install -e '.[test]') has pythonfmu")
FIXTURES = Path(__file__).resolve().parent / "fixtures"


def _law_module():
    """The fixture's source under another module name: the FMU imports its own copy as
    pd_controller, from its resources/, and must not find this one in sys.modules instead."""
    import importlib.util
    found = importlib.util.spec_from_file_location("pd_controller_law", FIXTURES / "pd_controller.py")
    module = importlib.util.module_from_spec(found)
    found.loader.exec_module(module)
    return module


pd = _law_module()

STEP = """\
name = "step"
stop_time = 3.0
[start]
q = [0.0, 0.0, 0.0, 0.5, 2.7, 1.0, 0.0, 0.0, 0.0]
[planner]
kind = "straight"
[[segment]]
kind = "hold"
start = 0.0
end = 1.0
target = [0.5, 2.7, 1.0]
[[segment]]
kind = "move"
start = 1.0
end = 2.0
target = [0.7, 2.7, 1.1]
[[segment]]
kind = "hold"
start = 2.0
end = 3.0
"""


@pytest.fixture(scope="session")
def step_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenario") / "step.toml"
    path.write_text(STEP)
    return path


@pytest.fixture(scope="session")
def pd_flight(pd_fmu, step_file, fmus):
    s = scenario.load(str(step_file))
    return s, *run_scenario(s, str(pd_fmu), fmus)


def test_the_hover_constants_of_the_fixture_are_the_model_hover():
    from cosim.analysis.equilibrium import hover_equilibrium
    from cosim.parameters import parameter_values
    p = parameter_values("default")
    assert np.allclose(pd.HOVER_GAMMA, hover_equilibrium()[1], rtol=1e-12, atol=1e-15)
    assert pd.M_TOTAL == pytest.approx(p["m_q"][0] + sum(p["m_l"]), rel=1e-12)
    assert (pd.L, pd.ALPHA_T) == pytest.approx((p["l"][0], p["alpha_T"][0]), rel=1e-9)


def test_the_check_accepts_it_and_records_its_optional_variables(pd_fmu):
    c = check(pd_fmu)
    assert c == c.name == Path(pd_fmu).name == "PdController.fmu"   # never a law's name
    assert c.path == Path(pd_fmu) and "PdController.fmu" in c.label
    assert c.optional == {"qd_r"}            # no qdd_r, no e
    assert c.declares_Ts
    assert [c.has(b) for b in ("q", "qd", "q_r", "qd_r", "qdd_r", "Gamma", "e")] == [True] * 4 + [False, True, False]


def test_a_checked_fmu_survives_pickling_and_copying(pd_fmu):
    import copy
    import pickle
    c = check(pd_fmu)
    for twin in (pickle.loads(pickle.dumps(c)), copy.deepcopy(c)):
        assert (twin, twin.path, twin.optional, twin.declares_Ts, twin.label) == \
            (c, c.path, c.optional, c.declares_Ts, c.label)


def test_our_own_law_passes_the_check_with_every_optional_variable(fmus):
    c = check(fmus["winf"])
    assert c.optional == {"qd_r", "qdd_r", "e"} and c.declares_Ts


def test_the_pythonfmu_fmu_runs_here_and_its_gamma_follows_the_inputs_it_was_just_given(pd_fmu):
    """Direct feedthrough: Gamma read after a set, before any fmi2DoStep, is the law of those inputs."""
    from cosim.loop.external_instance import ExternalControllerInstance
    rng = np.random.default_rng(3)
    with ExternalControllerInstance(check(pd_fmu)) as ctrl:
        ctrl.initialize(Ts=0.004)
        inputs, gamma = ctrl.port("q", "qd", "q_r", "qd_r", "qdd_r"), ctrl.port("Gamma", "e")
        for _ in range(3):
            x = rng.normal(scale=0.1, size=39)
            inputs.set(x)
            q, qd, q_r, qd_r = x[0:9], x[9:18], x[18:25], x[25:32]
            out = gamma.get().copy()
            assert out[:7].tolist() == pd.pd_law(q.tolist(), qd.tolist(), q_r.tolist(), qd_r.tolist())
            assert np.array_equal(out[7:], tracking_error(q.copy(), q_r))   # e, which the FMU lacks
            assert np.array_equal(inputs.get(), x)    # qdd_r as last set, the rest from the FMU
        ctrl.do_step(0.0, 0.004)


def test_ts_reaches_the_fmu(pd_fmu, step_file):
    """The fixture refuses a step other than its Ts (start 0.01 s): a run's Ts = 4 ms is set."""
    from cosim.loop.external_instance import ExternalControllerInstance
    from cosim.loop.fmu_instance import FmuError
    from cosim.run import controller_start_values
    c = check(pd_fmu)
    assert controller_start_values(scenario.load(str(step_file)), c) == {"Ts": 0.004}
    with ExternalControllerInstance(c) as ctrl:
        ctrl.initialize()
        with pytest.raises(FmuError, match="fmi2DoStep"):
            ctrl.do_step(0.0, 0.004)


def test_a_short_run_with_it_completes_and_tracks(pd_flight):
    """Bounds: without qdd_r the PD is a critically damped loop of natural frequency w driven
    by the reference acceleration it does not feed forward; its impulse response t e^(-w t) is
    positive with integral 1/w^2, so |e| <= max|qdd_r| / w^2. The attitude loop's lag (15 rad/s
    against 2 and 3 rad/s) adds a little: 1.5 times that. The move is in x and z and the arm
    swings in the body's x-z plane, so y and yaw see round-off only (1e-6). The arm's reference
    is constant; the body's acceleration (under 2 m/s^2 with the tilt's share of g) reacting on
    the 0.2 kg arm at about 0.2 m is under 0.04 N m, over the joints' 0.5 N m/rad: 0.08 rad,
    bounded here by 0.1 rad."""
    s, result, mission = pd_flight
    assert not result.diverged and not result.failure, result.divergence
    data = result.data
    assert len(data) == round(s.stop_time / s.Ts) + 1
    assert np.allclose(data[:, 0], np.arange(len(data)) * s.Ts)
    assert not np.isnan(data).any()
    e, qdd_r = np.abs(tracking_errors(data)).max(axis=0), np.abs(data[:, REF_ACC]).max(axis=0)
    assert e[1] <= 1.5 * qdd_r[1] / pd.W_XY ** 2 and e[3] <= 1.5 * qdd_r[3] / pd.W_Z ** 2
    assert max(e[0], e[2]) < 1e-6
    assert e[4:].max() < 0.1
    assert e[1] > 0.01     # it did have to fly the step: a bound that cannot pass by standing still


def test_the_error_series_of_an_fmu_without_e_is_the_loops_formula(pd_flight):
    _, result, _ = pd_flight
    d = result.data
    assert np.array_equal(d[:, ERROR], tracking_error(d[:, MEASURED][:, :9].copy(), d[:, REF]))
    assert np.allclose(d[:, ERROR], tracking_errors(d), atol=1e-6)    # float32 on the link


def test_our_law_flown_as_an_external_fmu_flies_as_the_built_in_one(fmus, tmp_path):
    """With every variable present, and with e hidden (computed in Python instead)."""
    from scenarios import HOVER, make
    s = make(HOVER, stop_time=0.5)
    built_in, _ = run_scenario(s, "winf", fmus)
    as_external, _ = run_scenario(s, str(fmus["winf"]), fmus)
    assert np.array_equal(built_in.data, as_external.data)
    no_e = rewrite(fmus["winf"], tmp_path / "winf_no_e.fmu", renamed("e", "err"))
    assert check(no_e).optional == {"qd_r", "qdd_r"}
    without_e, _ = run_scenario(s, str(no_e), fmus)
    assert np.array_equal(np.delete(built_in.data, np.r_[ERROR], axis=1),
                          np.delete(without_e.data, np.r_[ERROR], axis=1))
    assert np.allclose(without_e.data[:, ERROR], built_in.data[:, ERROR], rtol=0, atol=1e-15)


BAD = {   # how the FMU is spoiled -> the variable the error must name, and what it says
    "q9_removed": (lambda root: remove(root, "q[9]"), "q", "q: size: found 8 elements expected 9 (q[9] missing)"),
    "gamma_local": (lambda root: set_attribute(root, "Gamma", "causality", "local"), "Gamma",
                    "Gamma: causality local expected output"),
    "q_r_six": (lambda root: remove(root, "q_r[7]"), "q_r", "q_r: size: found 6 elements expected 7"),
    "qd_unit": (lambda root: set_attribute(root, "qd", "unit", "m", on_type=True), "qd", "unit m expected rad/s"),
    "ts_input": (lambda root: (set_attribute(root, "Ts", "causality", "input"),
                               set_attribute(root, "Ts", "variability", "continuous")), "Ts",
                 "Ts: causality input expected parameter"),
}


@pytest.fixture(scope="session")
def bad_fmus(pd_fmu, tmp_path_factory):
    folder = tmp_path_factory.mktemp("bad")
    return {key: rewrite(pd_fmu, folder / f"{key}.fmu", edit) for key, (edit, _, _) in BAD.items()}


def _named(line):
    """The variables a problem line names (before its first ': ')."""
    return [n.split("[")[0] for n in line.split(": ", 1)[0].split(", ")]


@pytest.mark.parametrize("key", BAD)
def test_a_bad_fmu_is_refused_naming_exactly_that_variable(bad_fmus, key):
    _, variable, message = BAD[key]
    with pytest.raises(ControllerInterfaceError) as e:
        check(bad_fmus[key])
    problems = str(e.value).splitlines()[1:]
    assert problems and all(_named(line) == [variable] * len(_named(line)) for line in problems), problems
    assert any(message in line for line in problems), problems


def test_every_problem_is_named_one_per_line(pd_fmu, tmp_path):
    def edit(root):
        remove(root, "q[9]")
        set_attribute(root, "Gamma", "causality", "local")
        set_attribute(root, "qd", "unit", "rad/s", on_type=True)   # right for qd[1..3], wrong for qd[4..6]
    with pytest.raises(ControllerInterfaceError) as e:
        check(rewrite(pd_fmu, tmp_path / "worse.fmu", edit))
    assert str(e.value).splitlines()[1:] == [
        "q: size: found 8 elements expected 9 (q[9] missing)",
        "qd[4], qd[5], qd[6]: unit rad/s expected m/s",
        "Gamma: causality local expected output"]


def test_a_model_description_fmpy_cannot_read_is_refused_with_its_reason(pd_fmu, tmp_path):
    """An input may not be fixed (FMI 2.0, 2.2.7): fmpy refuses to read it, and says which."""
    bad = rewrite(pd_fmu, tmp_path / "fixed_input.fmu", lambda root: set_attribute(root, "Ts", "causality", "input"))
    with pytest.raises(ControllerInterfaceError) as e:
        check(bad)
    assert 'modelDescription.xml: Variable "Ts"' in str(e.value) and 'causality="input"' in str(e.value)


def test_what_fits_but_fmpy_would_not_instantiate_is_refused_too(pd_fmu, tmp_path):
    """Our units, but not defined in <UnitDefinitions>: fmpy's validation (which FmuInstance
    runs) refuses it, so the check does, before anything flies."""
    from cosim.fmubuild.model_parameters import Q_UNITS

    def edit(root):
        for v, unit in zip(variables(root, "q"), Q_UNITS):
            v[0].set("unit", unit)
    with pytest.raises(ControllerInterfaceError) as e:
        check(rewrite(pd_fmu, tmp_path / "undefined_units.fmu", edit))
    problems = str(e.value).splitlines()[1:]
    assert len(problems) == 9 and all(f'"q[{i}]"' in p for i, p in enumerate(problems, 1)), problems
    assert all(p.startswith("modelDescription.xml: The unit") for p in problems)


def test_what_is_not_an_fmu_is_refused(tmp_path):
    assert "no such file" in str(pytest.raises(ControllerInterfaceError, check, tmp_path / "none.fmu").value)
    (tmp_path / "text.fmu").write_text("not a zip")
    assert "not a readable FMU" in str(pytest.raises(ControllerInterfaceError, check, tmp_path / "text.fmu").value)


@pytest.mark.parametrize("key", BAD)
def test_the_cli_refuses_a_bad_fmu_with_exit_2_and_writes_nothing(bad_fmus, step_file, tmp_path, capsys, key):
    """One error, not argparse's usage block before it."""
    out = tmp_path / "results"
    assert main(["run", str(step_file), "--controller", str(bad_fmus[key]), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert BAD[key][2] in err and err.startswith(f"error: --controller {bad_fmus[key]}: ") and "usage:" not in err
    assert not out.exists()


HOVER_NAMING = """\
name = "hover"
stop_time = 0.5
[controller]
name = "%s"
[start]
q = [0.0, 0.0, 0.0, 0.5, 2.7, 1.0, 0.0, 0.0, 0.0]
[[segment]]
kind = "hold"
start = 0.0
end = 0.5
target = [0.5, 2.7, 1.0]
"""


def test_a_scenario_names_its_own_fmu_beside_it(pd_fmu, bad_fmus, tmp_path, capsys):
    """[controller] name = "x.fmu", relative to the scenario file's folder: flown; a bad one exits 2."""
    import json
    import shutil
    from cosim.results.folders import read_timeseries
    shutil.copy(pd_fmu, tmp_path / "mine.fmu")
    shutil.copy(bad_fmus["q9_removed"], tmp_path / "bad.fmu")
    for name in ("mine", "bad"):
        (tmp_path / f"{name}.toml").write_text(HOVER_NAMING % f"{name}.fmu")
    out = tmp_path / "results"
    assert main(["run", str(tmp_path / "bad.toml"), "--out", str(out), "--quiet", "--no-figures"]) == 2
    err = capsys.readouterr().err
    assert "controller.name" in err and "q: size: found 8 elements expected 9" in err
    assert not out.exists() or not any(out.iterdir())
    assert main(["run", str(tmp_path / "mine.toml"), "--out", str(out), "--quiet", "--no-figures"]) == 0
    (folder,) = out.iterdir()
    assert folder.name.startswith("hover-mine.fmu-")
    run = json.loads((folder / "run.json").read_text())
    assert (run["controller"], run["controller_fmu"], run["status"]) == ("mine.fmu", str(tmp_path / "mine.fmu"),
                                                                         "completed")
    data, diverged = read_timeseries(folder / "timeseries.csv")
    assert not diverged and len(data) == round(0.5 / 0.004) + 1
    assert scenario.parse(scenario.to_table(scenario.load(str(tmp_path / "mine.toml")))).controller == "mine.fmu"


def test_the_cli_flies_it_from_the_command_line(pd_fmu, step_file, tmp_path, capsys):
    out = tmp_path / "results"
    code = main(["run", str(step_file), "--controller", str(pd_fmu), "--out", str(out), "--quiet",
                 "--no-figures", "--stop-time", "0.2"])
    assert code == 0, capsys.readouterr().err
    (folder,) = out.iterdir()
    assert folder.name.startswith("step-PdController.fmu-")


def test_an_external_fmu_is_refused_on_a_board(pd_fmu, step_file, fmus):
    with pytest.raises(ControllerInterfaceError, match="host only"):
        run_scenario(scenario.load(str(step_file)), str(pd_fmu), fmus, target="qemu")
