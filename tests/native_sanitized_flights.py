"""Flown in a subprocess by tests/test_native_loop_sanitized.py, with AddressSanitizer preloaded:
the native loop, built with the sanitizers, flies every case of tests/test_native_loop.py (and
a controller FMU lacking optional variables, when one is given) and each record is compared
with the fmpy master's. Prints one line per case; exits non-zero on a difference.

python tests/native_sanitized_flights.py LIBRARY [CONTROLLER.fmu]"""
from pathlib import Path
import sys

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from cosim.artifacts import build_all  # noqa: E402
from cosim.loop import native  # noqa: E402
from cosim.run import run_scenario  # noqa: E402
from test_native_loop import CASES, DISTURBED  # noqa: E402
from scenarios import make  # noqa: E402


def main():
    native.library(sys.argv[1])
    fmus = {r.name: r.path for r in build_all(log=lambda *_: None)}
    flights = [(case, s, "winf") for case, s in CASES.items()] + [("hinf, disturbed", make(DISTURBED), "hinf")]
    if len(sys.argv) > 2:
        flights.append(("a controller FMU lacking optional variables", make(DISTURBED), sys.argv[2]))
    differ = 0
    for case, s, controller in flights:
        reference, _ = run_scenario(s, controller, fmus, master="fmpy")
        flown, _ = run_scenario(s, controller, fmus, master="native")
        same = flown.master == "native" and np.array_equal(reference.data, flown.data, equal_nan=True)
        differ += not same
        print(f"{case}: {'same' if same else 'DIFFERENT'} ({len(flown.data)} samples, {flown.divergence or 'completed'})")
    sys.exit(1 if differ else 0)


if __name__ == "__main__":
    main()
