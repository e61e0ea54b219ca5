"""Every pointer from the code into docs/ lands on an existing page and anchor, the pages'
own links too, and nothing points at specification files outside the repository."""
from pathlib import Path
import re

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
CODE_DIRS = ("cosim", "fmu", "tests", "benchmarks")
CODE_SUFFIXES = {".py", ".c", ".h", ".toml"}
DOC_REFERENCE = re.compile(r"docs/([\w-]+\.md)(?:#([\w-]+))?")
PAGE_LINK = re.compile(r"\]\(([\w-]+\.md)?(?:#([\w-]+))?\)")
# How the code used to cite the specification: "(spec cosim.md, ...)", "the spec's", "(spec)";
# in the code also one of its page names without docs/ in front (the pages link each other bare).
SPEC_WORDS = r"\(spec\b|\bspec[:')]|\bthe spec\b|shared/spec"
SPEC_IN_DOCS = re.compile(SPEC_WORDS)
SPEC_IN_CODE = re.compile(SPEC_WORDS + r"|(?<!docs/)\b(?:cosim|interfaces|controllers|model)\.md\b")


def code_files():
    files = [ROOT / "build.py"] + [p for d in CODE_DIRS for p in (ROOT / d).rglob("*")
                                   if p.suffix in CODE_SUFFIXES and "__pycache__" not in p.parts]
    return [p for p in files if p.resolve() != Path(__file__).resolve()]


def slug(heading):
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def anchors(page):
    text = page.read_text()
    explicit = set(re.findall(r'<a id="([\w-]+)"></a>', text))
    return explicit | {slug(h) for h in re.findall(r"^#+ (.+)$", text, re.MULTILINE)}


def references():
    """(file, line number, page, anchor or None) of every docs/ reference in the code."""
    out = []
    for f in code_files():
        for n, line in enumerate(f.read_text(errors="replace").splitlines(), 1):
            out += [(f.relative_to(ROOT), n, page, anchor) for page, anchor in DOC_REFERENCE.findall(line)]
    return out


def test_the_code_points_into_the_docs():
    assert len(references()) >= 20   # the scan sees them (the code cites the docs throughout)


def test_slug_follows_github():
    assert slug("Eqs. 2-4: the DH table") == "eqs-2-4-the-dh-table"


@pytest.mark.parametrize("where, line, page, anchor", references(), ids=lambda v: str(v))
def test_every_docs_reference_resolves(where, line, page, anchor):
    target = DOCS / page
    assert target.is_file(), f"{where}:{line} cites docs/{page}, which does not exist"
    if anchor:
        assert anchor in anchors(target), f"{where}:{line} cites docs/{page}#{anchor}: no such anchor"


def test_links_between_the_pages_resolve():
    broken = []
    for page in DOCS.glob("*.md"):
        for target, anchor in PAGE_LINK.findall(page.read_text()):
            linked = DOCS / target if target else page
            if not linked.is_file() or (anchor and anchor not in anchors(linked)):
                broken.append(f"{page.name} -> {target}#{anchor}")
    assert broken == []


def _matches(files, pattern):
    return [f"{f.relative_to(ROOT)}:{n}: {line.strip()}" for f in files
            for n, line in enumerate(f.read_text(errors="replace").splitlines(), 1) if pattern.search(line)]


def test_no_reference_to_specification_files_remains():
    assert _matches(code_files(), SPEC_IN_CODE) == []
    assert _matches(sorted(DOCS.glob("*.md")), SPEC_IN_DOCS) == []


def test_the_spec_patterns_catch_the_old_citations():
    for old in ('"""The serial link (spec cosim.md, "The serial link").', "(spec: -sin(theta) in row 1)",
                "the figures the spec lists (controllers.md)", "below 1e-6 (spec), measured"):
        assert SPEC_IN_CODE.search(old), old
