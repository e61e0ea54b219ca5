"""Stability maps (docs/campaigns.md#stability-maps): each point is what `uam-cosim stability`
computes there, and the delay a free-running link applies is the master's."""
import math
import subprocess
import sys

import numpy as np
import pytest

from cosim import scenario
from cosim.analysis import stability
from cosim.campaign import stability_map as sm
from cosim.campaign.definition import CampaignError
from cosim.loop.link import LinkSettings, SerialLink


@pytest.fixture(scope="module")
def base():
    return scenario.to_table(scenario.load("paper"))


def test_map_points_equal_the_stability_command_at_the_same_points(base):
    m = sm.stability_map(base, sm.axis("controller.Ts", 0.002, 0.012, 2), sm.axis("controller.hinf.gamma", 12, 30, 2),
                         ["hinf", "winf"])
    for i, gamma in enumerate([12.0, 30.0]):
        for j, Ts in enumerate([0.002, 0.012]):
            assert m.radius["hinf"][i, j] == stability.spectral_radius(stability.linearize("hinf", gamma=gamma), Ts)
            assert m.radius["winf"][i, j] == stability.spectral_radius(stability.linearize("winf"), Ts)
    assert m.radius["hinf"][0, 0] != m.radius["hinf"][1, 0]      # gamma moves H-infinity's loop


def test_the_arm_pose_axis_linearizes_at_that_pose(base):
    m = sm.stability_map(base, sm.axis("start.q[7]", -2.0, -1.0, 2), sm.axis("controller.Ts", 0.004, 0.006, 2), ["winf"])
    assert m.radius["winf"][1, 0] == stability.spectral_radius(stability.linearize("winf", b=(0.0, -2.0, 0.0)), 0.006)


def test_a_free_running_link_applies_its_delay_in_whole_ticks(base):
    base = dict(base, link={**base["link"], "mode": "free-running"})
    m = sm.stability_map(base, sm.axis("link.baud", 115200, 921600, 2), sm.axis("controller.Ts", 0.004, 0.008, 2),
                         ["hinf"])
    lin = stability.linearize("hinf")
    for j, baud in enumerate([115200.0, 921600.0]):
        delay = SerialLink(LinkSettings(mode="free-running", baud=baud)).nominal_delay()
        applied = math.ceil(round(delay / 1e-3, 9)) * 1e-3
        for i, Ts in enumerate([0.004, 0.008]):
            assert m.radius["hinf"][i, j] == stability.spectral_radius(lin, Ts, applied / Ts)
    # 115200 baud: 10.5 ms on the wire and computing, 11 ms applied; faster links wait less
    assert sm.link_delay_samples(scenario.parse(base)) == pytest.approx(0.011 / 0.004)


def test_a_point_outside_the_scenario_limits_is_refused_naming_it(base):
    with pytest.raises(CampaignError, match=r"controller.hinf.gamma = 5.*must exceed"):
        sm.stability_map(base, sm.axis("controller.hinf.gamma", 5, 20, 2), sm.axis("controller.Ts", 0.004, 0.006, 2),
                         ["hinf"])
    with pytest.raises(CampaignError, match="has no 'Tss'"):
        sm.stability_map(base, sm.axis("controller.Tss", 1, 2, 2), sm.axis("controller.Ts", 0.004, 0.006, 2), ["hinf"])


@pytest.mark.parametrize("text", ["controller.Ts", "controller.Ts=0.01:0.001:5", "controller.Ts=0:1:5:log",
                                  "controller.Ts=0.001:0.01:1", "controller.Ts=a:b:c"])
def test_a_bad_axis_is_refused(text):
    with pytest.raises(CampaignError, match="axis"):
        sm.parse_axis(text)


