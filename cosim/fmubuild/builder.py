"""Build one FMU from its definition: generate C with CasADi, write modelDescription.xml and
the C tables, compile the binaries (linux64, and win64 and aarch64-linux where their cross
compilers are installed: platforms.py), and zip a binary + source FMU.

Every build works in a private temporary folder, holds a lock on its target, and puts only
the finished archive in place (one rename), so a reader sees the old FMU or the new one,
never a half-built tree, and nothing but the archive is ever written next to it."""
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
import hashlib
import os
from pathlib import Path
import secrets
import shutil
import subprocess
import tempfile
import zipfile

import fmpy

from .. import __version__, time_grid
from ..machine import cores
from ..build_paths import (CODEC_HEADER, CODEC_SOURCE, NATIVE_LOOP_HEADER, NATIVE_LOOP_SOURCE, PACKAGE_DIR,
                           build_home, c_sources_dir)
from ..laws.solves import DEFAULT_SOLVE, solve_folder
from ..parameters import MODEL_PARAMETERS
from .c_tables import variables_header
from .definitions import BuildError, load_definition  # noqa: F401 (BuildError: the callers' name)
from .documentation import documentation_html
from .file_lock import exclusive, lock_file_for
from .function_indexes import function_index_macros, generated_functions
from .model_description import model_description
from .platforms import HOST, PLATFORMS, available, compiler_version, unusable
from .source_closure import python_sources
from .tools import missing_compiler
from .variables import expand, first_vr

COMMON_SOURCES = ["fmi2_functions.c", "instance.c", "fmu_state.c"]
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
OWN_CFLAGS = ["-Wall", "-Wextra", "-Wpedantic", "-Werror"]
# CasADi's generated code leaves some arguments unused; nothing else is relaxed.
GENERATED_CFLAGS = ["-Wall", "-Wextra", "-Werror", "-Wno-unused-parameter"]
CODEC_CFLAGS = ["-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-std=c99", *OWN_CFLAGS]
# An FMU made here carries the digest of its inputs in the archive comment: the freshness
# check reads it from the very file it vouches for, so the two cannot disagree.
DIGEST_MARK = "uam-cosim inputs sha256 "


@dataclass
class BuildResult:
    name: str
    path: Path
    rebuilt: bool
    missing: tuple = ()     # the platforms left out: ((Platform, why), ...), their compiler missing or broken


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


def _c_files(definition):
    """The C files an FMU's sources/ holds (flat, so it rebuilds anywhere with one -I)."""
    common = c_sources_dir() / "common"
    return [common / s for s in COMMON_SOURCES] + sorted(common.glob("*.h")) + \
        [c_sources_dir() / s for s in definition.C_SOURCES]


def _compiler_version(compiler=HOST.compiler):
    try:
        return compiler_version(compiler)
    except (OSError, RuntimeError) as e:
        raise BuildError(str(e)) from None


def buildable_platforms():
    """(the platforms to build, ((platform, why it is left out), ...)): the host's always (its
    compiler is required), an optional one when its compiler is here and works."""
    built, left_out = [], []
    for p in PLATFORMS:
        why = None if p is HOST else \
            f"{p.compiler} not found: apt-get install {p.package}" if not available(p) else unusable(p)
        if why is None:
            built.append(p)
        else:
            left_out.append((p, why))
    return built, tuple(left_out)


def _digest_files(h, files, root):
    """Names relative to root (the same in a checkout and an installed package) and contents."""
    for f in files:
        h.update(Path(f).relative_to(root).as_posix().encode() + b"\0")
        h.update(Path(f).read_bytes())


