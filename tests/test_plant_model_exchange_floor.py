"""The plant in Model Exchange on the floor, as a user first flies it: from its default start
(at rest on the floor, z = 0, where both event indicators are 0), after a fall from 0.3 m, and
taking off at 5 % above the hover thrust, on the default floor and an undamped one (c = 0), in FMPy with CVODE and with its Euler (which takes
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


CASES = {"rest": {}, "landing": {"q0[6]": 0.3}, "takeoff": _takeoff(),
         "rest, undamped floor": {"c_ground": 0.0}, "landing, undamped floor": {"q0[6]": 0.3, "c_ground": 0.0}}
# The largest |z_ME - z_CS| over the 3 s (m), about 3 times what was measured (in brackets).
# CVODE (relative tolerance 1e-8) is close to the RK4 except at an impact, whose jump in the
# floor's force the RK4 steps over within one 1-ms step (0.4 mm); Euler's first-order error
# at FMPy's step is a few tenths of a millimetre. On the undamped floor (c = 0) the vehicle
# bounces for the 3 s (impacts, each a small phase error), and Euler is left out: explicit
# Euler adds energy to an undamped oscillation at every step. The fault guarded against is 44 m.
TOLERANCE = {("rest", "CVode"): 1e-5,                          # [1.2e-6]
             ("landing", "CVode"): 1.5e-3,                     # [4.0e-4]
             ("takeoff", "CVode"): 1e-6,                       # [1.4e-8]
             ("rest", "Euler"): 1.5e-3,                        # [4.1e-4]
             ("landing", "Euler"): 4e-3,                       # [1.2e-3]
             ("takeoff", "Euler"): 3e-3,                       # [7.4e-4]
             ("rest, undamped floor", "CVode"): 1e-5,          # [1.9e-6]
             ("landing, undamped floor", "CVode"): 2e-2}       # [7.5e-3]
RUNS = list(TOLERANCE)


def _as_arrays(start):
    """FMI 3.0's form of FMI 2.0 start values: {"q0[6]": v} as the array {"q0": [..., v, ...]}."""
    arrays, scalars = {"q0": np.zeros(9), "Gamma": np.zeros(7)}, {}
    for name, value in start.items():
        if "[" not in name:
            scalars[name] = value
            continue
        base, index = name[:-1].split("[")
        arrays[base][int(index) - 1] = value
    return {**scalars, **{name: list(values) for name, values in arrays.items() if values.any()}}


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


@pytest.mark.parametrize("case, solver", RUNS)
def test_model_exchange_stays_on_the_floor_as_co_simulation_does(fmus, co_simulation, case, solver):
    t, z = _z(fmus["plant"], "ModelExchange", CASES[case], solver)
    t_cs, z_cs = co_simulation[case]
    worst = np.abs(z - np.interp(t, t_cs, z_cs)).max()
    print(f"{case}, {solver}: z(3 s) = {z[-1]:.6g} m (co-simulation {z_cs[-1]:.6g}), largest difference {worst:.2e} m")
    assert worst <= TOLERANCE[case, solver]
    assert z.min() > -0.1          # never through the floor (at the impact 22 mm in, 57 mm on an undamped floor)
    if case == "takeoff":
        assert z[-1] > 2.0                                  # left the floor, not held by it
    elif "undamped" not in case:
        assert abs(z[-1] + SINK) < 0.1 * SINK               # resting at the floor's static sink


@pytest.mark.parametrize("case, solver", RUNS)
def test_fmi3_twin_on_the_floor_equals_fmi2(fmus, fmi3_fmus, case, solver):
    _, z2 = _z(fmus["plant"], "ModelExchange", CASES[case], solver)
    _, z3 = _z(fmi3_fmus["plant"], "ModelExchange", CASES[case], solver)
    assert np.array_equal(z2, z3)
    assert z3.min() > -0.1
