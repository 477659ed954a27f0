"""Perturbed copies of the robot's two tables (issue 22: "the table holds under last-bit changes"):
``TerrainTableSpec.start_offset`` / ``PushTableSpec.start_offset`` and ``--perturb DX[,DY]``.

A perturbed run starts every walk with the soles' midpoint at (dx, dy) on the terrain
(``Hrp2Sim.reset(base_xy=(dx, dy))``, as ``zmpmpc reproduce --perturb``). Checked here: bad offsets are
clear errors naming the field or the flag; the offset reaches the sim of every walk (the reset's
``base_xy`` and the settled base position, which moves by the offset: the floor is flat under the
starting soles, so the settle is the same motion translated); at (0, 0) a run's record and checkpoint key
are the ones of the tables before offsets existed; a checkpoint line of another offset is not resumed."""

from __future__ import annotations

import json

import numpy as np
import pytest

from zmpmpc.studies import push_table as pt
from zmpmpc.studies import terrain_table as tt


# --------------------------------------------------------------------------------------- validation
@pytest.mark.parametrize("bad", [0.06, -0.0501, (0.0, 0.06), (0.0, 0.0, 0.0), float("nan"), "0.01", True, (1e-9,)])
def test_specs_reject_a_bad_start_offset_naming_the_field(bad):
    for make in (lambda: tt.TerrainTableSpec(start_offset=bad), lambda: pt.PushTableSpec(plant="mujoco",
                                                                                          start_offset=bad)):
        with pytest.raises(ValueError, match=r"start_offset must be dx or \(dx, dy\), each finite and within "
                                             r"\+-0.05 m, got "):
            make()


def test_a_start_offset_is_normalised_and_reaches_every_task_and_cell():
    t = tt.TerrainTableSpec(families=["in_place"], heights_mm=[14], adjusters=["offline", "all"], layouts=2,
                            short=True, start_offset=1e-9)
    assert t.start_offset == (1e-9, 0.0)
    assert [x.start_offset for x in t.tasks()] == [(1e-9, 0.0)] * 4
    p = pt.PushTableSpec(plant="mujoco", directions=["forward"], phases=[0.5], adjusters=["offline", "all"],
                         start_offset=(-2e-3, 1e-3))
    assert [c.start_offset for c in p.cells()] == [(-2e-3, 1e-3)] * 2
    assert p.meta(p.cells())["start_offset_m"] == [-2e-3, 1e-3]
    assert "start_offset_m" not in pt.PushTableSpec(plant="mujoco", quick=True).meta(
        pt.PushTableSpec(plant="mujoco", quick=True).cells())  # an unperturbed table's JSON as before


def test_the_lipm_push_table_refuses_an_offset_naming_the_field():
    with pytest.raises(ValueError, match=r"start_offset \(1e-09, 0.0\) needs plant 'mujoco'.*got plant 'lipm'"):
        pt.PushTableSpec(plant="lipm", start_offset=1e-9)
    assert pt.PushTableSpec(plant="lipm", quick=True, start_offset=0.0).cells()[0].start_offset == (0.0, 0.0)


def test_the_cli_rejects_a_bad_perturb_naming_the_flag_value_and_range(tmp_path, capsys):
    from zmpmpc import cli

    for argv in (["terrain-table", "--perturb", "0.06"], ["push-table", "--plant", "mujoco", "--perturb", "1e-3,x"],
                 ["terrain-table", "--perturb", "nan"], ["push-table", "--plant", "mujoco", "--perturb", "1,2,3"]):
        rc = cli.main([*argv, "--out", str(tmp_path / "t")])
        err = capsys.readouterr().err
        assert rc == 2 and "--perturb must be DX or DX,DY in metres, each within +-0.05" in err, (argv, err)
        assert repr(argv[-1]) in err, err
    rc = cli.main(["push-table", "--plant", "lipm", "--perturb", "1e-9", "--out", str(tmp_path / "t")])
    err = capsys.readouterr().err
    assert rc == 2 and "--perturb 1e-09,0.0 needs --plant mujoco" in err, err
    assert not (tmp_path / "t").exists() or not any((tmp_path / "t").iterdir())  # refused before any run


