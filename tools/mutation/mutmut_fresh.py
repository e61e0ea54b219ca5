"""mutmut's survivors run again, each in a fresh process.

mutmut runs every mutant inside processes forked after the tests were collected, with the
mutated function chosen at run time. Code that runs at import time (a module's constants, the
codec's constants read from its header) or whose result a module caches (the codec library,
loaded once) runs before the mutant is chosen, so its mutants "survive" without having run.
This applies each survivor to the source with `mutmut apply`, runs the test files that cover it
(`mutmut tests-for-mutant`, or else the configured selection) in a new interpreter, and puts the
file back.

Run it where `mutmut run` ran (a copy of the checkout, with its mutants/ and a build/):

    python3 tools/mutation/mutmut_fresh.py --report fresh.json            # every survivor
    python3 tools/mutation/mutmut_fresh.py cosim.loop.link.x__codec__mutmut_2
"""
import argparse
import json
from pathlib import Path
import re
import subprocess
import sys
import time
import tomllib

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from run import PYTEST, first_failure, run  # noqa: E402

MUTMUT = [sys.executable, "-m", "mutmut"]


def survivors(cwd):
    """The names mutmut gives as survived or with no tests."""
    out = subprocess.run(MUTMUT + ["results"], cwd=cwd, capture_output=True, text=True, check=True).stdout
    return [m.group(1) for m in re.finditer(r"^\s*(\S+): (survived|no tests)$", out, re.M)]


def test_files(name, cwd):
    """The test files mutmut saw calling the mutated function, else the configured selection;
    in the selection's order (list the quick files first there: the first failure ends a run)."""
    config = tomllib.loads((Path(cwd) / "pyproject.toml").read_text())["tool"]["mutmut"]
    selection = [a for a in config.get("pytest_add_cli_args_test_selection", []) if a.startswith("tests/")]
    out = subprocess.run(MUTMUT + ["tests-for-mutant", name], cwd=cwd, capture_output=True, text=True).stdout
    files = {line.split("::", 1)[0] for line in out.splitlines() if line.startswith("tests/")}
    if not files:
        return selection
    return sorted(files, key=lambda f: (selection.index(f) if f in selection else len(selection), f))


def source_file(name):
    """cosim.loop.link.xǁChannelǁcarry__mutmut_3 -> cosim/loop/link.py"""
    module = re.split(r"\.x(?:_|ǁ)", name, maxsplit=1)[0]    # mutmut's prefix of a function, of a method
    return Path(*module.split(".")).with_suffix(".py")


def run_one(name, cwd, timeout):
    """(status, detail, seconds): the mutant applied, its tests run from a fresh interpreter."""
    path = source_file(name)
    original = (Path(cwd) / path).read_bytes()
    start = time.monotonic()
    try:
        subprocess.run(MUTMUT + ["apply", name], cwd=cwd, capture_output=True, text=True, check=True)
        if (Path(cwd) / path).read_bytes() == original:
            return "not applied", "mutmut apply changed nothing", 0.0
        proc = run(PYTEST + test_files(name, cwd), cwd, timeout)
        status = "survived" if proc.returncode == 0 else "killed"
        detail = "" if proc.returncode == 0 else first_failure(proc.stdout + proc.stderr)
    except subprocess.TimeoutExpired:
        status, detail = "timeout", f"the tests took longer than {timeout:g} s"
    finally:
        (Path(cwd) / path).write_bytes(original)
    return status, detail, time.monotonic() - start


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", help="mutants (default: every survivor of the last mutmut run)")
    parser.add_argument("--timeout", type=float, default=600.0, help="seconds per mutant (default: %(default)s)")
    parser.add_argument("--report", type=Path, help="the outcomes as JSON to this new file")
    args = parser.parse_args(argv)
    if args.report and args.report.exists():
        parser.error(f"--report {args.report}: exists already (it is not overwritten)")
    cwd = Path.cwd()
    names = args.names or survivors(cwd)
    outcomes = {}
    for i, name in enumerate(names, 1):
        status, detail, seconds = run_one(name, cwd, args.timeout)
        outcomes[name] = {"status": status, "detail": detail, "seconds": round(seconds, 1)}
        print(f"[{i}/{len(names)}] {status:9} {name}  {detail}", flush=True)
    counts = {s: sum(o["status"] == s for o in outcomes.values()) for s in sorted({o["status"] for o in outcomes.values()})}
    print(", ".join(f"{n} {s}" for s, n in counts.items()) or "no survivors")
    if args.report:
        args.report.write_text(json.dumps(outcomes, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
