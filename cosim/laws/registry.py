"""The control laws the project flies, one record each, in Table 2's column order. Every
consumer (scenarios, the FMU definitions, the PIL protocol and the firmware's law table,
stability, figures, Table 2, campaigns, cross-check, benchmarks) reads the laws from here;
tests/test_names_one_source.py fails on a law named anywhere else.

Loads no CasADi: a record names the module that defines the law (`Law.module`), imported only
by what needs the law itself.

A law's tuning entries are its FMU's tuning variables, in their order there. `reads` names the
entries the sampled law takes as its tuning vector, in that order; they are adjacent in the
entries (the FMU hands the law one run of values). Entries marked `calculated` are computed by
the FMU at initialization from the others (W-infinity's Riccati solution): read, never set.
"""
from dataclasses import dataclass
import importlib
import math

from ..columns import Q_NAMES, QC_NAMES
from . import lqr_gains as _lqr_gains

N_CONTROLLED = len(QC_NAMES)                  # psi, x, y, z, b1, b2, b3
N_STABILIZED = len(Q_NAMES) - N_CONTROLLED    # phi, theta


@dataclass(frozen=True)
class Tuning:
    """One tuning variable: a number (`scalar`) or a vector of `size` values."""
    name: str
    description: str
    default: tuple = None        # None for a calculated entry
    size: int = 1
    scalar: bool = False
    calculated: bool = False
    positive: bool = True        # the FMU refuses a value <= 0
    minimum: float = -math.inf
    maximum: float = math.inf
    unit: object = "1"           # the FMU variable's: a unit, one per element, or None (mixed units)

    def __post_init__(self):
        if self.default is not None and len(self.default) != self.size:
            raise ValueError(f"{self.name}: {len(self.default)} default values for size {self.size}")

    def default_value(self):
        """As a scenario writes it: a number for a scalar, a list else."""
        return self.default[0] if self.scalar else list(self.default)


@dataclass(frozen=True)
class Law:
    name: str                    # the FMU's model identifier, the scenarios' and the CLI's name
    label: str                   # figures' and tables' name
    colour: str                  # figures' colour (matplotlib)
    pil_id: int                  # the law's number in the PIL protocol's START frame
    module: str                  # the CasADi definition
    description: str             # the FMU's
    tuning: tuple                # Tuning entries, in the FMU's variable order
    reads: tuple                 # the entries the law's tuning vector holds, in its order
    check: object = None         # (tuning values) -> (entry, reason) the FMU also refuses, or None
    sample_goal_us: float = None  # benchmarks/generated_code.py: the generated sample's goal (us)
    computed_torque: bool = True  # ends in the computed-torque map, whose solve can be chosen (solves.py)

    def __post_init__(self):
        names = [t.name for t in self.tuning]
        start = names.index(self.reads[0]) if self.reads and self.reads[0] in names else -1
        if start < 0 or tuple(names[start:start + len(self.reads)]) != tuple(self.reads):
            raise ValueError(f"{self.name}: the entries it reads {self.reads} are not adjacent entries")

    @property
    def sample_name(self):
        """The generated sampled law the controller core and the firmware call."""
        return f"{self.name}_sample"

    def entry(self, name):
        return next(t for t in self.tuning if t.name == name)

    def settable(self):
        """The entries a scenario may set."""
        return tuple(t for t in self.tuning if not t.calculated)

    def defaults(self):
        """{name: value} of the settable entries, as a scenario writes them."""
        return {t.name: t.default_value() for t in self.settable()}

    def with_defaults(self, overrides):
        """The settable entries' values: overrides over the defaults, vectors as lists."""
        return {k: (v if self.entry(k).scalar else list(v)) for k, v in {**self.defaults(), **overrides}.items()}

    def layout(self):
        """{entry: slice} of the law's tuning vector."""
        out, start = {}, 0
        for name in self.reads:
            size = self.entry(name).size
            out[name] = slice(start, start + size)
            start += size
        return out

    def tuning_size(self):
        return sum(self.entry(n).size for n in self.reads)

    def definition(self):
        """The law's module (imports CasADi)."""
        return importlib.import_module(self.module)


class UnknownLaw(ValueError):
    pass


def _hinf_gamma_bound(values):
    """Its gains take sqrt(gamma^2 - w^2): gamma must exceed both input weights."""
    bound = max(values["w_us"], values["w_uc"])
    if not values["gamma"] > bound:
        return "gamma", f"= {values['gamma']!r} must exceed max(w_us, w_uc) = {bound!r}"
    return None


def _scalar(name, value, description):
    return Tuning(name, description, default=(value,), scalar=True)


def _per_dof(name, values, description):
    return Tuning(name, description, default=tuple(values), size=len(values))


