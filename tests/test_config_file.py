"""Configurations as files (zmpmpc.control.config_file) and the routing of ``of(**settings)``."""

import math
from dataclasses import dataclass, field, fields

import pytest

from zmpmpc.adjusters.analytic import AnalyticSettings
from zmpmpc.control.config import ControllerConfig, PatternConfig, StepLimits, route_settings
from zmpmpc.control.config_file import dumps, from_table, load, loads, save
from zmpmpc.geometry import Sole
from zmpmpc.landing import LandingArea
from zmpmpc.plants.lipm.adapter import LoopConfig
from zmpmpc.plants.lipm.plant import PlantConfig
from zmpmpc.swing import SwingLimits

# floats whose shortest decimal form is long, tiny or huge: repr must carry each back to the same double
ODD = (0.1 + 0.2, 1.0 / 3.0, 2.0 ** -40, 1.2345678901234567e-7)


def _controller() -> ControllerConfig:
    return ControllerConfig(
        pattern=PatternConfig(T=0.005, h=0.1 + 0.7, g=9.80665, R1=1e7, R2=ODD[0], N=321, gen_period=0.015,
                              regenerate=False, acceleration_estimate="generated"),
        limits=StepLimits(sole=Sole(0.2172, 0.138 + ODD[2]), landing_area=LandingArea(-0.1, 0.35, 0.2, 0.5),
                          swing_limits=SwingLimits(1.5, 12.0, ODD[1] / 10), min_single_support=0.25,
                          max_step_duration=2.0, adjust_window=(0.1, 0.7)),
        log_cycles=False)


def _assert_same(a, b):
    """Equal field for field, with the same types (tuples stay tuples, floats bit for bit)."""
    assert type(a) is type(b)
    if hasattr(a, "__dataclass_fields__"):
        for f in fields(a):
            _assert_same(getattr(a, f.name), getattr(b, f.name))
    elif isinstance(a, float):
        assert math.copysign(1, a) == math.copysign(1, b) and (a == b or (math.isnan(a) and math.isnan(b)))
    elif isinstance(a, tuple):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            _assert_same(x, y)
    else:
        assert a == b


def _round_trip(obj, name="x"):
    back = from_table(type(obj)() if _has_default(type(obj)) else obj, loads(dumps({name: obj}))[name])
    _assert_same(obj, back)
    return back


def _has_default(cls) -> bool:
    try:
        cls()
        return True
    except TypeError:
        return False


def test_loop_config_round_trip_exact_with_non_default_values():
    cfg = LoopConfig(controller=_controller(), feedback=False, feedback_poles=(-13.0, -3.5, -4.0 + ODD[3]),
                     lag_feedforward=False, estimator_tau=ODD[1] / 10, settle_time=2.25, stand_tol=0.004,
                     block_steps=False, compiled=False)
    assert cfg != LoopConfig()
    _round_trip(cfg)
    _round_trip(LoopConfig())  # feedback_poles None -> "None" -> None


def test_plant_config_analytic_settings_and_controller_round_trip_exact():
    _round_trip(PlantConfig(h=0.81, g=9.80665, mass=58.0 + ODD[0], zmp_lag=0.04, noise_com=1e-4, noise_vel=ODD[2],
                            noise_zmp=0.002, fall_margin=0.3, max_com_error=1.5))
    _round_trip(AnalyticSettings(margin=0.025, window_start=0.1, window_end=0.75,
                                 landing_area=LandingArea(-0.15, 0.3, 0.22, 0.4), enable_duration=False,
                                 max_extension=0.3 + ODD[3], use_dual_support_alpha=True))
    _round_trip(_controller())


