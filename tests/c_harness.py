"""Build a C test harness (tests/c/) linked with the sources/ of the project's FMUs, each
compiled with FMI2_FUNCTION_PREFIX=<id>_ as FMI 2.0 asks of a program holding several."""
from pathlib import Path
import subprocess
import zipfile

from fmpy import read_model_description

from cosim.fmubuild.builder import FMI_HEADERS, GENERATED_CFLAGS, OWN_CFLAGS

HARNESS_DIR = Path(__file__).resolve().parent / "c"
# As the FMU's binary is built (cosim/fmubuild/builder.py), so both compute the same numbers.
BASE_FLAGS = ["-O2", "-fPIC", "-fvisibility=hidden", "-std=c99"]


def _run(cmd):
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))}\n{proc.stderr}")


def compile_fmu_sources(fmu, work, flags=()):
    """The objects of one FMU's sources/, with its identifier as the function prefix."""
    md = read_model_description(str(fmu))
    ident = md.coSimulation.modelIdentifier
    src = work / ident / "sources"
    with zipfile.ZipFile(fmu) as z:
        for name in z.namelist():
            if name.startswith("sources/"):
                z.extract(name, work / ident)
    objects = []
    for name in md.buildConfigurations[0].sourceFileSets[0].sourceFiles:
        own = OWN_CFLAGS if name != "model_generated.c" else GENERATED_CFLAGS
        obj = work / ident / (Path(name).stem + ".o")
        _run(["gcc", "-c", *BASE_FLAGS, *own, *flags, f"-DFMI2_FUNCTION_PREFIX={ident}_", f"-I{src}",
              f"-I{FMI_HEADERS}", str(src / name), "-o", str(obj)])
        objects.append(obj)
    return objects


# The harness files a main needs besides itself.
HARNESS_PARTS = {"closed_loop.c": ["lockstep.c"]}


def link_harness(main, objects, work, flags=()):
    """tests/c/<main> (and the parts it uses) linked with the FMUs' objects into work/<stem>."""
    exe = Path(work) / Path(main).stem
    sources = [HARNESS_DIR / f for f in [main, *HARNESS_PARTS.get(main, [])]]
    _run(["gcc", *BASE_FLAGS, *OWN_CFLAGS, *flags, f"-I{HARNESS_DIR}", f"-I{FMI_HEADERS}",
          *map(str, sources), *map(str, objects), "-lm", "-o", str(exe)])
    return exe


def compile_fmi3_sources(fmu, work, flags=()):
    """The objects of one FMI 3.0 twin's sources/, compiled as its buildDescription.xml says (its
    preprocessor definitions), without a prefix: a harness links one twin alone."""
    md = read_model_description(str(fmu))
    ident = md.coSimulation.modelIdentifier
    src = work / ident / "sources"
    with zipfile.ZipFile(fmu) as z:
        for name in z.namelist():
            if name.startswith("sources/"):
                z.extract(name, work / ident)
    file_set = md.buildConfigurations[0].sourceFileSets[0]
    defines = [f"-D{d.name}" for d in file_set.preprocessorDefinitions]
    objects = []
    for name in file_set.sourceFiles:
        own = OWN_CFLAGS if name != "model_generated.c" else GENERATED_CFLAGS
        obj = work / ident / (Path(name).stem + ".o")
        _run(["gcc", "-c", *BASE_FLAGS, *own, *flags, *defines, f"-I{src}", f"-I{FMI_HEADERS}", str(src / name),
              "-o", str(obj)])
        objects.append(obj)
    return objects
