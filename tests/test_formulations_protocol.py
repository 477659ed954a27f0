"""The Formulation interface: f3, f4, f5 implement it, decode maps (d, nu) to the plan edit."""

import numpy as np
import pytest

from zmpmpc.adjusters.analytic import AnalyticSettings
from zmpmpc.adjusters.qp import QPAdjuster
from zmpmpc.formulations import Formulation, Posed, decision_to_adjustment
from zmpmpc.formulations.f3_footsteps import F3Formulation
from zmpmpc.formulations.f4_duration import F4Formulation
from zmpmpc.formulations.f5_adjustment import F5Formulation, F5Weights
from zmpmpc.formulations.mpc import MPCWeights
from zmpmpc.qp import Problem, solve_problem

from test_qp_adjuster import _ctx


def _all():
    la = AnalyticSettings().landing_area
    return [F5Formulation(F5Weights(w_area=100.0), la),
            F3Formulation(MPCWeights(w_slack=1e4), la, horizon=60, n_blocks=8),
            F4Formulation(MPCWeights(w_slack=1e4), la, horizon=60, n_blocks=8)]


def test_f3_f4_f5_implement_the_interface():
    names = []
    for f in _all():
        assert isinstance(f, Formulation)
        names.append(f.name)
    assert names == ["f5", "f3", "f4"]


@pytest.mark.parametrize("k", [0, 1, 2])
def test_build_then_decode_gives_the_adjusters_decision(k):
    """build -> solve -> decode by hand equals QPAdjuster.adjust on a context beyond the area."""
    ctx = _ctx(shift=(0.0, 0.0), push=(0.35, 0.0))
    f = _all()[k]
    posed = f.build(ctx)
    assert isinstance(posed, Posed) and isinstance(posed.problem, Problem)
    solver = "qpsolvers:quadprog"
    sol = solve_problem(posed.problem, solver)
    assert sol.found
    adj = f.decode(ctx, posed, sol, solver)
    ref = QPAdjuster(f.name, solver=solver, horizon=60, n_blocks=8, time_budget_s=1.0, deadband=False).adjust(ctx)
    assert adj.extension_samples == ref.extension_samples
    np.testing.assert_allclose(adj.delta_next_step, ref.delta_next_step, atol=1e-9)
    # a 0.35 m/s forward push at mid single support must be answered by a change of the plan
    assert adj.is_change and adj.strategy == "qp"


def test_decision_rounds_nu_up_and_zeroes_noise():
    ctx = _ctx()
    N, m = ctx.gains.N, ctx.m
    a = decision_to_adjustment(ctx, np.array([5e-8, -0.02]), 2.3, np.zeros(2))
    assert a.extension_samples == 3 and a.delta_next_step[0] == 0.0 and a.delta_next_step[1] == -0.02
    assert a.strategy == "qp"
    b = decision_to_adjustment(ctx, np.array([-5e-8, 5e-8]), 5e-7, np.zeros(2))
    assert b.extension_samples == 0 and not b.is_change and b.strategy == "shift"
    # an extension beyond the preview (N - m samples) is capped there
    c = decision_to_adjustment(ctx, np.zeros(2), float(N), np.zeros(2))
    assert c.extension_samples == N - m


def test_enumerated_timing_needs_the_duration_variable():
    from zmpmpc.formulations.mpc import MPCFormulation

    with pytest.raises(ValueError, match="timing='enumerated'"):
        MPCFormulation(duration=False, weights=MPCWeights(), landing_area=AnalyticSettings().landing_area,
                       timing="enumerated")
