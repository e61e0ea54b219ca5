"""The yaw wrap, numeric (Table 2's indexes, without CasADi) or symbolic (the laws): one
expression for both, so the indexes wrap exactly as the FMUs do."""
import math

import numpy as np


def wrap_angle(a):
    """a wrapped to (-pi, pi]; symbolic (the FMUs) or numeric (the indexes)."""
    if isinstance(a, (np.ndarray, float, int)):
        ceil = np.ceil
    else:
        import casadi as ca
        ceil = ca.ceil
    return a - 2 * math.pi * ceil((a - math.pi) / (2 * math.pi))
