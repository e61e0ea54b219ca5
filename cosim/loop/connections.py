"""The closed loop's wiring, once: which outputs feed which inputs (docs/link.md#the-loop). The
master reads its ports from it and cosim/exports/ssp.py writes it as the SSP connections, so the loop
flown here and the loop exported cannot be wired differently."""
from ..columns import N_GAMMA, Q_NAMES, QC_NAMES

# (from component, its output, to component, its input), base names. The controller's inputs
# are read in this order (measurement, then reference): the loop's record keeps them so.
CONNECTIONS = (
    ("plant", "q", "controller", "q"),
    ("plant", "qd", "controller", "qd"),
    ("mission", "q_r", "controller", "q_r"),
    ("mission", "qd_r", "controller", "qd_r"),
    ("mission", "qdd_r", "controller", "qdd_r"),
    ("controller", "Gamma", "plant", "Gamma"),
    ("mission", "delta", "plant", "delta"),
)
# The elements of each connected variable.
SIZES = {"q": len(Q_NAMES), "qd": len(Q_NAMES), "q_r": len(QC_NAMES), "qd_r": len(QC_NAMES),
         "qdd_r": len(QC_NAMES), "Gamma": N_GAMMA, "delta": len(Q_NAMES)}


def inputs(component):
    """The component's connected inputs, in CONNECTIONS' order."""
    return tuple(to_var for _, _, to, to_var in CONNECTIONS if to == component)


def sources(component):
    """{input: (component, output)} feeding the component."""
    return {to_var: (frm, var) for frm, var, to, to_var in CONNECTIONS if to == component}


def element_connections(controller):
    """(from, variable, to, variable) element by element (q[1] .. q[9], ...), the controller
    component named `controller`."""
    def name(component):
        return controller if component == "controller" else component
    return [(name(frm), f"{var}[{i}]", name(to), f"{to_var}[{i}]")
            for frm, var, to, to_var in CONNECTIONS for i in range(1, SIZES[var] + 1)]