def test_flown_runs_agree_with_the_map_where_it_is_decisive():
    """A slowly unstable loop (radius just above 1) is undecided over a short flight."""
    m = sm.StabilityMap(sm.Axis("a", [0.0, 1.0]), sm.Axis("b", [0.0]), {"winf": np.array([[0.999, 1.0001]])})
    flown = {"winf": [(0.0, 0.0, False), (1.0, 0.0, True), (1.0, 0.0, False)]}
    assert sm.agreement(m, flown, stop_time=1.0, Ts=0.004)["winf"] == {"runs": 3, "decisive": 1, "agree": 1,
                                                                       "undecided": 2}
    # over 1000 s the same mode grows e^25-fold: decisive, and a completed run there disagrees
    assert sm.agreement(m, flown, stop_time=1000.0, Ts=0.004)["winf"] == {"runs": 3, "decisive": 3, "agree": 2,
                                                                          "undecided": 0}


def test_the_stability_map_command_writes_the_map(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "cosim.cli", "stability-map", "paper", "--x",
                           "controller.Ts=0.004:0.012:3", "--y", "controller.hinf.gamma=15:25:2", "--out",
                           str(tmp_path), "--quiet"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    import json
    (folder,) = tmp_path.iterdir()
    m = json.loads((folder / "map.json").read_text())
    assert m["x"]["values"] == [0.004, 0.008, 0.012]
    assert m["spectral_radius"]["winf"][0][2] > 1 > m["spectral_radius"]["winf"][0][0]   # W-inf: 12 ms is too slow
    assert (folder / "map.png").stat().st_size > 10_000
    bad = subprocess.run([sys.executable, "-m", "cosim.cli", "stability-map", "paper", "--x", "controller.Ts=1",
                          "--y", "controller.hinf.gamma=15:25:2", "--out", str(tmp_path / "no")],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "TARGET=LOW:HIGH:POINTS" in bad.stderr and not (tmp_path / "no").exists()


def test_both_axes_on_one_target_are_refused(base):
    ts = sm.axis("controller.Ts", 0.004, 0.006, 2)
    with pytest.raises(CampaignError, match="both axes are 'controller.Ts'"):
        sm.stability_map(base, ts, sm.axis("controller.Ts", 0.002, 0.003, 2), ["hinf"])


@pytest.mark.parametrize("mass", [100.0, 1000.0, 1e4])
def test_the_hover_of_a_heavy_vehicle_is_found(mass):
    """Newton's residual is rounding at the size of the weight (1.8e-12 N at 1000 kg): the
    tolerance is relative to it, and the hover still balances the weight to 1e-13 of it."""
    from cosim.analysis import equilibrium
    from cosim import model
    from cosim.parameters import parameter_vector
    p = parameter_vector(m_q=[mass])
    q, gamma = equilibrium.hover_equilibrium(b=(0.3, -0.5, 0.2), p=p)
    balance = np.array(model.input_matrix(q, p) @ gamma - model.gravity_vector(q, p), dtype=float).ravel()
    assert np.max(np.abs(balance)) < 1e-13 * (mass + 0.2) * 9.81


def test_a_mass_axis_over_three_decades_is_mapped(base):
    m = sm.stability_map(base, sm.axis("plant.m_q", 2.24, 2240.0, 3, log=True), sm.axis("controller.Ts", 0.004, 0.006, 2),
                         ["hinf"])
    assert np.all(np.isfinite(m.radius["hinf"]))


def test_an_axis_the_linearization_does_not_read_gets_a_note(tmp_path):
    def stability_map_cli(*axes):
        return subprocess.run([sys.executable, "-m", "cosim.cli", "stability-map", "paper", "--x", axes[0], "--y",
                               axes[1], "--controllers", "winf", "--quiet", "--out", str(tmp_path)],
                              capture_output=True, text=True, timeout=300)
    noted = stability_map_cli("start.q[3]=0:1:2", "controller.Ts=0.004:0.006:2")    # the start position x
    assert noted.returncode == 0, noted.stderr
    assert "note: start.q[3] does not change the linearized loops" in noted.stderr
    assert "controller.Ts does not" not in noted.stderr
    plain = stability_map_cli("start.q[7]=-1:-0.5:2", "controller.Ts=0.004:0.006:2")  # the arm pose b2
    assert plain.returncode == 0 and "note:" not in plain.stderr