def inputs_digest(definition, resources, platforms):
    """Hash of everything an FMU is built from: its C sources, the Python modules its code and
    description come from (followed through their imports), the files in its resources/ (the
    mission table), the tools (fmpy's for the FMI headers) and the platforms built, each with
    its compiler's version and flags: an FMU built without a cross compiler is out of date once
    that compiler is installed. Parameters' defaults live in those modules."""
    import casadi as ca     # here, not at the top: flying imports this module without CasADi
    h = hashlib.sha256(f"{__version__} CasADi {ca.__version__} fmpy {fmpy.__version__}".encode())
    h.update(" ".join(OWN_CFLAGS + GENERATED_CFLAGS).encode())
    if getattr(definition, "VARIANT", ""):
        h.update(f"\0variant {definition.VARIANT}".encode())
    for p in platforms:
        h.update(f"\0{p.folder} {_compiler_version(p.compiler)} {' '.join(p.compile_flags + p.link_flags)}".encode())
    # fmu/ sits in the checkout and cosim/_c_sources in an installed package: both under PACKAGE_DIR.parent
    _digest_files(h, python_sources(definition.__file__, __file__), PACKAGE_DIR.parent)
    _digest_files(h, _c_files(definition), c_sources_dir())
    if resources.is_dir():
        _digest_files(h, sorted(f for f in resources.rglob("*") if f.is_file()), resources)
    return h.hexdigest()


def recorded_digest(fmu_path):
    """The inputs digest an FMU built here carries, or None (missing, unreadable, not ours)."""
    try:
        with zipfile.ZipFile(fmu_path) as z:
            comment = z.comment.decode("ascii", "replace")
    except (OSError, zipfile.BadZipFile):
        return None
    return comment[len(DIGEST_MARK):] if comment.startswith(DIGEST_MARK) else None


def made_by_uam_cosim(path):
    """True for an FMU this project built (any version: its modelDescription names us as the
    generation tool); such a file holds nothing that a rebuild does not make again."""
    try:
        with zipfile.ZipFile(path) as z:
            head = z.read("modelDescription.xml")[:2000].decode("utf-8", "replace")
    except (OSError, KeyError, zipfile.BadZipFile):
        return False
    return 'generationTool="uam-cosim ' in head


def _generate_c(definition, out_dir):
    """Generate the model's functions into out_dir; the #define lines the hand-written C
    needs for them (buffer sizes, argument indexes), or [] for a model without any."""
    import casadi as ca
    functions = generated_functions(definition)
    if not functions:
        return []
    # CasADi's helpers (sq, fmax, casadi_version, ...) are global: a per-model prefix keeps the
    # sources of several FMUs linkable into one program.
    cg = ca.CodeGenerator("model_generated.c", {"with_header": True, "prefix": f"{definition.IDENTIFIER}_generated"})
    for f in functions:
        cg.add(f)
    cg.generate(str(out_dir) + os.sep)
    _keep_generated_internal(out_dir / "model_generated.c")
    sizes = {
        "SCRATCH_ARG": max(f.sz_arg() for f in functions),
        "SCRATCH_RES": max(f.sz_res() for f in functions),
        "SCRATCH_IW": max(f.sz_iw() for f in functions) + 1,  # never a zero-length array
        "SCRATCH_W": max(f.sz_w() for f in functions) + 1,
    }
    return [f"#define {k} {v}" for k, v in sizes.items()] + function_index_macros(definition, functions)


# CasADi marks each generated function CASADI_SYMBOL_EXPORT, __declspec(dllexport) on Windows:
# defined empty ahead of its own default, the DLL exports the fmi2 functions only, as the .so does.
INTERNAL_GENERATED = ("/* uam-cosim: the generated functions stay inside the FMU's binary */\n"
                      "#define CASADI_SYMBOL_EXPORT\n")


def _keep_generated_internal(generated_c):
    generated_c.write_text(INTERNAL_GENERATED + generated_c.read_text())


def _compile(platforms, sources_dir, own_sources, generated_sources, binaries, obj_dir, defines=()):
    """Every platform's objects, compiled side by side on the machine's cores (the generated
    C, which takes longest, first), then each platform's binary linked. binaries: {platform: path};
    defines: -D flags for every file (the FMI 3.0 build's, builder3.py)."""
    jobs, objects = [], {}
    for platform in platforms:
        folder = obj_dir / platform.folder
        folder.mkdir()
        objects[platform] = []
        for src, flags in [(s, GENERATED_CFLAGS) for s in generated_sources] + [(s, OWN_CFLAGS) for s in own_sources]:
            obj = folder / (Path(src).stem + ".o")
            jobs.append((src in generated_sources, [platform.compiler, "-c", "-O2", "-std=c99", *platform.compile_flags,
                                                    *flags, *defines, f"-I{sources_dir}", f"-I{FMI_HEADERS}",
                                                    str(sources_dir / src), "-o", str(obj)]))
            objects[platform].append(str(obj))
    jobs.sort(key=lambda job: not job[0])
    with ThreadPoolExecutor(max_workers=cores()) as pool:
        for done in [pool.submit(_run, cmd) for _, cmd in jobs]:
            done.result()                    # the first failure, as a BuildError
    for platform in platforms:
        binaries[platform].parent.mkdir(parents=True)
        _run([platform.compiler, "-o", str(binaries[platform]), *objects[platform], *platform.link_flags])


