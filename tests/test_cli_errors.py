"""Every CLI error is one line on stderr with exit status 2, and --out is checked before any
command computes; help texts are plain (no RST markup, no doubled %) and list the choices."""

import argparse
import subprocess
import sys

import pytest

from zmpmpc import cli


def _subcommands(parser: argparse.ArgumentParser, path=()):
    """(argv prefix, parser) of every leaf subcommand."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield path, parser
        return
    for name, sp in subs[0].choices.items():
        yield from _subcommands(sp, path + (name,))


def _required(parser: argparse.ArgumentParser) -> list[str]:
    argv = []
    for a in parser._actions:
        if a.required and a.option_strings and a.dest != "out":
            argv += [a.option_strings[0], "x"]
    return argv


def _commands_with_out():
    out = []
    for path, sp in _subcommands(cli.build_parser()):
        if any(a.dest == "out" for a in sp._actions):
            out.append((path, sp.get_default("out_kind") or "dir"))
    return out


COMMANDS = _commands_with_out()


def test_the_commands_with_out_are_found():
    names = {" ".join(p) for p, _ in COMMANDS}
    assert {"reproduce", "push-table", "walk", "validate sensitivities", "bench solvers", "sim stand",
            "sim render"} <= names


@pytest.fixture
def no_compute(monkeypatch):
    """build_parser whose commands record that they ran instead of computing."""
    calls = []
    real_build = cli.build_parser

    def build():
        parser = real_build()
        for _path, sp in _subcommands(parser):
            sp.set_defaults(run=lambda args: calls.append(args.command) or 0)
        return parser

    monkeypatch.setattr(cli, "build_parser", build)
    return calls


@pytest.mark.parametrize("path, kind", COMMANDS, ids=[" ".join(p) for p, _ in COMMANDS])
def test_bad_out_is_one_line_rc2_before_computing(path, kind, tmp_path, capsys, no_compute):
    a_file = tmp_path / "taken"
    a_file.write_text("")
    bad = [tmp_path] if kind == "file" else [a_file, a_file / "sub", "/proc/zmpmpc-cannot-write-here"]
    parser = dict(_subcommands(cli.build_parser()))[path]
    for out in bad:
        rc = cli.main([*path, *_required(parser), "--out", str(out)])
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1 and f"--out={out}" in err and "Traceback" not in err
    assert no_compute == []  # rejected before the command ran
    good = tmp_path / "new" / ("f.png" if kind == "file" else "dir")
    assert cli.main([*path, *_required(parser), "--out", str(good)]) == 0
    assert no_compute == [path[0]]


def test_errors_inside_a_command_are_one_line(monkeypatch, capsys, tmp_path):
    real_build = cli.build_parser

    def failing(exc):
        def build():
            parser = real_build()
            for _path, sp in _subcommands(parser):
                sp.set_defaults(run=lambda args: (_ for _ in ()).throw(exc))
            return parser
        return build

    cases = [(PermissionError(13, "Permission denied", str(tmp_path / "x.json")), "Permission denied"),
             (ValueError("step must be an integer in [0, 6], got 99"), "step must be"),
             (ModuleNotFoundError("No module named 'mujoco'", name="mujoco"), "optional package 'mujoco'"),
             (RuntimeError("solver crashed"), "RuntimeError: solver crashed")]
    for exc, text in cases:
        monkeypatch.setattr(cli, "build_parser", failing(exc))
        assert cli.main(["reproduce", "fig2", "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and text in err and err.startswith("zmpmpc reproduce: error:")


def test_usage_errors_are_one_line(capsys):
    assert cli.main(["walk", "--terrain", "moon"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "invalid choice: 'moon'" in err and "'edge28'" in err
    assert cli.main(["reproduce", "--bogus"]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def _help(argv, capsys) -> str:
    with pytest.raises(SystemExit) as e:
        cli.main([*argv, "--help"])
    assert e.value.code == 0
    return capsys.readouterr().out


def test_help_texts_are_plain(capsys):
    for path, _ in _subcommands(cli.build_parser()):
        text = _help(list(path), capsys)
        assert "``" not in text and "%%" not in text and ":func:" not in text, path
    assert "(10 % of it long" in _help(["push-table"], capsys)


def test_terrain_choices_are_listed(capsys):
    from zmpmpc.plants.hrp2.sim.terrain import PRESETS

    for argv in (["walk"], ["sim", "stand"]):
        text = " ".join(_help(argv, capsys).split())
        assert ", ".join(PRESETS) in text


def test_top_level_help_imports_no_simulator():
    code = ("import sys; from zmpmpc.cli import build_parser; build_parser().format_help(); "
            "print(sorted({'mujoco', 'placo', 'casadi', 'matplotlib'} & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.parametrize("argv, option, value", [
    (["walk", "--push-bw", "nan"], "--push-bw", "nan"), (["walk", "--push-bw", "inf"], "--push-bw", "inf"),
    (["walk", "--step-length=-inf"], "--step-length", "-inf"), (["push-table", "--tol", "NaN"], "--tol", "NaN"),
    (["sim", "push", "--force", "1e999"], "--force", "1e999")])
def test_a_non_finite_number_is_refused_naming_the_option(argv, option, value, capsys):
    """nan and inf parse as floats; no numeric option means them (``--push-bw nan`` walked unpushed with status
    ok): every float option of every command refuses them before anything runs."""
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"argument {option}: must be a finite number, got {value!r}" in err


def test_every_float_option_is_checked_for_finiteness():
    for path, sp in _subcommands(cli.build_parser()):
        for a in sp._actions:
            assert a.type is not float, (path, a.option_strings)  # Parser.add_argument swaps in finite_float
