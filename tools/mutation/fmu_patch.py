#!/usr/bin/env python3
"""Rebuild a tree's FMUs after one of fmu/common/*.c changed, in seconds rather than minutes.

A full build regenerates and recompiles the CasADi C of every FMU (about 5 minutes on 2 cores);
a mutant of the wrapper changes one small file. Run inside a tree (its cosim/ is the one
imported, so the flags, the platforms and the inputs digest are that tree's):

    python3 tools/mutation/fmu_patch.py prepare CACHE [--coverage [--reuse CACHE0]]
        every FMU in build/ (and build/fmi3*/): sources and objects into CACHE, once (with
        --reuse, the CasADi objects of an earlier prepare are taken rather than recompiled)
    python3 tools/mutation/fmu_patch.py patch CACHE fmu/common/FILE.c
        each FMU whose sources/ holds FILE.c: that object recompiled from the tree's FILE.c,
        the binary relinked, the archive rewritten with the digest this tree's builder computes,
        so the tests take it as up to date

With --coverage the FMUs' own sources are compiled with gcov's instrumentation (their .gcda
land in CACHE) and put back in build/ under their own digest, for tests/ to fly."""
import argparse
import json
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
import zipfile

TREE = Path.cwd()
sys.path.insert(0, str(TREE))

from cosim.fmubuild import builder, builder3  # noqa: E402
from cosim.fmubuild.definitions import load_definition  # noqa: E402
from cosim.fmubuild.platforms import HOST, PLATFORMS  # noqa: E402

FOLDER_OF = {**{p.folder: p for p in PLATFORMS}, **{v: p for p in PLATFORMS
                                                   for k, v in builder3.FMI3_FOLDERS.items() if k == p.folder}}


def archives(build):
    return sorted([*build.glob("*.fmu"), *build.glob("fmi3*/*.fmu")])


def _platforms(tree):
    return [FOLDER_OF[d.name] for d in (tree / "binaries").iterdir() if d.name in FOLDER_OF]


def _flags(name, fmi3):
    flags = builder.GENERATED_CFLAGS if name == "model_generated.c" else builder.OWN_CFLAGS
    return [*flags, *(builder3.DEFINES if fmi3 else ())]


def _compile(platform, sources, name, obj, fmi3, coverage):
    cmd = [platform.compiler, "-c", "-O2", "-std=c99", *platform.compile_flags, *_flags(name, fmi3),
           f"-I{sources}", f"-I{builder.FMI_HEADERS}", str(sources / name), "-o", str(obj)]
    if coverage and name != "model_generated.c":
        cmd[cmd.index("-O2")] = "-O0"       # at -O2 gcov gives some executed lines no count
        cmd.insert(1, "--coverage")
    builder._run(cmd)


def _link(platform, tree, objects, coverage):
    binary = next(p for p in (tree / "binaries").glob(f"*/*{platform.suffix}") if FOLDER_OF[p.parent.name] is platform)
    builder._run([platform.compiler, "-o", str(binary), *map(str, objects), *platform.link_flags,
                  *(["--coverage"] if coverage else [])])


def _archive(tree, fmu_path, digest):
    fmu_path.unlink()
    builder._archive(tree, fmu_path, digest)


def prepare(cache, coverage, reuse=None):
    build = TREE / "build"
    index = {}
    for fmu in archives(build):
        key = fmu.relative_to(build).as_posix().replace("/", "__")
        tree, obj = cache / key / "tree", cache / key / "obj"
        with zipfile.ZipFile(fmu) as z:
            z.extractall(tree)
        fmi3 = fmu.parent.name.startswith("fmi3")
        platforms = [HOST] if coverage else _platforms(tree)
        sources = tree / "sources"
        for platform in platforms:
            (obj / platform.folder).mkdir(parents=True)
            for c in sorted(sources.glob("*.c")):
                target = obj / platform.folder / (c.stem + ".o")
                same = reuse / key / "obj" / platform.folder / target.name if reuse else None
                if c.name == "model_generated.c" and same is not None and same.exists():
                    shutil.copy2(same, target)       # not instrumented: the same object as the baseline's
                else:
                    _compile(platform, sources, c.name, target, fmi3, coverage)
            if coverage:
                _link(platform, tree, sorted((obj / platform.folder).glob("*.o")), coverage)
        if coverage:
            _archive(tree, fmu, builder.recorded_digest(fmu))
        index[key] = {"fmu": fmu.relative_to(build).as_posix(), "fmi3": fmi3,
                      "platforms": [p.folder for p in platforms], "sources": sorted(c.name for c in sources.glob("*.c"))}
    (cache / "index.json").write_text(json.dumps(index, indent=1))


def _fmi2_digest(tree, identifier):
    definition = load_definition(identifier)
    return builder.inputs_digest(definition, tree / "resources", builder.buildable_platforms()[0])


def patch(cache, changed):
    """Rebuild every FMU whose sources hold `changed` (a .c in fmu/common/); relabel the others,
    whose digest covers fmu/common/ as a whole while their binary is the same."""
    build = TREE / "build"
    index = json.loads((cache / "index.json").read_text())
    name = Path(changed).name
    new_text = (TREE / changed).read_text()
    fmi2_digests, patched = {}, 0
    for key in sorted(index, key=lambda k: index[k]["fmi3"]):     # the FMI 2.0 digests first
        entry = index[key]
        fmu, identifier = build / entry["fmu"], Path(entry["fmu"]).stem
        with tempfile.TemporaryDirectory(prefix="fmu-patch-") as scratch:
            scratch = Path(scratch)
            tree = scratch / "tree"
            shutil.copytree(cache / key / "tree", tree)
            if entry["fmi3"]:
                platforms = [HOST] if fmu.parent.name == builder3.HOST_ONLY_FOLDER else builder.buildable_platforms()[0]
                digest = builder3._inputs_digest3(fmi2_digests[identifier], platforms)
            else:
                digest = fmi2_digests[identifier] = _fmi2_digest(tree, identifier)
            touched = name in entry["sources"]
            if not touched and builder.recorded_digest(fmu) == digest:
                continue
            if touched:
                (tree / "sources" / name).write_text(new_text)
                for folder in entry["platforms"]:
                    platform = FOLDER_OF[folder]
                    objects = scratch / "obj" / folder
                    shutil.copytree(cache / key / "obj" / folder, objects)
                    _compile(platform, tree / "sources", name, objects / (Path(name).stem + ".o"), entry["fmi3"], False)
                    _link(platform, tree, sorted(objects.glob("*.o")), False)
                patched += 1
            _archive(tree, fmu, digest)
    print(f"{patched} FMUs rebuilt for {changed}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("prepare")
    p.add_argument("cache", type=Path)
    p.add_argument("--coverage", action="store_true")
    p.add_argument("--reuse", type=Path, help="a cache whose model_generated objects are taken as they are")
    q = sub.add_parser("patch")
    q.add_argument("cache", type=Path)
    q.add_argument("file")
    args = parser.parse_args(argv)
    try:
        if args.command == "prepare":
            prepare(args.cache, args.coverage, args.reuse)
        else:
            patch(args.cache, args.file)
    except builder.BuildError as e:
        print(f"build failed: {e}", file=sys.stderr)
        return 3
    return 0


if __name__ == "__main__":
    sys.exit(main())