def test_walk_config_round_trip_exact_with_a_changed_stabilizer():
    pytest.importorskip("placo")
    from zmpmpc.plants.hrp2.adapter import WalkConfig
    from zmpmpc.plants.hrp2.stabilizer import StabilizerConfig

    stab = StabilizerConfig(zmp_lag=0.05 + ODD[3], poles=(-12.0, None, -3.0), gains=(-1.4, -0.4, ODD[0]),
                            ankle_damping=(80.0, 120.0), enable_force_difference=False)
    cfg = WalkConfig.of(stabilizer=stab, estimator="truth", zmp_feedback=3.0 + ODD[1], ik_iterations=3,
                        swing_feedback_error="motion", h=0.79, adjust_window=(0.2, 0.8))
    back = _round_trip(cfg)
    assert back.stabilizer.poles[1] is None and isinstance(back.stabilizer.poles, tuple)
    _round_trip(WalkConfig.of(stabilizer=None))  # the whole stabiliser off: None through the file


def test_demo_scenario_round_trip_and_a_partial_table(tmp_path):
    from zmpmpc.studies.demo import DemoScenario

    sc = DemoScenario(forward_steps=2, step_length=0.15 + ODD[2], push_bw=0.3, push_direction="outward",
                      push_phase=ODD[1], terrain="edge14")
    path = save(tmp_path / "run.toml", {"scenario": sc, "adjuster": {"name": "qp-f4", "window": (0.0, 1.0)}},
                header="a test")
    s = load(path)
    _assert_same(sc, from_table(DemoScenario(), s["scenario"]))
    assert s["adjuster"] == {"name": "qp-f4", "window": (0.0, 1.0)}
    # a hand-written file may hold only what it changes
    part = loads('[scenario]\npush_bw = 0.2\n\n[loop.controller.pattern]\nN = 200\n')
    assert from_table(DemoScenario(), part["scenario"]) == DemoScenario(push_bw=0.2)
    assert from_table(LoopConfig(), part["loop"]) == LoopConfig.of(N=200)


