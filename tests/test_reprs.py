"""What users see: short reprs with shapes and key numbers, and the typing marker."""

import pathlib
import tomllib

import numpy as np

import zmpmpc
from zmpmpc.qp import Problem, Solution

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_py_typed_is_shipped():
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "py.typed" in data["tool"]["setuptools"]["package-data"]["zmpmpc"]
    assert (ROOT / "src" / "zmpmpc" / "py.typed").is_file()


def test_trajectory_repr_is_short_with_shapes_and_end_values():
    gains = zmpmpc.preview_gains()
    plan = zmpmpc.walk_forward(4)
    p_ref = plan.sample(0.0, 600 + gains.N, gains.T)
    traj = zmpmpc.PreviewGenerator(gains).generate(zmpmpc.CoMState.at_rest(p_ref[0]), p_ref, 600)
    r = repr(traj)
    assert len(r) < 200  # the default dataclass repr printed all 600 x 8 numbers (35 kB)
    assert "n=600" in r and "q(601, 3, 2)" in r and "p_gen(601, 2)" in r
    assert f"{traj.p_gen[-1, 0]:.4f}" in r


def test_plan_repr_rounds_times():
    plan = zmpmpc.walk_forward(4, timing=zmpmpc.GaitTiming(step_duration=0.80001))
    r = repr(plan)
    assert "t_end=6.000," in r and "T_dl=0.100," in r  # 6.00005 -> 6.000: no 16-digit floats


def test_problem_and_solution_reprs_are_short():
    n = 400
    pr = Problem(P=np.eye(n), q=np.ones(n), G=np.ones((3, n)), h=np.ones(3), name="f5", meta={"H": 160, "m": 30})
    r = repr(pr)
    assert len(r) < 150 and "n=400" in r and "m_in=3" in r and "H: 160" in r
    sol = Solution(solver="osqp", status="solved", found=True, x=np.zeros(n), obj=0.123456789,
                   primal_residual=1e-9, solve_time_s=1.23456e-4)
    r = repr(sol)
    assert len(r) < 200 and "x=(400,)" in r and "obj=0.123457" in r and "time=123.5 us" in r


def test_printed_numbers_are_rounded_to_significant_digits():
    from zmpmpc.commands import rounded

    out = rounded({"t_end_s": 7.50100000000084, "err": 2.518298070075531e-14, "n": np.int64(3),
                   "xy": np.array([0.1 + 0.2, np.inf]), "ok": True, "name": "flat"})
    assert out == {"t_end_s": 7.501, "err": 2.5183e-14, "n": 3, "xy": [0.3, np.inf], "ok": True, "name": "flat"}
    assert type(out["n"]) is int and out["ok"] is True
