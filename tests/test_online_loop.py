"""The online loop: regeneration from the actual state, Fig. 8, faults, determinism, bad input."""

import numpy as np
import pytest

from zmpmpc.adjusters import get_adjuster
from zmpmpc.adjusters.base import Adjustment, NoAdjustment
from zmpmpc.footsteps import GaitTiming, walk_forward, walk_sideways
from zmpmpc.plants.lipm.adapter import LoopConfig, feedback_gains, run
from zmpmpc.plants.lipm.plant import CoMShift, PlantConfig
from zmpmpc.studies.scenarios import forward_walk


class Recorder(NoAdjustment):
    name = "recorder"

    def __init__(self):
        self.seen = []

    def adjust(self, ctx):
        self.seen.append((ctx.t, ctx.state.q[0].copy()))
        return super().adjust(ctx)


def test_feedback_gains_reproduce_kajita_2010():
    # published for h = 0.8 m, ZMP lag 0.04 s, poles -13, -3.5, -4 (their g = 9.8)
    k1, k2, k3 = feedback_gains(np.sqrt(9.8 / 0.8), 0.04)
    assert (k1, k2, k3) == pytest.approx((-1.41429, -0.404082, -0.18), abs=2e-5)
    k1, k2, k3 = feedback_gains(np.sqrt(9.81 / 0.8), 0.0)
    assert k3 == 0.0 and k2 == pytest.approx(-7.5 / (9.81 / 0.8))


def test_loop_regenerates_from_the_actual_state():
    plan = forward_walk(3)
    rec = Recorder()
    t_shift = 2.0
    res = run(plan, rec, disturbances=[CoMShift(t_shift, (0.05, 0.0))])
    assert res.status == "ok"
    t_cycles = np.array([t for t, _ in rec.seen])
    assert np.allclose(np.diff(t_cycles), 0.02)  # 20 ms generation cycle
    # every generation starts from the plant's CoM at that instant (no noise: estimate = truth)
    for t, c in rec.seen[::25]:
        k = int(round((t - res.t[0]) / 0.001))
        assert c == pytest.approx(res.com[k], abs=1e-12)
    # the generation right after the shift sees the shifted CoM, not the old pattern
    i = int(np.searchsorted(t_cycles, t_shift + 1e-9))
    k = int(round((t_cycles[i] - res.t[0]) / 0.001))
    assert rec.seen[i][1][0] == pytest.approx(res.com[k, 0])
    assert rec.seen[i][1][0] - rec.seen[i - 1][1][0] > 0.04


def test_fig8_divergence_band():
    """The loop's largest divergence equals the preview law's response to a 0.05 m state error
    (derived from the generator alone) within 10 %, and exceeds the shift itself: to bring the
    displaced CoM back the ZMP must pass it (LIPM: e_c'' = w^2 (e_c - e_p))."""
    from zmpmpc.figures.fig8 import divergence_run, open_loop_prediction

    res, t_s, div, _ = divergence_run()
    pred = open_loop_prediction()
    assert res.status == "ok"
    assert 0.05 < div
    assert div == pytest.approx(pred, rel=0.10)
    assert abs(div - 0.075) < 0.03


class Raising:
    name = "raising"

    def adjust(self, ctx):
        raise RuntimeError("solver exploded")


class NaNReturning:
    name = "nan"

    def adjust(self, ctx):
        return Adjustment(delta_next_step=np.array([np.nan, 0.0]), strategy="position")


class Garbage:
    name = "garbage"

    def adjust(self, ctx):
        return {"delta": 1}


@pytest.mark.parametrize("adj", [Raising(), NaNReturning(), Garbage()])
def test_adjuster_faults_are_isolated(adj):
    plan = forward_walk(2)
    res = run(plan, adj)
    assert res.status == "ok"
    assert len(res.faults) == len(res.cycles) > 0
    assert all(c.strategy == "fault" for c in res.cycles)
    assert res.plan_final.footsteps == pytest.approx(res.plan_initial.footsteps)


def test_deterministic_for_a_seed():
    plan = forward_walk(2)
    pc = PlantConfig(noise_com=0.002, noise_vel=0.01, noise_zmp=0.005, zmp_lag=0.04)
    a = run(plan, "all", plant_config=pc, seed=7)
    b = run(plan, "all", plant_config=pc, seed=7)
    c = run(plan, "all", plant_config=pc, seed=8)
    assert a.status == b.status == "ok"
    assert np.array_equal(a.zmp_measured, b.zmp_measured) and np.array_equal(a.com, b.com)
    assert not np.array_equal(a.zmp_measured, c.zmp_measured)


def test_bad_input_is_rejected_clearly():
    with pytest.raises(ValueError, match="landing area"):
        run(walk_forward(3, step_length=0.6, timing=GaitTiming(step_duration=1.2)), "none")
    with pytest.raises(ValueError, match="out of range"):
        run(walk_forward(3, timing=GaitTiming(step_duration=0.3)), "none")
    with pytest.raises(ValueError, match="initial_com"):
        run(forward_walk(2), "none", initial_com=np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="multiple of T"):
        run(walk_forward(3, timing=GaitTiming(step_duration=0.805)), "none")
    with pytest.raises(ValueError, match="gen_period"):
        LoopConfig.of(gen_period=0.015)
    with pytest.raises(ValueError, match="unknown adjuster"):
        get_adjuster("magic")
    # feet closer than the neutral position violate the landing area
    with pytest.raises(ValueError, match="lateral"):
        run(walk_forward(2, step_width=0.15), "none")
    run(walk_sideways(1, step_length=0.1), "none")  # open/close keeps the neutral width: accepted
    from zmpmpc.generator import CoMState

    with pytest.raises(ValueError, match="finite"):
        CoMState(q=np.full((3, 2), np.nan), u_prev=np.zeros(2))


def test_offline_mode_tracks_the_pattern():
    res = run(forward_walk(3), "none", loop=LoopConfig.of(regenerate=False))
    assert res.status == "ok" and res.adjuster == "offline" and not res.cycles
    assert np.max(np.abs(res.zmp_generated - res.zmp_designed)) < 0.02


def test_registry_names_and_qp_lazy():
    assert get_adjuster("none").name == "shift"  # an alias: the adjuster carries the canonical name
    assert get_adjuster("analytic").name == "all"
    assert get_adjuster("shift+duration").settings.enable_position is False
    assert get_adjuster("shift+position").settings.enable_duration is False
    assert get_adjuster("all", margin=0.02).settings.margin == 0.02
    with pytest.raises(ValueError, match="setting"):
        get_adjuster("all", bogus=1)
    # the 'qp' extra is installed wherever the tests run (.ci/run installs .[all,test])
    assert callable(get_adjuster("qp").adjust)
