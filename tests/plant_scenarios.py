"""Open-loop plant scenarios whose outputs are kept as regression references."""
import numpy as np

from cosim.analysis.equilibrium import hover_equilibrium
from cosim.loop.fmu_instance import FmuInstance

OUTPUTS = [f"q[{i}]" for i in range(1, 10)] + [f"qd[{i}]" for i in range(1, 10)] + \
    [f"p_ee[{i}]" for i in range(1, 4)]
DURATION, H, EVERY = 2.0, 1e-3, 10  # 2 s at 1 ms, a row every 10 ms


def free_fall_arm_swinging(fmu_path):
    """No thrust, the arm released from an unfolded pose with joint rates: it falls and swings."""
    return _run(fmu_path, dict(q0=[0, 0, 0, 0.5, 2.7, 20.0, 0.5, -1.5, 1.0],
                               qd0=[0, 0, 0, 0, 0, 0, 1.0, -2.0, 3.0]), lambda t: {})


def hover_with_disturbance_step(fmu_path):
    """The hover equilibrium's inputs held; at 0.5 s a 1 N lift and 0.02 N m on b1 appear."""
    q, gamma = hover_equilibrium(position=(0.5, 2.7, 1.0))
    step = np.zeros(9)
    step[5], step[6] = 1.0, 0.02
    return _run(fmu_path, dict(q0=q, Gamma=gamma),
                lambda t: {"delta": step if t >= 0.5 else np.zeros(9)})


def _run(fmu_path, start, inputs_at):
    rows = []
    with FmuInstance(fmu_path) as plant:
        plant.initialize(**start)
        out = plant.port(*[o.split("[")[0] for o in ("q", "qd", "p_ee")])
        n = int(round(DURATION / H))
        for k in range(n + 1):
            t = k * H
            if k % EVERY == 0:
                rows.append(np.concatenate([[t], out.get()]))
            if k == n:
                break
            for name, value in inputs_at(t).items():
                plant.set(**{name: value})
            plant.do_step(t, H)
    return np.array(rows)


SCENARIOS = {"plant_free_fall": free_fall_arm_swinging, "plant_hover_disturbance": hover_with_disturbance_step}
