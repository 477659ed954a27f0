"""The README's library example is examples/planning_cycle.py, runs as printed, and is right."""

import pathlib
import re

import numpy as np

import zmpmpc

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def readme_block() -> str:
    return re.findall(r"```python\n(.*?)```", README.read_text(), re.S)[0]


def test_readme_example_is_the_example_script():
    script = (ROOT / "examples" / "planning_cycle.py").read_text()
    assert script.endswith(readme_block())


def test_readme_example_runs_and_is_consistent():
    ns: dict = {}
    exec(compile(readme_block(), "README.md", "exec"), ns)
    plan, gains, state, n, m = ns["plan"], ns["gains"], ns["state"], ns["n"], ns["m"]
    assert ns["a"] < 0 < ns["b"]
    # alpha and Eq. (26) use the plan's T_dl: the prediction is exact (the problem is linear)
    assert ns["a"] == zmpmpc.alpha(gains, m, plan.T_dl) != zmpmpc.alpha(gains, m)
    np.testing.assert_allclose(ns["a"] * ns["dx"], [-0.01, 0.0], atol=1e-15)
    np.testing.assert_allclose(ns["moved"], [-0.01, 0.0], atol=1e-12)
    # the start is physical: the CoM state comes from walking the pattern, the next generated ZMP
    # lies on the stance sole, and the CoM is between the stance foot and the previous one
    local = np.abs(ns["p_gen_next"] - ns["stance"][:2])
    assert np.all(local <= zmpmpc.Sole().half_extents())
    assert plan.footsteps[n - 1, 0] < state.q[0, 0] < plan.footsteps[n + 1, 0]


def test_readme_test_command_is_the_ci_command():
    ci = (README.parent / ".ci" / "run").read_text()
    cmd = 'python3 -m venv .venv && .venv/bin/pip install -q -e ".[all,test]" && .venv/bin/python -m pytest'
    assert cmd in README.read_text() and cmd in ci
