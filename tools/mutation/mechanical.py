"""Mechanical mutation of our own C: every operator mutant of the named files (c_operators.py),
each run against the tests that execute its line (gcov), as run.py runs a slip.

    python3 tools/mutation/run.py --mechanical c cosim/link_codec.c [--jobs 1] [--report out.json]
    python3 tools/mutation/run.py --mechanical c fmu/common/instance.c --list     # the mutants, and exit

The tree is taken from a commit (--rev, default HEAD: what others are editing meanwhile is not
taken), with the checkout's build/ beside it; the cross compilers are masked so FMUs are built
for the host alone (the tests fly that binary). Steps:
  1. baseline: build.py in the copy (host only); for fmu/ targets, fmu_patch.py prepare.
  2. coverage: a second copy with the targets instrumented (--coverage); each of the target's
     test files (c_targets.toml) run once, alone, its .gcda read by gcov: line -> test files.
     A test file that fails unmutated is left out, and said. A target's `always` files build
     the source themselves (under the sanitizers, say), where gcov cannot see: they run first,
     for every mutant; its `last` files are the same but slow, and run after the covering
     ones, so only for a mutant that those do not kill (with -x).
  3. mutants: generated, those in equivalent.toml set aside, each syntax-checked with the
     project's warning flags (-Werror: one that does not compile is "build failed", not counted).
  4. each mutant: a copy of the baseline, the file mutated, rebuilt (fmu: fmu_patch.py patch),
     the covering test files run with -x, fastest first. No covering test: "not covered" (a
     survivor). A timeout counts as killed, as in run.py.
With --rerun REPORT (an earlier --report of the same commit's sources plus new tests), only the
mutants that survived there are run again; the others keep their outcome.
"""
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
import json
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import c_operators  # noqa: E402
from run import PYTEST, ROOT, first_failure, run  # noqa: E402

TARGETS = HERE / "c_targets.toml"
EQUIVALENT = HERE / "equivalent.toml"
CROSS_COMPILERS = ("x86_64-w64-mingw32-gcc", "aarch64-linux-gnu-gcc")
COUNTED = ("killed", "survived", "timeout", "not covered")


class MechanicalError(ValueError):
    """A target or equivalent file, or a choice on the command line, that cannot be used."""


@dataclass
class Target:
    kind: str
    files: list
    tests: list
    reason: str
    always: list = field(default_factory=list)    # test files that compile the source themselves:
                                                  # outside the instrumented build, run for every mutant
    last: list = field(default_factory=list)      # the same, but slow: run after the covering tests
                                                  # (with -x, only for a mutant those do not kill)


@dataclass
class Result:
    ident: str
    file: str
    line: int
    column: int
    operator: str
    original: str
    replacement: str
    status: str          # killed | survived | timeout | not covered | build failed | equivalent | not run | error
    detail: str = ""
    tests: list = field(default_factory=list)
    seconds: float = 0.0


def load_targets(path=TARGETS):
    with open(path, "rb") as f:
        data = tomllib.load(f)
    targets = []
    for k, entry in enumerate(data.get("target", [])):
        missing = [key for key in ("kind", "files", "tests", "reason") if key not in entry]
        if missing:
            raise MechanicalError(f"{path}: target[{k}] has no {', '.join(missing)}")
        if entry["kind"] not in ("host", "fmu", "firmware"):
            raise MechanicalError(f"{path}: target[{k}] has an unknown kind {entry['kind']!r}")
        targets.append(Target(**entry))
    return targets


def target_of(file, targets):
    for t in targets:
        if file in t.files:
            return t
    raise MechanicalError(f"{file} is not a target in {TARGETS.name} (our own C only: "
                          f"{', '.join(f for t in targets for f in t.files)})")


def load_equivalent(path=EQUIVALENT):
    """{(file, code, column, original, replacement, context): reason}: matched on the line's text,
    not its number, so an edit elsewhere in the file keeps the entry; `context` (the text of the
    line above, stripped) tells apart two lines that read the same, and is "" when not needed."""
    if not path.exists():
        return {}
    with open(path, "rb") as f:
        data = tomllib.load(f)
    out = {}
    for k, e in enumerate(data.get("mutant", [])):
        missing = [key for key in ("file", "code", "column", "original", "replacement", "reason") if key not in e]
        if missing:
            raise MechanicalError(f"{path}: mutant[{k}] has no {', '.join(missing)}")
        out[(e["file"], e["code"], e["column"], e["original"], e["replacement"], e.get("context", ""))] = e["reason"]
    return out


