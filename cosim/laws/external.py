"""A user's own controller FMU (FMI 2.0 co-simulation, made by any tool): its modelDescription
checked against the controller interface our laws have (docs/interfaces.md#your-own-controller).

Nothing here instantiates the FMU; cosim/loop/external_instance.py flies it.
"""
from pathlib import Path
import zipfile

from .registry import NAMES as CONTROLLERS

# The loop's controller variables, in its order; their causality, size and units come from the
# one list our own controller FMUs are built from (cosim/fmubuild/controller_variables.py).
INPUTS, OUTPUTS = ("q", "qd", "q_r", "qd_r", "qdd_r"), ("Gamma", "e")
REQUIRED = ("q", "qd", "q_r", "Gamma")


def expected_variables():
    """{name: (causality, unit of each element)} of INPUTS, OUTPUTS and Ts, as ours declare them."""
    from ..fmubuild.controller_variables import controller_io_variables  # here: the runtime loads no build code
    return {v.name: (v.causality, v.element_units()) for v in controller_io_variables()
            if v.name in INPUTS + OUTPUTS + ("Ts",)}


class ControllerInterfaceError(ValueError):
    """The FMU is not a controller the loop can fly; one line per problem."""


class ExternalController(str):
    """A checked controller FMU. The str is its name, the file's name with its suffix
    ('mine.fmu'): it names the run (results folder, run.json, Table 2, a reference) where a
    built-in law's name would, and, ending in .fmu as no registered law's name does, it never
    equals one ('hinf.fmu' is not hinf). digest: the file's sha256, what makes it this FMU."""

    def __new__(cls, path, optional, declares_Ts, model_identifier, name=None, digest=None):
        path = Path(path)
        self = super().__new__(cls, name or path.name)
        self.path = path
        self.name = str(self)
        self.label = f"{self.path.name} (external controller FMU)"
        self.optional = frozenset(optional)     # the optional variables it has, e.g. {"qd_r", "e"}
        self.declares_Ts = declares_Ts
        self.model_identifier = model_identifier
        self.digest = digest
        return self

    def has(self, base):
        return base in REQUIRED or base in self.optional

    def renamed(self, name):
        return type(self)(self.path, self.optional, self.declares_Ts, self.model_identifier, name, self.digest)

    def __reduce__(self):   # a campaign or a worker process gets the same checked FMU
        return (type(self), (self.path, self.optional, self.declares_Ts, self.model_identifier, self.name,
                             self.digest))


assert not any(n.lower().endswith(".fmu") for n in CONTROLLERS), "a law's name must not look like an FMU's"


def file_digest(path):
    import hashlib
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def distinct(controllers):
    """The controllers, each under a name of its own: a law or an FMU (by its content) given
    twice is refused; FMUs of one file name but different contents are all flown, each named
    <stem>-<first 8 digits of its sha256><suffix> (a/pd.fmu, b/pd.fmu: pd-1a2b3c4d.fmu, ...)."""
    seen = {}
    for c in controllers:
        key = getattr(c, "digest", None) or ("law", str(c))
        if key in seen:
            first = seen[key]
            same = f"{first.path} and {c.path} are the same FMU (identical files)" \
                if isinstance(c, ExternalController) and first.path != c.path else f"{getattr(c, 'path', c)} is given twice"
            raise ControllerInterfaceError(f"the same controller twice: {same}")
        seen[key] = c
    names = [str(c) for c in controllers]
    out = [c.renamed(f"{c.path.stem}-{c.digest[:8]}{c.path.suffix}")
           if isinstance(c, ExternalController) and names.count(str(c)) > 1 else c for c in controllers]
    if len({str(c) for c in out}) != len(out):
        raise ControllerInterfaceError(f"two controllers share a name: {', '.join(map(str, out))}")
    return out


def is_fmu_path(text):
    return isinstance(text, (str, Path)) and str(text).lower().endswith(".fmu")


def external(controller):
    """The ExternalController of a .fmu path (checked now) or of one already checked; None for
    anything else (a built-in law's name)."""
    if isinstance(controller, ExternalController):
        return controller
    return check(controller) if is_fmu_path(controller) else None


def resolve(name_or_path):
    """A built-in law's name as it is, or an ExternalController for an existing .fmu file."""
    if isinstance(name_or_path, ExternalController) or name_or_path in CONTROLLERS:
        return name_or_path
    if is_fmu_path(name_or_path):
        return check(name_or_path)
    raise ControllerInterfaceError(f"invalid choice: {str(name_or_path)!r} (a built-in controller: "
                                   f"{', '.join(CONTROLLERS)}, or an existing .fmu file)")


