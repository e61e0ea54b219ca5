"""The importer snippets of docs/platforms.md#other-importers run as written on the exported
paper loop, print what the page says they print, and what they print is our master's end
position after 10 s (cosim/exports/jacobi.py in the importer's start convention) to the
printed 9 decimals (5e-10; the importers' round-off is below 1e-11, the two conventions
differ by 7e-5 in z)."""
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cosim import scenario
from cosim.exports.jacobi import run_jacobi

PAGE = Path(__file__).resolve().parents[1] / "docs" / "platforms.md"
SNIPPET = re.compile(r"```python\n(# (\S+):.*?\n)# prints: (.*?)\n```", re.DOTALL)
START = {"libcosim": "propagated", "Ecos": "propagated", "fmpy.ssp": "zeros"}
MODULE = {"libcosim": "libcosimpy", "Ecos": "ecospy", "fmpy.ssp": "fmpy"}
SECONDS, PRINTED = 10.0, 5e-10


def snippets():
    """{importer: (code, the line the page says it prints)} of the section's Python blocks."""
    section = PAGE.read_text().split('<a id="other-importers"></a>', 1)[1].split("<a id=", 1)[0]
    return {m.group(2): (m.group(1), m.group(3)) for m in SNIPPET.finditer(section)}


def test_the_page_has_one_snippet_per_importer():
    assert sorted(snippets()) == sorted(START)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """Where the page's export command wrote paper-winf.ssp."""
    from cosim.cli import main
    out = tmp_path_factory.mktemp("snippets")
    assert main(["export-ssp", "paper", "--controller", "winf", "--out", str(out / "paper-winf.ssp")]) == 0
    return out


@pytest.fixture(scope="module")
def end_positions(fmus):
    s = scenario.load("paper")
    s.stop_time = SECONDS
    return {start: run_jacobi(fmus, s, "winf", 1e-3, SECONDS, initial=start)[-1, 4:7] for start in set(START.values())}


@pytest.mark.parametrize("importer", sorted(START))
def test_snippet_prints_our_master_s_end_position(importer, folder, end_positions):
    pytest.importorskip(MODULE[importer], reason="the test extra (pip install -e '.[test]') has it")
    code, said = snippets()[importer]
    run = subprocess.run([sys.executable, "-c", code], cwd=folder, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == said
    printed = np.array([float(v) for v in said.split(":")[1].split()])
    assert np.max(np.abs(printed - end_positions[START[importer]])) <= PRINTED
    other = "zeros" if START[importer] == "propagated" else "propagated"
    assert np.max(np.abs(printed - end_positions[other])) > 100 * PRINTED   # the convention shows
