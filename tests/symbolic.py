"""Numeric CasADi functions of the model shared by the tests."""
from functools import lru_cache

import casadi as ca

from cosim import model
from cosim.parameters import N_MODEL_PARAMETERS


@lru_cache(maxsize=None)
def functions():
    """The model's functions, built once per session."""
    return build_functions()


def build_functions():
    """The same, built afresh from cosim.model as it is now (a test may have patched it)."""
    q = ca.SX.sym("q", 9)
    qd = ca.SX.sym("qd", 9)
    p = ca.SX.sym("p", N_MODEL_PARAMETERS)
    M = model.mass_matrix(q, p)
    h = model.coriolis_times_qd_plus_gravity(q, qd, p)
    G = model.gravity_vector(q, p)
    M_energy = model.energy_mass_matrix(q, qd, p)
    T = model.kinetic_energy(q, qd, p)
    U = model.potential_energy(q, p)
    C = model.christoffel_coriolis(M, q, qd)
    M_dot = ca.reshape(ca.jtimes(ca.reshape(M, -1, 1), q, qd), 9, 9)
    # Lagrange on the energy form: C q' = d/dt(M q') - dT/dq with q'' = 0.
    h_energy = ca.jtimes(ca.mtimes(M_energy, qd), q, qd) - ca.gradient(T, q) + ca.gradient(U, q)
    return {
        "M": ca.Function("M", [q, p], [M]),
        "h": ca.Function("h", [q, qd, p], [h]),
        "G": ca.Function("G", [q, p], [G]),
        "B": ca.Function("B", [q, p], [model.input_matrix(q, p)]),
        "M_energy": ca.Function("M_energy", [q, qd, p], [M_energy]),
        "h_energy": ca.Function("h_energy", [q, qd, p], [h_energy]),
        "C": ca.Function("C", [q, qd, p], [C]),
        "M_dot": ca.Function("M_dot", [q, qd, p], [M_dot]),
        "energy": ca.Function("E", [q, qd, p], [T + U]),
        "kinetic": ca.Function("T", [q, qd, p], [T]),
    }
