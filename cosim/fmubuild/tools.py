"""What building from source needs (CasADi, the host's C compiler), checked before a build
starts, so that a machine without them gets one line naming what to install instead of a
traceback or a bare `[Errno 2] ... 'gcc'`. Light: loads neither CasADi nor the builder."""
import shutil

from ..extras import install_line, missing
from .platforms import HOST

PREBUILT_HINT = "or install a wheel with prebuilt FMUs"
# an installed wheel is such a wheel: advising it again would send the user in a circle
HAS_PREBUILT_HINT = "the other commands fly this install's prebuilt FMUs without building"


def prebuilt_hint():
    """The way around a build this install offers: its own prebuilt FMUs, or a wheel that has them."""
    from ..prebuilt import manifest
    return HAS_PREBUILT_HINT if manifest() is not None else PREBUILT_HINT


def missing_compiler(what="building the FMUs"):
    """One line when the host's C compiler is not on PATH, else None."""
    if shutil.which(HOST.compiler) is None:
        return f"{what} needs a C compiler: apt-get install {HOST.package} ({prebuilt_hint()})"
    return None


def missing_build_tools():
    """One line naming what to install when the FMUs cannot be built here, else None."""
    if missing("build"):
        return f"{install_line(missing('build'), 'building the FMUs')} ({prebuilt_hint()})"
    return missing_compiler()
