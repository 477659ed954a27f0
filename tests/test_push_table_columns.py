"""``zmpmpc push-table --directions/--phases/--estimator``: the columns a user asks for, and clear
errors naming the bad value and the allowed set or range."""

import json

import pytest

from zmpmpc import cli
from zmpmpc.commands.push_table import parse_directions, parse_phases
from zmpmpc.studies.push_table import Cell, _cell_key, grid, push_table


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
    results, paths = push_table(tmp_path, adjusters=["offline", "all"], tol=0.25,
                                directions=["backward"], phases=[0.3], workers=1)
    assert [(r.direction, r.phase, r.adjuster) for r in results] == [("backward", 0.3, "offline"),
                                                                      ("backward", 0.3, "all")]
    meta = json.loads((tmp_path / "push_table.json").read_text())["meta"]
    assert meta["directions"] == ["backward"] and meta["phases"] == [0.3]
    md = open(paths["md"]).read()
    assert "backward @0.3" in md and "forward" not in md.split("\n")[0]


def test_estimator_cells_and_old_checkpoints():
    cells = grid(directions=["forward"], phases=[0.5], adjusters=["all"], plant="mujoco", estimator="truth")
    assert [c.estimator for c in cells] == ["truth"]
    with pytest.raises(ValueError, match="estimator"):
        grid(estimator="perfect", plant="mujoco")
    with pytest.raises(ValueError, match="mujoco"):
        grid(estimator="truth")
    # a checkpoint record written before the field existed resumes as the measured estimator's cell
    old = {"direction": "forward", "phase": 0.5, "adjuster": "all", "step": 3, "upper": 1.0, "tol": 0.0625,
           "duration_fraction": 0.1, "plant": "mujoco"}
    assert _cell_key(old) == _cell_key(Cell("forward", 0.5, "all", upper=1.0, tol=0.0625, plant="mujoco"))
    assert _cell_key(old) != _cell_key(cells[0].__class__(**{**old, "estimator": "truth"}))