def _run(cmd):
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"command failed: {' '.join(cmd)}\n{proc.stderr}")


def _unique_sibling(path):
    """A name next to `path` that no other process or earlier call uses."""
    return path.with_name(f".{path.name}.{os.getpid()}-{secrets.token_hex(4)}.tmp")


def _put_in_place(tmp, target, may_replace):
    """Rename the finished file over `target`; refuse to replace a file this build did not make."""
    if target.exists() and not may_replace(target):
        tmp.unlink()
        raise FileExistsError(f"{target} exists and was not made by this build; it is left as it "
                              "was (remove it or choose another output)")
    os.replace(tmp, target)


def _archive(tree, fmu_path, digest):
    tmp = _unique_sibling(fmu_path)
    try:
        with open(tmp, "xb") as f, zipfile.ZipFile(f, "w", zipfile.ZIP_DEFLATED) as z:
            for item in sorted(tree.rglob("*")):
                if item.is_file():
                    z.write(item, item.relative_to(tree).as_posix())
            z.comment = (DIGEST_MARK + digest).encode()
        _put_in_place(tmp, fmu_path, made_by_uam_cosim)
    finally:
        tmp.unlink(missing_ok=True)


def _build_tree(definition, work, obj_dir, platforms):
    """Sources, generated C, modelDescription.xml, documentation/ and a binary per platform into `work`
    (resources/ is already there for an FMU that has them)."""
    import casadi as ca
    sources = work / "sources"
    sources.mkdir()
    for f in _c_files(definition):
        shutil.copy2(f, sources / f.name)
    defines = _generate_c(definition, sources)
    generated = ["model_generated.c"] if defines else []
    own = COMMON_SOURCES + [Path(s).name for s in definition.C_SOURCES]
    xml, guid = model_description(definition, own + generated, f"uam-cosim {__version__} (CasADi {ca.__version__})")
    header = variables_header(definition, guid)
    header = header.replace("#endif\n", "".join(f"{d}\n" for d in defines) + "#endif\n")
    (sources / "model_variables.h").write_text(header)
    (sources / "time_grid.h").write_text(time_grid.c_header())
    (work / "modelDescription.xml").write_text(xml)
    (work / "documentation").mkdir()
    (work / "documentation" / "index.html").write_text(documentation_html(xml, [p.folder for p in platforms]))
    obj_dir.mkdir()
    binaries = {p: work / "binaries" / p.folder / f"{definition.IDENTIFIER}{p.suffix}" for p in platforms}
    _compile(platforms, sources, own, generated, binaries, obj_dir)


def _choose_solve(definition, solve):
    """A controller FMU built with another computed-torque solve than the default: a variant,
    with its own GUID and a description that says so."""
    if not hasattr(definition, "SOLVE"):
        raise BuildError(f"the {definition.IDENTIFIER} FMU has no computed-torque solve to choose")
    solve_folder(solve)                     # a known solve, or ValueError
    definition.SOLVE = solve
    definition.VARIANT = f"solve={solve}"
    definition.DESCRIPTION += f" Computed torque solved by {solve}."


