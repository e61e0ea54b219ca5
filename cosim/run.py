"""One closed-loop run of a scenario with one controller: FMUs instantiated with the
scenario's parameters, the mission sampled, the master run."""
import numpy as np

from . import hinf, winf
from .fmu_instance import FmuInstance
from .link import SerialLink
from .master import run_loop
from .mission import Mission
from .parameters import parameter_values

CONTROLLERS = ("hinf", "winf")


class _SampledMission:
    """The mission's reference precomputed on the sample grid, so the loop only indexes."""

    def __init__(self, mission, Ts, stop_time):
        self.mission = mission
        self.Ts = Ts
        n = int(round(stop_time / Ts)) + 1
        self.q_r, self.qd_r, self.qdd_r = mission.sample(np.arange(n) * Ts)
        self._inputs = np.hstack([self.q_r, self.qd_r, self.qdd_r])
        self.breakpoints = mission.breakpoints

    def reference_table(self, n):
        return self.q_r[:n], self.qd_r[:n], self.qdd_r[:n]

    def inputs(self, k):
        """The controller's reference inputs of sample k, q_r, qd_r, qdd_r in one row."""
        return self._inputs[k]

    def disturbance(self, t):
        return self.mission.disturbance(t)

    def disturbance_table(self, times):
        return self.mission.disturbance_table(times)


def controller_tuning(scenario, controller):
    """FMU parameter values of the controller's tuning from the scenario's overrides."""
    t = scenario.tuning.get(controller, {})
    defaults = hinf.DEFAULT_TUNING if controller == "hinf" else winf.DEFAULT_TUNING
    return {**defaults, **t}


def model_parameters(scenario):
    return parameter_values(scenario.parameter_set, **scenario.plant_overrides)


def run_scenario(scenario, controller, fmus, progress=None, profile=False, mission=None):
    """fmus: {'plant': path, 'hinf': path, 'winf': path}. Returns (LoopResult, Mission)."""
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; known: {', '.join(CONTROLLERS)}")
    mission = mission or Mission(scenario)
    params = model_parameters(scenario)
    with FmuInstance(fmus["plant"], "plant") as plant, FmuInstance(fmus[controller], controller) as ctrl:
        plant.initialize(q0=scenario.q0, ground_contact=scenario.ground_contact, **params)
        ctrl.initialize(Ts=scenario.Ts, **params, **controller_tuning(scenario, controller))
        sampled = _SampledMission(mission, scenario.Ts, scenario.stop_time)
        result = run_loop(plant, ctrl, sampled, scenario.Ts, scenario.stop_time,
                          link=SerialLink(scenario.link), progress=progress, profile=profile)
        result.guids = {"plant": plant.model_description.guid, controller: ctrl.model_description.guid}
    return result, mission
