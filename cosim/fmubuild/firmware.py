"""Build the PIL firmware (docs/pil.md#the-firmware): both laws' CasADi-generated C with
casadi_real = float, the frame codec (cosim/link_codec.c, the master's own), the protocol and
the STM32F405/407 startup, compiled with arm-none-eabi-gcc for the Cortex-M4F's
single-precision FPU, into <build home>/firmware/uam_pil.elf with its map file and a size
report. A build that would link any software double-precision routine fails.

Like the FMUs, the ELF is rebuilt only when an input changed (a digest of the sources, the
generating Python, the compiler and flags, kept beside it), under a lock, in a private
folder, and put in place by renames."""
import hashlib
import json
import os
from pathlib import Path
import re
import shutil
import subprocess
import tempfile

from .. import __version__
from ..build_paths import CODEC_HEADER, CODEC_SOURCE, build_home, firmware_sources_dir
from ..laws.registry import LAWS
from ..laws.solves import DEFAULT_SOLVE, solve_folder
from ..laws.structure import SAMPLE_INPUTS, SAMPLE_OUTPUTS
from .definitions import BuildError
from .file_lock import exclusive, lock_file_for
from .source_closure import python_sources

COMPILER = "arm-none-eabi-gcc"
PACKAGES = "gcc-arm-none-eabi libnewlib-arm-none-eabi"
ELF_NAME = "uam_pil.elf"
TARGET = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16"]
# -fsingle-precision-constant: CasADi writes its constants as doubles; -Wdouble-promotion
# then catches any double arithmetic left. -fno-math-errno lets sqrtf be the FPU's VSQRT.
COMMON_FLAGS = [*TARGET, "-O2", "-std=c99", "-ffunction-sections", "-fdata-sections", "-fno-math-errno",
                "-fsingle-precision-constant", "-Wdouble-promotion", "-Wall", "-Wextra", "-Werror"]
OWN_FLAGS = COMMON_FLAGS + ["-Wpedantic"]
GENERATED_FLAGS = COMMON_FLAGS + ["-Wno-unused-parameter", "-include", "float_math.h"]
LINK_FLAGS = [*TARGET, "-nostartfiles", "-specs=nano.specs", "-Wl,--gc-sections"]
FIRMWARE_SOURCES = ["startup.c", "clock.c", "usart.c", "ticks.c", "reference.c", "pil_main.c"]
# The AEABI's software double routines (and libgcc's names for them): none may be linked.
DOUBLE_ROUTINE = re.compile(r"^(__aeabi_(d[a-z0-9]+|[fil2]*2d|l2d|ul2d|ui2d|f2d)|__(add|sub|mul|div|neg|extendsf|"
                            r"truncdf|fix|fixuns|float|floatun)[a-z]*df[0-9]*|__(eq|ne|lt|le|gt|ge|un)df2)$")


def available():
    return shutil.which(COMPILER) is not None


def firmware_dir(home=None, solve=DEFAULT_SOLVE):
    """<build home>/firmware, or for another computed-torque solve <build home>/solve-<solve>/firmware."""
    return Path(home or build_home()) / solve_folder(solve) / "firmware"


def _run(cmd, cwd=None):
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    if proc.returncode != 0:
        raise BuildError(f"command failed: {' '.join(map(str, cmd))}\n{proc.stderr}")
    return proc.stdout


def _law_functions(solve=DEFAULT_SOLVE):
    """Each law's sample function with the computed-torque solve `solve`, in the registry's
    order (the firmware's table of laws)."""
    from ..pil.protocol import TUNING_SIZES
    functions = []
    for law in LAWS:
        name = law.name
        f = law.definition().sample(solve)
        if tuple(f.name_in()) != SAMPLE_INPUTS or tuple(f.name_out()) != SAMPLE_OUTPUTS:
            raise BuildError(f"{f.name()}: its arguments are not the controller core's {SAMPLE_INPUTS}")
        n_tuning = f.size1_in(SAMPLE_INPUTS.index("tuning"))
        if n_tuning != TUNING_SIZES[name]:
            raise BuildError(f"{f.name()} takes {n_tuning} tuning values, cosim/pil/protocol.py says "
                             f"{TUNING_SIZES[name]}")
        functions.append(f)
    return functions


def _generate(folder, solve=DEFAULT_SOLVE):
    """laws_generated.c/.h (float32) and pil_protocol.h into folder."""
    import casadi as ca
    from ..pil.protocol import c_header
    functions = _law_functions(solve)
    cg = ca.CodeGenerator("laws_generated.c", {"with_header": True, "prefix": "pil_generated",
                                               "casadi_real": "float", "casadi_int": "int"})
    for f in functions:
        cg.add(f)
    cg.generate(str(folder) + os.sep)
    header = folder / "laws_generated.h"
    sizes = {"LAWS_ARG": max(f.sz_arg() for f in functions), "LAWS_RES": max(f.sz_res() for f in functions),
             "LAWS_IW": max(f.sz_iw() for f in functions) + 1, "LAWS_W": max(f.sz_w() for f in functions) + 1}
    lines = [f"#define {k} {v}" for k, v in sizes.items()]
    lines += [f"#define SAMPLE_IN_{n} {i}" for i, n in enumerate(SAMPLE_INPUTS)]
    lines += [f"#define SAMPLE_OUT_{n} {i}" for i, n in enumerate(SAMPLE_OUTPUTS)]
    header.write_text(header.read_text() + "\n/* The laws' buffers and argument indexes (uam-cosim build). */\n"
                      + "\n".join(lines) + "\n")
    (folder / "pil_protocol.h").write_text(c_header())