def test_the_cli_perturb_becomes_the_specs_start_offset():
    from zmpmpc.cli import build_parser
    from zmpmpc.commands import push_table as push_cmd
    from zmpmpc.commands import terrain_table as terrain_cmd

    args = build_parser().parse_args(["terrain-table", "--perturb", "1e-9,-2e-9", "--short"])
    assert terrain_cmd.table_spec(args).start_offset == (1e-9, -2e-9)
    args = build_parser().parse_args(["push-table", "--plant", "mujoco", "--perturb=-3e-5"])
    assert push_cmd.table_spec(args).start_offset == (-3e-5, 0.0)
    args = build_parser().parse_args(["push-table", "--plant", "mujoco"])
    assert push_cmd.table_spec(args).start_offset == (0.0, 0.0)


# ------------------------------------------------------------------------ records and checkpoint keys
#: the records main 68be9db wrote (layouts.jsonl / cells.jsonl lines' "task" / "cell")
MAIN_TASK = {"family": "in_place", "height_mm": 14.0, "seed": 0, "adjuster": "offline", "short": True,
             "foot": "rigid", "contact": "rigid", "config": ""}
MAIN_CELL = {"direction": "forward", "phase": 0.5, "adjuster": "offline", "step": 3, "upper": 1.0, "tol": 0.125,
             "duration_fraction": 0.1, "plant": "mujoco", "config": "", "foot": "rigid", "contact": "rigid",
             "estimator": "measured"}


def test_a_zero_offset_gives_the_records_and_keys_of_before():
    task = tt.TerrainTableSpec(families=["in_place"], heights_mm=[14], adjusters=["offline"], layouts=1,
                               short=True).tasks()[0]
    assert tt.task_record(task) == MAIN_TASK and tt.Task(**MAIN_TASK) == task
    assert tt._key(task) == tt._key(MAIN_TASK) and "start_offset" not in tt._key(task)
    moved = tt.Task(**{**MAIN_TASK, "start_offset": [1e-9, 0.0]})
    assert tt.task_record(moved) == {**MAIN_TASK, "start_offset": [1e-9, 0.0]}
    assert tt._key(moved) != tt._key(task) and tt._key(moved) == tt._key(tt.task_record(moved))
    cell = pt.PushTableSpec(plant="mujoco", directions=["forward"], phases=[0.5], adjusters=["offline"],
                            tol=0.125).cells()[0]
    assert pt.cell_record(cell) == MAIN_CELL and pt._cell_key(cell) == pt._cell_key(MAIN_CELL)
    moved_cell = pt.Cell(**{**MAIN_CELL, "start_offset": [1e-9, 0.0]})
    assert pt.cell_record(moved_cell) == {**MAIN_CELL, "start_offset": [1e-9, 0.0]}
    assert pt._cell_key(moved_cell) != pt._cell_key(cell)
    assert pt._cell_key(moved_cell) == pt._cell_key(pt.cell_record(moved_cell))


def test_a_push_checkpoint_line_of_another_offset_is_not_resumed(tmp_path):
    ck = tmp_path / pt.CHECKPOINT
    cell = pt.Cell(**MAIN_CELL)
    moved = pt.Cell(**{**MAIN_CELL, "start_offset": (1e-9, 0.0)})
    r = pt.CellResult("forward", 0.5, "offline", 0.375, 0.5, 5)
    pt._append_checkpoint(ck, moved, r)
    done = pt.load_checkpoint(ck)
    assert pt._cell_key(moved) in done and pt._cell_key(cell) not in done


# --------------------------------------------------------------------------------- the sim of each walk
class Stop(Exception):
    """Ends a walk at its first generation period (the reset, the part checked here, has happened)."""


@pytest.fixture
def resets(monkeypatch):
    """Every ``Hrp2Sim.reset``: (base_xy, the settled base position x, y); every walk stops before its loop."""
    pytest.importorskip("mujoco")
    pytest.importorskip("placo")
    from zmpmpc.control.closed_loop import LoopRun
    from zmpmpc.plants.hrp2.sim import Hrp2Sim

    seen: list[tuple[tuple[float, float], np.ndarray]] = []
    original = Hrp2Sim.reset

    def reset(self, q=None, base_xy=(0.0, 0.0), **kw):
        original(self, q, base_xy=base_xy, **kw)
        seen.append((tuple(base_xy), self.base_pose()[0][:2].copy()))

    def stop(self, k_pause=None):
        raise Stop

    monkeypatch.setattr(Hrp2Sim, "reset", reset)
    monkeypatch.setattr(LoopRun, "advance", stop)
    return seen


