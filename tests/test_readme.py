"""The README is the front door: short, its commands the ones CI and the CLI have, and every
relative link in it and in the pages it leads to lands on an existing file and anchor."""
import argparse
from pathlib import Path
import re

import pytest

from cosim.cli import parser
from test_docs_references import anchors

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAGES = [README, *sorted((ROOT / "docs").glob("*.md")), ROOT / "benchmarks" / "README.md",
         ROOT / "tools" / "mutation" / "README.md"]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
FENCE = re.compile(r"^```.*?^```", re.MULTILINE | re.DOTALL)
MAX_LINES = 150
QUICK_START = "python3 -m pip install -e '.[build]' && uam-cosim compare paper"
TEST_COMMAND = "python3 -m pip install -e '.[test]' && python3 -m pytest -q"


def relative_links(page):
    return relative_links_in(page.read_text())


def relative_links_in(text):
    """(target file or None for the page itself, anchor or None) of every relative link, code
    blocks left out."""
    out = []
    for target in LINK.findall(FENCE.sub("", text)):
        if re.match(r"[a-z]+:", target) or target.startswith("/"):
            continue   # http:, https:, mailto: and absolute paths are not the repository's
        path, _, anchor = target.partition("#")
        out.append((path or None, anchor or None))
    return out


def test_the_readme_is_at_most_150_lines():
    assert len(README.read_text().splitlines()) <= MAX_LINES


def test_the_pages_are_all_there():
    assert all(p.is_file() for p in PAGES)


def test_the_link_scan_sees_links():
    assert len(relative_links(README)) >= 20
    assert relative_links(README)[0] == ("docs/platforms.md", "where-the-fmus-are-built")
    assert relative_links_in("[a](x.md#b) [c](#d) [e](https://f.org/g.md)\n```\n[j](k)\n```") == [
        ("x.md", "b"), (None, "d")]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves(page):
    broken = []
    for path, anchor in relative_links(page):
        target = (page.parent / path).resolve() if path else page
        if not target.exists():
            broken.append(f"{path}: no such file")
        elif anchor and (target.suffix != ".md" or anchor not in anchors(target)):
            broken.append(f"{path or ''}#{anchor}: no such anchor")
    assert broken == []


def test_every_docs_page_is_in_the_readme_s_map():
    section = README.read_text().split("## Documentation", 1)[1]
    listed = {path for path, _ in relative_links_in(section)}
    assert {f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md")} <= listed


def subcommands():
    actions = [a for a in parser()._actions if isinstance(a, argparse._SubParsersAction)]
    return sorted(actions[0].choices)


def test_every_command_has_its_line():
    section = README.read_text().split("## Command line", 1)[1].split("\n## ", 1)[0]
    lines = [line for line in section.splitlines() if line.startswith("- `")]
    named = [re.match(r"- `([\w-]+)", line).group(1) for line in lines]
    assert sorted(named) == subcommands()   # one line each, no command missing or twice
    assert len(subcommands()) == 14


def test_the_quick_start_is_the_installed_command():
    text = README.read_text()
    assert f"```sh\n{QUICK_START}\n```" in text
    assert 'uam-cosim = "cosim.cli:main"' in (ROOT / "pyproject.toml").read_text()


def test_ci_runs_the_readme_s_test_command():
    assert f"```sh\n{TEST_COMMAND}\n```" in README.read_text()
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    install, run = TEST_COMMAND.split(" && ")
    pip, editable = install.split(" -e ")
    assert any(line.startswith(pip) and line.endswith(f"-e {editable}") for line in ci)
    assert run in ci


@pytest.mark.parametrize("path", [".venv/bin/python", "venv/lib/site.py"])
def test_a_virtual_environment_in_the_checkout_is_ignored_by_git(path):
    """`python3 -m venv .venv` in the checkout, as most users do, leaves git's status clean."""
    import shutil
    import subprocess
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    assert subprocess.run(["git", "check-ignore", "-q", path], cwd=ROOT).returncode == 0, f"{path} is not ignored"