def _sources():
    src = firmware_sources_dir()
    return sorted(src.glob("*.[ch]")) + sorted(src.glob("*.ld")) + [CODEC_SOURCE, CODEC_HEADER]


def inputs_digest(solve=DEFAULT_SOLVE):
    import casadi as ca
    h = hashlib.sha256(f"{__version__} CasADi {ca.__version__}".encode())
    if solve != DEFAULT_SOLVE:
        h.update(f"\0solve {solve}".encode())
    h.update(_run([COMPILER, "--version"]).encode())
    h.update(" ".join(OWN_FLAGS + GENERATED_FLAGS + LINK_FLAGS).encode())
    import importlib.util
    modules = [importlib.util.find_spec(law.module).origin for law in LAWS]   # found, not run
    for f in python_sources(*modules, __file__):
        h.update(f.name.encode() + b"\0" + f.read_bytes())
    for f in _sources():
        h.update(f.name.encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


def _no_double_routines(elf):
    """The software double routines linked into the ELF (there must be none)."""
    symbols = _run(["arm-none-eabi-nm", str(elf)])
    return sorted({line.split()[-1] for line in symbols.splitlines() if DOUBLE_ROUTINE.match(line.split()[-1])})


def size_report(elf):
    """Flash, static RAM and the stack reserved, in bytes, from the ELF's sections."""
    out = _run(["arm-none-eabi-size", "-A", str(elf)])
    sections = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0].startswith("."):
            sections[parts[0]] = int(parts[1])
    flash = sum(sections.get(s, 0) for s in (".vectors", ".text", ".ARM.exidx", ".data"))
    ram = sections.get(".data", 0) + sections.get(".bss", 0)
    return {"flash_bytes": flash, "flash_total": 1024 * 1024, "static_ram_bytes": ram,
            "stack_bytes": sections.get(".stack", 0), "ram_total": 128 * 1024, "sections": sections}


def write_size_report(elf, size):
    """size.json beside the ELF (replaced whole: it is the build's own file)."""
    path = Path(elf).parent / "size.json"
    tmp = path.with_name(f".size.json.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(size, indent=1) + "\n")
    os.replace(tmp, path)


def build_firmware(force=False, home=None, log=print, solve=DEFAULT_SOLVE):
    """The firmware ELF with the computed-torque solve `solve`, built if its inputs changed; its
    path. BuildError without the compiler."""
    if not available():
        raise BuildError(f"{COMPILER} not found: the PIL firmware needs it (apt-get install {PACKAGES})")
    out = firmware_dir(home, solve)
    elf = out / ELF_NAME
    digest_file = out / "inputs.sha256"
    out.mkdir(parents=True, exist_ok=True)
    digest = inputs_digest(solve)
    with exclusive(lock_file_for(elf, Path(home or build_home()))):
        if not force and elf.exists() and digest_file.exists() and digest_file.read_text().strip() == digest:
            return elf
        work = Path(tempfile.mkdtemp(prefix="firmware-", dir=out))
        try:
            _build_into(work, solve)
            for name in (ELF_NAME, "uam_pil.map", "size.json"):   # the digest last: it vouches for the rest
                os.replace(work / name, out / name)
            (work / "inputs.sha256").write_text(digest + "\n")
            os.replace(work / "inputs.sha256", digest_file)
        finally:
            shutil.rmtree(work, ignore_errors=True)
    log(f"firmware: built {elf}")
    return elf


def _build_into(work, solve=DEFAULT_SOLVE):
    src = firmware_sources_dir()
    _generate(work, solve)
    include = [f"-I{work}", f"-I{src}", f"-I{CODEC_HEADER.parent}"]
    objects = []
    jobs = [(work / "laws_generated.c", GENERATED_FLAGS)] + [(src / s, OWN_FLAGS) for s in FIRMWARE_SOURCES]
    jobs.append((CODEC_SOURCE, OWN_FLAGS + ["-DLINK_CODEC_FLOAT_ONLY"]))
    for source, flags in jobs:
        obj = work / (source.stem + ".o")
        _run([COMPILER, "-c", *flags, *include, str(source), "-o", str(obj)])
        objects.append(str(obj))
    elf = work / ELF_NAME
    _run([COMPILER, *LINK_FLAGS, f"-T{src / 'stm32f4.ld'}", f"-Wl,-Map={work / 'uam_pil.map'}", *objects,
          "-lm", "-lc", "-o", str(elf)])
    doubles = _no_double_routines(elf)
    if doubles:
        raise BuildError(f"the firmware links software double-precision routines: {', '.join(doubles)}")
    (work / "size.json").write_text(json.dumps(size_report(elf), indent=1) + "\n")
