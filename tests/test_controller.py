"""PatternController: what one generation cycle does to the plan, tested directly."""

import numpy as np
import pytest

from zmpmpc.adjusters.base import Adjustment, NoAdjustment
from zmpmpc.generator import CoMState
from zmpmpc.control.config import ControllerConfig, StepLimits
from zmpmpc.control.controller import PatternController
from zmpmpc.studies.scenarios import push_plan
from zmpmpc.swing import SwingLimits


class Fixed(NoAdjustment):
    """Returns the same decision every cycle."""

    name = "fixed"

    def __init__(self, delta=(0.0, 0.0), nu=0):
        self.delta, self.nu, self.seen = np.array(delta, float), nu, []

    def adjust(self, ctx):
        self.seen.append(ctx)
        return Adjustment(delta_next_step=self.delta.copy(), extension_samples=self.nu, strategy="position")


def _cycle_at(adjuster, phase, config=None):
    plan = push_plan()
    ctl = PatternController(plan, adjuster, config)
    a, b = plan.single_support_interval(3)
    t = round((a + phase * (b - a)) / 0.02) * 0.02
    state = CoMState.at_rest(plan.footsteps[3, :2])
    return ctl, ctl.cycle(t, state), t


def test_swing_limits_reduce_a_late_footstep_change():
    """0.3 m of footstep change asked at 90 % of single support (70 ms to touchdown): the swing
    redesign under v_max = 2 m/s, a_max = 15 m/s^2 can reach far less; the controller applies what
    it reaches, logs the reduction and moves the plan by exactly that."""
    ctl, rec, t = _cycle_at(Fixed(delta=(0.3, 0.0)), 0.9)
    before = ctl.plan_initial.footsteps[4, :2]
    applied = ctl.plan.footsteps[4, :2] - before
    assert 0.0 < applied[0] < 0.3 * 0.5
    np.testing.assert_allclose(rec.applied_delta, applied, atol=1e-12)
    assert rec.reduction == pytest.approx(0.3 - np.linalg.norm(applied), abs=1e-9)
    assert len(ctl.swing_reductions) == 1 and ctl.swing_reductions[0][1] == 3
    # early in single support the same change is reachable in full
    ctl2, rec2, _ = _cycle_at(Fixed(delta=(0.1, 0.0)), 0.2)
    assert rec2.applied_delta[0] == pytest.approx(0.1) and rec2.reduction == 0.0


def test_extension_is_capped_at_the_longest_step():
    """An extension of N samples would make the step 0.8 + 1.6 s; the step limits allow 1.2 s."""
    cfg = ControllerConfig(limits=StepLimits(max_step_duration=1.2))
    ctl, rec, _ = _cycle_at(Fixed(nu=160), 0.5, cfg)
    assert ctl.plan.durations[3] == pytest.approx(1.2)
    assert rec.extension_samples == 40
    # and the following steps start 0.4 s later
    assert ctl.plan.step_start_times()[4] - ctl.plan_initial.step_start_times()[4] == pytest.approx(0.4)


def test_context_carries_the_step_limits():
    lim = StepLimits(adjust_window=(0.2, 0.8), swing_limits=SwingLimits(height=0.04))
    adj = Fixed()
    _cycle_at(adj, 0.5, ControllerConfig(limits=lim))
    ctx = adj.seen[0]
    assert ctx.adjust_window == (0.2, 0.8) and ctx.landing_area is lim.landing_area and ctx.sole is lim.sole


def test_analytic_adjuster_reads_the_window_from_the_context():
    """The same p_gen outside the permissible area at 10 % of single support: adjusted with the
    paper's 0-80 % window, kept with the robot's 20-80 %."""
    from zmpmpc.adjusters import get_adjuster

    plan = push_plan()
    a, b = plan.single_support_interval(3)
    t = round((a + 0.1 * (b - a)) / 0.02) * 0.02
    state = CoMState(q=np.array([plan.footsteps[3, :2] + (0.05, 0.0), [0.6, 0.0], [0.0, 0.0]]), u_prev=np.zeros(2))
    rec_paper = PatternController(plan, get_adjuster("all")).cycle(t, state)
    robot = ControllerConfig(limits=StepLimits(adjust_window=(0.2, 0.8)))
    rec_robot = PatternController(plan, get_adjuster("all"), robot).cycle(t, state)
    assert rec_paper.strategy == "position" and rec_paper.applied_delta[0] > 0
    assert rec_robot.strategy == "shift" and not np.any(rec_robot.applied_delta)


def test_bad_step_limits_are_clear_errors():
    with pytest.raises(ValueError, match="adjust_window"):
        StepLimits(adjust_window=(0.9, 0.1))
    with pytest.raises(ValueError, match="max_step_duration"):
        StepLimits(max_step_duration=-1.0)