def test_a_bad_file_names_the_file_and_the_field(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[walk\n", encoding="utf-8")
    with pytest.raises(ValueError, match="bad.toml: not a TOML"):
        load(bad)
    with pytest.raises(ValueError, match=r"unknown setting\(s\) \['N_'\]"):
        from_table(LoopConfig(), loads("[loop.controller.pattern]\nN_ = 3\n")["loop"])
    with pytest.raises(ValueError, match="N must be"):  # the dataclass's own validation still runs
        from_table(LoopConfig(), loads("[loop.controller.pattern]\nN = 0\n")["loop"])


@dataclass(frozen=True)
class _Plant:
    h: float = 0.8
    mass: float = 58.0


@dataclass(frozen=True)
class _Tree:
    """A tree whose two branches share the name ``h`` (the pattern's and the plant's CoM height)."""

    controller: ControllerConfig = field(default_factory=ControllerConfig)
    plant: _Plant = field(default_factory=_Plant)


def test_a_name_two_branches_share_is_refused_with_the_branches_and_the_nested_form():
    with pytest.raises(ValueError) as e:
        route_settings(_Tree(), {"h": 0.9})
    msg = str(e.value)
    assert "'h'" in msg and "controller.pattern.h" in msg and "plant.h" in msg
    assert "controller={'pattern': {'h': ...}}" in msg and "**{'controller.pattern.h': ...}" in msg
    # the nested and dotted forms reach each branch; unique names still route flat
    t = route_settings(_Tree(), {"controller": {"pattern": {"h": 0.9}}, "plant.h": 0.7, "mass": 60.0, "N": 200})
    assert (t.controller.pattern.h, t.plant.h, t.plant.mass, t.controller.pattern.N) == (0.9, 0.7, 60.0, 200)
    with pytest.raises(ValueError, match="given twice"):
        route_settings(_Tree(), {"plant.h": 0.7, "plant": {"h": 0.6}})


def test_run_configs_route_every_unique_name_of_their_tree():
    # deeper than before: the swing limits, the sole, the landing area are reachable by name
    cfg = LoopConfig.of(height=0.03, x_max=0.35, regenerate=False, settle_time=2.0)
    assert (cfg.limits.swing_limits.height, cfg.limits.landing_area.x_max, cfg.pattern.regenerate,
            cfg.settle_time) == (0.03, 0.35, False, 2.0)
    with pytest.raises(ValueError, match=r"unknown setting\(s\) \['nope'\]"):
        LoopConfig.of(nope=1)


def test_walk_and_demo_refuse_a_bad_config_file_in_one_line(tmp_path, capsys):
    pytest.importorskip("placo")
    pytest.importorskip("mujoco")
    from zmpmpc.cli import main

    bad = tmp_path / "bad.toml"
    bad.write_text("[walk]\nestimator = 'psychic'\n", encoding="utf-8")
    assert main(["walk", "--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "bad.toml: [walk]" in err and "estimator must be one of" in err and "psychic" in err
    other = tmp_path / "other.toml"
    other.write_text("[robot]\nx = 1\n", encoding="utf-8")
    assert main(["demo", "--config", str(other), "--out", str(tmp_path / "o")]) == 2
    assert "unknown section(s) ['robot']" in capsys.readouterr().err


def test_reproduce_refuses_a_config_that_sets_regenerate(tmp_path, capsys):
    pytest.importorskip("placo")
    pytest.importorskip("mujoco")
    from zmpmpc.cli import main

    f = tmp_path / "c.toml"
    f.write_text("[walk.controller.pattern]\nregenerate = false\n", encoding="utf-8")
    assert main(["reproduce", "fig11", "--short", "--no-video", "--config", str(f), "--out", str(tmp_path)]) == 2
    assert "regenerate is set by each configuration" in capsys.readouterr().err


def test_changes_is_the_nested_form_that_rebuilds_the_config():
    from zmpmpc.control.config_file import changes

    c = LoopConfig.of(h=0.7, settle_time=2.0, adjust_window=(0.1, 0.8))
    d = changes(LoopConfig(), c)
    assert d == {"controller": {"pattern": {"h": 0.7}, "limits": {"adjust_window": (0.1, 0.8)}}, "settle_time": 2.0}
    assert from_table(LoopConfig(), d) == c and changes(c, c) == {}


def test_walk_with_config_walks_the_files_values_and_saves_them(tmp_path):
    """``zmpmpc walk --config``: the file's [walk], [adjuster] and [scenario] are used, an option given
    on the command line wins over the file, and the run's own TOML reads back as what it walked."""
    pytest.importorskip("placo")
    pytest.importorskip("mujoco")
    import json

    from zmpmpc.cli import main
    from zmpmpc.plants.hrp2.adapter import WalkConfig

    walk = WalkConfig.of(settle_time=0.25, contact_log_every=0, zmp_feedback=3.5)
    save(tmp_path / "in.toml", {"walk": walk, "adjuster": {"name": "shift"},
                                "scenario": {"steps": 1, "step_length": 0.15, "push_bw": 0.0}})
    out = tmp_path / "out"
    assert main(["walk", "--config", str(tmp_path / "in.toml"), "--step-length", "0.1", "--out", str(out)]) == 0
    stem = out / "walk_flat_online_shift"
    s = json.loads(stem.with_suffix(".json").read_text())
    assert (s["steps"], s["step_length"]) == (1, 0.1)  # the file's steps, the command line's step length
    back = load(stem.with_suffix(".toml"))
    assert from_table(WalkConfig(), back["walk"]) == walk and back["adjuster"] == {"name": "shift"}
    assert back["scenario"]["steps"] == 1 and back["scenario"]["step_length"] == 0.1


def test_push_table_cells_walk_the_configs_changes(tmp_path):
    """A cell with a configuration runs exactly ``run(..., loop=base with the changes)`` (bit for bit,
    from the shared prefix too), which differs from the default cell's rollout; ``--config`` reaches
    every cell and DIR/config.toml reads back as the configuration walked; a default cell keeps its
    checkpoint key."""
    import json

    import numpy as np

    from zmpmpc.cli import main
    from zmpmpc.plants.lipm.adapter import run
    from zmpmpc.studies.push_table import Cell, _cell_key, lipm_rollout, run_config_text
    from zmpmpc.studies.scenarios import PushSpec, push_plan

    changes = {"controller": {"pattern": {"N": 120}}, "feedback": False}
    cell = Cell("forward", 0.5, "all", config=run_config_text("lipm", changes))
    res, _ = lipm_rollout(cell, 0.4)
    plan = push_plan()
    ref = run(plan, "all", disturbances=[PushSpec(step=3, phase=0.5, fraction_bw=0.4).force(plan)],
              loop=LoopConfig.of(N=120, feedback=False, log_cycles=True))
    assert np.array_equal(res.zmp_generated, ref.zmp_generated) and np.array_equal(res.com, ref.com)
    default, _ = lipm_rollout(Cell("forward", 0.5, "all"), 0.4)
    assert not np.array_equal(res.zmp_generated, default.zmp_generated)
    assert "config" not in _cell_key(Cell("forward", 0.5, "all"))
    with pytest.raises(ValueError, match="regenerate"):
        run_config_text("lipm", {"controller": {"pattern": {"regenerate": False}}})

    f = tmp_path / "in.toml"
    save(f, {"loop": LoopConfig.of(N=120, feedback=False)})
    out = tmp_path / "table"
    assert main(["push-table", "--quick", "--adjusters", "shift", "--workers", "1", "--config", str(f),
                 "--out", str(out)]) == 0
    assert from_table(LoopConfig(), load(out / "config.toml")["loop"]) == LoopConfig.of(N=120, feedback=False)
    cells = [json.loads(line)["cell"] for line in (out / "cells.jsonl").read_text().splitlines()]
    assert len(cells) == 2 and all(c["config"] == cell.config for c in cells)


def test_soak_rollouts_run_the_configs_loop_and_a_resume_keeps_it(tmp_path):
    """A soak case with a configuration runs ``run(..., loop=the configured LoopConfig)`` bit for bit;
    ``soak --config`` writes DIR/config.toml and refuses to resume a folder run with another one."""
    import dataclasses

    import numpy as np

    from zmpmpc.adjusters import get_adjuster
    from zmpmpc.cli import main
    from zmpmpc.plants.lipm.adapter import run
    from zmpmpc.studies.push_table import run_config_text
    from zmpmpc.studies.soak import _rollout, case_plan, draw_case

    c = dataclasses.replace(draw_case(0), adjuster="shift", fault_rate=0.0, push_bw=0.0,
                            config=run_config_text("lipm", {"controller": {"pattern": {"N": 120}}}))
    plant_kw = dict(zmp_lag=c.zmp_lag)
    r, _ = _rollout(c, case_plan(c), [], plant_kw, truth=False)
    ref = run(case_plan(c), get_adjuster("shift"), plant_config=PlantConfig(**plant_kw), loop=LoopConfig.of(N=120),
              seed=c.seed)
    other = run(case_plan(c), get_adjuster("shift"), plant_config=PlantConfig(**plant_kw), seed=c.seed)
    assert np.array_equal(r.zmp_generated, ref.zmp_generated)
    assert not np.array_equal(r.zmp_generated, other.zmp_generated)

    f = tmp_path / "in.toml"
    save(f, {"loop": LoopConfig.of(N=120)})
    out = tmp_path / "soak"
    assert main(["soak", "--n", "2", "--workers", "1", "--config", str(f), "--out", str(out)]) == 0
    assert from_table(LoopConfig(), load(out / "config.toml")["loop"]) == LoopConfig.of(N=120)
    save(f, {"loop": LoopConfig.of(N=100)})
    assert main(["soak", "--n", "3", "--workers", "1", "--config", str(f), "--out", str(out)]) == 2
