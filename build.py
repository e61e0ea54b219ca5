#!/usr/bin/env python3
"""Build every FMU from source: python build.py [--force] [--out DIR] [--fmi-version 3] [NAME ...]"""
import argparse
import sys

from cosim.artifacts import FMU_NAMES, build_all, fmi3_twins
from cosim.fmubuild.builder import BuildError


def main(argv=None):
    parser = argparse.ArgumentParser(description="Generate the C with CasADi, compile and zip the FMUs "
                                     "(linux64 binary + sources/). Up-to-date FMUs are skipped.")
    parser.add_argument("names", nargs="*", default=list(FMU_NAMES), help=f"FMUs to build (default: {' '.join(FMU_NAMES)})")
    parser.add_argument("--out", default=None, help="output folder (default: build/)")
    parser.add_argument("--force", action="store_true", help="rebuild even if up to date")
    parser.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                        help="3: also each FMU's FMI 3.0 twin, into fmi3/ beside it (default: FMI 2.0 only)")
    args = parser.parse_args(argv)
    try:
        built = build_all(args.out, args.force, args.names)
        if args.fmi_version == 3:
            fmi3_twins({r.name: r.path for r in built}, args.force, log=print)
    except BuildError as e:
        print(f"build failed: {e}", file=sys.stderr)
        return 3     # as `uam-cosim build`: a failed build is not bad input
    return 0


if __name__ == "__main__":
    sys.exit(main())
