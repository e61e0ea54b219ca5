"""The nonlinear W-infinity law's tuning: Upsilon_0,1 of the stabilized DOF (phi, theta) and
Lambda_0..3 of the N controlled DOF (psi, x, y, z, b1, b2, b3)."""
N = 7
TUNING_NAMES = ("Y0", "Y1", "L0", "L1", "L2", "L3")
DEFAULT_TUNING = {
    "Y0": [50.0, 50.0],
    "Y1": [1.0, 1.0],
    "L0": [0.35, 0.001, 0.001, 0.001, 0.05, 0.08, 0.08],
    "L1": [1.0, 1.0, 1.0, 1.0, 0.1, 0.1, 0.1],
    # The printed list has six entries; b3's is taken equal to b2's (docs/departures.md).
    "L2": [0.1, 0.01, 0.01, 1.0, 0.1, 0.1, 0.1],
    "L3": [0.01] * 7,
}
