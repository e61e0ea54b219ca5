"""A scenario as a complete table (scenario.to_table, what a campaign edits) flies as the
scenario does, and [controller.model] changes the controllers' model only."""
import dataclasses

import pytest

from cosim import scenario
from cosim.run import controller_start_values, plant_start_values
from cosim.laws.registry import NAMES as CONTROLLERS


def flight(s):
    """What a scenario hands to the FMUs, the link and the mission."""
    d = dataclasses.asdict(s)
    for k in ("tuning", "plant_overrides", "plant_only", "source"):
        d.pop(k)
    plant = {**{k: scenario.fmu_variables("plant")[k].start for k in scenario.PLANT_ONLY}, **plant_start_values(s)}
    return d, plant, {c: controller_start_values(s, c) for c in CONTROLLERS}


@pytest.mark.parametrize("name", ["paper", "pillar"])
def test_the_complete_table_flies_as_the_scenario(name):
    s = scenario.load(name)
    assert flight(scenario.parse(scenario.to_table(s), s.source)) == flight(s)


def test_a_scenario_with_every_section_set_round_trips(tmp_path):
    table = scenario.to_table(scenario.load("paper"))
    table["plant"].update(m_q=2.5, joint_friction=[0.01, 0.02, 0.03], k_ground=4000.0)
    table["controller"]["model"] = {"m_q": 2.0, "I_l": [0.002, 0.002, 0.002]}
    table["controller"]["winf"]["L0"][4] = 5.0
    table["link"].update(mode="free-running", drop_rate=0.01)
    table["disturbance"][0]["z"] = 2.0
    s = scenario.parse(table)
    assert flight(scenario.parse(scenario.to_table(s))) == flight(s)


def test_the_controllers_model_differs_from_the_plant_only_where_controller_model_says():
    table = scenario.to_table(scenario.load("paper"))
    table["controller"]["model"] = {"m_q": 2.0}
    s = scenario.parse(table)
    assert plant_start_values(s)["m_q"] == [2.24]
    for c in CONTROLLERS:
        assert controller_start_values(s, c)["m_q"] == [2.0]
        assert controller_start_values(s, c)["I_q"] == plant_start_values(s)["I_q"]


def test_the_controllers_model_is_held_to_the_controllers_limits():
    table = scenario.to_table(scenario.load("paper"))
    table["controller"]["model"] = {"m_q": -1.0}
    with pytest.raises(scenario.ScenarioError, match="controller.model.m_q: must be positive"):
        scenario.parse(table)
    table["controller"]["model"] = {"mass": 1.0}
    with pytest.raises(scenario.ScenarioError, match="controller.model.mass: unknown field"):
        scenario.parse(table)
