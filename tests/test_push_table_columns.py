"""``zmpmpc push-table --directions/--phases/--estimator``: the columns a user asks for, and clear
errors naming the bad value and the allowed set or range."""

import json

import pytest

from zmpmpc import cli
from zmpmpc.commands.push_table import parse_directions, parse_phases
from zmpmpc.studies.push_table import Cell, PushTableSpec, _cell_key, grid, push_table


def test_parse_directions_and_phases():
    assert parse_directions(None) is None and parse_phases(None) is None
    assert parse_directions(" backward,outward ") == ("backward", "outward")
    assert parse_phases("0.2, 0.8") == (0.2, 0.8)
    assert parse_phases("0") == (0.0,)


@pytest.mark.parametrize("text, words", [
    ("sideways", ["'sideways'", "forward, backward, outward, inward"]),
    ("forward,forward", ["twice"]),
    (",", ["at least one"]),
])
def test_bad_directions_name_the_value_and_the_set(text, words):
    with pytest.raises(ValueError) as e:
        parse_directions(text)
    assert all(w in str(e.value) for w in words), str(e.value)


@pytest.mark.parametrize("text, words", [
    ("1.0", ["'1.0'", "[0, 1)"]),
    ("-0.1", ["'-0.1'", "[0, 1)"]),
    ("nan", ["'nan'", "[0, 1)"]),
    ("half", ["'half'", "not a number"]),
    ("0.5,0.50", ["twice"]),
    ("", ["at least one"]),
])
def test_bad_phases_name_the_value_and_the_range(text, words):
    with pytest.raises(ValueError) as e:
        parse_phases(text)
    assert all(w in str(e.value) for w in words), str(e.value)


def test_cli_bad_columns_are_one_line_errors(tmp_path, capsys):
    for argv in (["--directions", "up"], ["--phases", "2"], ["--estimator", "truth"]):
        rc = cli.main(["push-table", "--out", str(tmp_path / "t"), *argv])
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    # the LIPM plant has no estimator; the message says so
    cli.main(["push-table", "--out", str(tmp_path / "t"), "--estimator", "truth"])
    assert "--plant mujoco" in capsys.readouterr().err


def test_the_table_has_exactly_the_columns_asked_for(tmp_path):
    """One column (backward @0.3) of two rows at a coarse tolerance on the LIPM: 2 cells, and the
    table's files carry only that column."""
    spec = PushTableSpec(adjusters=["offline", "all"], tol=0.25, directions=["backward"], phases=[0.3])
    results, paths = push_table(tmp_path, spec, workers=1)
    assert [(r.direction, r.phase, r.adjuster) for r in results] == [("backward", 0.3, "offline"),
                                                                      ("backward", 0.3, "all")]
    meta = json.loads((tmp_path / "push_table.json").read_text())["meta"]
    assert meta["directions"] == ["backward"] and meta["phases"] == [0.3]
    md = open(paths["md"]).read()
    assert "backward @0.3" in md and "forward" not in md.split("\n")[0]


def test_estimator_cells_and_old_checkpoints():
    cells = PushTableSpec(directions=["forward"], phases=[0.5], adjusters=["all"], plant="mujoco",
                          estimator="truth").cells()
    assert [c.estimator for c in cells] == ["truth"]
    with pytest.raises(ValueError, match="estimator"):
        PushTableSpec(estimator="perfect", plant="mujoco")
    with pytest.raises(ValueError, match="mujoco"):
        PushTableSpec(estimator="truth")
    # a checkpoint record written before the field existed resumes as the measured estimator's cell
    old = {"direction": "forward", "phase": 0.5, "adjuster": "all", "step": 3, "upper": 1.0, "tol": 0.0625,
           "duration_fraction": 0.1, "plant": "mujoco"}
    assert _cell_key(old) == _cell_key(Cell("forward", 0.5, "all", upper=1.0, tol=0.0625, plant="mujoco"))
    assert _cell_key(old) != _cell_key(cells[0].__class__(**{**old, "estimator": "truth"}))


@pytest.mark.parametrize("kw, words", [
    ({"plant": "ode"}, ["plant", "'ode'", "lipm, mujoco"]),
    ({"tol": -0.1}, ["tol", "-0.1", "> 0"]),
    ({"upper": 0.0}, ["upper", "0.0", "> 0"]),
    ({"phases": [1.2]}, ["phases", "1.2", "[0, 1)"]),
    ({"directions": "forward"}, ["directions", "'forward'", "sequence"]),
    ({"adjusters": ["qp-f9"]}, ["adjuster", "'qp-f9'", "qp-f5"]),
    ({"foot": "stiff"}, ["foot='stiff'", "mujoco"]),
    ({"bound": True, "plant": "mujoco"}, ["bound", "'mujoco'", "lipm"]),
    ({"config": {"controller": {"pattern": {"regenerate": False}}}}, ["regenerate"]),
])
def test_spec_errors_name_the_field_the_value_and_the_allowed(kw, words):
    with pytest.raises(ValueError) as e:
        PushTableSpec(**kw)
    assert all(w in str(e.value) for w in words), str(e.value)


def test_spec_defaults_follow_the_plant_and_quick():
    """The rows, columns and bisection a spec leaves out: the LIPM's 5 rows x 12 columns at 0.005 bw
    on [0, 1.5], quick 2 columns at 0.05 bw; the robot's 7 rows at 0.0625 bw on [0, 1]."""
    lipm, quick, robot = PushTableSpec(), PushTableSpec(quick=True), PushTableSpec(plant="mujoco")
    assert len(lipm.cells()) == 5 * 12 and lipm.bisection() == (0.005, 1.5)
    assert quick.columns() == (("forward", "inward"), (0.5,)) and quick.bisection() == (0.05, 1.5)
    assert len(robot.rows()) == 7 and robot.bisection() == (0.0625, 1.0)
    assert grid(quick) == quick.cells() and grid() == lipm.cells()


def test_deprecated_keyword_forms_warn_and_give_the_same_table(tmp_path):
    """0.1's ``push_table(out, adjusters=..., tol=..., ...)`` and ``grid(directions=..., ...)`` work for
    one release: a DeprecationWarning naming the keywords, and the same cells and the same CSV, byte
    for byte, as the spec; 0.1's grid defaults (tol 0.005, upper 1.5 whatever the plant) kept."""
    spec = PushTableSpec(adjusters=["all"], tol=0.25, directions=["inward"], phases=[0.5])
    push_table(tmp_path / "new", spec, workers=1)
    with pytest.warns(DeprecationWarning, match=r"push_table\(adjusters=\.\.\., tol=\.\.\."):
        push_table(tmp_path / "old", adjusters=["all"], tol=0.25, directions=["inward"], phases=[0.5], workers=1)
    assert (tmp_path / "old" / "push_table.csv").read_bytes() == (tmp_path / "new" / "push_table.csv").read_bytes()
    with pytest.warns(DeprecationWarning, match="grid"):
        cells = grid(adjusters=("all",), plant="mujoco", foot="stiff")
    assert {(c.tol, c.upper, c.foot) for c in cells} == {(0.005, 1.5, "stiff")} and len(cells) == 12
    with pytest.raises(TypeError, match="unexpected keyword argument 'rows'"):
        push_table(tmp_path / "x", rows=["all"])
    with pytest.raises(TypeError, match="not both"):
        push_table(tmp_path / "x", spec, quick=True)
