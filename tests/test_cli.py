"""The command line: help, figures with their numbers, clear errors."""

import json
import subprocess
import sys

from zmpmpc.cli import main


def test_help_lists_commands(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert "reproduce" in out


def test_reproduce_writes_png_and_json(tmp_path):
    assert main(["reproduce", "fig2", "fig6", "--out", str(tmp_path)]) == 0
    numbers = json.loads((tmp_path / "fig2.json").read_text())
    assert numbers["N"] == 160 and numbers["Gp_peak"] < 0
    assert (tmp_path / "fig2.png").stat().st_size > 10_000
    six = json.loads((tmp_path / "fig6.json").read_text())
    assert six["max_abs_beta25_minus_fd"] < 1e-10


def test_unknown_figure_is_a_clear_error(tmp_path, capsys):
    assert main(["reproduce", "fig99", "--out", str(tmp_path)]) == 2
    assert "unknown: fig99" in capsys.readouterr().err


def test_import_is_light():
    code = ("import sys, zmpmpc; "
            "heavy = {'mujoco', 'casadi', 'placo', 'pinocchio', 'osqp', 'matplotlib', 'proxsuite'}; "
            "print(sorted(heavy & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