def _riccati(name, description):
    return Tuning(name, description, size=N_CONTROLLED, calculated=True, positive=False)


LAWS = (
    Law("hinf", "H-infinity", "tab:red", 1, "cosim.laws.hinf",
        "Sampled nonlinear H-infinity trajectory-tracking controller of the aerial manipulator",
        (_scalar("w_us", 0.55, "weight of the stabilized DOF's input"),
         _scalar("w_uc", 8.45, "weight of the controlled DOF's input"),
         _scalar("w_1s", 3.2, "state weight w1 of the stabilized DOF"),
         _scalar("w_1c", 0.55, "state weight w1 of the controlled DOF"),
         _scalar("w_2c", 0.75, "state weight w2 of the controlled DOF"),
         _scalar("w_3c", 2.75, "state weight w3 of the controlled DOF"),
         _scalar("gamma", 20.0, "attenuation level; must exceed max(w_us, w_uc)")),
        reads=("w_us", "w_uc", "w_1s", "w_1c", "w_2c", "w_3c", "gamma"),
        check=_hinf_gamma_bound, sample_goal_us=10.0),
    Law("winf", "W-infinity", "tab:blue", 2, "cosim.laws.winf",
        "Sampled nonlinear W-infinity trajectory-tracking controller of the aerial manipulator",
        # Upsilon_0,1 of the stabilized DOF (phi, theta), Lambda_0..3 of the controlled DOF.
        (_per_dof("Y0", [50.0] * N_STABILIZED, "weight Upsilon_0 of the stabilized DOF (phi, theta)"),
         _per_dof("Y1", [1.0] * N_STABILIZED, "weight Upsilon_1 of the stabilized DOF"),
         _per_dof("L3", [0.01] * N_CONTROLLED, "weight Lambda_3 (input) of the controlled DOF"),
         _riccati("Qw", "Riccati solution Q (eqs. 42-43), per controlled DOF"),
         _riccati("Kw", "Riccati solution K (eqs. 42-43), per controlled DOF"),
         _riccati("F", "integral gain sqrt(L0 L3), per controlled DOF"),
         _per_dof("L0", [0.35, 0.001, 0.001, 0.001, 0.05, 0.08, 0.08],
                  "weight Lambda_0 (integral of the error) of the controlled DOF"),
         _per_dof("L1", [1.0, 1.0, 1.0, 1.0, 0.1, 0.1, 0.1], "weight Lambda_1 (error) of the controlled DOF"),
         # The printed list has six entries; b3's is taken equal to b2's (docs/departures.md).
         _per_dof("L2", [0.1, 0.01, 0.01, 1.0, 0.1, 0.1, 0.1],
                  "weight Lambda_2 (error rate) of the controlled DOF")),
        reads=("Y0", "Y1", "L3", "Qw", "Kw", "F"), sample_goal_us=5.0),
    # A linear baseline (docs/baseline.md): LQR with integral action at the folded hover; its
    # defaults are the design at the default parameters, kept in lqr_gains.py.
    Law("lqr", "LQR", "tab:green", 3, "cosim.laws.lqr",
        "Sampled linear LQR baseline with integral action, designed at the folded hover",
        (Tuning("K", "state-feedback gain on z = [q_s - qs0; e; q_s'; e'; int e], 7x25 row-major",
                default=tuple(_lqr_gains.K), size=len(_lqr_gains.K), positive=False, unit=None),
         Tuning("Gamma0", "the input at the design hover", default=tuple(_lqr_gains.Gamma0),
                size=len(_lqr_gains.Gamma0), positive=False, unit=("N",) * 4 + ("N.m",) * 3),
         Tuning("qs0", "roll and pitch at the design hover", default=tuple(_lqr_gains.qs0),
                size=len(_lqr_gains.qs0), positive=False, unit="rad")),
        reads=("K", "Gamma0", "qs0"), sample_goal_us=2.0, computed_torque=False),
)

NAMES = tuple(law.name for law in LAWS)
DEFAULT = "winf"                 # a scenario's controller when it names none
PAPER_RATIO = ("hinf", "winf")   # Table 2's ratio in the paper: the first's index over the second's


def law(name):
    """The record of a registered law; UnknownLaw names the known ones."""
    for candidate in LAWS:
        if candidate.name == name:
            return candidate
    raise UnknownLaw(f"unknown controller {name!r}; known: {', '.join(NAMES)}")


def _check():
    if len(set(NAMES)) != len(NAMES) or len({x.pil_id for x in LAWS}) != len(LAWS):
        raise ValueError("two laws share a name or a PIL id")
    if DEFAULT not in NAMES or not set(PAPER_RATIO) <= set(NAMES):
        raise ValueError("the default law or the paper's pair is not registered")


_check()
