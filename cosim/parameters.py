"""The physical parameters of the UAM (paper Table 1, docs/model.md#parameters) and their order.

The order of MODEL_PARAMETERS is the layout of the symbolic parameter vector that every
generated function takes, and of the parameter block in every FMU that carries a model.
"""
from dataclasses import dataclass
import math

import numpy as np


@dataclass(frozen=True)
class Parameter:
    name: str
    size: int
    unit: str
    description: str
    positive: bool = False  # refused when <= 0 (masses, inertias, lengths that divide)


MODEL_PARAMETERS = (
    Parameter("m_q", 1, "kg", "mass of the quadrotor body", True),
    Parameter("I_q", 3, "kg.m2", "principal inertias of the quadrotor body (x, y, z)", True),
    Parameter("m_l", 3, "kg", "masses of the arm links 1..3", True),
    Parameter("I_l", 3, "kg.m2", "principal inertias of each arm link about its CoM, frame l_i", True),
    Parameter("l", 1, "m", "distance from the rotors to the body frame origin", True),
    Parameter("b", 1, "N.s2", "propeller thrust coefficient", True),
    Parameter("k_tau", 1, "N.m.s2", "propeller drag coefficient"),
    Parameter("alpha_T", 1, "rad", "inward tilt of the rotors"),
    Parameter("g", 1, "m/s2", "gravitational acceleration (along -z)"),
    Parameter("dh_offset", 3, "rad", "DH joint angle offsets (vartheta_i = offset_i + b_i)"),
    Parameter("dh_a", 3, "m", "DH link lengths a_i"),
    Parameter("mount_p", 3, "m", "arm base position in the body frame"),
    Parameter("mount_rpy", 3, "rad", "arm base orientation in the body frame (roll, pitch, yaw; R = Rz Ry Rx)"),
)

N_MODEL_PARAMETERS = sum(p.size for p in MODEL_PARAMETERS)

# The DH rows' d_i and alpha_i fix the arm's kinematic structure (two parallel joints, then a
# quarter twist); they are not tunable (docs/interfaces.md#plant lists offsets and lengths only), which
# keeps the generated step free of the terms a general twist would add.
DH_D = (0.0, 0.0, 0.0)
DH_ALPHA = (0.0, 0.0, math.pi / 2)

_DEFAULT = {
    "m_q": [2.24],
    "I_q": [0.0118, 0.0235, 0.0117],
    # Table 1's 0.2 kg read as the arm's total (docs/departures.md#d-link-masses).
    "m_l": [0.2 / 3] * 3,
    "I_l": [0.0011, 0.0011, 0.0012],
    "l": [0.3],
    "b": [9.5e-6],
    "k_tau": [1.7e-7],
    "alpha_T": [math.radians(5.0)],
    "g": [9.81],
    "dh_offset": [0.3670, 2.5813, 2.9486],
    "dh_a": [0.0765, 0.1485, 0.1635],
    # ProVANT's uam3axis.urdf: joint 1 94 mm below the CoM, joint axes along body y.
    "mount_p": [0.0, 0.0, -0.094],
    "mount_rpy": [-math.pi / 2, 0.0, 0.0],
}

PARAMETER_SETS = {
    "default": _DEFAULT,
    "table1-literal": {**_DEFAULT, "m_l": [0.2, 0.2, 0.2]},
}


def parameter_values(set_name="default", **overrides):
    """Parameter values by name (lists), from a named set with optional overrides."""
    try:
        values = dict(PARAMETER_SETS[set_name])
    except KeyError:
        raise ValueError(f"unknown parameter set {set_name!r}; known: {', '.join(PARAMETER_SETS)}") from None
    for name, value in overrides.items():
        spec = next((p for p in MODEL_PARAMETERS if p.name == name), None)
        if spec is None:
            raise ValueError(f"unknown model parameter {name!r}")
        value = list(np.atleast_1d(np.asarray(value, dtype=float)))
        if len(value) != spec.size:
            raise ValueError(f"model parameter {name!r} has {spec.size} values, got {len(value)}")
        values[name] = value
    return values


def parameter_vector(set_name="default", **overrides):
    """The parameter vector in the order of MODEL_PARAMETERS."""
    values = parameter_values(set_name, **overrides)
    return np.concatenate([np.asarray(values[p.name], dtype=float) for p in MODEL_PARAMETERS])


def total_mass(set_name="default", **overrides):
    values = parameter_values(set_name, **overrides)
    return values["m_q"][0] + sum(values["m_l"])


def parameter_slice(name):
    """Where a named parameter sits in the parameter vector."""
    k = 0
    for p in MODEL_PARAMETERS:
        if p.name == name:
            return slice(k, k + p.size)
        k += p.size
    raise KeyError(name)
