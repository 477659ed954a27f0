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
