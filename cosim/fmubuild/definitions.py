"""An FMU's definition (fmu/<name>/definition.py: its variables, C sources and generated
functions) as a module. Light on purpose: reading the variables, as the scenario checker does
for their limits, loads neither CasADi nor the rest of the build."""
import types

from ..build_paths import c_sources_dir


class BuildError(RuntimeError):
    pass


def load_definition(name):
    """fmu/<name>/definition.py as a module, run without writing bytecode next to it (an
    installed package's folder is not ours to write)."""
    path = c_sources_dir() / name / "definition.py"
    if not path.exists():
        raise BuildError(f"no FMU named {name!r}: {path} does not exist")
    module = types.ModuleType(f"fmu_definition_{name}")
    module.__file__ = str(path)
    exec(compile(path.read_text(), str(path), "exec"), module.__dict__)
    return module
