"""The Python files an FMU's generated code and description come from: a file and every
module of the cosim package it imports, followed transitively (module- and function-level
imports both, since a definition may import inside the function that generates the code)."""
import ast
from pathlib import Path

from ..build_paths import PACKAGE_DIR

PACKAGE = PACKAGE_DIR.name


def _module_file(dotted):
    """The file of a cosim module or package, or None for anything outside the package."""
    parts = dotted.split(".")
    if parts[0] != PACKAGE:
        return None
    base = PACKAGE_DIR.parent.joinpath(*parts)
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _own_package(path):
    """Dotted name of the package a cosim file is in (for relative imports), else None."""
    try:
        rel = path.resolve().relative_to(PACKAGE_DIR.parent)
    except ValueError:
        return None
    return ".".join(rel.parts[:-1])   # a module's package, and a package's __init__ its own


def _imported_names(path):
    package = _own_package(path)
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                if package is None:
                    continue
                anchor = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{anchor}.{node.module}" if node.module else anchor
            else:
                base = node.module
            yield base
            yield from (f"{base}.{a.name}" for a in node.names)   # `from . import model`


def python_sources(*entries):
    """Sorted paths of the entries and of every cosim module they import, with the packages'
    __init__.py files that importing them runs."""
    seen, todo = set(), [Path(e).resolve() for e in entries]
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for name in _imported_names(path):
            parts = name.split(".")
            for i in range(1, len(parts) + 1):
                f = _module_file(".".join(parts[:i]))
                if f is not None:
                    todo.append(f.resolve())
    return sorted(seen)
