"""The argument order of the generated functions, for the hand-written C: one #define per
input and output index, by name, read from the CasADi Functions themselves (so the C and the
Function cannot disagree on which pointer goes where).

A function `f` gets F_IN_<input>, F_N_IN, F_OUT_<output>, F_N_OUT (F = f upper-cased). The
law's sample function, the one the definition names SAMPLE_FUNCTION, gets the names the shared
controller core uses whatever the law: SAMPLE_FUNCTION (the C function), SAMPLE_IN_*, SAMPLE_OUT_*;
its forward derivative, which the build generates beside it (generated_functions), gets
SAMPLE_FWD_FUNCTION, SAMPLE_FWD_IN_*, SAMPLE_FWD_OUT_* (fmi2GetDirectionalDerivative's)."""
from ..laws.signature import SAMPLE_INPUTS, SAMPLE_OUTPUTS
from .c_tables import c_name
from .definitions import BuildError
from .variables import continuous_states


def _check_sample_signature(identifier, f):
    """The core sets exactly SAMPLE_INPUTS and reads SAMPLE_OUTPUTS: a missing name would not
    compile (or be read from a stale pointer), an extra one would be left unset."""
    for kind, have, want in (("input", f.name_in(), SAMPLE_INPUTS), ("output", f.name_out(), SAMPLE_OUTPUTS)):
        missing = [n for n in want if n not in have]
        extra = [n for n in have if n not in want]
        if missing or extra:
            raise BuildError(f"{identifier}: sample function {f.name()} does not have the controller core's "
                             f"{kind}s {', '.join(want)}" + (f"; missing {', '.join(missing)}" if missing else "")
                             + (f"; not set by the core: {', '.join(extra)}" if extra else ""))


def _index_lines(prefix, f):
    lines = [f"#define {prefix}_IN_{c_name(n)} {i}" for i, n in enumerate(f.name_in())]
    lines.append(f"#define {prefix}_N_IN {f.n_in()}")
    lines += [f"#define {prefix}_OUT_{c_name(n)} {i}" for i, n in enumerate(f.name_out())]
    lines.append(f"#define {prefix}_N_OUT {f.n_out()}")
    return lines


def provides_directional_derivative(definition, interface="CoSimulation"):
    """In co-simulation a sampled controller answers fmi2GetDirectionalDerivative
    (fmu/common/sampled_controller.c) from its sample function's forward derivative; in Model
    Exchange an FMU with continuous states does, from its derivatives' forward derivative
    (fmu/plant/plant_model.c). Nothing else does."""
    if interface == "ModelExchange":
        return bool(continuous_states(definition.VARIABLES)[0])
    return getattr(definition, "SAMPLE_FUNCTION", None) is not None


def generated_functions(definition):
    """The definition's functions, and the forward derivative of its sample function generated
    from that very Function (so the derivative and the law cannot disagree)."""
    functions = list(definition.functions())
    if provides_directional_derivative(definition, "CoSimulation"):
        from ..laws.structure import sample_forward    # CasADi, only when generating
        functions += [sample_forward(f) for f in functions if f.name() == definition.SAMPLE_FUNCTION]
    return functions


def function_index_macros(definition, functions):
    """#define lines for the generated header; BuildError if the sample function named by the
    definition is missing or does not have the core's signature."""
    sample_name = getattr(definition, "SAMPLE_FUNCTION", None)
    names = [f.name() for f in functions]
    if sample_name is not None and sample_name not in names:
        raise BuildError(f"{definition.IDENTIFIER}: SAMPLE_FUNCTION {sample_name!r} is not among the generated "
                         f"functions ({', '.join(names)})")
    indicators = [f for f in functions if f.name() == f"{definition.IDENTIFIER}_event_indicators"]
    declared = getattr(definition, "EVENT_INDICATORS", 0)
    if indicators and indicators[0].numel_out(0) != declared:
        raise BuildError(f"{definition.IDENTIFIER}: EVENT_INDICATORS = {declared}, and the generated "
                         f"{indicators[0].name()} gives {indicators[0].numel_out(0)}")
    lines = []
    for f in functions:
        if f.name() == sample_name:
            _check_sample_signature(definition.IDENTIFIER, f)
            lines.append(f"#define SAMPLE_FUNCTION {sample_name}")
            lines += _index_lines("SAMPLE", f)
        elif sample_name is not None and f.name() == f"{sample_name}_fwd":
            lines.append(f"#define SAMPLE_FWD_FUNCTION {f.name()}")
            lines += _index_lines("SAMPLE_FWD", f)
        else:
            lines += _index_lines(c_name(f.name()).upper(), f)
    return lines
