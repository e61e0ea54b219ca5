#!/usr/bin/env python3
"""Build every FMU from source: python build.py [--force] [--out DIR] [NAME ...]"""
import argparse
import sys

from cosim.artifacts import FMU_NAMES, build_all
from cosim.fmubuild.builder import BuildError


def main(argv=None):
    parser = argparse.ArgumentParser(description="Generate the C with CasADi, compile and zip the FMUs "
                                     "(linux64 binary + sources/). Up-to-date FMUs are skipped.")
    parser.add_argument("names", nargs="*", default=list(FMU_NAMES), help=f"FMUs to build (default: {' '.join(FMU_NAMES)})")
    parser.add_argument("--out", default=None, help="output folder (default: build/)")
    parser.add_argument("--force", action="store_true", help="rebuild even if up to date")
    args = parser.parse_args(argv)
    try:
        build_all(args.out, args.force, args.names)
    except BuildError as e:
        print(f"build failed: {e}", file=sys.stderr)
        return 3     # as `uam-cosim build`: a failed build is not bad input
    return 0


if __name__ == "__main__":
    sys.exit(main())