def build_fmu(name, out_dir=None, force=False, scenario=None, fmu_name=None, solve=DEFAULT_SOLVE, started=None):
    """Build fmu/<name> into <out_dir>/<fmu_name or name>.fmu (default: the build home, or for
    a solve other than the default its subfolder, cosim/laws/solves.py) unless the FMU there was
    built from the same inputs. `scenario` is the one the mission FMU plays (required for it).
    Replaces only an FMU this build made; writes nothing else into out_dir. started(line), if
    given, is told when a build begins (it takes up to a minute or two), not for an FMU up to date."""
    definition = load_definition(name)
    if solve != DEFAULT_SOLVE:
        _choose_solve(definition, solve)
    if definition.IDENTIFIER != name:
        raise BuildError(f"{name}/definition.py declares IDENTIFIER {definition.IDENTIFIER!r}")
    has_resources = hasattr(definition, "resources")
    if has_resources and scenario is None:
        raise BuildError(f"the {name} FMU plays a scenario: pass one")
    _check_parameter_block(definition)
    home = build_home()
    out_dir = Path(out_dir) if out_dir else home / solve_folder(solve)
    fmu_path = out_dir / f"{fmu_name or name}.fmu"
    out_dir.mkdir(parents=True, exist_ok=True)
    (home / "work").mkdir(parents=True, exist_ok=True)
    with exclusive(lock_file_for(fmu_path, home)):
        scratch = Path(tempfile.mkdtemp(prefix=f"{name}-", dir=home / "work"))   # ours alone
        try:
            work = scratch / "fmu"
            work.mkdir()
            if has_resources:
                (work / "resources").mkdir()
                definition.resources(scenario, work / "resources")
            platforms, missing = buildable_platforms()
            digest = inputs_digest(definition, work / "resources", platforms)
            if not force and recorded_digest(fmu_path) == digest:
                return BuildResult(name, fmu_path, False, missing)
            if started is not None:
                started(f"{name}: building (CasADi's C, compiled for {', '.join(p.folder for p in platforms)}) ...")
            _build_tree(definition, work, scratch / "obj", platforms)
            _archive(work, fmu_path, digest)
        finally:
            shutil.rmtree(scratch)
    return BuildResult(name, fmu_path, True, missing)


def host_libraries():
    """The master's own C libraries: {stem: (sources, headers)}; the wheel carries them prebuilt."""
    return {"link_codec": ([CODEC_SOURCE], [CODEC_HEADER]),
            "native_loop": ([NATIVE_LOOP_SOURCE, CODEC_SOURCE], [NATIVE_LOOP_HEADER, CODEC_HEADER])}


def build_link_codec(out_dir=None):
    """The master's frame codec (cosim/link_codec.c) as a shared library."""
    return _host_library("link_codec", *host_libraries()["link_codec"], out_dir)


def build_native_loop(out_dir=None):
    """The master's loop in C (cosim/loop/native_loop.c) with the codec it sends frames through."""
    return _host_library("native_loop", *host_libraries()["native_loop"], out_dir)


def _host_library(stem, sources, headers, out_dir=None):
    """A shared library of the master's own C, named by the hash of its sources, flags and
    compiler: an existing file of that name is the right one. Without a compiler, the wheel's
    prebuilt library compiled from the same sources (cosim/prebuilt.py), or a one-line BuildError."""
    if missing_compiler():
        return _prebuilt_host_library(stem, [*sources, *headers])
    out_dir = Path(out_dir) if out_dir else build_home()
    h = hashlib.sha256(b"".join(path.read_bytes() for path in [*sources, *headers]))
    h.update(" ".join(CODEC_CFLAGS + [_compiler_version(HOST.compiler)]).encode())
    lib = out_dir / f"{stem}-{h.hexdigest()[:16]}.so"
    if lib.exists():
        return lib
    out_dir.mkdir(parents=True, exist_ok=True)
    include = [f"-I{folder}" for folder in dict.fromkeys(header.parent for header in headers)]
    with exclusive(lock_file_for(lib, out_dir)):
        if not lib.exists():
            tmp = _unique_sibling(lib)
            try:
                _run(["gcc", *CODEC_CFLAGS, *include, *map(str, sources), "-o", str(tmp), "-lm"])
                os.replace(tmp, lib)
            finally:
                tmp.unlink(missing_ok=True)
    return lib


def _prebuilt_host_library(stem, files):
    from ..prebuilt import prebuilt_library
    lib = prebuilt_library(stem, files)
    if lib is None:
        raise BuildError(missing_compiler(f"compiling the master's {stem} library"))
    return lib
