"""Our master in the configuration other FMI masters use for an SSP loop: fixed step, Jacobi
order (every FMU steps on the inputs of the previous step's end), direct float64 connections,
no link. It runs the same components, parameters and connections as the SSP export, so the
exported loop can be checked against it (tests/test_ssp.py)."""
import numpy as np

from ..loop.fmu_instance import FmuInstance
from .ssp import loop_connections, loop_parameters

INITIAL = ("zeros", "propagated")


def run_jacobi(fmus, scenario, controller, h, stop_time, initial="propagated", record=("plant", "q")):
    """Rows [t, values of `record`] after each step. initial="zeros" starts every connection at
    0 (fmpy.ssp); "propagated" passes outputs to inputs in initialization mode until they settle,
    then starts from them (libcosim)."""
    if initial not in INITIAL:
        raise ValueError(f"initial must be one of {INITIAL}")
    params = loop_parameters(scenario, controller)
    connections = loop_connections(controller)
    instances = {}
    try:
        for comp in ("mission", controller, "plant"):
            instances[comp] = FmuInstance(fmus[comp], comp)
            instances[comp].setup(**params[comp])
        ins = {c: instances[c].port(*[tv for fc, fv, tc, tv in connections if tc == c]) for c in instances}
        outs = {c: instances[c].port(*[fv for fc, fv, tc, tv in connections if fc == c]) for c in instances}
        # where each input comes from: (component, index in its output port)
        source = {c: [(fc, outs[fc].names.index(fv)) for fc, fv, tc, tv in connections if tc == c] for c in instances}
        if initial == "propagated":
            for _ in range(len(instances)):   # the loop's longest chain settles in as many passes
                current = {c: outs[c].get().copy() for c in instances}
                for c in instances:
                    ins[c].set([current[fc][i] for fc, i in source[c]])
        for inst in instances.values():
            inst._call("exitInitializationMode")
        current = {c: (outs[c].get().copy() if initial == "propagated" else np.zeros(outs[c].n)) for c in instances}
        watched = instances[record[0]].port(record[1])
        n = int(round(stop_time / h))
        rows = np.zeros((n, 1 + watched.n))
        for k in range(n):
            t = k * h
            for c, inst in instances.items():
                ins[c].set([current[fc][i] for fc, i in source[c]])
                inst.do_step(t, h)
            current = {c: outs[c].get().copy() for c in instances}
            rows[k, 0] = t + h
            rows[k, 1:] = watched.get()
        return rows
    finally:
        for inst in instances.values():
            inst.free()
