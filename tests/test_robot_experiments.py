"""The paper's HRP-2 experiments on the MuJoCo model (``zmpmpc reproduce fig11 fig13 fig15``):
the stance-frame transform of the plots, the terrain layouts against the plans, and one short real
robot run through the command (no video), whose JSON is checked against the physics it ran."""

import json

import numpy as np
import pytest

from zmpmpc.plants.hrp2.sim import preset


def test_stance_frame_of_the_designed_zmp_is_the_local_zmp_in_single_support():
    """Eqs. (12)-(14): in single support of step n the designed ZMP is x_f^n + R(theta_n) p_l^n, so
    R^T (p_des - x_f^n) = p_l^n exactly (a LIPM run: the transform is plant-independent)."""
    from zmpmpc.plants.lipm.adapter import run
    from zmpmpc.studies.scenarios import sideways_walk
    from zmpmpc.studies.experiments import stance_frame

    res = run(sideways_walk(n_cycles=2), "none")
    local = stance_frame(res, res.zmp_designed)
    plan = res.plan_final
    n = np.clip(np.searchsorted(plan.step_start_times(), res.t + 1e-9, side="right") - 1, 0, plan.n_steps - 1)
    single = np.isfinite(local[:, 0])
    # every walking step contributes its single support (duration - T_dl) sampled at 1 ms, the
    # standing steps nothing (+-1 sample per interval end)
    walking = [n for n in range(plan.n_steps) if not plan.standing[n]]
    expected = sum(plan.durations[n] - plan.T_dl for n in walking) / 1e-3
    assert single.sum() == pytest.approx(expected, abs=2 * len(walking))
    assert np.all(~single[res.t < plan.single_support_interval(1)[0] - 1e-9])
    np.testing.assert_allclose(local[single], plan.zmp_local[n[single]], atol=1e-9)


def test_fig11_edges_lie_under_the_middle_of_the_left_landings():
    """The documented layout: each edge (the paper's 14 mm) along x under the centre line of a left
    sole's landing, so half that sole rests on the tile (half width 0.069 m each side)."""
    from zmpmpc.plants.hrp2.sim.terrain import FIG11_EDGES, FIG11_HEIGHT
    from zmpmpc.studies.experiments import sideways_plan

    plan = sideways_plan()
    ter = preset("fig11")
    left_y = [f[1] for f, s in zip(plan.footsteps, plan.sides) if s == "left"]
    for e in FIG11_EDGES:
        assert min(abs(y - e) for y in left_y) < 1e-9
    assert [t.height for t in ter.tiles] == [FIG11_HEIGHT, FIG11_HEIGHT] == [0.014, 0.014]
    # just inside the edge the surface is one tile higher than just outside
    for e in FIG11_EDGES:
        assert ter.height_under(0.0, e + 1e-3) - ter.height_under(0.0, e - 1e-3) == pytest.approx(FIG11_HEIGHT)


def test_fig13_edge_is_under_the_soles_stepping_in_place():
    from zmpmpc.plants.hrp2.sim.terrain import FIG13_EDGE, FIG13_HEIGHT
    from zmpmpc.studies.experiments import forward_then_in_place_plan

    plan = forward_then_in_place_plan()
    ter = preset("fig13")
    assert np.allclose(plan.footsteps[3:, 0], FIG13_EDGE)  # the steps in place stand on the edge
    drop = ter.height_under(FIG13_EDGE - 1e-3, 0.0) - ter.height_under(FIG13_EDGE + 1e-3, 0.0)
    assert drop == pytest.approx(FIG13_HEIGHT)
    # the paper's 28 mm: two stacked tiles of 14 mm
    assert [t.height for t in preset("fig13_28mm").tiles] == [0.014, 0.014]


def test_fig15_tiles_lie_under_the_documented_parts_of_the_soles():
    """The documented layout (terrain.fig15_layout): three tiles of the paper's 14 mm; E1 raises the
    outer 45 % of the left sole at x = 0.4 m over its whole length, E2 the heel 55 % of the right sole
    at x = 1.0 m over its whole width, E3 the inner half of the left sole at x = 1.2 m over 74 % of its
    length; the other planned soles rest on the floor (sole 0.2172 m x 0.138 m)."""
    from zmpmpc.plants.hrp2.limits import hrp2_limits
    from zmpmpc.plants.hrp2.sim.terrain import FIG15_HEIGHT
    from zmpmpc.studies.experiments import forward_plan

    sole = hrp2_limits().sole
    hx, hy = sole.length / 2, sole.width / 2
    ter = preset("fig15")
    assert [t.height for t in ter.tiles] == [FIG15_HEIGHT] * 3 == [0.014] * 3

    def raised(x, y, t):  # fraction of the sole rectangle at (x, y) lying on tile t
        ox = max(0.0, min(x + hx, t.x1) - max(x - hx, t.x0)) / sole.length
        oy = max(0.0, min(y + hy, t.y1) - max(y - hy, t.y0)) / sole.width
        return ox * oy

    plan = forward_plan()
    e1, e2, e3 = ter.tiles
    expected = {(0.4, 0.095): (e1, 0.0615 / 0.138), (1.0, -0.095): (e2, (1.01 - 0.8914) / 0.2172),
                (1.2, 0.095): (e3, 0.5 * 0.16 / 0.2172)}
    for f in plan.footsteps:
        key = (round(float(f[0]), 3), round(float(f[1]), 3))
        on = [raised(f[0], f[1], t) for t in ter.tiles]
        if key in expected:
            tile, frac = expected[key]
            assert raised(f[0], f[1], tile) == pytest.approx(frac, abs=2e-3)
            assert sum(v > 0 for v in on) == 1  # one tile per sole: one edge under it
        else:
            assert max(on) == 0.0, (key, on)


