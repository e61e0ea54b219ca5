"""Regression on FMU outputs: a reference file (reference.py), the tolerance tube and the
comparison (tube.py), its figures (figures.py) and the `regress` use case (regress.py)."""