def _line_above(text, line):
    lines = text.split("\n")
    return lines[line - 2].strip() if line >= 2 else ""


def equivalent_reason(m, text, equivalent):
    """The reason m is equivalent, or None."""
    plain = (m.file, m.code, m.column, m.original, m.replacement)
    return equivalent.get(plain + (_line_above(text, m.line),)) or equivalent.get(plain + ("",))


def equivalent_matches(m, text, equivalent):
    """The keys of `equivalent` that m matches (a test checks each key matches one mutant)."""
    plain = (m.file, m.code, m.column, m.original, m.replacement)
    return [key for key in (plain + (_line_above(text, m.line),), plain + ("",)) if key in equivalent]


# --- trees -------------------------------------------------------------------------------------

def masked_cross_compilers(folder):
    """A folder of stand-ins for the cross compilers that fail, first on PATH: the builder then
    leaves those platforms out (cosim/fmubuild/platforms.py unusable), as on a machine without them."""
    folder.mkdir(parents=True, exist_ok=True)
    for name in CROSS_COMPILERS:
        stub = folder / name
        stub.write_text("#!/bin/sh\necho 'masked for the mutation run' >&2\nexit 1\n")
        stub.chmod(0o755)
    return folder


def tree_from(rev, target):
    """The files of commit rev into target, with the checkout's build/ (its up-to-date parts are reused)."""
    archive = subprocess.run(["git", "archive", "--format=tar", rev], cwd=ROOT, capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(target)], input=archive, check=True)
    if (ROOT / "build").is_dir():
        shutil.copytree(ROOT / "build", target / "build", symlinks=True, dirs_exist_ok=True,
                        ignore=shutil.ignore_patterns("work", "locks", "*.tmp", "wine-prefix"))


def copy_of(tree, prefix):
    target = Path(tempfile.mkdtemp(prefix=prefix))
    shutil.copytree(tree, target, symlinks=True, dirs_exist_ok=True, ignore=shutil.ignore_patterns("*.gcda"))
    return target


def fmu_patch(tree, *args, timeout=600):
    return run([sys.executable, "tools/mutation/fmu_patch.py", *args], tree, timeout)


# --- coverage ----------------------------------------------------------------------------------

def instrument(tree, kind, cache, reuse):
    """Build tree's copy of the target with gcov's instrumentation."""
    if kind == "host":
        builder = tree / "cosim" / "fmubuild" / "builder.py"
        text = builder.read_text()
        old = 'CODEC_CFLAGS = ["-O2",'
        if old not in text:
            raise MechanicalError("cosim/fmubuild/builder.py has no CODEC_CFLAGS to instrument")
        # -O0: at -O2 gcov gives some executed lines (a declaration's initializer) no count
        builder.write_text(text.replace(old, 'CODEC_CFLAGS = ["--coverage", "-O0",'))
    elif kind == "fmu":
        proc = fmu_patch(tree, "prepare", str(cache), "--coverage", "--reuse", str(reuse), timeout=3600)
        if proc.returncode != 0:
            raise MechanicalError(f"the instrumented FMUs did not build: {proc.stderr.strip()[-400:]}")


def _gcov_lines(gcda):
    """{source basename: {line numbers executed}} of one .gcda."""
    proc = subprocess.run(["gcov", "-t", "-j", str(gcda)], capture_output=True, text=True, cwd=gcda.parent)
    out = {}
    decoder, text, pos = json.JSONDecoder(), proc.stdout, 0
    while pos < len(text):
        while pos < len(text) and text[pos].isspace():
            pos += 1
        if pos >= len(text):
            break
        doc, pos = decoder.raw_decode(text, pos)
        for f in doc.get("files", []):
            lines = {ln["line_number"] for ln in f["lines"] if ln["count"] > 0}
            out.setdefault(Path(f["file"]).name, set()).update(lines)
    return out


