"""The nonlinear H-infinity law's tuning: the weights of Appendix A and the attenuation level."""
TUNING = ("w_us", "w_uc", "w_1s", "w_1c", "w_2c", "w_3c", "gamma")
DEFAULT_TUNING = {"w_us": 0.55, "w_uc": 8.45, "w_1s": 3.2, "w_1c": 0.55, "w_2c": 0.75, "w_3c": 2.75,
                  "gamma": 20.0}
