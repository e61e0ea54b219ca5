"""The scripts outside the suite (benchmarks, build.py, the reference generator, the mutation
tool) import names from the package that exist: they run rarely, so a moved function would
otherwise be found only by whoever next measures something."""
import ast
import importlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted([*ROOT.glob("benchmarks/*.py"), ROOT / "build.py", ROOT / "tests" / "references" / "generate.py",
                  *ROOT.glob("tools/*/*.py")])


def package_imports(path):
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "cosim":
            yield node.module, [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            yield from ((a.name, []) for a in node.names if a.name.split(".")[0] == "cosim")


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_package_name_a_script_imports_exists(script):
    missing = []
    for module_name, names in package_imports(script):
        module = importlib.import_module(module_name)
        for name in names:
            if not hasattr(module, name) and importlib.util.find_spec(f"{module_name}.{name}") is None:
                missing.append(f"{module_name}.{name}")
    assert missing == []


def test_the_check_sees_a_moved_name(tmp_path):
    script = tmp_path / "old.py"
    script.write_text("from cosim.fmubuild.builder import build_all\n")
    assert list(package_imports(script)) == [("cosim.fmubuild.builder", ["build_all"])]
    assert not hasattr(importlib.import_module("cosim.fmubuild.builder"), "build_all")
