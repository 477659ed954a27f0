"""qpbenchmark test set: the QPs recorded in zmpmpc's closed loop (``docs/qp_bench/problems``).

    .venv/bin/qpbenchmark --results-path docs/qp_bench/qpbenchmark/zmpmpc_closed_loop.csv \
        bench/qpbench/zmpmpc_closed_loop.py run --settings default
    .venv/bin/qpbenchmark --results-path docs/qp_bench/qpbenchmark/zmpmpc_closed_loop.csv \
        bench/qpbench/zmpmpc_closed_loop.py report --author zmpmpc

(``pip install zmpmpc[qpbench]``). ``--results-path`` is an option of qpbenchmark itself, not of its
subcommands: it goes before the test set (after ``run`` qpbenchmark 2.7.1 stops with "unrecognized
arguments"; checked against its argument parser). Problems: every ``<formulation>_H<H>/NNNN.npz`` written by
``zmpmpc bench solvers`` (``zmpmpc.qp.Problem.to_npz``: the recorded generation cycles of a pushed
walk, one problem per formulation per cycle): f2/f3/f4 at H = 80 and 160 (move-blocked, every 5th
sample constrained, soft ZMP constraints), the full f4 (H = 160, 324 variables), f5 (the small
adjustment QP, hard permissible area). Named ``<formulation>_H<H>_<NNNN>``. Dense problems
(``sparse_only = False``); infinite bounds are passed as they are, as zmpmpc's harness does.
The test set's own tolerances/settings are qpbenchmark's defaults.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Iterator

import numpy as np

from qpbenchmark import Problem, TestSet

#: where the recorded problems are (override with ZMPMPC_QP_PROBLEMS)
PROBLEMS = Path(os.environ.get("ZMPMPC_QP_PROBLEMS", Path(__file__).resolve().parents[2] / "docs" / "qp_bench"
                               / "problems"))


def load_npz(path: Path) -> Problem:
    """One ``Problem.to_npz`` file as a qpbenchmark Problem (the conventions are qpsolvers' in both)."""
    with np.load(path, allow_pickle=False) as d:
        def block(M, v):
            return (None, None) if d[M].shape[0] == 0 else (np.array(d[M], float), np.array(d[v], float))
        G, h = block("G", "h")
        A, b = block("A", "b")
        lb = None if np.all(np.isneginf(d["lb"])) else np.array(d["lb"], float)
        ub = None if np.all(np.isposinf(d["ub"])) else np.array(d["ub"], float)
        return Problem(np.array(d["P"], float), np.array(d["q"], float), G, h, A, b, lb, ub,
                       name=f"{path.parent.name}_{path.stem}")


class ZmpmpcClosedLoop(TestSet):
    """The recorded closed-loop QPs of zmpmpc (module docstring)."""

    @property
    def description(self) -> str:
        return ("QPs of ZMP preview-control balance adjusters (Nishiwaki & Kagami, ICRA 2010) recorded in "
                "zmpmpc's closed loop: ZMP MPC f2-f4 (condensed, pre-stabilised) and the adjustment QP f5")

    @property
    def title(self) -> str:
        return "zmpmpc closed-loop test set"

    @property
    def sparse_only(self) -> bool:
        return False

    def __iter__(self) -> Iterator[Problem]:
        for path in sorted(PROBLEMS.glob("*/*.npz")):
            yield load_npz(path)
