"""The platforms an FMU's binaries are built for: the folder under binaries/, the compiler and
the flags that make each binary need nothing beyond the platform's own C runtime.

linux64 is the host and required. The cross compilers are optional: without one, or with one
that cannot build a trivial shared library (a broken install), that platform's binary is left
out (the build says so, and why), and the FMU's inputs digest records which were built, so the
FMU is rebuilt once the compiler is installed or mended.

The aarch64 Linux folder: FMI 2.0 names only win32/win64/linux32/linux64/darwin32/darwin64, and
linux64 holds the x86_64 binary, so the ARM one goes under the FMI 3.0 platform tuple,
aarch64-linux, the folder FMPy's own FMI 2.0 container importer (native/container-fmu,
fmi2.rs: PLATFORM = "aarch64-linux" on aarch64 Linux) loads. FMPy's Python loader (fmpy.fmi1
and fmi2: binaries/<fmpy.platform>, which is "linux64" on aarch64 too) and the FMI Library
(FMI_PLATFORM "linux64" for any LP64 Linux) look in linux64 on ARM as well: docs/platforms.md#aarch64-folder
says how their users load it."""
from dataclasses import dataclass
from functools import cache
import os
import shutil
import subprocess
import tempfile


@dataclass(frozen=True)
class Platform:
    folder: str            # binaries/<folder>/<model identifier><suffix>
    compiler: str
    suffix: str
    package: str           # the Debian package that provides the compiler
    compile_flags: tuple   # besides the project's -O2 -std=c99 and warning flags
    link_flags: tuple


PLATFORMS = (
    Platform("linux64", "gcc", ".so", "gcc", ("-fPIC", "-fvisibility=hidden"), ("-shared", "-lm")),
    # -static-libgcc: no libgcc_s DLL beside the FMU (the win32-thread compiler needs no
    # winpthread either); FMI2_Export is __declspec(dllexport) on _WIN32, so the DLL exports the
    # fmi2 functions and nothing else. __USE_MINGW_ANSI_STDIO: mingw's own printf/scanf, linked
    # in, so the mission table reads with correctly rounded conversions on any Windows version
    # (msvcrt.dll's scanf differs between versions), and C99 formats print as they do on Linux.
    Platform("win64", "x86_64-w64-mingw32-gcc", ".dll", "gcc-mingw-w64-x86-64",
             ("-D__USE_MINGW_ANSI_STDIO=1",), ("-shared", "-static-libgcc", "-Wl,--no-insert-timestamp")),
    Platform("aarch64-linux", "aarch64-linux-gnu-gcc", ".so", "gcc-aarch64-linux-gnu",
             ("-fPIC", "-fvisibility=hidden"), ("-shared", "-lm")),
)
HOST = PLATFORMS[0]


def by_folder(folder):
    return next(p for p in PLATFORMS if p.folder == folder)


def available(platform):
    """True if the platform's compiler is on PATH."""
    return shutil.which(platform.compiler) is not None


def _executable(compiler):
    """The compiler's file as found on PATH now, with its size and time: what the answers
    below are remembered by, so a compiler installed, upgraded or replaced is asked again."""
    path = shutil.which(compiler)
    if path is None:
        raise RuntimeError(f"{compiler} not found")
    st = os.stat(path)
    return os.path.realpath(path), st.st_size, st.st_mtime_ns


def compiler_version(compiler):
    """The first line of `compiler --version` (an input of every binary it makes)."""
    return _version(compiler, _executable(compiler))


@cache
def _version(compiler, executable):
    proc = subprocess.run([compiler, "--version"], capture_output=True, text=True)
    lines = proc.stdout.splitlines()
    if proc.returncode != 0 or not lines:
        raise RuntimeError(f"{compiler} --version failed: {_last_line(proc.stderr) or f'exit {proc.returncode}'}")
    return lines[0]


def unusable(platform):
    """None if the platform's compiler answers --version and builds a trivial shared library
    with the platform's flags; otherwise why not, in one line (a broken cross compiler)."""
    try:
        return _probe(platform, _executable(platform.compiler))
    except (OSError, RuntimeError) as e:
        return str(e)


@cache
def _probe(platform, executable):
    try:
        compiler_version(platform.compiler)
    except (OSError, RuntimeError) as e:
        return str(e)
    with tempfile.TemporaryDirectory(prefix="uam-cosim-probe-") as folder:
        source = os.path.join(folder, "probe.c")
        with open(source, "w") as f:
            f.write("int uam_cosim_probe(void) { return 0; }\n")
        proc = subprocess.run([platform.compiler, "-O2", "-std=c99", *platform.compile_flags, source,
                               *platform.link_flags, "-o", os.path.join(folder, "probe" + platform.suffix)],
                              capture_output=True, text=True)
    if proc.returncode != 0:
        return f"{platform.compiler} cannot build a shared library: {_last_line(proc.stderr) or f'exit {proc.returncode}'}"
    return None


def _last_line(text):
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    return lines[-1] if lines else ""
