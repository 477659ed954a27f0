"""Every script in examples/ runs as a user would run it (a fresh interpreter, from the repository
root) and prints numbers that are checked here against the math they illustrate."""

import json
import pathlib
import re
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))
SOLE_HALF = (0.2172 / 2, 0.138 / 2)  # HRP-2 sole, zmpmpc.Sole defaults


def run(path: pathlib.Path) -> str:
    proc = subprocess.run([sys.executable, str(path)], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "Warning" not in proc.stderr, proc.stderr  # no deprecated calls in the examples
    return proc.stdout


def check_planning_cycle(out: str) -> None:
    nums = lambda pattern: [float(v) for v in re.search(pattern, out).groups()]  # noqa: E731
    sx, sy = nums(r"stance foot at \(([-\d.]+), ([-\d.]+)\)")
    px, py = nums(r"p_gen\(k_s\+1\) = \(([-\d.]+), ([-\d.]+)\)")
    # a physically sensible start: the next generated ZMP is on the stance sole (the README's old
    # example started at rest at the origin and put it 0.38 m behind the foot)
    assert abs(px - sx) < SOLE_HALF[0] and abs(py - sy) < SOLE_HALF[1]
    a, b = nums(r"alpha = ([-\d.]+), beta\(nu=10\) = ([-\d.]+)")
    assert a < 0 < b
    (dx,) = nums(r"next footstep moved by ([-+\d.]+) m")
    mx, my = nums(r"p_gen\(k_s\+1\) moved by \(([-+\d.]+), ([-+\d.]+)\)")
    # Eq. (26) with the plan's T_dl is exact: the regenerated ZMP moved by what was asked, to the
    # 6 printed decimals; alpha printed to 4 decimals bounds a * dx to |dx| * 5e-5
    assert mx == pytest.approx(-0.01, abs=1e-6) and my == pytest.approx(0.0, abs=1e-6)
    assert a * dx == pytest.approx(-0.01, abs=abs(dx) * 5e-5 + 5e-9)


def check_sensitivities(out: str) -> None:
    res = json.loads(out.strip().splitlines()[-1])
    assert res["max_abs_alpha_minus_fd"] < 1e-10 and res["max_abs_beta_minus_fd"] < 1e-10  # linear: round-off
    assert res["alpha_m1"] == pytest.approx(-0.556, abs=5e-4)  # issue 12's finite difference at m = 1


CHECKS = {"planning_cycle.py": check_planning_cycle, "sensitivities.py": check_sensitivities}


def test_every_example_has_a_check():
    assert EXAMPLES and sorted(p.name for p in EXAMPLES) == sorted(CHECKS)


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs_and_its_numbers_hold(path):
    CHECKS[path.name](run(path))
