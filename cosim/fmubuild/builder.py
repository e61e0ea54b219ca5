"""Build one FMU from its definition: generate C with CasADi, write modelDescription.xml and
the C tables, compile the linux64 binary, and zip a binary + source FMU."""
from dataclasses import dataclass
import hashlib
import importlib.util
import os
from pathlib import Path
import shutil
import subprocess
import zipfile

import casadi as ca
import fmpy

from .. import __version__
from ..parameters import MODEL_PARAMETERS
from .c_tables import variables_header
from .model_description import model_description
from .variables import expand, first_vr

ROOT = Path(__file__).resolve().parents[2]
FMU_DIR = ROOT / "fmu"
COMMON_DIR = FMU_DIR / "common"
COMMON_SOURCES = ["fmi2_functions.c", "instance.c", "fmu_state.c"]
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
OWN_CFLAGS = ["-Wall", "-Wextra", "-Wpedantic", "-Werror"]
# CasADi's generated code leaves some arguments unused; nothing else is relaxed.
GENERATED_CFLAGS = ["-Wall", "-Wextra", "-Werror", "-Wno-unused-parameter"]
FMU_NAMES = ("plant", "hinf", "winf", "mission")
MISSION_MODULES = ("scenario", "mission", "rrt", "trajectory", "link")
# The Python modules the generated C comes from: a change elsewhere (CLI, master) rebuilds nothing.
MODEL_MODULES = ("__init__", "model", "parameters", "laws", "hinf", "winf")


class BuildError(RuntimeError):
    pass


@dataclass
class BuildResult:
    name: str
    path: Path
    rebuilt: bool


def load_definition(name):
    path = FMU_DIR / name / "definition.py"
    if not path.exists():
        raise BuildError(f"no FMU named {name!r}: {path} does not exist")
    spec = importlib.util.spec_from_file_location(f"fmu_definition_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _check_parameter_block(definition):
    """The generated functions read the model parameters as one block starting at m_q."""
    names = [s.var.name for s in expand(definition.VARIABLES)]
    if MODEL_PARAMETERS[0].name not in names:
        return
    scalars = [s for s in expand(definition.VARIABLES) if s.var.type == "Real"]
    start = first_vr(scalars, MODEL_PARAMETERS[0].name)
    expected = start
    for p in MODEL_PARAMETERS:
        if first_vr(scalars, p.name) != expected:
            raise BuildError(f"{definition.IDENTIFIER}: model parameter {p.name} is not contiguous")
        expected += p.size


def _inputs_digest(name, scenario=None):
    """Hash of everything an FMU is built from: skip the build when it is unchanged."""
    h = hashlib.sha256(__version__.encode())
    if name == "mission":   # the table: the scenario file and the code that plans it
        h.update(repr(scenario).encode())
        for m in MISSION_MODULES:
            h.update((ROOT / "cosim" / f"{m}.py").read_bytes())
        h.update((ROOT / "cosim" / "scenarios" / "paper.toml").read_bytes())
    model_sources = [ROOT / "cosim" / f"{m}.py" for m in MODEL_MODULES]
    files = model_sources + sorted((ROOT / "cosim" / "fmubuild").glob("*.py")) + \
        sorted((FMU_DIR / name).glob("*")) + sorted(COMMON_DIR.glob("*"))
    for f in files:
        if f.is_file() and "__pycache__" not in f.parts:
            h.update(str(f.relative_to(ROOT)).encode())
            h.update(f.read_bytes())
    h.update(ca.__version__.encode())
    return h.hexdigest()


def _generate_c(definition, out_dir):
    functions = definition.functions()
    if not functions:
        return {}
    # CasADi's helpers (sq, fmax, casadi_version, ...) are global: a per-model prefix keeps the
    # sources of several FMUs linkable into one program.
    cg = ca.CodeGenerator("model_generated.c", {"with_header": True, "prefix": f"{definition.IDENTIFIER}_generated"})
    for f in functions:
        cg.add(f)
    cg.generate(str(out_dir) + os.sep)
    sizes = {
        "SCRATCH_ARG": max(f.sz_arg() for f in functions),
        "SCRATCH_RES": max(f.sz_res() for f in functions),
        "SCRATCH_IW": max(f.sz_iw() for f in functions) + 1,  # never a zero-length array
        "SCRATCH_W": max(f.sz_w() for f in functions) + 1,
    }
    return sizes


def _compile(sources_dir, own_sources, generated_sources, binary):
    objects = []
    obj_dir = binary.parent / "obj"
    obj_dir.mkdir(parents=True, exist_ok=True)
    for src, flags in [(s, OWN_CFLAGS) for s in own_sources] + [(s, GENERATED_CFLAGS) for s in generated_sources]:
        obj = obj_dir / (Path(src).stem + ".o")
        cmd = ["gcc", "-c", "-O2", "-fPIC", "-fvisibility=hidden", "-std=c99", *flags,
               f"-I{sources_dir}", f"-I{FMI_HEADERS}", str(sources_dir / src), "-o", str(obj)]
        _run(cmd)
        objects.append(str(obj))
    _run(["gcc", "-shared", "-o", str(binary), *objects, "-lm"])
    shutil.rmtree(obj_dir)


def _run(cmd):
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"command failed: {' '.join(cmd)}\n{proc.stderr}")


