"""The replay's poses from the time series, through the plant's own kinematics (cosim/model.py):
the body's position and rotation, the arm's frames from its DH chain, the rotors' hubs and
thrust axes. One CasADi Function built from model.py's expressions, mapped over the samples,
so the replay cannot drift from the plant it shows. Without CasADi (a wheel's install), the
same Function is evaluated as the C CasADi generated from it, prebuilt (replay_library.py)."""
import functools

import numpy as np

from ..columns import Q_NAMES
from ..parameters import N_MODEL_PARAMETERS

N_ROTORS = 4


def rotor_geometry(p):
    """Each rotor's hub and unit thrust axis in the body frame, read off the rotor matrix the
    plant flies with (model.rotor_matrix, Nbar = [torques; forces] per rotor): the force column
    is the thrust axis a, the torque column is r x a plus the drag about body z, so the hub is
    r = a x (tau - drag e3) / |a|^2 moved along a into the body's plane (z = 0), where the
    rotors sit at the distance l."""
    import casadi as ca
    from .. import model
    N = model.rotor_matrix(p)
    e3 = ca.DM([0, 0, 1])
    hubs, axes = [], []
    for i in range(N_ROTORS):
        a = N[3:6, i]
        arm_torque = N[0:3, i] - N[2, i] * e3
        r = ca.cross(a, arm_torque) / ca.dot(a, a)
        hubs.append(r - r[2] / a[2] * a)
        axes.append(a / ca.norm_2(a))
    return ca.horzcat(*hubs), ca.horzcat(*axes)


@functools.cache
def pose_function():
    """replay_pose(q, p) -> (body origin 3x1, body rotation 3x3, arm points 3x4: mount, joint 2,
    joint 3, end effector; rotor hubs 3x4, rotor axes 3x4), all in the inertial frame."""
    import casadi as ca
    from .. import model
    q = ca.SX.sym("q", len(Q_NAMES))
    p = ca.SX.sym("p", N_MODEL_PARAMETERS)
    R = model.body_rotation(q)
    origin = q[3:6]
    arm = ca.horzcat(*[origin + ca.mtimes(R, position) for _, position in model.arm_frames(q[6:9], p)])
    hubs, axes = rotor_geometry(p)
    hubs_world = ca.repmat(origin, 1, N_ROTORS) + ca.mtimes(R, hubs)
    return ca.Function("replay_pose", [q, p], [origin, ca.reshape(R, 9, 1), arm, hubs_world, ca.mtimes(R, axes)],
                       ["q", "p"], ["origin", "R", "arm", "hubs", "axes"])


def poses(q, p):
    """The poses of n samples q (n x 9, Q_NAMES' order) for the parameters p: a dict of arrays
    origin (n x 3), R (n x 3 x 3), arm (n x 4 x 3), hubs (n x 4 x 3), axes (n x 4 x 3).
    Through CasADi where it is installed, else through the prebuilt generated C."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    try:
        import casadi  # noqa: F401
    except ImportError:
        from .replay_library import prebuilt_poses
        return as_poses(q.shape[0], *prebuilt_poses(q, p))
    return casadi_poses(q, p)


def casadi_poses(q, p):
    """poses() evaluated by CasADi."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    n = q.shape[0]
    f = pose_function().map(n, "serial")     # p, one column, is repeated for every sample
    return as_poses(n, *(np.asarray(x) for x in f(q.T, np.asarray(p, dtype=float))))


def as_poses(n, origin, R, arm, hubs, axes):
    """The mapped function's outputs (3 x n, 9 x n, 3 x 4n three times, CasADi's column-major
    layout) as poses()'s dict."""
    return {"origin": origin.T,
            "R": R.T.reshape(n, 3, 3).transpose(0, 2, 1),   # column-major 9 -> the 3 x 3 matrices
            "arm": arm.reshape(3, n, 4).transpose(1, 2, 0),
            "hubs": hubs.reshape(3, n, 4).transpose(1, 2, 0),
            "axes": axes.reshape(3, n, 4).transpose(1, 2, 0)}
