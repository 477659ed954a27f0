"""``zmpmpc demo``: the main job, on its short scenario without video (as CI runs it)."""

import json

import pytest

pytest.importorskip("placo")
pytest.importorskip("mujoco")

from zmpmpc.cli import main  # noqa: E402
from zmpmpc.studies.demo import DemoScenario, demo_plan  # noqa: E402


def test_demo_plan_opens_and_closes_sideways_never_inside_the_neutral_width():
    from zmpmpc.plants.hrp2.limits import hrp2_limits

    plan = demo_plan(DemoScenario())
    la = hrp2_limits().landing_area
    for n in range(1, plan.n_steps - 1):
        assert la.contains(plan.footsteps[n], plan.footsteps[n + 1, :2], plan.sides[n + 1])
    # 4 forward moves of 0.2 m, then 2 sideways openings of 0.1 m to the left
    assert plan.footsteps[-1, 0] == pytest.approx(0.8) and plan.footsteps[:, 1].max() == pytest.approx(0.295)


def test_demo_short_no_video(tmp_path, capsys):
    rc = main(["demo", "--short", "--no-video", "--out", str(tmp_path)])
    assert rc == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    for key in ("fell", "sim_time_s", "wall_time_s", "duration_changes", "position_changes"):
        assert key in s
    assert s["fell"] is False, s["reason"]
    assert s["sim_time_s"] > 5.0
    assert len(s["position_changes"]) >= 1  # the push is recovered with a footstep change
    assert (tmp_path / "demo.png").stat().st_size > 10_000 and not (tmp_path / "demo.mp4").exists()
    assert "wrote summary" in capsys.readouterr().out
    # one frame in the plot: at rest after the push the measured ZMP (plan frame, support-anchored)
    # lies under the CoM; with MuJoCo's world-frame CoM it sat 7 cm ahead in the full demo (the feet
    # landed behind their plan); the CoM converted by the plan-frame offset agrees within 2 cm
    # (the standing sway is millimetres)
    assert s["plot_frame"].startswith("plan frame")
    gap = s["rest_zmp_minus_com"]
    assert max(abs(v) for v in gap["plot_frame_m"]) < 0.02, gap
    # the run's configuration beside its results, read back equal
    from zmpmpc.control.config_file import from_table, load
    from zmpmpc.plants.hrp2.adapter import WalkConfig

    cfg = load(tmp_path / "config.toml")
    assert from_table(WalkConfig(), cfg["walk"]) == WalkConfig()
    assert from_table(DemoScenario(), cfg["scenario"]) == DemoScenario.short()
    assert cfg["adjuster"] == {"name": "all"}


def test_demo_with_config_runs_the_files_values(tmp_path):
    """``--config`` sets the walk, the scenario and the adjuster; the run's own config.toml holds them."""
    from zmpmpc.control.config_file import from_table, load, save
    from zmpmpc.plants.hrp2.adapter import WalkConfig

    walk = WalkConfig.of(settle_time=0.3, zmp_feedback=3.0, contact_log_every=0)
    sc = DemoScenario(forward_steps=1, sideways_cycles=0, push_bw=0.0)
    save(tmp_path / "in.toml", {"walk": walk, "adjuster": {"name": "shift"}, "scenario": sc})
    out = tmp_path / "out"
    assert main(["demo", "--no-video", "--config", str(tmp_path / "in.toml"), "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["adjuster"] == "shift" and s["scenario"]["forward_steps"] == 1 and s["scenario"]["push_bw"] == 0.0
    plan = demo_plan(sc)
    assert s["sim_time_s"] == pytest.approx(plan.t_end + 0.3, abs=2e-3)  # the file's settle_time
    back = load(out / "config.toml")
    assert from_table(WalkConfig(), back["walk"]) == walk and from_table(DemoScenario(), back["scenario"]) == sc


def test_demo_run_checks_its_fields():
    from zmpmpc.studies.demo import DemoRun

    for kw, words in (({"adjuster": "nope"}, ["adjuster", "'nope'", "offline"]),
                      ({"foot": "soft"}, ["foot", "'soft'", "compliant"]),
                      ({"contact": "ice"}, ["contact", "'ice'", "carpet"]),
                      ({"scenario": "short"}, ["scenario", "DemoScenario"])):
        with pytest.raises(ValueError) as e:
            DemoRun(**kw)
        assert all(w in str(e.value) for w in words), str(e.value)
    assert DemoRun(adjuster="offline").walk_config().controller.pattern.regenerate is False
    assert DemoRun(foot="stiff").walk_config().foot == "stiff"


def test_deprecated_run_demo_form_warns_and_walks_the_same(tmp_path):
    """0.1's ``run_demo(out, scenario, adjuster=..., config=...)`` works for one release: a
    DeprecationWarning, and the same walk as :class:`DemoRun` (the summaries equal but for the wall
    time and the paths); a DemoRun and keywords at once are refused."""
    from zmpmpc.plants.hrp2.adapter import WalkConfig
    from zmpmpc.studies.demo import DemoRun, run_demo

    sc = DemoScenario(forward_steps=1, sideways_cycles=0, push_bw=0.0)
    cfg = WalkConfig.of(settle_time=0.3, contact_log_every=0)
    new = run_demo(tmp_path / "new", DemoRun(sc, adjuster="shift", config=cfg), video=False, progress=False,
                   log=lambda s: None)
    with pytest.warns(DeprecationWarning, match=r"run_demo\(scenario=\.\.\., adjuster=\.\.\., config=\.\.\.\)"):
        old = run_demo(tmp_path / "old", sc, adjuster="shift", config=cfg, video=False, progress=False,
                       log=lambda s: None)

    def strip(s):
        return {k: v for k, v in s.items() if k not in ("wall_time_s", "real_time_factor", "files")}

    assert strip(old) == strip(new) and old["sim_time_s"] > 1.0
    with pytest.raises(TypeError, match="not both"):
        run_demo(tmp_path / "x", DemoRun(sc), adjuster="all")
