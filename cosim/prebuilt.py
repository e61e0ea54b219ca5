"""The FMUs and host libraries a wheel carries ready made (cosim/_prebuilt/, filled by
tools/build_wheel.py), so that flying needs neither CasADi nor a C compiler.

manifest.json says which version made them and, for each host library, the hash of the C it
was compiled from: a prebuilt file is used only when it matches the installed package, and it
is read in place (site-packages is never written)."""
import hashlib
import json
import platform
import sys
import zipfile

from . import __version__
from .build_paths import PACKAGE_DIR

PREBUILT_DIR = PACKAGE_DIR / "_prebuilt"
MANIFEST_NAME = "manifest.json"
# The folder under binaries/ for this machine (cosim/fmubuild/platforms.py's names).
HOST_FOLDERS = {("linux", "x86_64"): "linux64", ("linux", "aarch64"): "aarch64-linux",
                ("win32", "amd64"): "win64", ("win32", "x86_64"): "win64"}


def host_folder():
    """This machine's platform folder, or None for one no wheel carries libraries for."""
    return HOST_FOLDERS.get((sys.platform, platform.machine().lower()))


def sources_hash(files):
    """The hash of the C a host library is compiled from (names and contents), the same for a
    checkout and an installed package."""
    h = hashlib.sha256()
    for f in files:
        h.update(f.name.encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


def manifest(folder=PREBUILT_DIR):
    """The manifest, or None where there is none, it is another version's or not of the shape
    build_wheel writes (a corrupt one is never read as if it were whole)."""
    try:
        m = json.loads((folder / MANIFEST_NAME).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(m, dict) or m.get("version") != __version__:
        return None
    if not isinstance(m.get("fmus", {}), dict) or not isinstance(m.get("libraries", {}), dict):
        return None
    return m


def _file_inside(folder, relative):
    """folder/relative when it names a file inside `folder` (a manifest's entry cannot point a
    loader elsewhere), else None."""
    if not isinstance(relative, str):
        return None
    path = folder / relative
    try:
        inside = path.resolve().is_relative_to(folder.resolve())
    except OSError:
        return None
    return path if inside and path.is_file() else None


def prebuilt_fmu(name, folder=PREBUILT_DIR):
    """The prebuilt <name>.fmu of this version (its manifest's and its own description's), or None."""
    m = manifest(folder)
    if m is None or name not in m.get("fmus", {}):
        return None
    path = _file_inside(folder, m["fmus"][name])
    return path if path is not None and generated_by_version(path) else None


def prebuilt_library(stem, sources, folder=PREBUILT_DIR):
    """The prebuilt host library `stem` for this machine, compiled from exactly `sources`, or None."""
    m = manifest(folder)
    entry = (m or {}).get("libraries", {}).get(stem)
    if not isinstance(entry, dict) or entry.get("sources") != sources_hash(sources):
        return None
    files = entry.get("files")
    if not isinstance(files, dict) or host_folder() not in files:
        return None
    return _file_inside(folder, files[host_folder()])


def generated_by_version(fmu_path):
    """True for an FMU this version of uam-cosim made (its modelDescription's generationTool)."""
    try:
        with zipfile.ZipFile(fmu_path) as z:
            head = z.read("modelDescription.xml")[:2000].decode("utf-8", "replace")
    except (OSError, KeyError, zipfile.BadZipFile):
        return False
    return f'generationTool="uam-cosim {__version__} ' in head
