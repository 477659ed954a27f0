"""bench/push_goals.py: issue 23's goal counts from a push table's exact bisection values."""

import importlib.util
import json
import pathlib

import pytest

_PATH = pathlib.Path(__file__).resolve().parents[1] / "bench" / "push_goals.py"
_spec = importlib.util.spec_from_file_location("push_goals", _PATH)
assert _spec is not None and _spec.loader is not None
push_goals = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(push_goals)


def _table(tmp_path, cells):
    d = tmp_path / "t"
    d.mkdir(exist_ok=True)
    (d / "push_table.json").write_text(json.dumps({"meta": {}, "cells": [
        {"direction": k[0], "phase": k[1], "adjuster": k[2], "max_push_bw": v, "upper_failed_bw": v + 0.03125}
        for k, v in cells.items()]}))
    return d


def test_exactly_1_3x_counts_and_the_csv_rounding_would_not(tmp_path):
    """0.40625 = 1.3 x 0.3125 exactly: the goal 'all >= 1.3x offline' is met in that cell; the CSV's 0.4062 is not."""
    cells = {("outward", 0.5, "offline"): 0.3125, ("outward", 0.5, "all"): 0.40625,
             ("outward", 0.8, "offline"): 0.40625, ("outward", 0.8, "all"): 0.375,
             ("outward", 0.5, "qp"): 0.4375, ("outward", 0.8, "qp"): 0.375}
    g = push_goals.goals(push_goals.load(_table(tmp_path, cells)))
    assert g["all"]["ge_1.3x_offline_early"] == 1 and g["all"]["early_cells"] == 1
    assert 0.4062 < 1.3 * 0.3125
    assert g["all"]["ge_offline"] == 1 and g["all"]["below_offline"] == ["outward@0.8"]
    assert g["all"]["ge_offline_late"] == 0 and g["all"]["late_cells"] == 1
    assert g["qp"]["ge_all"] == 2
    assert g["all"]["mean_bw"] == pytest.approx((0.40625 + 0.375) / 2)


def test_a_table_without_offline_needs_offline_from(tmp_path):
    t = _table(tmp_path, {("forward", 0.2, "shift"): 0.3})
    with pytest.raises(ValueError, match="offline-from"):
        push_goals.goals(push_goals.load(t))
    off = {("forward", 0.2, "offline"): 0.25}
    g = push_goals.goals(push_goals.load(t), off)
    assert g["shift"]["ge_offline"] == 1