def build_fmu(name, out_dir=None, force=False, scenario=None, fmu_name=None):
    """Build fmu/<name> into <out_dir>/<fmu_name or name>.fmu (default: build/); skips an
    up-to-date FMU. `scenario` is the one the mission FMU plays (default: paper)."""
    out_dir = Path(out_dir or ROOT / "build")
    fmu_name = fmu_name or name
    fmu_path = out_dir / f"{fmu_name}.fmu"
    stamp = out_dir / fmu_name / ".inputs-digest"
    digest = _inputs_digest(name, scenario)
    if not force and fmu_path.exists() and stamp.exists() and stamp.read_text() == digest:
        return BuildResult(name, fmu_path, False)
    definition = load_definition(name)
    if definition.IDENTIFIER != name:
        raise BuildError(f"fmu/{name}/definition.py declares IDENTIFIER {definition.IDENTIFIER!r}")
    _check_parameter_block(definition)

    work = out_dir / fmu_name
    if work.exists():
        shutil.rmtree(work)
    sources = work / "sources"
    sources.mkdir(parents=True)
    # sources/ is flat, so the FMU rebuilds anywhere with one include path.
    for f in [COMMON_DIR / s for s in COMMON_SOURCES] + sorted(COMMON_DIR.glob("*.h")) + \
            [FMU_DIR / s for s in definition.C_SOURCES]:
        shutil.copy2(f, sources / f.name)
    sizes = _generate_c(definition, sources)
    generated = ["model_generated.c"] if sizes else []
    if hasattr(definition, "resources"):
        from .. import scenario as scenarios
        (work / "resources").mkdir()
        definition.resources(scenario or scenarios.load(definition.DEFAULT_SCENARIO), work / "resources")
    own = COMMON_SOURCES + [Path(s).name for s in definition.C_SOURCES]
    xml, guid = model_description(definition, own + generated, f"uam-cosim {__version__} (CasADi {ca.__version__})")
    header = variables_header(definition, guid)
    header = header.replace("#endif\n", "".join(f"#define {k} {v}\n" for k, v in sizes.items()) + "#endif\n")
    (sources / "model_variables.h").write_text(header)
    (work / "modelDescription.xml").write_text(xml)
    binary = work / "binaries" / "linux64" / f"{name}.so"
    binary.parent.mkdir(parents=True)
    _compile(sources, own, generated, binary)

    tmp = fmu_path.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        for f in sorted(work.rglob("*")):
            if f.is_file() and f.name != ".inputs-digest":
                z.write(f, f.relative_to(work).as_posix())
    os.replace(tmp, fmu_path)
    stamp.write_text(digest)
    return BuildResult(name, fmu_path, True)


def build_all(out_dir=None, force=False, names=FMU_NAMES, log=print):
    results = []
    for name in names:
        if not (FMU_DIR / name / "definition.py").exists():
            continue
        result = build_fmu(name, out_dir, force)
        log(f"{name}: {'built' if result.rebuilt else 'up to date'} {result.path}")
        results.append(result)
    return results


LINK_CODEC_SOURCE = ROOT / "cosim" / "link_codec.c"


def build_link_codec(out_dir=None):
    """The master's frame codec (cosim/link_codec.c) as build/link_codec.so; skipped when fresh."""
    out_dir = Path(out_dir or ROOT / "build")
    lib = out_dir / "link_codec.so"
    if lib.exists() and lib.stat().st_mtime >= LINK_CODEC_SOURCE.stat().st_mtime:
        return lib
    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = lib.with_suffix(f".{os.getpid()}.tmp")
    _run(["gcc", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-std=c99", *OWN_CFLAGS,
          str(LINK_CODEC_SOURCE), "-o", str(tmp)])
    os.replace(tmp, lib)
    return lib
