"""An FMU's variables, declared once in Python; the build writes both modelDescription.xml
and the C tables of the shared wrapper from the same list, so the two cannot disagree."""
from dataclasses import dataclass, field
import math

# SI base-unit exponents of every unit the project uses (FMI 2.0 <BaseUnit>).
UNITS = {
    "s": {"s": 1},
    "m": {"m": 1},
    "kg": {"kg": 1},
    "rad": {"rad": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "kg.m2": {"kg": 1, "m": 2},
    "N.s2": {"kg": 1, "m": 1},
    "N.m.s2": {"kg": 1, "m": 2},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "1": {},
}


@dataclass
class Variable:
    """One variable, or an array of `size` scalars named name[1]..name[size]."""
    name: str
    causality: str            # parameter | calculatedParameter | input | output | local
    variability: str          # fixed | tunable | discrete | continuous
    description: str
    start: list = None        # one value per element, or None (initial="calculated")
    unit: object = None       # a unit name, or a list of one per element
    size: int = 1
    type: str = "Real"        # Real | Boolean
    positive: bool = False
    min: float = -math.inf
    max: float = math.inf
    depends_on: list = field(default_factory=list)  # inputs an output depends on directly
    # Or, where each element depends on its own few: one list of input element names per element.
    element_depends_on: list = None
    # Model Exchange: the variable whose time derivative this one is, element by element (its
    # elements are then the continuous states, in declaration order).
    derivative_of: str = None

    def element_names(self):
        if self.size == 1 and not self.name.endswith("]"):
            return [self.name]
        return [f"{self.name}[{i + 1}]" for i in range(self.size)]

    def element_units(self):
        if isinstance(self.unit, (list, tuple)):
            return list(self.unit)
        return [self.unit] * self.size


@dataclass
class Scalar:
    name: str
    vr: int
    index: int                # 1-based position in ModelVariables
    var: Variable
    element: int

    @property
    def start(self):
        return None if self.var.start is None else self.var.start[self.element]

    @property
    def unit(self):
        return self.var.element_units()[self.element]


def expand(variables):
    """Scalars in declaration order, value references counted per type from 0."""
    scalars, next_vr, index = [], {"Real": 0, "Boolean": 0}, 1
    for var in variables:
        if var.start is not None and len(var.start) != var.size:
            raise ValueError(f"{var.name}: {len(var.start)} start values for {var.size} elements")
        for k, name in enumerate(var.element_names()):
            scalars.append(Scalar(name, next_vr[var.type], index, var, k))
            next_vr[var.type] += 1
            index += 1
    return scalars


def first_vr(scalars, name):
    """Value reference of the first element of a declared variable."""
    for s in scalars:
        if s.var.name == name:
            return s.vr
    raise KeyError(name)


def continuous_states(variables):
    """(states, derivatives): the scalars that are Model Exchange states, in value-reference
    order, and for each the scalar that is its derivative; ([], []) for a co-simulation-only
    FMU. The wrapper reads the states as one block, so they must be adjacent."""
    by_name = {s.name: s for s in expand(variables)}
    pairs = []
    for var in variables:
        if var.derivative_of is not None:
            of = next(v for v in variables if v.name == var.derivative_of)
            if of.size != var.size:
                raise ValueError(f"{var.name} has {var.size} elements, {of.name} {of.size}")
            pairs += [(by_name[x], by_name[d]) for x, d in zip(of.element_names(), var.element_names())]
    pairs.sort(key=lambda pair: pair[0].vr)
    vrs = [x.vr for x, _ in pairs]
    if vrs and vrs != list(range(vrs[0], vrs[0] + len(vrs))):
        raise ValueError("the continuous states must be adjacent Real variables")
    return [x for x, _ in pairs], [d for _, d in pairs]
