#!/usr/bin/env python3
"""Mutation testing: does the test suite notice a realistic slip in the code?

Each slip in slips.toml is a textual search/replace on one file (Python in cosim/, C in fmu/
and cosim/link_codec.c, or the CasADi definitions that reach the generated code). For each
slip, one at a time, in a copy of the repository under the system's temporary folder: apply
it, rebuild the FMUs (only those whose inputs changed), and run the suite with -x -q (or the
slip's own subset, when it gives a reason). A failing suite kills the slip; a passing one
means the slip survives, which points at a missing test.

    python3 tools/mutation/run.py --list
    python3 tools/mutation/run.py --check             # every slip still applies (no build, no tests)
    python3 tools/mutation/run.py [--only NAME ...] [--jobs N] [--report out.json]
    python3 tools/mutation/run.py --mechanical c FILE.c ...   # operator mutants of our C (mechanical.py)

The working tree is copied as it is (tracked and new files, not ignored ones), together with
its build/ folder so that up-to-date FMUs are reused. The repository itself is never changed.
The unmutated copy is built and tested first: a suite that fails without any slip would kill
every slip and prove nothing (skip with --no-baseline).
"""
import argparse
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
import json
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib

ROOT = Path(__file__).resolve().parents[2]
SLIPS = Path(__file__).resolve().parent / "slips.toml"
PYTEST = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider"]
COUNTED = ("killed", "survived", "timeout")   # what the kill rate is made of


class SlipError(ValueError):
    """A slips file or a command-line choice that cannot be used."""


@dataclass
class Slip:
    name: str
    file: str
    find: str
    replace: str
    what: str
    tests: list = None
    reason: str = ""


@dataclass
class Outcome:
    name: str
    status: str        # killed | survived | timeout | not applicable | build failed | error
    detail: str = ""   # the first failing test, or why the slip did not run
    seconds: float = 0.0


def load_slips(path=SLIPS):
    with open(path, "rb") as f:
        data = tomllib.load(f)
    slips, seen = [], set()
    for k, entry in enumerate(data.get("slip", [])):
        missing = [key for key in ("name", "file", "find", "replace", "what") if key not in entry]
        if missing:
            raise SlipError(f"{path}: slip[{k}] has no {', '.join(missing)}")
        if entry["name"] in seen:
            raise SlipError(f"{path}: slip name {entry['name']!r} appears twice")
        if entry.get("tests") and not entry.get("reason"):
            raise SlipError(f"{path}: slip {entry['name']!r} runs a subset of the suite without a reason")
        if entry["find"] == entry["replace"]:
            raise SlipError(f"{path}: slip {entry['name']!r} replaces a text by itself")
        seen.add(entry["name"])
        slips.append(Slip(**{key: entry[key] for key in Slip.__dataclass_fields__ if key in entry}))
    return slips


def applied_text(slip, root):
    """The slipped file's new text, or SlipError when the text to find is not there exactly once."""
    path = root / slip.file
    if not path.is_file():
        raise SlipError(f"{slip.file} does not exist")
    text = path.read_text()
    count = text.count(slip.find)
    if count != 1:
        raise SlipError(f"the text to replace occurs {count} times in {slip.file} (must be once)")
    return text.replace(slip.find, slip.replace)


def working_tree_files(root):
    out = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=root,
                         capture_output=True, check=True).stdout
    return [f for f in out.decode().split("\0") if f and (root / f).is_file()]


def copy_tree(source, files, target):
    """The listed files and the build/ folder of source, into target (times kept, so
    up-to-date builds stay up to date)."""
    for f in files:
        (target / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(source / f, target / f)
    if (source / "build").is_dir():
        shutil.copytree(source / "build", target / "build", symlinks=True, dirs_exist_ok=True)


def run(cmd, cwd, timeout):
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": "1"}
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)


def first_failure(output):
    for line in output.splitlines():
        if line.startswith(("FAILED ", "ERROR ")):
            return line
    lines = [line for line in output.splitlines() if line.strip()]
    return lines[-1] if lines else "no output"


def build_and_test(tree, tests, timeout):
    """(status, detail) of building the FMUs in tree and running the tests there."""
    start = time.monotonic()
    try:
        build = run([sys.executable, "build.py"], tree, timeout)
    except subprocess.TimeoutExpired:
        return "timeout", "the build took longer than the timeout"
    if build.returncode != 0:
        return "build failed", (build.stderr.strip().splitlines() or ["no message"])[-1]
    try:
        proc = run(PYTEST + list(tests or []), tree, max(1.0, timeout - (time.monotonic() - start)))
    except subprocess.TimeoutExpired:
        return "timeout", f"the tests took longer than {timeout:g} s"
    if proc.returncode == 0:
        return "survived", ""
    if proc.returncode in (1, 2):      # tests failed, or collection failed (the suite fails too)
        return "killed", first_failure(proc.stdout)
    return "error", f"pytest exit code {proc.returncode}: {first_failure(proc.stdout + proc.stderr)}"


def mutate(slip, baseline, files, timeout, keep):
    start = time.monotonic()
    tree = Path(tempfile.mkdtemp(prefix=f"uam-mutation-{slip.name}-"))
    try:
        copy_tree(baseline, files, tree)
        try:
            text = applied_text(slip, tree)
        except SlipError as e:
            return Outcome(slip.name, "not applicable", str(e), time.monotonic() - start)
        (tree / slip.file).write_text(text)
        status, detail = build_and_test(tree, slip.tests, timeout)
        return Outcome(slip.name, status, detail, time.monotonic() - start)
    finally:
        if keep:
            print(f"  kept {tree}", file=sys.stderr)
        else:
            shutil.rmtree(tree, ignore_errors=True)


