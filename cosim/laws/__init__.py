"""The control laws: what they share (structure.py: the tracking error, the trapezoidal
integral, the computed-torque map, the sampled law's signature), one module per law (its
CasADi definition) and the registry (registry.py), the one list of the laws with everything
about each that needs no CasADi: names, labels, colours, PIL ids, tuning entries.

Importing this package loads nothing; import the registry for the list, a law's module for
the law itself."""