#: the base moves by the offset to within this [m]: the same 2 s settle translated on a floor flat under the
#: soles, exact up to the rounding of positions of ~0.1 m (ulp 1.4e-17 m; measured: <= 1.9e-16 m after the
#: 2000 settle steps, for offsets of 1e-9 to 3e-4 m); 1e-12 m is far below the 1e-4 m offsets checked
TRANSLATION_TOL = 1e-12


def test_the_offset_reaches_the_sim_of_a_terrain_table_walk(resets):
    base = tt.TerrainTableSpec(families=["in_place"], heights_mm=[14], adjusters=["all"], layouts=1, short=True)
    off = (1e-4, -2e-4)
    got = {}
    for spec in (base, tt.TerrainTableSpec(**{**base.__dict__, "start_offset": off})):
        resets.clear()
        o = tt.run_task(spec.tasks()[0])
        assert o.status == "error" and o.error.startswith("Stop")  # stopped after the reset, recorded
        got[spec.start_offset] = resets[-1]
    assert got[(0.0, 0.0)][0] == (0.0, 0.0) and got[off][0] == off
    np.testing.assert_allclose(got[off][1] - got[(0.0, 0.0)][1], off, rtol=0, atol=TRANSLATION_TOL)
    assert o.task["start_offset"] == list(off)  # the perturbed run's record carries its offset


def test_the_offset_reaches_the_sim_of_a_robot_push_rollout(resets, monkeypatch):
    from zmpmpc.studies import robot_push

    monkeypatch.setattr(robot_push, "_PREFIXES", {})
    off = (-3e-4, 1e-4)
    got = {}
    for start in ((0.0, 0.0), off):
        for bw in (0.0, 0.3):  # the unpushed walk and a pushed rollout (its shared prefix)
            cell = pt.Cell(**{**MAIN_CELL, "adjuster": "all", "start_offset": start})
            resets.clear()
            with pytest.raises(Stop):
                robot_push.survives_on_robot(cell, bw, "all")
            got[start, bw] = resets[-1]
    for bw in (0.0, 0.3):
        assert got[(0.0, 0.0), bw][0] == (0.0, 0.0) and got[off, bw][0] == off
        np.testing.assert_allclose(got[off, bw][1] - got[(0.0, 0.0), bw][1], off, rtol=0, atol=TRANSLATION_TOL)


# ------------------------------------------------------------------------------- a tiny perturbed table
def test_a_perturbed_terrain_table_records_its_offset_and_is_not_resumed_unperturbed(tmp_path):
    """One short walk with the offset 1e-9 m, then the same table unperturbed into the same folder: the
    first run's line carries the offset, the JSON and the Markdown say it; the second table does not take
    that line (it walks again) and writes the files of an unperturbed table."""
    pytest.importorskip("mujoco")
    pytest.importorskip("placo")
    spec = tt.TerrainTableSpec(families=["in_place"], heights_mm=[14], adjusters=["offline"], layouts=1, short=True,
                               start_offset=1e-9)
    out, paths = tt.terrain_table(tmp_path, spec, workers=1)
    assert out[0].task["start_offset"] == [1e-9, 0.0] and out[0].status in ("ok", "fallen")
    data = json.loads(open(paths["json"]).read())
    assert data["meta"]["start_offset_m"] == [1e-9, 0.0] and data["runs"][0]["task"]["start_offset"] == [1e-9, 0.0]
    assert "(dx, dy) = (1e-09, 0.0) m" in open(paths["md"]).read()
    assert "--perturb=1e-09,0.0" in (tmp_path / "config.toml").read_text()
    ran = []
    out0, paths = tt.terrain_table(tmp_path, tt.TerrainTableSpec(**{**spec.__dict__, "start_offset": 0.0}),
                                   workers=1, progress=ran.append)
    assert len(ran) == 1 and "start_offset" not in out0[0].task
    lines = [json.loads(s) for s in (tmp_path / tt.CHECKPOINT).read_text().splitlines()]
    assert len(lines) == 2 and lines[1]["task"] == MAIN_TASK  # walked again, its record as before offsets
    data = json.loads(open(paths["json"]).read())
    assert "start_offset_m" not in data["meta"] and "perturbed" not in open(paths["md"]).read()
    assert "perturb" not in (tmp_path / "config.toml").read_text()