def select(slips, only):
    if not only:
        return slips
    names = {s.name for s in slips}
    unknown = [n for n in only if n not in names]
    if unknown:
        raise SlipError(f"unknown slip {', '.join(unknown)}; --list shows them")
    return [s for s in slips if s.name in only]


def summary(outcomes, slips):
    what = {s.name: s.what for s in slips}
    lines = [f"{'slip':34} {'result':15} {'s':>5}  first failing test / reason"]
    for o in outcomes:
        lines.append(f"{o.name:34} {o.status:15} {o.seconds:5.0f}  {o.detail[:110]}")
    counted = [o for o in outcomes if o.status in COUNTED]
    killed = [o for o in counted if o.status != "survived"]
    lines.append("")
    if counted:
        lines.append(f"killed {len(killed)} of {len(counted)} slips: {100 * len(killed) / len(counted):.0f} % "
                     f"(timeouts count as killed)")
    for o in outcomes:
        if o.status == "survived":
            lines.append(f"  survived: {o.name}: {what[o.name]}")
    for o in outcomes:
        if o.status not in COUNTED:
            lines.append(f"  not counted ({o.status}): {o.name}: {o.detail}")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--slips", type=Path, default=SLIPS, help="the slips file (default: %(default)s)")
    parser.add_argument("--list", action="store_true", help="list the slips and exit")
    parser.add_argument("--check", action="store_true", help="check that every slip applies, and exit")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run these slips only")
    parser.add_argument("--jobs", type=int, default=1, help="slips run at once (default: 1)")
    parser.add_argument("--timeout", type=float, default=900.0, help="seconds per slip, build and tests")
    parser.add_argument("--no-baseline", action="store_true", help="skip the unmutated suite's run")
    parser.add_argument("--keep", action="store_true", help="keep the mutated copies (their paths are printed)")
    parser.add_argument("--report", type=Path, help="also write the outcomes as JSON to this new file")
    parser.add_argument("--mechanical", nargs="+", metavar="c FILE",
                        help="instead of the slips: every operator mutant of these C files (mechanical.py)")
    parser.add_argument("--rev", default="HEAD", help="--mechanical: the commit to mutate (default: %(default)s)")
    parser.add_argument("--max-minutes", type=float, help="--mechanical: start no mutant after this many minutes")
    parser.add_argument("--rerun", type=Path, help="--mechanical: run again only the survivors of this earlier --report")
    parser.add_argument("--score", type=Path, help="--mechanical: the score of this earlier --report, with today's "
                        "equivalent.toml, and exit")
    args = parser.parse_args(argv)
    if args.mechanical:
        return _mechanical(args)
    try:
        slips = select(load_slips(args.slips), args.only)
        if args.jobs < 1:
            raise SlipError(f"--jobs must be at least 1, got {args.jobs}")
        if args.report and args.report.exists():
            raise SlipError(f"--report {args.report} exists; it is not overwritten")
    except (SlipError, OSError, tomllib.TOMLDecodeError) as e:
        print(f"mutation: {e}", file=sys.stderr)
        return 2
    if args.list:
        for s in slips:
            print(f"{s.name:34} {s.file:36} {s.what}")
        return 0
    if args.check:
        bad = 0
        for s in slips:
            try:
                applied_text(s, ROOT)
            except SlipError as e:
                bad += 1
                print(f"{s.name}: {e}")
        print(f"{len(slips) - bad} of {len(slips)} slips apply")
        return 1 if bad else 0

    files = working_tree_files(ROOT)
    baseline = Path(tempfile.mkdtemp(prefix="uam-mutation-baseline-"))
    try:
        copy_tree(ROOT, files, baseline)
        if not args.no_baseline:
            print("baseline: building and testing the unmutated copy", file=sys.stderr)
            status, detail = build_and_test(baseline, None, args.timeout)
            if status != "survived":
                print(f"mutation: the unmutated suite does not pass ({status}: {detail}); no slip can be judged",
                      file=sys.stderr)
                return 1
        else:
            run([sys.executable, "build.py"], baseline, args.timeout)
        outcomes = []
        with ThreadPoolExecutor(max_workers=args.jobs) as pool:
            futures = [pool.submit(mutate, s, baseline, files, args.timeout, args.keep) for s in slips]
            for k, future in enumerate(futures):
                o = future.result()
                outcomes.append(o)
                print(f"[{k + 1}/{len(slips)}] {o.name}: {o.status} {o.detail[:100]}", file=sys.stderr, flush=True)
    finally:
        shutil.rmtree(baseline, ignore_errors=True)
    print(summary(outcomes, slips))
    if args.report:
        args.report.write_text(json.dumps([asdict(o) for o in outcomes], indent=1) + "\n")
    return 0


def _mechanical(args):
    import mechanical
    language, *files = args.mechanical
    try:
        if language != "c" or not files:
            raise SlipError("--mechanical takes c and the C files (Python: mutmut, README.md)")
        if args.jobs < 1:
            raise SlipError(f"--jobs must be at least 1, got {args.jobs}")
        return mechanical.main(files, args)
    except (SlipError, mechanical.MechanicalError, OSError, tomllib.TOMLDecodeError) as e:
        print(f"mutation: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
