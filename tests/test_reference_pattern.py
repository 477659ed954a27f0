"""The un-reset reference pattern (``PatternController.keep_reference``): generated in 20 ms pieces
from its own state it is the offline pattern, whatever the estimates the regenerated pattern starts
from; a cycle whose adjuster edits the plan re-bases it on the estimate."""

import numpy as np
import pytest

from zmpmpc.adjusters.base import Adjustment, NoAdjustment
from zmpmpc.control.config import ControllerConfig, PatternConfig
from zmpmpc.control.controller import PatternController, StateEstimate
from zmpmpc.generator import CoMState
from zmpmpc.studies.scenarios import push_plan


def _config(regenerate):
    return ControllerConfig(pattern=PatternConfig(regenerate=regenerate, acceleration_estimate="generated"))


def _run(ctl, plan, t_end, noise, rng):
    """Cycles every 20 ms from estimates = the regenerated pattern's state + noise; the reference
    pattern sampled at every 10 ms sample."""
    ctl.start(CoMState.at_rest(ctl.plan.footsteps[:2, :2].mean(axis=0)), t_end)
    out, recs, gen = [], [], []
    t = plan.t0
    while t < t_end - 1e-9:
        if ctl.trajectory is None:
            est = StateEstimate(com=ctl.plan.footsteps[:2, :2].mean(axis=0), vel=np.zeros(2), zmp=np.zeros(2))
        else:
            s = ctl.sample(t)
            est = StateEstimate(com=np.array(s.com) + noise * rng.standard_normal(2),
                                vel=np.array(s.vel) + 10 * noise * rng.standard_normal(2), zmp=np.zeros(2))
        recs.append(ctl.cycle(t, est))
        for j in range(2):
            out.append(ctl.sample_reference(t + 0.01 * j))
            gen.append(ctl.sample(t + 0.01 * j).com)
        t = round(t + 0.02, 10)
    return out, recs, np.array(gen)


def test_reference_pattern_is_the_offline_pattern_despite_the_estimates():
    """With no plan edit the reference is the preview law (Eq. 8) run from its own state on the same
    designed ZMP: the offline pattern to rounding (1e-9 m), while the regenerated pattern follows
    estimates perturbed by 5 mm / 5 cm/s (it differs from the offline one by millimetres)."""
    plan = push_plan()
    t_end = plan.t0 + 3.0
    off = PatternController(plan, None, _config(False))
    off.start(CoMState.at_rest(plan.footsteps[:2, :2].mean(axis=0)), t_end)
    ctl = PatternController(plan, "none", _config(True))
    ctl.keep_reference(True)
    ref, _, c_gen = _run(ctl, plan, t_end, 0.005, np.random.default_rng(1))
    ts = plan.t0 + 0.01 * np.arange(len(ref))
    c_off = np.array([off.sample(t).com for t in ts])
    v_off = np.array([off.sample(t).vel for t in ts])
    p_off = np.array([off.sample(t).zmp_generated for t in ts])
    np.testing.assert_allclose(np.array([r[0] for r in ref]), c_off, atol=1e-9)
    np.testing.assert_allclose(np.array([r[1] for r in ref]), v_off, atol=1e-8)
    np.testing.assert_allclose(np.array([r[2] for r in ref]), p_off, atol=1e-8)
    assert np.max(np.abs(c_gen - c_off)) > 1e-3  # the regenerated pattern does follow the estimates
    # offline, sample_reference is the pattern itself
    s7 = off.sample(ts[7])
    assert off.sample_reference(ts[7]) == (s7.com, s7.vel, s7.zmp_generated)


class EditOnce(NoAdjustment):
    """Moves the next footstep by 1 cm at the cycle at t_edit, nothing otherwise."""

    name = "edit-once"

    def __init__(self, t_edit):
        self.t_edit = t_edit

    def adjust(self, ctx):
        d = (0.01, 0.0) if abs(ctx.t - self.t_edit) < 1e-9 else (0.0, 0.0)
        return Adjustment(delta_next_step=np.array(d), extension_samples=0, strategy="position")


@pytest.mark.parametrize("rebase", [True, False])
def test_an_edit_rebases_the_reference_on_the_estimate(rebase):
    """In the cycle whose adjuster moved a footstep the reference is generated from the estimate
    (it equals the regenerated pattern there), without ``rebase_on_edit`` from its own state."""
    plan = push_plan()
    a, b = plan.single_support_interval(3)
    t_edit = round((a + 0.5 * (b - a)) / 0.02) * 0.02
    ctl = PatternController(plan, EditOnce(t_edit), _config(True))
    ctl.keep_reference(True, rebase_on_edit=rebase)
    _, recs, _ = _run(ctl, plan, t_edit + 0.001, 0.005, np.random.default_rng(2))
    assert np.any(recs[-1].applied_delta != 0) and abs(recs[-1].t - t_edit) < 1e-9
    same = np.allclose(ctl.reference_trajectory.q, ctl.trajectory.q, atol=1e-12, rtol=0)
    assert same == rebase
