"""The closed loop for other tools: the SSP archive (ssp.py), the FMI Cross-Check layout
(crosscheck.py) and the Jacobi master on fmpy (jacobi.py)."""
