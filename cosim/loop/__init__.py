"""The closed loop in libcosim's shape: the algorithm (master.py: the communication grid, the
plant stepped from one exchange to the next, the free-running arrivals), the record one row per
sample is kept in (record.py), the observers that consume it (observers.py: indexes, the time
series, progress), the targets the controller runs on behind a fixed interface (targets.py:
the controller FMU over the link model; cosim/pil/target.py: a board), and the wiring
(connections.py), which the SSP export reads too."""
