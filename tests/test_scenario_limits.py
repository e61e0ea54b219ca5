"""The scenario checker refuses what the FMUs would refuse, with the FMUs' own limits, and
bounds its input; every refusal names the file and the field."""
import pytest

from cosim import scenario
from cosim.loop.fmu_instance import FmuError, FmuInstance
from cosim.fmubuild.definitions import load_definition
from cosim.parameters import MODEL_PARAMETERS, parameter_values
from cosim.scenario import ScenarioError
from scenarios import HOVER, make


def fmu_variables(fmu):
    return {v.name: v for v in load_definition(fmu).VARIABLES}


def refused(message, **changes):
    with pytest.raises(ScenarioError) as e:
        make(HOVER, **changes)
    assert message in str(e.value)
    assert str(e.value).startswith("scenario hover: ")
    return str(e.value)


POSITIVE_PARAMETERS = [p for p in MODEL_PARAMETERS if fmu_variables("plant")[p.name].positive]


def test_the_limits_come_from_the_fmu_definitions():
    """The plant FMU declares the masses, inertias, l and b positive; the checker reads that."""
    assert {p.name for p in POSITIVE_PARAMETERS} == {"m_q", "I_q", "m_l", "I_l", "l", "b"}
    assert all(fmu_variables(law)["Ts"].positive for law in ("hinf", "winf"))


@pytest.mark.parametrize("parameter", POSITIVE_PARAMETERS, ids=lambda p: p.name)
def test_a_parameter_the_plant_fmu_refuses_is_refused_by_the_checker(parameter, fmus):
    bad = [0.0] * parameter.size
    with FmuInstance(fmus["plant"], "plant") as plant, pytest.raises(FmuError):
        plant.initialize(**parameter_values("default", **{parameter.name: bad}))
    value = bad if parameter.size > 1 else bad[0]
    refused(f"plant.{parameter.name}: must be positive (the plant FMU refuses 0.0)",
            **{f"plant.{parameter.name}": value})


def test_gamma_below_the_hinf_bound_is_refused_as_the_fmu_does(fmus):
    with FmuInstance(fmus["hinf"], "hinf") as ctrl, pytest.raises(FmuError, match="must exceed"):
        ctrl.initialize(Ts=0.004, **parameter_values("default"), gamma=5.0)
    table = {**HOVER, "controller": {"hinf": {"gamma": 5.0}}}
    with pytest.raises(ScenarioError, match=r"controller\.hinf\.gamma: = 5.0 must exceed max\(w_us, w_uc\) = 8.45"):
        scenario.parse(table, "hover")
    # the bound moves with the weights: a larger w_uc makes the default gamma = 20 too small
    table = {**HOVER, "controller": {"hinf": {"w_uc": 30.0}}}
    with pytest.raises(ScenarioError, match=r"controller\.hinf\.gamma: = 20.0 must exceed .* = 30.0"):
        scenario.parse(table, "hover")
    scenario.parse({**HOVER, "controller": {"hinf": {"gamma": 8.5}}}, "hover")   # just above: accepted


@pytest.mark.parametrize("law, key, value", [
    ("hinf", "w_1s", 0.0), ("winf", "L3", [0.01] * 6 + [0.0]), ("winf", "Y0", [-1.0, 50.0]),
])
def test_tuning_weights_must_be_positive(law, key, value):
    table = {**HOVER, "controller": {law: {key: value}}}
    with pytest.raises(ScenarioError, match=rf"controller\.{law}\.{key}: must be positive \(the {law} FMU refuses"):
        scenario.parse(table, "hover")