def test_bad_experiment_and_configuration_raise():
    from zmpmpc.studies.experiments import experiment, run_configuration, sideways_plan

    with pytest.raises(ValueError, match="experiment must be one of"):
        experiment("fig12")
    with pytest.raises(ValueError, match="configuration must be one of .*got 'none'"):
        run_configuration(sideways_plan(short=True), preset("flat"), "none")
    with pytest.raises(ValueError, match="walk_config must not set 'regenerate'"):
        run_configuration(sideways_plan(short=True), preset("flat"), "all", walk_config={"regenerate": False})


def test_a_start_offset_beyond_5_cm_or_malformed_is_a_clear_error(tmp_path):
    """``ExperimentRun(start_offset=...)`` / ``reproduce --perturb``: the perturbed start is checked
    when the run is made, before any robot is built (|dx|, |dy| <= 0.05 m; DX or DX,DY)."""
    import argparse

    from zmpmpc.commands.reproduce import _offset
    from zmpmpc.studies.experiments import ExperimentRun

    with pytest.raises(ValueError, match=r"start_offset .*within \+-0.05 m, got 0.06"):
        ExperimentRun("fig13", start_offset=0.06)
    with pytest.raises(ValueError, match=r"start_offset .*got \(0.0, 0.0, 0.0\)"):
        ExperimentRun("fig13", start_offset=(0.0, 0.0, 0.0))
    assert ExperimentRun("fig13", start_offset=1e-9).start_offset == (1e-9, 0.0)
    assert _offset("1e-9") == (1e-9, 0.0) and _offset("-0.002,0.001") == (-0.002, 0.001)
    for bad in ("0.051", "nan", "1,2,3", "x"):
        with pytest.raises(argparse.ArgumentTypeError, match=f"--perturb .*got {bad!r}"):
            _offset(bad)


def test_reproduce_fig11_short_writes_the_numbers_of_a_real_run(tmp_path):
    """One short robot run (1 sideways cycle over the fig11 tiles, 14 mm, ``all``, no video), through
    the command: it walks, the JSON has the issue's fields, and they agree with the run's own logs."""
    pytest.importorskip("placo")
    pytest.importorskip("mujoco")
    from zmpmpc.cli import main
    from zmpmpc.studies.experiments import sideways_plan

    # through --config: the [walk] table's changes reach every configuration and are recorded
    (tmp_path / "in.toml").write_text("[walk]\ncontact_log_every = 20\n", encoding="utf-8")
    rc = main(["reproduce", "fig11", "--short", "--no-video", "--configurations", "all", "--out", str(tmp_path),
               "--config", str(tmp_path / "in.toml")])
    assert rc == 0
    d = json.loads((tmp_path / "fig11.json").read_text())
    assert d["walk_config"] == {"contact_log_every": 20}
    from zmpmpc.control.config_file import from_table, load
    from zmpmpc.plants.hrp2.adapter import WalkConfig

    assert from_table(WalkConfig(), load(tmp_path / "fig11_config.toml")["walk"]) == WalkConfig.of(contact_log_every=20)
    for key in ("fell", "duration_changes", "position_changes", "configurations", "terrain", "plan"):
        assert key in d
    run = d["configurations"]["all"]
    assert list(d["configurations"]) == ["all"]
    assert d["fell"] == run["fell"] and d["position_changes"] == run["position_changes"]
    assert run["fell"] == (run["status"] != "ok")
    plan = sideways_plan(short=True)
    assert np.allclose(d["plan"]["footsteps"], np.round(plan.footsteps, 4))
    assert d["terrain"]["name"] == "fig11" and len(d["terrain"]["tiles"]) == 2
    # a real 1 ms run: one sample per ms over the simulated time, F/T ZMP measured on most samples
    assert run["samples"] == pytest.approx(run["sim_time_s"] / 1e-3 + 1, abs=1.5)
    assert run["sim_time_s"] > 1.0
    assert run["measured_zmp_samples"] > 0.5 * run["samples"]
    # `all` walks the paper's 14 mm edge (before the early-touchdown hold of the sole target it fell
    # at 3.60 s in this short run: the sole, chattering on the tile's edge, was driven into the tile)
    assert not run["fell"], run["reason"]
    assert run["sim_time_s"] == pytest.approx(plan.t_end + 1.0, abs=0.01)  # the whole plan + 1 s settling
    # every listed change is a real difference between the planned and the final plan
    for c in run["position_changes"]:
        assert np.hypot(*np.subtract(c["final"], c["planned"])) > 0
    for c in run["duration_changes"]:
        assert c["final_s"] != c["planned_s"]
    assert (tmp_path / "fig11_hrp2.png").stat().st_size > 10_000
    assert (tmp_path / "fig11_hrp2_top.png").stat().st_size > 10_000
    assert not (tmp_path / "fig11_hrp2.mp4").exists()


