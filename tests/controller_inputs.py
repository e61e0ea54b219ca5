"""Controller inputs near hover, shared by the controller FMU tests."""
from cosim.analysis.equilibrium import hover_equilibrium


def hover_inputs(dz=0.0):
    """q at hover at (0.5, 2.7, 1.0), lowered by dz, and the reference q_r at hover."""
    q, _ = hover_equilibrium(position=(0.5, 2.7, 1.0))
    q_r = q[2:].copy()
    q = q.copy()
    q[5] += dz
    return dict(q=q, q_r=q_r)