@pytest.mark.parametrize("changes, message", [
    ({"stop_time": 1.0005}, "stop_time: 1.0005 s is not a whole number of 1 ms communication steps"),
    ({"controller.Ts": 0.0045}, "controller.Ts: 0.0045 s is not a whole number of 1 ms"),
    ({"controller.Ts": 0.0}, "controller.Ts: must be positive (the hinf FMU refuses 0.0)"),
    ({"controller.Ts": 2.0}, "controller.Ts: = 2.0 s is longer than stop_time = 1.0 s"),
    ({"link.seed": -1}, "link.seed: must be at least 0, got -1"),
    ({"planner.goal_bias": 1.5}, "planner.goal_bias: must be at most 1.0, got 1.5"),
    ({"planner.goal_bias": -0.1}, "planner.goal_bias: must be at least 0.0"),
    ({"planner.max_iterations": 10 ** 9}, "planner.max_iterations: must be at most 10,000"),
    ({"planner.obstacles": [{"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]}] * 101},
     "planner.obstacles: 101 entries, more than the 100 allowed"),
    ({"segment": [{"kind": "hold", "start": float(i), "end": i + 1.0} for i in range(1001)]},
     "segment: 1,001 entries, more than the 1,000 allowed"),
    ({"planner.max_iterations": 10_000,
      "segment": [{"kind": "path", "start": float(i), "end": i + 1.0, "target": [0.5, 2.7, 1.0]} for i in range(11)]},
     "planner.max_iterations: 11 path segments x 10,000 iterations exceeds the planning budget of 100,000"),
    ({"name": "../../x"}, "name: '../../x' is used in folder names"),
    ({"name": "/tmp/abs"}, "name: '/tmp/abs' is used in folder names"),
    ({"name": ".hidden"}, "name: '.hidden' is used in folder names"),
    ({"name": ""}, "name: '' is used in folder names"),
    ({"name": "x" * 65}, "is used in folder names: at most 64"),
])
def test_bad_values_are_refused_naming_the_field(changes, message):
    refused(message, **changes)


def test_safe_names_are_accepted():
    assert make(HOVER, name="paper_v2.1-test").name == "paper_v2.1-test"


def test_a_file_name_that_is_no_safe_folder_name_is_refused(tmp_path):
    path = tmp_path / "my mission.toml"
    path.write_text('stop_time = 1.0\n[start]\nq = [0, 0, 0, 0.5, 2.7, 1.0, 0, 0, 0]\n'
                    '[[segment]]\nkind = "hold"\nstart = 0.0\nend = 1.0\n')
    with pytest.raises(ScenarioError, match=r"name \(taken from the file name\): 'my mission'"):
        scenario.load(str(path))


@pytest.mark.parametrize("content, message", [
    (b"\x00\x01\xff\xfe binary", "not a UTF-8 text file"),
    ("name = 'caf\u00e9'\n".encode("latin-1"), "not a UTF-8 text file"),
    (b"#" * 1_000_001, "1,000,001 bytes, more than the 1,000,000"),
])
def test_unreadable_files_are_refused_naming_the_file(tmp_path, content, message):
    path = tmp_path / "bad.toml"
    path.write_bytes(content)
    with pytest.raises(ScenarioError) as e:
        scenario.load(str(path))
    assert str(e.value).startswith(f"scenario {path}: ") and message in str(e.value)


def test_a_byte_order_mark_is_named_in_a_scenario_and_a_campaign(tmp_path):
    from cosim.campaign import definition
    from cosim.campaign.definition import CampaignError
    paper = (scenario.BUILT_IN / "paper.toml").read_text()
    for kind, text, load, error in (("scenario", paper, scenario.load, ScenarioError),
                                    ("campaign", 'scenario = "paper"\nruns = 1\n', definition.load, CampaignError)):
        path = tmp_path / f"{kind}.toml"
        path.write_text(text, encoding="utf-8-sig")
        with pytest.raises(error, match=f"^{kind} {path}: starts with a UTF-8 byte-order mark"):
            load(str(path))
        path.write_text(text)        # the same text without the mark is accepted
        load(str(path))


def test_a_folder_is_not_a_scenario(tmp_path):
    folder = tmp_path / "mission.toml"
    folder.mkdir()
    with pytest.raises(ScenarioError, match="is a directory, not a scenario file"):
        scenario.load(str(folder))


def test_the_cli_refuses_m_q_zero_with_exit_2_before_flying(tmp_path, capsys):
    from cosim.cli import main
    path = tmp_path / "heavy.toml"
    path.write_text((scenario.BUILT_IN / "paper.toml").read_text().replace(
        'parameter_set = "default"', 'parameter_set = "default"\nm_q = 0.0'))
    assert main(["run", str(path), "--out", str(tmp_path / "r"), "--quiet"]) == 2
    assert "plant.m_q: must be positive" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
