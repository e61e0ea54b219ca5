"""One arrow between build and runtime: no import cycle among the package's modules, and the
runtime modules load neither CasADi nor the build system when imported."""
import ast
import json
from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "cosim"
# what flies and reports from a wheel's prebuilt FMUs, without CasADi, is among them
RUNTIME = ("cosim.scenario", "cosim.loop.link", "cosim.loop.master", "cosim.exports.jacobi", "cosim.results.indexes",
           "cosim.report.kinematics", "cosim.pil.protocol", "cosim.artifacts", "cosim.prebuilt")


def _module_name(path):
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _resolve(name, modules):
    """The longest prefix of a dotted name that is one of the package's modules."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        if ".".join(parts[:i]) in modules:
            return ".".join(parts[:i])
    return None


def _statements(tree, in_functions):
    """The import statements Python runs when the module is imported (top level, and under a
    top-level if/try), or with in_functions every import statement in the file."""
    if in_functions:
        yield from (n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom)))
        return
    todo = list(tree.body)
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.If, ast.Try)):
            todo += node.body + node.orelse + getattr(node, "finalbody", []) + \
                [s for h in getattr(node, "handlers", []) for s in h.body]
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node


def import_graph(in_functions=False):
    """{module: set of the package's modules it imports}."""
    files = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph = {}
    for name, path in files.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        deps = set()
        for node in _statements(ast.parse(path.read_text()), in_functions):
            if isinstance(node, ast.Import):
                deps |= {_resolve(a.name, files) for a in node.names}
                continue
            base = node.module or ""
            if node.level:
                anchor = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{anchor}.{base}" if base else anchor
            deps |= {_resolve(f"{base}.{a.name}", files) for a in node.names} | {_resolve(base, files)}
        graph[name] = _with_parents(name, deps - {None, name}, files)
    return graph


def _with_parents(name, deps, modules):
    """deps and the packages above each: importing cosim.api.flight first runs
    cosim/api/__init__.py, and whatever that imports (a package of the importer's own is
    already running, so it adds nothing)."""
    own = {name.rsplit(".", k)[0] for k in range(1, name.count(".") + 1)} | {name}
    out = set(deps)
    for d in deps:
        out |= {p for p in (d.rsplit(".", k)[0] for k in range(1, d.count(".") + 1)) if p in modules} - own
    return out


def find_cycle(graph):
    """One import cycle as a list of modules, or None."""
    state, stack = {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for d in sorted(graph.get(m, ())):
            if state.get(d) == "open":
                return stack[stack.index(d):] + [d]
            if d not in state and (cycle := visit(d)):
                return cycle
        stack.pop()
        state[m] = "done"

    for m in sorted(graph):
        if m not in state and (cycle := visit(m)):
            return cycle
    return None


def test_the_cycle_finder_finds_a_cycle():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_the_graph_sees_relative_and_function_level_imports():
    graph = import_graph()
    assert "cosim.parameters" in graph["cosim.fmubuild.builder"]      # from ..parameters import
    assert "cosim.laws.structure" in graph["cosim.laws.hinf"]         # from .structure import
    assert "cosim.model" in graph["cosim.laws.hinf"]                  # from .. import model
    assert "cosim.fmubuild.builder" not in graph["cosim.artifacts"]
    assert "cosim.fmubuild.builder" in import_graph(in_functions=True)["cosim.artifacts"]


def test_the_graph_counts_the_package_an_import_runs_first():
    """An import of cosim.api.regress from outside cosim.api runs cosim/api/__init__.py too."""
    assert "cosim.api" in import_graph(in_functions=True)["cosim.cli"]
    assert "cosim.api" not in import_graph()["cosim.api.regress"]       # its own package


def test_no_import_cycle_among_the_package_modules():
    assert find_cycle(import_graph()) is None


def test_no_cycle_even_through_imports_inside_functions():
    """The build never reaches back into the runtime that calls it (it once did: the builder
    loaded a scenario, the scenario imports the link, the link built its codec)."""
    assert find_cycle(import_graph(in_functions=True)) is None


@pytest.mark.parametrize("module", RUNTIME)
def test_runtime_module_loads_neither_casadi_nor_the_build(module):
    probe = (f"import sys, json; import {module}; "
             "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] == 'casadi' "
             "or m.startswith('cosim.fmubuild'))))")
    out = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True,
                         env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == []
