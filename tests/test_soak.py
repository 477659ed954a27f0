"""The randomized soak (CI's 20-rollout version): no crash, no NaN, no undetected fall, resumable."""

import json

from zmpmpc.cli import main
from zmpmpc.studies.soak import draw_case, summarize


def test_cases_are_reproducible_and_cover_the_adjusters():
    assert draw_case(7, seed=3) == draw_case(7, seed=3) != draw_case(8, seed=3)
    assert {draw_case(i).adjuster for i in range(60)} >= {"offline", "all", "qp", "qp-f4"}


def test_soak_20_rollouts_resumes(tmp_path):
    assert main(["soak", "--n", "12", "--workers", "2", "--out", str(tmp_path)]) == 0
    assert main(["soak", "--n", "20", "--workers", "2", "--out", str(tmp_path)]) == 0
    s = json.loads((tmp_path / "soak.json").read_text())
    assert s["runs"] == 20 and s["resumed"] == 12
    assert s["crashes"] == 0, s["crash_examples"]
    assert s["nans"] == 0 and s["undetected_falls"] == 0
    lines = (tmp_path / "soak.csv").read_text().splitlines()
    assert len(lines) == 21  # header + one line per rollout
    assert s["faults_caught"] > 0  # the injected adjuster failures were isolated, not fatal


def test_summary_counts_disagreements():
    base = dict(crash="", nan="False", faults="0", fallbacks="0", cycle_max_us="10", adjuster="all")
    rows = [dict(base, status="ok", truth="fallen"), dict(base, status="fallen", truth="standing"),
            dict(base, status="ok", truth="standing"), dict(base, crash="ValueError: x", status="", truth="")]
    s = summarize(rows)
    assert (s["undetected_falls"], s["false_falls"], s["crashes"], s["runs"]) == (1, 1, 1, 4)
