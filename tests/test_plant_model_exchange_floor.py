"""The plant in Model Exchange on the floor, as a user first flies it: from its default start
(at rest on the floor, z = 0, where both event indicators are 0), after a fall from 0.3 m, and
taking off at 5 % above the hover thrust, in FMPy with CVODE and with its Euler (which takes
only a sign change from a nonzero value for an event), FMI 2.0 and the FMI 3.0 twin, against
the co-simulation RK4 of the same FMU. Without the floor's branch taken at the start, the
vehicle falls through it: 44 m down in 3 s."""
import numpy as np
import pytest
from fmpy import simulate_fmu

from cosim.analysis.equilibrium import hover_equilibrium

STOP, INTERVAL = 3.0, 1e-3
# The floor's static sink under the whole vehicle, M g / k (2.44 kg, 9.81, 5000 N/m): 4.8 mm.
SINK = (2.24 + 0.2) * 9.81 / 5000.0


def _takeoff():
    _, gamma = hover_equilibrium(position=(0.0, 0.0, 1.0))
    return {f"Gamma[{k}]": 1.05 * gamma[k - 1] for k in range(1, 8)}


CASES = {"rest": {}, "landing": {"q0[6]": 0.3}, "takeoff": _takeoff()}
# The largest |z_ME - z_CS| over the 3 s (m), about 3 times what was measured (in brackets).
# CVODE (relative tolerance 1e-8) is close to the RK4 except at the impact, whose jump in the
# floor's force the RK4 steps over within one 1-ms step (0.4 mm); Euler's first-order error
# at FMPy's step is a few tenths of a millimetre. The fault this guards against is 44 m.
TOLERANCE = {("rest", "CVode"): 1e-5,          # [1.2e-6]
             ("landing", "CVode"): 1.5e-3,     # [4.0e-4]
             ("takeoff", "CVode"): 1e-6,       # [1.4e-8]
             ("rest", "Euler"): 1.5e-3,        # [4.1e-4]
             ("landing", "Euler"): 4e-3,       # [1.2e-3]
             ("takeoff", "Euler"): 3e-3}       # [7.4e-4]


def _as_arrays(start):
    """FMI 3.0's form of FMI 2.0 start values: {"q0[6]": v} as the array {"q0": [..., v, ...]}."""
    arrays = {"q0": np.zeros(9), "Gamma": np.zeros(7)}
    for name, value in start.items():
        base, index = name[:-1].split("[")
        arrays[base][int(index) - 1] = value
    return {name: list(values) for name, values in arrays.items() if values.any()}


def _z(path, fmi_type, start, solver=None):
    """The time and z of a 3-s simulation of the plant in FMPy."""
    fmi3 = path.parent.name.startswith("fmi3")
    kwargs = dict(solver=solver, relative_tolerance=1e-8) if solver else {}
    r = simulate_fmu(str(path), fmi_type=fmi_type, stop_time=STOP, output_interval=INTERVAL,
                     start_values=_as_arrays(start) if fmi3 else dict(start),
                     output=["q"] if fmi3 else ["q[6]"], **kwargs)
    return r["time"], (r["q"][:, 5] if fmi3 else r["q[6]"])


@pytest.fixture(scope="module")
def co_simulation(fmus):
    return {case: _z(fmus["plant"], "CoSimulation", start) for case, start in CASES.items()}


@pytest.mark.parametrize("solver", ["CVode", "Euler"])
@pytest.mark.parametrize("case", list(CASES))
def test_model_exchange_stays_on_the_floor_as_co_simulation_does(fmus, co_simulation, case, solver):
    t, z = _z(fmus["plant"], "ModelExchange", CASES[case], solver)
    t_cs, z_cs = co_simulation[case]
    worst = np.abs(z - np.interp(t, t_cs, z_cs)).max()
    print(f"{case}, {solver}: z(3 s) = {z[-1]:.6g} m (co-simulation {z_cs[-1]:.6g}), largest difference {worst:.2e} m")
    assert worst <= TOLERANCE[case, solver]
    assert z.min() > -0.05                                  # never through the floor (22 mm at the impact)
    if case != "takeoff":
        assert abs(z[-1] + SINK) < 0.1 * SINK               # resting at the floor's static sink
    else:
        assert z[-1] > 2.0                                  # left the floor, not held by it


@pytest.mark.parametrize("solver", ["CVode", "Euler"])
@pytest.mark.parametrize("case", list(CASES))
def test_fmi3_twin_on_the_floor_equals_fmi2(fmus, fmi3_fmus, case, solver):
    _, z2 = _z(fmus["plant"], "ModelExchange", CASES[case], solver)
    _, z3 = _z(fmi3_fmus["plant"], "ModelExchange", CASES[case], solver)
    assert np.array_equal(z2, z3)
    assert z3.min() > -0.05
