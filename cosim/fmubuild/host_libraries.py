"""The master's C libraries (the link codec, the native loop) and the replay's generated pose
function compiled for every platform whose compiler is here, as the wheel carries them
(tools/build_wheel.py). The run-time build of the host's own copy stays in builder.py."""
from pathlib import Path

from .builder import CODEC_CFLAGS, GENERATED_CFLAGS, OWN_CFLAGS, _run, buildable_platforms

# mingw ignores (and warns about) the ELF visibility the sources ask for; a DLL without any
# dllexport exports every function, as the .so's visible ones.
WINDOWS_DROPS = ("-fPIC", "-fvisibility=hidden")
WINDOWS_ADDS = ("-Wno-attributes", "-static-libgcc")


def library_name(stem, platform):
    return f"{stem}{'.dll' if platform.suffix == '.dll' else '.so'}"


def flags_for(platform, generated):
    """The host library flags (CODEC_CFLAGS), those of CasADi's C for generated code, made to fit `platform`."""
    flags = list(CODEC_CFLAGS)
    if generated:
        # CasADi marks its entry points visible only when told the compiler supports it
        flags = [f for f in flags if f not in OWN_CFLAGS] + GENERATED_CFLAGS + ["-DGCC_HASCLASSVISIBILITY"]
    if platform.suffix == ".dll":
        flags = [f for f in flags if f not in WINDOWS_DROPS] + list(WINDOWS_ADDS)
    return flags


def compile_library(stem, sources, headers, out_dir, platforms=None, generated=False):
    """{platform folder: path} of `stem` compiled for each platform (default: those whose compiler
    is here) into out_dir/<folder>/."""
    platforms = platforms or buildable_platforms()[0]
    include = [f"-I{folder}" for folder in dict.fromkeys(Path(h).parent for h in [*sources, *headers])]
    made = {}
    for p in platforms:
        folder = Path(out_dir) / p.folder
        folder.mkdir(parents=True, exist_ok=True)
        lib = folder / library_name(stem, p)
        _run([p.compiler, *flags_for(p, generated), *include, *map(str, sources), "-o", str(lib), "-lm"])
        made[p.folder] = lib
    return made
