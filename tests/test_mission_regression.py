"""The first 15 s of the paper's mission for both controllers against references produced by
tests/references/generate.py (reviewed: the climb to 1 m, the first path leg starting at 10 s).

Tube per signal: |y - y_ref| <= 2e-3 range(y_ref) + 1e-6 (cosim/regression/tube.py, the tube
`uam-cosim regress` uses). Why: the link rounds every
measurement and command to float32, so a change of 1e-12 in the start state (or an ulp of
difference in libm elsewhere) flips some roundings. `python3 tests/mission_regression.py`
re-measures it; on 2026-12-14 it moved W-infinity's roll rate by 4.4e-6, 0.38 of its tube
(H-infinity: 0.05 of a tube), so the tube is 2.6x wider than that noise, and a 1 % change of
the body mass, a physical change, leaves it (tested below). The versions that made the
references are in references/versions.json."""
from pathlib import Path

import numpy as np
import pytest

from mission_regression import KEPT, outside_tube, paper_first_seconds

REFERENCES = Path(__file__).resolve().parent / "references"


def reference(controller):
    return np.loadtxt(REFERENCES / f"paper_15s_{controller}.csv", delimiter=",", skiprows=1)


@pytest.mark.parametrize("controller", ["hinf", "winf"])
def test_paper_mission_first_15_s_matches_reference(fmus, controller):
    ref = reference(controller)
    got = paper_first_seconds(fmus, controller)
    assert got.shape == ref.shape
    excess = outside_tube(got, ref)
    row, col = np.unravel_index(np.argmax(excess), excess.shape)
    assert excess.max() <= 0, f"{KEPT[col]} at t = {ref[row, 0]:.3f} s: {got[row, col]!r} vs {ref[row, col]!r}"


def test_tube_catches_a_one_percent_mass_change(fmus, monkeypatch):
    from cosim import parameters
    heavier = {**parameters.PARAMETER_SETS["default"], "m_q": [2.24 * 1.01]}
    monkeypatch.setitem(parameters.PARAMETER_SETS, "default", heavier)   # plant and controller model alike
    got = paper_first_seconds(fmus, "winf")
    assert outside_tube(got, reference("winf")).max() > 0


def test_references_record_the_versions_that_made_them():
    """A reference that moves on another machine is judged against the tools that made it."""
    import json
    recorded = json.loads((REFERENCES / "versions.json").read_text())
    assert recorded["references"] == sorted(p.name for p in REFERENCES.glob("*.csv"))
    for tool in ("casadi", "gcc", "libc", "numpy"):
        assert recorded["made_with"][tool], tool
