"""Every file-scope struct initializer in our C names its fields (designated
initializers), so a reordered or added field cannot shift the values into the wrong ones."""
from pathlib import Path
import re
import zipfile

import pytest

ROOT = Path(__file__).resolve().parents[1]
# A file-scope initializer of a struct, or of an array of structs: what follows its first brace(s).
STRUCT_INIT = re.compile(r"^(?:(?:static )?const |\} )[^=;()]*=\s*\{\s*(\{\s*)?(\S)", re.M)
ROW = re.compile(r"^\s*\{(\S)", re.M)


def _struct_initializers(text):
    return [(m.group(0), m.group(2)) for m in STRUCT_INIT.finditer(text) if m.group(1) or not
            re.match(r"[-\d\"'{]", m.group(2))]


def test_hand_written_struct_initializers_are_designated():
    found = 0
    for c in sorted([*(ROOT / "fmu").rglob("*.[ch]"), *(ROOT / "tests" / "c").glob("*.[ch]"),
                     *(ROOT / "cosim").glob("*.c")]):
        for head, first in _struct_initializers(c.read_text()):
            found += 1
            assert first == ".", f"{c.relative_to(ROOT)}: {head!r}"
    assert found >= 7     # model_info x3, controller_law x2, the log category table, a harness's callbacks


@pytest.mark.parametrize("name", ["plant", "hinf", "winf", "mission"])
def test_generated_variable_tables_are_designated(fmus, name):
    with zipfile.ZipFile(fmus[name]) as z:
        header = z.read("sources/model_variables.h").decode()
    rows = ROW.findall(header)
    assert len(rows) >= 4 and set(rows) == {"."}
