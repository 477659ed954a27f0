"""Thin wrapper: ``python bench/bench_solvers.py --out DIR [--quick]`` = ``zmpmpc bench solvers``."""

import sys

from zmpmpc.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "solvers", *sys.argv[1:]]))