def coverage_map(tree, baseline, target, cache, timeout, log):
    """({file: {line: [test files]}}, {test file: seconds}, {test file: why left out})."""
    covered = {f: {} for f in target.files}
    names = {Path(f).name: f for f in target.files}
    seconds, left_out = {}, {}
    roots = [tree / "build", cache]
    for test in target.tests:
        for root in roots:
            for g in root.rglob("*.gcda"):
                g.unlink()
        start = time.monotonic()
        try:
            proc = run(PYTEST + [test], tree, timeout)
        except subprocess.TimeoutExpired:
            left_out[test] = f"longer than {timeout:g} s unmutated"
            continue
        seconds[test] = time.monotonic() - start
        if proc.returncode == 5 or " skipped" in proc.stdout and " passed" not in proc.stdout:
            left_out[test] = "runs nothing here (skipped): " + first_failure(proc.stdout)
            continue
        if proc.returncode != 0:
            # A failure of the instrumented build alone (gcov's symbols exported, say) is not the
            # suite's: the coverage counts, and the mutants run in an uninstrumented tree.
            plain = run(PYTEST + [test], baseline, timeout)
            if plain.returncode != 0:
                left_out[test] = "fails unmutated: " + first_failure(plain.stdout)
                continue
            log(f"coverage: {test} fails only instrumented ({first_failure(proc.stdout)[:80]}); its coverage is kept")
        for root in roots:
            for g in root.rglob("*.gcda"):
                for name, lines in _gcov_lines(g).items():
                    if name in names:
                        for line in lines:
                            covered[names[name]].setdefault(line, set()).add(test)
        log(f"coverage: {test} ({seconds[test]:.0f} s)")
    return ({f: {line: sorted(tests) for line, tests in lines.items()} for f, lines in covered.items()},
            seconds, left_out)


# --- mutants -----------------------------------------------------------------------------------

def compile_check(kind, file, text, tree, cache):
    """None if the mutated text compiles with the project's flags, else the compiler's first error."""
    if kind == "firmware":
        includes = [f"-I{tree / 'firmware'}", f"-I{tree / 'cosim'}"]
        cmd = ["arm-none-eabi-gcc", "-mcpu=cortex-m4", "-mthumb", "-std=c99", "-Wall", "-Wextra", "-Werror",
               "-DLINK_CODEC_FLOAT_ONLY", *includes]
        if shutil.which(cmd[0]) is None:
            return None
    elif kind == "host":
        cmd = ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Werror", f"-I{tree / 'cosim'}",
               f"-I{tree / 'cosim' / 'loop'}"]
    else:
        index = json.loads((cache / "index.json").read_text())
        key = next(k for k, e in index.items() if Path(file).name in e["sources"])
        import fmpy
        cmd = ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Werror",
               *(["-DFMU_FMI2_INSIDE"] if index[key]["fmi3"] else []),
               f"-I{cache / key / 'tree' / 'sources'}", f"-I{Path(fmpy.__file__).parent / 'c-code'}"]
    proc = subprocess.run([*cmd, "-fsyntax-only", "-x", "c", "-"], input=text, capture_output=True, text=True)
    if proc.returncode == 0:
        return None
    errors = [line for line in proc.stderr.splitlines() if "error" in line]
    return (errors or ["does not compile"])[0].replace("<stdin>", file)


def result_of(m, status, detail="", tests=(), seconds=0.0):
    return Result(m.ident, m.file, m.line, m.column, m.operator, m.original, m.replacement, status, detail,
                  list(tests), seconds)


