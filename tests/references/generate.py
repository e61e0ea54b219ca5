"""Write the regression references from the current build: python tests/references/generate.py

Review the change of a reference (git diff, and a plot if needed) before committing it.
versions.json records the tools that made them: an ulp of difference in libm or another
CasADi can move a reference, and this says what to compare against."""
import json
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))
sys.path.insert(0, str(HERE.parent))

from cosim.artifacts import build_all  # noqa: E402
from plant_scenarios import OUTPUTS, SCENARIOS  # noqa: E402


def main():
    fmus = {r.name: r.path for r in build_all()}
    for name, scenario in SCENARIOS.items():
        data = scenario(fmus["plant"])
        np.savetxt(HERE / f"{name}.csv", data, delimiter=",", header=",".join(["time"] + OUTPUTS),
                   comments="", fmt="%.17g")
        print(f"wrote {name}.csv ({len(data)} rows)")


def mission_references():
    from mission_regression import KEPT, paper_first_seconds
    fmus = {r.name: r.path for r in build_all()}
    for controller in ("hinf", "winf"):
        data = paper_first_seconds(fmus, controller)
        np.savetxt(HERE / f"paper_15s_{controller}.csv", data, delimiter=",", header=",".join(KEPT), comments="",
                   fmt="%.17g")
        print(f"wrote paper_15s_{controller}.csv ({len(data)} rows)")


def tool_versions():
    import casadi
    import fmpy
    gcc = subprocess.run(["gcc", "--version"], capture_output=True, text=True, check=True).stdout.splitlines()[0]
    libc, libc_version = platform.libc_ver()
    return {"casadi": casadi.__version__, "numpy": np.__version__, "fmpy": fmpy.__version__, "gcc": gcc,
            "libc": f"{libc} {libc_version}", "python": platform.python_version(), "machine": platform.machine()}


def write_versions():
    references = sorted(p.name for p in HERE.glob("*.csv"))
    (HERE / "versions.json").write_text(json.dumps({"references": references, "made_with": tool_versions()},
                                                   indent=2) + "\n")
    print(f"wrote versions.json ({len(references)} references)")


if __name__ == "__main__":
    main()
    mission_references()
    write_versions()
