"""The sampled law's signature, without CasADi, so the PIL protocol's tables load where only
prebuilt FMUs fly: the shared C core (fmu/common/sampled_controller.c) passes each argument by
these names (SAMPLE_IN_<name>, SAMPLE_OUT_<name>, written by the build). structure.py, which
builds the law on them, re-exports both."""
SAMPLE_INPUTS = ("q", "qd", "q_r", "qd_r", "qdd_r", "int_prev", "e_prev", "first", "Ts", "p", "tuning")
SAMPLE_OUTPUTS = ("Gamma", "e", "int")
