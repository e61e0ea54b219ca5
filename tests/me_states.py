"""Model Exchange instances of the plant at chosen states, shared by the Model Exchange tests."""
import numpy as np

from cosim.loop.fmu_instance import FmuInstance

K_GROUND, C_GROUND = 5000.0, 200.0          # the plant's defaults
Z, ZD, QDD_Z = 5, 9 + 5, 9 + 5               # z, z' in the state; z'' in the derivatives
ARM = [0.05, -0.03, 0.2, 0.5, 2.7, None, 0.3, -0.5, 0.4]
# The same expressions evaluated in another instance (floor off, or a fresh one): equal up to the
# round-off of a multiplication by 0 or 1; 1e-12 relative, the tolerance of the plant's other
# comparisons of one generated function against itself.
RELATIVE = 1e-12


def state(z, zd):
    """The arm's pose and rates with the vehicle's height z and its rate z'."""
    q = [0.0 if v is None else v for v in ARM]
    q[Z] = z
    qd = [0.1, 0.2, -0.1, 0.0, 0.3, zd, 1.0, -0.5, 0.7]
    return np.array(q + qd)


def me(fmus, x, **values):
    """A Model Exchange instance initialized at state x, in continuous-time mode."""
    plant = FmuInstance(fmus["plant"], interface="ModelExchange")
    plant.initialize(q0=x[:9], qd0=x[9:], **values)
    plant.enter_continuous_time_mode()
    return plant


def derivatives_at(fmus, x, **values):
    with me(fmus, x, **values) as plant:
        return plant.derivatives()


def close(a, b):
    return np.max(np.abs(a - b) / np.maximum(np.abs(b), 1.0)) < RELATIVE
