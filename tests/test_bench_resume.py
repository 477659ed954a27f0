"""Nothing lost: ``zmpmpc bench solvers`` keeps each finished (formulation, solver, warm) row and resumes."""

import json
import pathlib

import pytest

pytest.importorskip("qpsolvers")

from zmpmpc.commands.bench import bench  # noqa: E402
from zmpmpc.qp import Problem  # noqa: E402

PROBLEMS = pathlib.Path(__file__).resolve().parents[1] / "docs" / "qp_bench" / "problems"


class Stop(Exception):
    pass


class Bar:
    def __init__(self, stop_after=None):
        self.n, self.stop_after = 0, stop_after

    def update(self, k):
        self.n += k
        if self.stop_after is not None and self.n >= self.stop_after:
            raise Stop


def test_interrupted_solver_bench_resumes(tmp_path):
    probs = {k: [Problem.from_npz(p) for p in sorted((PROBLEMS / k).glob("*.npz"))] for k in ("f5", "f3_H80")}
    solvers = ["qpsolvers:quadprog", "qpsolvers:daqp"]
    ck = tmp_path / "solvers.partial.jsonl"
    n3 = len(probs["f5"])
    with pytest.raises(Stop):  # interrupted inside the third row (f5, daqp, cold)
        bench(probs, solvers, 10, Bar(stop_after=2 * n3 + 1), checkpoint=ck)
    assert len(ck.read_text().splitlines()) == 2
    bar = Bar()
    rows = bench(probs, solvers, 10, bar, checkpoint=ck)
    full = bench(probs, solvers, 10)
    assert len(rows) == len(full) == 8 and bar.n == sum(len(p) for p in probs.values()) * 4
    keys = ("formulation", "solver", "warm_start", "problems", "success_rate", "n_vars")
    assert [{k: r[k] for k in keys} for r in rows] == [{k: r[k] for k in keys} for r in full]
    assert [json.loads(x)["row"] for x in ck.read_text().splitlines()[:2]] == rows[:2]  # measured once, kept
