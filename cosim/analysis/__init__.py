"""Analysis of the closed loop without flying it: the hover equilibrium, the linearized and
sampled-data loops with their eigenvalues and delay margins, and the FMUs' Jacobians by
finite differences (the references their directional derivatives are checked against)."""
