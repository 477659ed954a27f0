"""The README's library example runs as printed."""

import pathlib
import re

README = pathlib.Path(__file__).resolve().parents[1] / "README.md"


def test_readme_example_runs():
    block = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)[0]
    ns: dict = {}
    exec(compile(block, "README.md", "exec"), ns)
    assert ns["a"] < 0 < ns["b"]
    assert abs(ns["a"] * ns["dx"][0] - 0.02) < 1e-12


def test_readme_test_command_is_the_ci_command():
    ci = (README.parent / ".ci" / "run").read_text()
    cmd = 'python3 -m venv .venv && .venv/bin/pip install -q -e ".[all,test]" && .venv/bin/python -m pytest'
    assert cmd in README.read_text() and cmd in ci
