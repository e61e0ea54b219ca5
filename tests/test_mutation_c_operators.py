"""The mechanical C mutator (tools/mutation/c_operators.py): the operators give the expected
mutants on a snippet, never inside comments, strings or preprocessor lines, and each mutant
applies to exactly the text it names."""
from pathlib import Path
import sys

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools" / "mutation"))

import c_operators  # noqa: E402
import mechanical  # noqa: E402

SNIPPET = r'''#include <stdio.h>
#define LIMIT (3 < 4)
/* a comment: a < b && !c, return 1; */
static int f(int a, const double *p, int n)
{
    const char *s = "x < y || 2"; // b >= 7
    if (a <= 0) return -1;
    for (int i = 0; i < n; i++) {
        if (!p[i]) { return 2; }
    }
    double buf[8];
    (void)buf;
    return a * 2 + n;
}
'''


def by_text(ms):
    return {(m.line, m.original, m.replacement) for m in ms}


def test_each_operator_gives_its_mutants_at_the_right_place():
    ms = c_operators.mutants(SNIPPET, "snippet.c")
    found = by_text(ms)
    assert {(7, "<=", "<"), (7, "<=", ">"), (8, "<", "<="), (8, "<", ">=")} <= found      # ror
    assert {(13, "*", "/"), (13, "+", "-")} <= found                                      # aor, binary
    assert (9, "!", "") in found                                                          # not removed
    assert {(7, "0", "1"), (13, "2", "1"), (13, "2", "3")} <= found                       # constants
    assert (7, "return -1;", "(void)0;") in found and (9, "return 2;", "(void)0;") in found  # early returns
    assert not any(m.line == 13 and m.operator == "ret" for m in ms), "the last return is not early"
    le = next(m for m in ms if m.line == 7 and m.original == "<=")
    assert (le.column, le.code) == (11, "if (a <= 0) return -1;")


def test_comments_strings_preprocessor_declarations_and_unary_operators_are_not_mutated():
    ms = c_operators.mutants(SNIPPET, "snippet.c")
    assert not [m for m in ms if m.line in (1, 2, 3)], "#include, #define and a comment are left alone"
    assert not [m for m in ms if m.line == 6], "a string and a // comment are left alone"
    assert not [m for m in ms if m.line == 11], "an array's size in its declaration is left alone"
    assert not [m for m in ms if m.line == 4 and m.original == "*"], "a pointer declarator is not a product"
    assert (7, "-", "+") not in by_text(ms), "a unary minus is not a subtraction"


def test_a_mutant_changes_exactly_its_text_and_refuses_a_changed_file():
    ms = c_operators.mutants(SNIPPET, "snippet.c")
    m = next(m for m in ms if m.line == 8 and m.original == "<" and m.replacement == "<=")
    mutated = m.apply(SNIPPET)
    assert mutated.splitlines()[7] == "    for (int i = 0; i <= n; i++) {"
    assert mutated.splitlines()[:7] == SNIPPET.splitlines()[:7]
    with pytest.raises(ValueError):
        m.apply(SNIPPET.replace("i < n", "i != n"))
    assert m.ident == "snippet.c:8:23 '<' -> '<='"


def test_every_equivalent_entry_names_exactly_one_mutant_of_the_source():
    """An entry whose line was edited away would silently stop excluding anything; one that
    matches two lines would exclude a mutant nobody judged."""
    root = Path(__file__).resolve().parents[1]
    equivalent = mechanical.load_equivalent()
    matches = {key: 0 for key in equivalent}
    for f in {key[0] for key in equivalent}:
        text = (root / f).read_text()
        for m in c_operators.mutants(text, f):
            for key in mechanical.equivalent_matches(m, text, equivalent):
                matches[key] += 1
    assert all(n == 1 for n in matches.values()), {k: n for k, n in matches.items() if n != 1}
    assert all(reason.strip() for reason in equivalent.values())


def test_every_target_file_is_our_own_c_and_exists():
    root = Path(__file__).resolve().parents[1]
    for target in mechanical.load_targets():
        for f in target.files:
            assert (root / f).is_file(), f
            assert "generated" not in f
        for t in target.tests + target.always + target.last:
            assert (root / t).is_file(), t


def test_the_facts_equivalent_mutants_rest_on_still_hold():
    """equivalent.toml's instance.c entry holds only while no FMU variable has a finite maximum."""
    import math
    from cosim.artifacts import FMU_NAMES
    from cosim.fmubuild.definitions import load_definition
    finite = [(fmu, v.name) for fmu in FMU_NAMES for v in load_definition(fmu).VARIABLES
              if math.isfinite(getattr(v, "max", math.inf))]
    assert not finite, f"{finite} declare a maximum: the '>' -> '>=' entry of instance.c in equivalent.toml must go"


def test_no_fmu_has_two_booleans():
    """equivalent.toml's fmu_state.c entries on the Booleans' offsets hold only for one Boolean."""
    from cosim.artifacts import FMU_NAMES
    from cosim.fmubuild.definitions import load_definition
    from cosim.fmubuild.variables import expand
    counts = {fmu: sum(s.var.type == "Boolean" for s in expand(load_definition(fmu).VARIABLES)) for fmu in FMU_NAMES}
    assert max(counts.values()) <= 1, f"{counts}: the Boolean offset entries of fmu_state.c in equivalent.toml must go"


def test_the_fmu_patch_tool_imports_and_knows_both_interfaces_binary_folders():
    import fmu_patch
    from cosim.fmubuild.platforms import HOST
    assert fmu_patch.FOLDER_OF["linux64"] is HOST and fmu_patch.FOLDER_OF["x86_64-linux"] is HOST