def check(path):
    """The ExternalController of the FMU at path; ControllerInterfaceError naming every problem."""
    from fmpy import read_model_description
    path = Path(path)
    if not path.is_file():
        raise ControllerInterfaceError(f"{path}: no such file" if not path.exists() else f"{path}: not a file")
    try:
        # fmpy's schema validation would stop at the first problem; we name them all below
        md = read_model_description(str(path), validate=False)
    except Exception as e:
        raise ControllerInterfaceError(f"{path}: not a readable FMU:\nmodelDescription.xml: "
                                       f"{' '.join(str(e).split())}") from None
    problems = _fmu_problems(path, md)
    variables = {v.name: v for v in md.modelVariables}
    optional = set()
    expected = expected_variables()
    for base in INPUTS + OUTPUTS:
        causality, units = expected[base]
        found, array_problems = _array_problems(variables, base, causality, units, base in REQUIRED)
        problems += array_problems
        if found and base not in REQUIRED:
            optional.add(base)
    declares_Ts = "Ts" in variables
    if declares_Ts:
        causality, (unit,) = expected["Ts"]
        problems += _variable_problems("Ts", variables["Ts"], causality, unit)
    if not problems:   # what fits our interface must also pass fmpy's validation, which instantiating runs
        problems = _validation_problems(path)
    if problems:
        raise ControllerInterfaceError(f"{path}: not a controller FMU the loop can fly:\n" + "\n".join(problems))
    return ExternalController(path, optional, declares_Ts, md.coSimulation.modelIdentifier, digest=file_digest(path))


def _validation_problems(path):
    from fmpy import read_model_description
    try:
        read_model_description(str(path), validate=True)
    except Exception as e:
        return [f"modelDescription.xml: {' '.join(p.split())}" for p in getattr(e, "problems", [str(e)])]
    return []


def _fmu_problems(path, md):
    if md.fmiVersion != "2.0":
        return [f"fmiVersion: {md.fmiVersion} expected 2.0"]
    if md.coSimulation is None:
        return ["CoSimulation: missing (a Model Exchange only FMU cannot be stepped by the loop)"]
    from fmpy import platform, sharedLibraryExtension
    binary = f"binaries/{platform}/{md.coSimulation.modelIdentifier}{sharedLibraryExtension}"
    with zipfile.ZipFile(path) as z:
        if binary not in z.namelist():
            return [f"{binary}: missing (the FMU has no binary for this platform)"]
    return []


def _array_problems(variables, base, causality, units, required):
    """(present, problems) of the array base[1..n]."""
    n = len(units)
    if base in variables:
        return True, [f"{base}: size: found a scalar expected {n} elements {base}[1]..{base}[{n}]"]
    elements = sorted((k for k in variables if k.startswith(base + "[") and k.endswith("]")), key=_index)
    if not elements:
        return False, [f"{base}: missing"] if required else []
    expected = [f"{base}[{i}]" for i in range(1, n + 1)]
    problems = []
    if elements != expected:
        absent = [e for e in expected if e not in elements]
        detail = f" ({', '.join(absent)} missing)" if absent else ""
        problems.append(f"{base}: size: found {len(elements)} elements expected {n}{detail}")
    for name, unit in zip(expected, units):
        if name in variables:
            problems += _variable_problems(name, variables[name], causality, unit)
    return True, _grouped(problems, base, len([e for e in expected if e in variables]))


def _variable_problems(name, v, causality, unit):
    problems = []
    if v.causality != causality:
        problems.append(f"{name}: causality {v.causality} expected {causality}")
    if v.type != "Real":
        problems.append(f"{name}: type {v.type} expected Real")
    declared = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
    if declared is not None and declared != unit:   # a missing unit is accepted
        problems.append(f"{name}: unit {declared} expected {unit}")
    return problems


def _grouped(problems, base, n_present):
    """One line per problem: 'Gamma: causality local expected output' when every element has
    it, else the elements that have it ('qd[4], qd[5]: unit m expected m/s')."""
    by_what = {}
    for p in problems:
        name, what = p.split(": ", 1)
        by_what.setdefault(what, []).append(name)
    lines = []
    for what, names in by_what.items():
        if len(names) == n_present and n_present > 1 and names[0] != base:
            lines.append(f"{base}: {what}")
        else:
            lines.append(f"{', '.join(names)}: {what}")
    return lines


def _index(name):
    try:
        return int(name[name.index("[") + 1:-1])
    except ValueError:
        return 10 ** 9   # not a number: sorts last, and the size check names the array