def run_mutant(m, kind, baseline, cache, tests, timeout, keep):
    start = time.monotonic()
    tree = copy_of(baseline, "uam-mutant-")
    try:
        path = tree / m.file
        path.write_text(m.apply(path.read_text()))
        if kind == "fmu":
            try:
                proc = fmu_patch(tree, "patch", str(cache), m.file, timeout=timeout)
            except subprocess.TimeoutExpired:
                return result_of(m, "timeout", "the rebuild took longer than the timeout", tests, time.monotonic() - start)
            if proc.returncode != 0:
                return result_of(m, "build failed", (proc.stderr.strip().splitlines() or ["no message"])[-1],
                                 tests, time.monotonic() - start)
        try:
            proc = run(PYTEST + list(tests), tree, max(1.0, timeout - (time.monotonic() - start)))
        except subprocess.TimeoutExpired:
            return result_of(m, "timeout", f"the tests took longer than {timeout:g} s", tests, time.monotonic() - start)
        if proc.returncode == 0:
            return result_of(m, "survived", "", tests, time.monotonic() - start)
        if proc.returncode in (1, 2):
            return result_of(m, "killed", first_failure(proc.stdout), tests, time.monotonic() - start)
        if proc.returncode < 0:         # the test process crashed (SIGSEGV, SIGFPE): a user sees that
            return result_of(m, "killed", f"the tests crashed (signal {-proc.returncode})", tests,
                             time.monotonic() - start)
        return result_of(m, "error", f"pytest exit code {proc.returncode}: {first_failure(proc.stdout + proc.stderr)}",
                         tests, time.monotonic() - start)
    finally:
        if keep:
            print(f"  kept {tree}", file=sys.stderr)
        else:
            shutil.rmtree(tree, ignore_errors=True)


def score_lines(results):
    """Per file: killed of the non-equivalent mutants that compile."""
    lines = []
    for file in dict.fromkeys(r.file for r in results):
        mine = [r for r in results if r.file == file]
        counted = [r for r in mine if r.status in COUNTED]
        killed = [r for r in counted if r.status in ("killed", "timeout")]
        rate = f"{100 * len(killed) / len(counted):.0f} %" if counted else "-"
        others = {s: sum(r.status == s for r in mine) for s in ("equivalent", "build failed", "not run", "error")}
        lines.append(f"{file}: killed {len(killed)} of {len(counted)} ({rate}); "
                     + ", ".join(f"{n} {s}" for s, n in others.items() if n))
    return lines


def summary(results):
    lines = [f"{'mutant':70} {'result':13} {'s':>4}  detail"]
    for r in results:
        lines.append(f"{r.ident[:70]:70} {r.status:13} {r.seconds:4.0f}  {r.detail[:100]}")
    lines.append("")
    lines += score_lines(results)
    for r in results:
        if r.status in ("survived", "not covered"):
            lines.append(f"  {r.status}: {r.ident}  [{r.operator}]")
    return "\n".join(lines)


def _earlier(path):
    """{ident: (status, Result)} of an earlier --report, for --rerun."""
    return {r["ident"]: (r["status"], Result(**r)) for r in json.loads(Path(path).read_text())}


def rescore(files, report):
    """The per-file score of an earlier --report with today's equivalent.toml (a mutant judged
    equivalent since is set aside) and a crash of the tests counted as killed."""
    equivalent = load_equivalent()
    results = [Result(**r) for r in json.loads(Path(report).read_text()) if r["file"] in files]
    by_ident = {m.ident: (m, f) for f in files for m in c_operators.mutants((ROOT / f).read_text(), f)}
    for r in results:
        m, f = by_ident.get(r.ident, (None, None))
        reason = m and equivalent_reason(m, (ROOT / f).read_text(), equivalent)
        if reason and r.status != "build failed":
            r.status, r.detail = "equivalent", reason
        elif r.status == "error" and "exit code -" in r.detail:
            r.status = "killed"
    return score_lines(results)


