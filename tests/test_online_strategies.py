"""Each strategy triggers in its scenario and improves survival over 'none'; push tables; Dask path."""

import csv

import pytest

from zmpmpc.plants.lipm.adapter import LoopConfig, run
from zmpmpc.studies.push_table import Cell, PushTableSpec, bisect_cell, run_cells, write_outputs
from zmpmpc.studies.scenarios import PushSpec, push_plan


def _push(adjuster, direction, bw, offline=False):
    plan = push_plan()
    spec = PushSpec(step=3, phase=0.5, fraction_bw=bw, direction=direction)
    return run(plan, adjuster, disturbances=[spec.force(plan)], loop=LoopConfig.of(regenerate=not offline))


def test_duration_strategy_saves_an_outward_push():
    # outward: the generated ZMP goes beyond l_o (opposite the next step) -> extend the step
    assert not _push("none", "outward", 0.55).survived
    res = _push("shift+duration", "outward", 0.55)
    assert res.survived
    assert res.strategies_used().get("duration", 0) > 0
    assert res.plan_final.durations[3] > res.plan_initial.durations[3]
    assert all(c.extension_samples >= 0 for c in res.cycles)


def test_position_strategy_saves_forward_and_inward_pushes():
    for direction, bw in (("forward", 0.75), ("inward", 0.6)):
        assert not _push("none", direction, bw).survived
        res = _push("shift+position", direction, bw)
        assert res.survived, (direction, res.reason)
        assert res.strategies_used().get("position", 0) > 0
        moved = res.plan_final.footsteps[4, :2] - res.plan_initial.footsteps[4, :2]
        if direction == "forward":
            assert moved[0] > 0.02  # next step lands further forward
        else:
            assert moved[1] < -0.02  # stance is left: inward = -y, the right foot steps out further


def test_landing_area_and_window_respected():
    from zmpmpc.landing import LandingArea

    res = _push("all", "forward", 1.2)  # huge: clipped at the landing area
    la = LandingArea()
    p = res.plan_final
    for n in range(1, p.n_steps - 2):
        assert la.contains(p.footsteps[n], p.footsteps[n + 1, :2], p.sides[n + 1])
    for c in res.cycles:
        if c.strategy in ("duration", "position"):
            assert c.phase is not None and 0.0 <= c.phase <= 0.8 + 1e-9


def test_bisection_and_outputs(tmp_path):
    cell = Cell("forward", 0.5, "shift+position", tol=0.2)
    r = bisect_cell(cell)
    assert 0.6 < r.max_push_bw <= 1.5 and r.upper_failed_bw - r.max_push_bw <= 0.2
    write_outputs([r], tmp_path, {"tol": 0.2, "upper": 1.5, "step": 3, "duration_fraction": 0.1, "plant": "lipm"})
    rows = list(csv.DictReader(open(tmp_path / "push_table.csv")))
    assert list(rows[0]) == ["direction", "phase", "adjuster", "max_push_bw"]
    assert (tmp_path / "push_table.md").read_text().startswith("| configuration |")
    assert (tmp_path / "push_table.png").stat().st_size > 0
    with pytest.raises(ValueError, match="direction"):
        PushTableSpec(directions=("up",))


def test_dask_path_matches_local():
    distributed = pytest.importorskip("distributed")
    cells = [Cell("inward", 0.5, "shift", tol=0.3)]
    local = run_cells(cells, workers=1)
    with distributed.LocalCluster(n_workers=1, processes=False, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            remote = run_cells(cells, scheduler=client)
        remote2 = run_cells(cells, scheduler=cluster.scheduler_address)
    assert [r.max_push_bw for r in remote] == [r.max_push_bw for r in local] == [r.max_push_bw for r in remote2]
