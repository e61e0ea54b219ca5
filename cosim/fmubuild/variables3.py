"""An FMU's variables as FMI 3.0 sees them: each declared variable one Float64, Float32 or
Boolean variable (an array with its size as <Dimension>), over the same scalars the FMI 2.0
wrapper stores. modelDescription.xml (model_description3.py) and the C table
(c_tables3.py) are written from this one list."""
from dataclasses import dataclass

from .controller_variables import WIRE_FLOAT32
from .variables import expand, first_vr

EVENT_INDICATORS = "event_indicators"
SAMPLE_CLOCK = "sample_clock"


@dataclass
class Variable3:
    name: str
    vr: int                 # FMI 3.0 value reference
    kind: str               # time | float64 | float32 | boolean | event_indicators | clock
    first: int              # value reference of the first scalar in the FMI 2.0 layer (clock: its period's)
    count: int              # scalars (array elements)
    var: object = None      # the declared Variable, for a variable the FMI 2.0 FMU has too


def float32_names(definition):
    """Float32 where the value is float32 on the wire: a law's measured state and command."""
    return WIRE_FLOAT32 if hasattr(definition, "LAW") else ()


def fmi3_variables(definition):
    """time (value reference 0, as FMI 3.0 names the independent variable), the declared
    variables in their order from 1, then the variables only FMI 3.0 has: a Model Exchange
    FMU's event indicators (FMI 3.0 reads them as a variable) and a law's sample clock."""
    scalars = expand(definition.VARIABLES)
    wire = float32_names(definition)
    out = [Variable3("time", 0, "time", 0, 1)]
    for var in definition.VARIABLES:
        kind = "boolean" if var.type == "Boolean" else "float32" if var.name in wire else "float64"
        out.append(Variable3(var.name, len(out), kind, first_vr(scalars, var.name), var.size, var))
    n_indicators = getattr(definition, "EVENT_INDICATORS", 0)
    if n_indicators:
        out.append(Variable3(EVENT_INDICATORS, len(out), "event_indicators", 0, n_indicators))
    if hasattr(definition, "LAW"):
        out.append(Variable3(SAMPLE_CLOCK, len(out), "clock", first_vr(scalars, "Ts"), 1))
    return out
