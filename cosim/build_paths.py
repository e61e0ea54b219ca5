"""Where the build reads its C sources and writes generated code and FMUs.

An editable checkout keeps both in the checkout (fmu/ and build/); an installed package
carries the sources as package data (cosim/_c_sources) and builds into a per-user cache,
because site-packages is not ours to write. UAM_COSIM_BUILD_DIR overrides the build folder."""
import os
from pathlib import Path

from . import __version__

BUILD_DIR_ENV = "UAM_COSIM_BUILD_DIR"
PACKAGE_DIR = Path(__file__).resolve().parent
CHECKOUT = PACKAGE_DIR.parent
CODEC_SOURCE = PACKAGE_DIR / "link_codec.c"
CODEC_HEADER = PACKAGE_DIR / "link_codec.h"
NATIVE_LOOP_SOURCE = PACKAGE_DIR / "loop" / "native_loop.c"
NATIVE_LOOP_HEADER = PACKAGE_DIR / "loop" / "native_loop.h"


def is_checkout():
    """True when running from the project's source tree (plain or editable install)."""
    return (CHECKOUT / "pyproject.toml").is_file() and (CHECKOUT / "fmu").is_dir()


def c_sources_dir():
    """The folder with common/, plant/, hinf/, winf/, mission/ (each FMU's definition and C)."""
    return CHECKOUT / "fmu" if is_checkout() else PACKAGE_DIR / "_c_sources"


def firmware_sources_dir():
    """The PIL firmware's C (firmware/ in a checkout, cosim/_firmware_sources installed)."""
    return CHECKOUT / "firmware" if is_checkout() else PACKAGE_DIR / "_firmware_sources"


def build_home():
    """The folder for FMUs, the codec library, locks and work trees (not created here)."""
    if os.environ.get(BUILD_DIR_ENV):
        return Path(os.environ[BUILD_DIR_ENV]).expanduser()
    if is_checkout():
        return CHECKOUT / "build"
    cache = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(cache) / "uam-cosim" / __version__