def test_a_sole_that_touched_the_tile_early_is_never_aimed_below_it():
    """The first left landing of the fig11 plan meets the 14 mm tile about 0.15 s before the plan's
    touchdown (1.75 s) and its contact chatters on the tile's edge. For the rest of that swing and
    the double support that follows (to 1.85 s) the sole's IK target height stays at the surface it
    touched (>= 12 mm; the tile's top is 14 mm): before the hold, each contact loss put the target
    back on the swing trajectory, down to 0 mm at 1.75 s, 14 mm into the tile."""
    pytest.importorskip("placo")
    pytest.importorskip("mujoco")
    from zmpmpc.studies.experiments import sideways_plan
    from zmpmpc.plants.hrp2.adapter import WalkConfig, walk

    plan = sideways_plan(short=True)
    r = walk(plan, "all", config=WalkConfig.of(settle_time=0.0, contact_log_every=0), terrain=preset("fig11_14mm"))
    s = r.signals
    t = np.asarray(r.t)
    z_left_target = s["feet_target"][:, 1, 2]
    z_left_actual = s["feet_actual"][:, 1, 2]
    # the early touchdown: the real sole stops at the tile's top before the plan's touchdown
    first = t[(t > 1.3) & (z_left_actual < 0.016)][0]
    assert first < 1.70
    w = (t >= 1.70) & (t <= 1.85)
    assert np.min(z_left_target[w]) > 0.012


def test_experiment_run_checks_its_fields():
    from zmpmpc.studies.experiments import ExperimentRun

    for kw, words in (({"name": "fig12"}, ["experiment", "'fig12'", "fig11, fig13, fig15"]),
                      ({"name": "fig11", "configurations": ["all", "nope"]}, ["configurations", "'nope'", "qp"]),
                      ({"name": "fig11", "configurations": ()}, ["configurations", "empty"]),
                      ({"name": "fig11", "configurations": "all"}, ["configurations", "string"])):
        with pytest.raises(ValueError) as e:
            ExperimentRun(**kw)
        assert all(w in str(e.value) for w in words), str(e.value)
    assert ExperimentRun("fig13").terrain_walked()[1] == "fig13"
    assert ExperimentRun("fig13", terrain="fig13_28mm").terrain_walked()[1] == "fig13_28mm"


def test_deprecated_run_experiment_form_warns_and_walks_the_same(tmp_path):
    """0.1's ``run_experiment(name, out_dir, configurations, short=..., video=...)`` works for one
    release: a DeprecationWarning, and the same numbers as :class:`ExperimentRun` (but the wall times)."""
    pytest.importorskip("placo")
    pytest.importorskip("mujoco")
    from zmpmpc.studies.experiments import ExperimentRun, run_experiment

    quiet = {"progress": False, "log": lambda s: None}
    new = run_experiment(ExperimentRun("fig13", ("offline",), short=True), tmp_path / "new", video=False, **quiet)
    with pytest.warns(DeprecationWarning, match=r"run_experiment\(name=\.\.\., configurations=\.\.\., short"):
        old = run_experiment("fig13", tmp_path / "old", ("offline",), short=True, video=False, **quiet)

    def strip(o):
        if isinstance(o, dict):
            return {k: strip(v) for k, v in o.items() if "wall" not in k}
        return o

    assert strip(old) == strip(new) and old["configurations"]["offline"]["samples"] > 1000
    with pytest.raises(TypeError, match="not both"):
        run_experiment(ExperimentRun("fig13"), tmp_path, short=True)
    with pytest.raises(TypeError, match="multiple values for argument 'configurations'"):
        run_experiment("fig13", tmp_path, ("all",), configurations=("all",))
