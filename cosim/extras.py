"""The optional dependency sets (pyproject.toml's extras) and the one line a command prints when
the set it needs is not installed: flying needs none of them (docs/platforms.md#extras)."""
import importlib

EXTRAS = {"build": ("casadi",), "campaign": ("dask", "distributed", "pyarrow")}
EXTRA_OF = {module: extra for extra, modules in EXTRAS.items() for module in modules}


class MissingExtra(RuntimeError):
    """A command needs an extra that is not installed; the message names what to install."""


def missing(extra):
    """The first of the extra's modules that does not import, or None."""
    for module in EXTRAS[extra]:
        try:
            importlib.import_module(module)
        except ImportError:
            return module
    return None


def install_line(module, what="this command"):
    """What to run to get `module` (one of the extras')."""
    return f"{what} needs {module}: pip install 'uam-cosim[{EXTRA_OF[module]}]'"


def require(extra, what):
    """Raise MissingExtra (one line) unless every module of `extra` imports."""
    module = missing(extra)
    if module:
        raise MissingExtra(install_line(module, what))