def main(files, args, log=lambda s: print(s, file=sys.stderr, flush=True)):
    if args.score:
        print("\n".join(rescore(files, args.score)))
        return 0
    targets = load_targets()
    equivalent = load_equivalent()
    by_target = {}
    for f in files:
        t = target_of(f, targets)
        by_target.setdefault(id(t), (t, []))[1].append(f)
    if args.report and args.report.exists():
        raise MechanicalError(f"--report {args.report} exists; it is not overwritten")
    all_mutants = {f: c_operators.mutants((ROOT / f).read_text(), f) for f in files}
    earlier = _earlier(args.rerun) if args.rerun else None
    if args.list:
        for f, ms in all_mutants.items():
            for m in ms:
                mark = "  (equivalent)" if equivalent_reason(m, (ROOT / f).read_text(), equivalent) else ""
                print(f"{m.ident}  [{m.operator}]{mark}")
        print(f"{sum(map(len, all_mutants.values()))} mutants")
        return 0

    scratch = Path(tempfile.mkdtemp(prefix="uam-mechanical-"))
    os.environ["PATH"] = f"{masked_cross_compilers(scratch / 'masked-bin')}{os.pathsep}{os.environ['PATH']}"
    deadline = time.monotonic() + 60 * args.max_minutes if args.max_minutes else None
    results = []
    try:
        baseline = scratch / "baseline"
        baseline.mkdir()
        tree_from(args.rev, baseline)
        all_mutants = {f: c_operators.mutants((baseline / f).read_text(), f) for f in files}
        log(f"baseline: {args.rev}; building the FMUs for the host")
        build = run([sys.executable, "build.py"], baseline, 3600)
        if build.returncode != 0:
            raise MechanicalError(f"the unmutated tree does not build: {build.stderr.strip()[-400:]}")
        cache = scratch / "objects"
        if any(t.kind == "fmu" for t, _ in by_target.values()):
            twins = run([sys.executable, "-c", "from cosim.artifacts import build_all, fmi3_twins; fmi3_twins("
                         "{r.name: r.path for r in build_all(log=lambda *_: None)}, host_only=True)"],
                        baseline, 3600)   # the twins tests/conftest.py flies
            if twins.returncode != 0:
                raise MechanicalError(f"the FMI 3.0 twins do not build: {twins.stderr.strip()[-400:]}")
            proc = fmu_patch(baseline, "prepare", str(cache), timeout=3600)
            if proc.returncode != 0:
                raise MechanicalError(f"the FMUs' objects did not build: {proc.stderr.strip()[-400:]}")
        for target, target_files in by_target.values():
            if target.kind == "firmware":
                coverage, seconds = None, {}
                log(f"no coverage for {', '.join(target_files)}: every mutant runs {', '.join(target.tests)}")
            else:
                cov_tree = copy_of(baseline, "uam-mechanical-coverage-")
                try:
                    cov_cache = scratch / "coverage-objects"
                    instrument(cov_tree, target.kind, cov_cache, cache)
                    coverage, seconds, left_out = coverage_map(cov_tree, baseline, target, cov_cache, args.timeout, log)
                finally:
                    shutil.rmtree(cov_tree, ignore_errors=True)
                for test, why in left_out.items():
                    log(f"coverage: {test} left out: {why}")
            for f in target_files:
                pending = []
                for m in all_mutants[f]:
                    before = earlier.get(m.ident, (None,))[0] if earlier is not None else None
                    if before not in (None, "survived", "not covered", "not run", "error"):
                        results.append(earlier[m.ident][1])     # killed (or not counted) before: tests were only added
                        continue
                    reason = equivalent_reason(m, (baseline / f).read_text(), equivalent)
                    if reason:
                        results.append(result_of(m, "equivalent", reason))
                        continue
                    error = compile_check(target.kind, f, m.apply((baseline / f).read_text()), baseline, cache)
                    if error:
                        results.append(result_of(m, "build failed", error))
                        continue
                    if coverage is None:
                        tests = target.tests
                    else:
                        tests = target.always + sorted(coverage[f].get(m.line, []), key=lambda t: seconds.get(t, 0))
                        tests += target.last if tests else []
                    if not tests:
                        results.append(result_of(m, "not covered", "no test file executes this line"))
                        continue
                    pending.append((m, tests))
                log(f"{f}: {len(all_mutants[f])} mutants, {len(pending)} to run")
                with ThreadPoolExecutor(max_workers=args.jobs) as pool:
                    def one(item):
                        m, tests = item
                        if deadline and time.monotonic() > deadline:
                            return result_of(m, "not run", f"past --max-minutes {args.max_minutes:g}", tests)
                        return run_mutant(m, target.kind, baseline, cache, tests, args.timeout, args.keep)
                    for k, r in enumerate(pool.map(one, pending)):
                        results.append(r)
                        log(f"[{k + 1}/{len(pending)}] {r.ident}: {r.status} {r.detail[:90]}")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    results.sort(key=lambda r: (files.index(r.file), r.line, r.column, r.replacement))
    print(summary(results))
    if args.report:
        args.report.write_text(json.dumps([asdict(r) for r in results], indent=1) + "\n")
    return 0
