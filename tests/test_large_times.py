"""The FMUs at large times: a master that starts at 1e6 s or at 1.7e9 s (the epoch time
real-time masters use) gets every sample and every RK4 step it gets at 0, to the bit (the laws
and the plant do not read the time), and the point the last step started from is refused there
as at 0. Times are formed as a counting master does, start + k h (one rounding each)."""
import numpy as np
import pytest

from cosim.loop.fmu_instance import FmuInstance
from controller_inputs import hover_inputs
from fmu_errors import expect_refusal

STARTS = [0.0, 1e6, 1.7e9]
LAST_SUCCESSFUL_TIME = 2    # fmi2StatusKind fmi2LastSuccessfulTime
N = 1000


def _inputs(k):
    """Inputs that change at every step, so that every sample reads another error."""
    return hover_inputs(dz=-0.1 - 2e-4 * k)


def fly_controller(fmu, start, h, Ts=0.004):
    """Gamma at each of N communication points start + k h, as a master in lock-step reads it:
    the inputs of that point set, Gamma read (at a sample instant, that sample's), one step."""
    with FmuInstance(fmu) as ctrl:
        ctrl.initialize(start_time=start, Ts=Ts, **_inputs(0))
        out = []
        for k in range(N):
            ctrl.set(**_inputs(k))
            out.append(ctrl.get("Gamma").copy())
            ctrl.do_step(start + k * h, h)
        end = ctrl.slave.getRealStatus(LAST_SUCCESSFUL_TIME)
        stale = start + (N - 1) * h
        expect_refusal(ctrl, lambda: ctrl.do_step(stale, h), "fmi2DoStep", "currentCommunicationPoint")
        return np.array(out), end


@pytest.mark.parametrize("kind", ["hinf", "winf"])
@pytest.mark.parametrize("h", [1e-3, 4e-3])           # the master's lock-step, and one step per sample
def test_controller_commits_every_sample_at_large_start_times(fmus, kind, h):
    reference, _ = fly_controller(fmus[kind], 0.0, h)
    samples = round(N * h / 0.004)
    # Gamma changes at each sample (the error changes at every step) and only there.
    changes = np.count_nonzero(np.any(np.diff(reference, axis=0) != 0, axis=1))
    assert changes == samples - 1
    for start in STARTS[1:]:
        got, end = fly_controller(fmus[kind], start, h)
        # Same inputs, same samples, same integral: the same arithmetic, so equal to the bit.
        assert np.array_equal(got, reference), (kind, start)
        assert end == start + N * h


def fly_plant(fmu, start, h=1e-3):
    with FmuInstance(fmu) as plant:
        plant.initialize(start_time=start, q0=[0.1, -0.05, 0, 0, 0, 1.0, 0.2, 0, 0])
        plant.set(Gamma=[6.0, 5.5, 6.0, 5.5, 0.1, 0, 0])
        out = []
        for k in range(N):
            plant.do_step(start + k * h, h)
            out.append(plant.get("q").copy())
        end = plant.slave.getRealStatus(LAST_SUCCESSFUL_TIME)
        stale = start + (N - 1) * h
        expect_refusal(plant, lambda: plant.do_step(stale, h), "fmi2DoStep", "currentCommunicationPoint")
        return np.array(out), end


def test_plant_takes_every_rk4_step_at_large_start_times(fmus):
    reference, _ = fly_plant(fmus["plant"], 0.0)
    assert np.ptp(reference[:, 5]) > 1e-3                 # it moves
    for start in STARTS[1:]:
        got, end = fly_plant(fmus["plant"], start)
        assert np.array_equal(got, reference), start
        assert end == start + N * 1e-3


@pytest.mark.parametrize("kind", ["plant", "hinf", "winf"])
@pytest.mark.parametrize("start", STARTS)
def test_a_point_off_by_a_hundredth_of_a_step_is_refused_at_any_time(fmus, kind, start):
    """A tolerance relative to t (1e-9 t: 1.7 s at 1.7e9 s) would take a point 1e-5 s off for the
    FMU's time; the tolerance is at most 1 % of the step (1e-5 s for 1 ms), so 2 % is refused."""
    with FmuInstance(fmus[kind]) as inst:
        inst.initialize(start_time=start, **({"q0": [0, 0, 0, 0, 0, 1.0, 0, 0, 0]} if kind == "plant" else {}))
        inst.do_step(start, 1e-3)
        expect_refusal(inst, lambda: inst.do_step(start + 1e-3 + 2e-5, 1e-3), "fmi2DoStep",
                       "currentCommunicationPoint")


@pytest.mark.parametrize("kind", ["plant", "hinf"])
def test_a_step_too_short_to_resolve_at_that_time_is_refused(fmus, kind):
    """At 1.7e9 s doubles are 2.4e-7 s apart: a 1e-5-s step is 42 of them, too few to tell its
    end from round-off (its tolerance, 1 % of it, is under 4 of them); refused, with the reason."""
    with FmuInstance(fmus[kind]) as inst:
        inst.initialize(start_time=1.7e9, **({"q0": [0, 0, 0, 0, 0, 1.0, 0, 0, 0], "h_int": 1e-5}
                                             if kind == "plant" else {}))
        expect_refusal(inst, lambda: inst.do_step(1.7e9, 1e-5), "fmi2DoStep", "communicationStepSize = 1e-05",
                       "too short to be resolved")


def test_ts_too_short_to_resolve_at_that_time_is_refused(fmus):
    with FmuInstance(fmus["winf"]) as inst:
        inst.initialize(start_time=1.7e9, Ts=1e-5)
        expect_refusal(inst, lambda: inst.do_step(1.7e9, 1e-3), "fmi2DoStep", "Ts = 1e-05",
                       "too short to be resolved")


def fly_differencing(fmu, start, h, n=500):
    """A master that, as fmpy does, passes each step as the difference of its grid times
    start + k h: at 1.7e9 s those differ from h by an ulp of t (2.4e-7 s) either way."""
    with FmuInstance(fmu) as inst:
        plant = "plant" in str(fmu)
        inst.initialize(start_time=start, **({"q0": [0, 0, 0, 0, 0, 1.0, 0, 0, 0]} if plant else _inputs(0)))
        out, t = [], start
        for k in range(n):
            if not plant:
                inst.set(**_inputs(k))
            following = start + (k + 1) * h
            inst.do_step(t, following - t)
            t = following
            out.append(inst.get("q" if plant else "Gamma").copy())
        return np.array(out)


@pytest.mark.parametrize("kind, h", [("plant", 1e-3), ("hinf", 1e-3), ("winf", 4e-3)])
def test_steps_as_differences_of_grid_times_give_the_same_run_at_large_times(fmus, kind, h):
    """A step within round-off of times of a whole number of h_int is that many RK4 steps (not
    one and a sliver), and the samples fall where they fall at 0: the same run to the bit."""
    assert np.array_equal(fly_differencing(fmus[kind], 1.7e9, h), fly_differencing(fmus[kind], 0.0, h))
