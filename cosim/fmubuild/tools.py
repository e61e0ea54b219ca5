"""What building from source needs (CasADi, the host's C compiler), checked before a build
starts, so that a machine without them gets one line naming what to install instead of a
traceback or a bare `[Errno 2] ... 'gcc'`. Light: loads neither CasADi nor the builder."""
import shutil

from ..extras import install_line, missing
from .platforms import HOST

PREBUILT_HINT = "or install a wheel with prebuilt FMUs"


def missing_compiler(what="building the FMUs"):
    """One line when the host's C compiler is not on PATH, else None."""
    if shutil.which(HOST.compiler) is None:
        return f"{what} needs a C compiler: apt-get install {HOST.package} ({PREBUILT_HINT})"
    return None


def missing_build_tools():
    """One line naming what to install when the FMUs cannot be built here, else None."""
    if missing("build"):
        return f"{install_line(missing('build'), 'building the FMUs')} ({PREBUILT_HINT})"
    return missing_compiler()
