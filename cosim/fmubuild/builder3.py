"""Build an FMU's FMI 3.0 twin from its FMI 2.0 build: the same sources and CasADi-generated C
(taken from the FMI 2.0 archive's sources/, so CasADi runs once for both), the same resources,
with fmu/common/fmi3_functions.c over the FMI 2.0 wrapper, an FMI 3.0 modelDescription.xml and
the FMI 3.0 platform folders (docs/platforms.md#fmi-3).

As builder.py: a private temporary folder, a lock on the target, one rename into place, and an
up-to-date twin (same inputs digest) is left as it is."""
import hashlib
from pathlib import Path
import re
import shutil
import tempfile
import zipfile

from .. import __version__
from ..build_paths import build_home, c_sources_dir
from .builder import (BuildError, _archive, _compile, _compiler_version, buildable_platforms,
                      made_by_uam_cosim, recorded_digest)
from .platforms import HOST
from .c_tables3 import variables3_header
from .definitions import load_definition
from .documentation import documentation_html
from .file_lock import exclusive, lock_file_for
from .model_description3 import model_description3

FMI3_FOLDERS = {"linux64": "x86_64-linux", "win64": "x86_64-windows", "aarch64-linux": "aarch64-linux"}
# fmi3_functions.c maps onto the FMI 2.0 functions, compiled in but not exported (fmi2_inside.h).
DEFINES = ("-DFMU_FMI2_INSIDE",)
FMI3_FILES = ("fmi3_functions.c", "fmi2_inside.h")
# The Python that writes what only the FMI 3.0 FMU has: its description, its C table, this build.
FMI3_MODULES = ("builder3.py", "model_description3.py", "variables3.py", "c_tables3.py",
                "controller_variables.py", "documentation.py")


HOST_ONLY_FOLDER = "fmi3-host"


def fmi3_path(fmi2_path, host_only=False):
    """Where an FMU's FMI 3.0 twin goes: the fmi3/ folder beside it, under the same name (a twin
    with the host's binary only, for the tests: fmi3-host/)."""
    fmi2_path = Path(fmi2_path)
    return fmi2_path.parent / (HOST_ONLY_FOLDER if host_only else "fmi3") / fmi2_path.name


def _inputs_digest3(fmi2_digest, platforms):
    h = hashlib.sha256(f"fmi3 {__version__} {fmi2_digest} {' '.join(DEFINES)}".encode())
    for p in platforms:
        h.update(f"\0{FMI3_FOLDERS[p.folder]} {_compiler_version(p.compiler)}".encode())
    for f in [c_sources_dir() / "common" / name for name in FMI3_FILES] + \
            [Path(__file__).parent / name for name in FMI3_MODULES]:
        h.update(f.name.encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


def _fmi2_contents(fmi2_path, work):
    """Extract the FMI 2.0 archive's sources/ and resources/ into work; (identifier, GUID)."""
    with zipfile.ZipFile(fmi2_path) as z:
        description = z.read("modelDescription.xml").decode()
        for item in z.namelist():
            if item.startswith(("sources/", "resources/")) and not item.endswith("/"):
                z.extract(item, work)
    identifier = re.search(r'<CoSimulation modelIdentifier="([^"]+)"', description).group(1)
    guid = re.search(r'guid="(\{[^"]+\})"', description).group(1)
    return identifier, guid


def _build_description(identifier, c_files):
    files = "\n".join(f'        <SourceFile name="{f}"/>' for f in c_files)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="{identifier}">
    <SourceFileSet language="C99">
{files}
      <PreprocessorDefinition name="FMU_FMI2_INSIDE" description="the FMI 2.0 functions are the inner layer of the FMI 3.0 ones, not exported"/>
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
"""


def build_fmu3(fmi2_path, out_path=None, force=False, host_only=False):
    """The FMI 3.0 twin of an FMI 2.0 FMU this project built (default location: fmi3_path),
    unless the one there was built from the same inputs; (path, rebuilt). host_only: the host's
    binary alone (a third of the compile time: what the tests fly). Replaces only an FMU this
    project made."""
    fmi2_path = Path(fmi2_path)
    if not made_by_uam_cosim(fmi2_path) or recorded_digest(fmi2_path) is None:
        raise BuildError(f"{fmi2_path}: not an FMU built by uam-cosim, so it has no sources to build an FMI 3.0 twin from")
    out_path = Path(out_path) if out_path else fmi3_path(fmi2_path, host_only)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    home = build_home()
    (home / "work").mkdir(parents=True, exist_ok=True)
    platforms = [HOST] if host_only else buildable_platforms()[0]
    digest = _inputs_digest3(recorded_digest(fmi2_path), platforms)
    with exclusive(lock_file_for(out_path, home)):
        if not force and recorded_digest(out_path) == digest:
            return out_path, False
        scratch = Path(tempfile.mkdtemp(prefix=f"{fmi2_path.stem}-fmi3-", dir=home / "work"))   # ours alone
        try:
            work = scratch / "fmu"
            work.mkdir()
            identifier, guid = _fmi2_contents(fmi2_path, work)
            definition = load_definition(identifier)
            sources = work / "sources"
            for name in FMI3_FILES:
                shutil.copy2(c_sources_dir() / "common" / name, sources / name)
            if not (sources / "fmi2_functions.c").exists():
                raise BuildError(f"{fmi2_path}: its sources/ has no fmi2_functions.c")
            (sources / "model_variables3.h").write_text(variables3_header(definition))
            c_files = sorted(f.name for f in sources.glob("*.c"))
            generated = [f for f in c_files if f == "model_generated.c"]
            own = [f for f in c_files if f not in generated]
            (sources / "buildDescription.xml").write_text(_build_description(identifier, c_files))
            from casadi import __version__ as casadi_version
            description = model_description3(definition, guid, f"uam-cosim {__version__} (CasADi {casadi_version})")
            (work / "modelDescription.xml").write_text(description)
            binaries = {p: work / "binaries" / FMI3_FOLDERS[p.folder] / f"{identifier}{p.suffix}" for p in platforms}
            (work / "documentation").mkdir()
            (work / "documentation" / "index.html").write_text(
                documentation_html(description, [FMI3_FOLDERS[p.folder] for p in platforms]))
            (scratch / "obj").mkdir()
            _compile(platforms, sources, own, generated, binaries, scratch / "obj", DEFINES)
            _archive(work, out_path, digest)
        finally:
            shutil.rmtree(scratch)
    return out_path, True
