"""f6 (two footsteps and their timing on the capture point): the QP against its CasADi oracle and
the exact LIPM, the cost bookkeeping, the swing replica against the controller, and the adjuster
in the loop."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import formulations.f6_two_steps as ref6
from zmpmpc.formulations import f6_two_steps as f6
from zmpmpc.plants.lipm.adapter import LoopConfig, run
from zmpmpc.studies.scenarios import PushSpec, push_plan


def _pushed_context(direction="backward", fraction=1.0, phase=0.5):
    """The first context of a pushed push-table walk in which f6 is posed (plan copied)."""
    from zmpmpc.adjusters.qp import QPAdjuster

    got = []

    class Capture(QPAdjuster):
        def adjust(self, ctx):
            adj = super().adjust(ctx)
            if not got and adj.info.get("qp_formulation") == "f6" and ctx.t > 3.03:
                got.append(dataclasses.replace(ctx, plan=ctx.plan.copy()))
            return adj

    plan = push_plan()
    spec = PushSpec(step=3, phase=phase, duration_fraction=0.1, fraction_bw=fraction, direction=direction)
    run(plan, Capture("f6", time_budget_s=math.inf), disturbances=[spec.force(plan)])
    assert got, "f6 was never posed"
    return got[0]


@pytest.fixture(scope="module")
def ctx():
    return _pushed_context()


def _inp(ctx):
    form = f6.F6Formulation()
    posed = form.build(ctx)
    return posed.data


@pytest.mark.parametrize("iv_index, e1", [(0, 0.0), (2, 0.2), (-1, 0.0)])
def test_qp_equals_the_casadi_oracle_of_the_bilinear_problem(ctx, iv_index, e1):
    """The perspective variables (z_0, sigma_0) make the bilinear / exponential problem a QP without
    changing it: the same optimum as ipopt on p_0, e_0 directly. Tolerances: the QP's Hessian has a
    condition number ~2e7 (w_xi2 sigma_1^2 ~ 3e4 against eps_zmp = 1e-3), so quadprog's optimum is
    ~1e-6 relative off in the cost (measured 4e-7). The applied decision (d_1, e_0) is compared at
    5e-5 m / s; the ZMPs p_0, r_1, the later foot d_2 and with them xi_2 trade against each other
    laterally at the curvature eps_zmp only (the flat direction of that condition number), hence
    5e-4 m there: the optimal value is the test of the reformulation."""
    from zmpmpc.qp import solve_problem

    inp = _inp(ctx)
    assert inp.two_steps
    iv = f6.e0_intervals(inp)[iv_index]
    pr = f6.build_problem(inp, e1, f6.F6Weights(), iv)
    sol = solve_problem(pr, "quadprog")
    assert sol.found
    qp = f6.unpack(inp, sol.x, e1)
    ref = ref6.solve_opti(inp, e1, f6.F6Weights(), iv)
    for k, tol in (("d1", 5e-5), ("xi1", 5e-5), ("xi2", 5e-4), ("d2", 5e-4), ("p0", 5e-4), ("r1", 5e-4)):
        np.testing.assert_allclose(qp[k], ref[k], atol=tol, err_msg=k)
    assert abs(qp["e0"] - ref["e0"]) < 1e-5
    assert abs(sol.obj + pr.meta["const"] - ref["cost"]) < 2e-6 * abs(ref["cost"])


def test_objective_plus_constant_is_the_physical_cost(ctx):
    """obj + meta['const'] of the QP equals :func:`f6.cost` of the unpacked decision, to the rounding of
    the cancellation of obj and const (each up to ~3e4 when sigma_1 is large): 1e-12 of their size."""
    from zmpmpc.qp import solve_problem

    inp = _inp(ctx)
    for iv, e1 in f6.candidates(inp):
        pr = f6.build_problem(inp, e1, f6.F6Weights(), iv)
        sol = solve_problem(pr, "quadprog")
        c = f6.cost(inp, f6.unpack(inp, sol.x, e1), e0a=iv[0])
        assert abs(sol.obj + pr.meta["const"] - c) < 1e-12 * (abs(sol.obj) + abs(pr.meta["const"])) + 1e-12


def test_predicted_capture_points_match_the_exact_lipm(ctx):
    """xi_1 and xi_2 of the QP's decision equal the cosh/sinh LIPM driven by the decided
    piecewise-constant ZMP for the decided durations (1e-9 m: the same model, rounding only)."""
    from zmpmpc.qp import solve_problem

    inp = _inp(ctx)
    pr = f6.build_problem(inp, 0.2, f6.F6Weights(), f6.e0_intervals(inp)[1])
    dec = f6.unpack(inp, solve_problem(pr, "quadprog").x, 0.2)
    q = np.asarray(ctx.state.q)
    u1 = inp.x1[:2] + dec["d1"]
    xs = f6.rollout(inp.omega, q[0], q[1], [dec["p0"], u1 + dec["r1"]],
                    [inp.T_r + dec["e0"], inp.T1 + 0.2])
    np.testing.assert_allclose(xs[0], dec["xi1"], atol=1e-9)
    np.testing.assert_allclose(xs[1], dec["xi2"], atol=1e-9)


def test_constraints_hold_at_the_optimum(ctx):
    """p_0 in the stance sole shrunk by the margin, d_1 / d_2 in their landing areas, d_1 in the swing reach."""
    from zmpmpc.qp import solve_problem

    inp = _inp(ctx)
    iv = f6.e0_intervals(inp)[0]
    dec = f6.unpack(inp, solve_problem(f6.build_problem(inp, 0.0, f6.F6Weights(), iv), "quadprog").x)
    assert np.all(np.abs(dec["p0"] - inp.stance[:2]) <= inp.half + 1e-9)
    assert np.all(np.abs(dec["r1"]) <= inp.half + 1e-9)
    G1, h1 = inp.box1.rows(0.0, inp.side1)
    G2, h2 = inp.box2.rows(0.0, inp.side2)
    assert np.all(G1 @ dec["d1"] <= h1 + 1e-9) and np.all(G2 @ dec["d2"] <= h2 + 1e-9)
    lo, hi = inp.reach[iv[0]]
    u1 = inp.x1[:2] + dec["d1"]
    assert np.all(u1 >= lo - 1e-9) and np.all(u1 <= hi + 1e-9)
    assert iv[0] - 1e-9 <= dec["e0"] <= iv[1] + 1e-9


def test_reference_capture_point_is_the_backward_integral():
    """xi_ref of a constant reference is that constant; of the walk, it satisfies xi' = omega (xi - p)
    between samples (finite difference over 1 ms, 1e-3 m/s: the O(dt) error of the difference)."""
    plan = push_plan()
    om = math.sqrt(9.81 / 0.8)
    t = np.array([plan.t_end + 1.0])
    np.testing.assert_allclose(f6.reference_capture_point(plan, t, 0.01, om)[0], plan.reference_zmp(t)[0],
                               atol=1e-12)
    ts = np.array([3.001, 3.002])
    xi = f6.reference_capture_point(plan, ts, 0.01, om)
    p = plan.reference_zmp(np.array([3.0]))[0]
    np.testing.assert_allclose((xi[1] - xi[0]) / 1e-3, om * (xi[0] - p), atol=1e-3 * (1 + om))


def _run(adjuster, direction, fraction, phase=0.5):
    plan = push_plan()
    spec = PushSpec(step=3, phase=phase, duration_fraction=0.1, fraction_bw=fraction, direction=direction)
    return run(plan, adjuster, disturbances=[spec.force(plan)], loop=LoopConfig.of(log_cycles=True))


def test_swing_replica_predicts_the_controller_reach():
    """With the reach in the QP (the replica of the controller's swing) the controller never reduces an
    f6 footstep; without it the same push gets reduced steps (the reason the replica exists)."""
    from zmpmpc.adjusters.qp import QPAdjuster
    from zmpmpc.formulations.f6_two_steps import F6Formulation

    with_reach = _run(QPAdjuster("f6", time_budget_s=math.inf), "backward", 1.1)
    moved = np.abs(with_reach.plan_final.footsteps[4, 0] - 0.75)
    assert moved > 0.2
    assert with_reach.swing_reductions == []
    no_reach = QPAdjuster("f6", time_budget_s=math.inf)
    no_reach.formulation_impl = F6Formulation(reach=False)
    assert len(_run(no_reach, "backward", 1.1).swing_reductions) > 0


def test_qp_2step_survives_where_the_paper_rule_falls():
    """backward @0.5 at 1.10 bw: `all` falls (its table value is 1.017), f6 survives."""
    from zmpmpc.adjusters import get_adjuster
    from zmpmpc.adjusters.qp import QPAdjuster

    assert not _run(get_adjuster("all"), "backward", 1.1).survived
    assert _run(QPAdjuster("f6", time_budget_s=math.inf), "backward", 1.1).survived


def test_bad_input_names_the_field(ctx):
    with pytest.raises(ValueError, match="F6Weights.w_xi2"):
        f6.F6Weights(w_xi2=0.0)
    inp = _inp(ctx)
    with pytest.raises(ValueError, match="e0_range"):
        f6.build_problem(inp, 0.0, f6.F6Weights(), (0.0, inp.e_max + 1.0))
    bad = dataclasses.replace(ctx, step=ctx.plan.n_steps - 1)
    with pytest.raises(ValueError, match="n_steps"):
        f6.f6_input(bad)


def test_one_step_ablation_drops_the_second_foot(ctx):
    """two_steps=False poses the one-step problem (5 variables, terminal on xi_1) in the same context
    where the default poses nine; its optimum is a different decision (the second foot changes it)."""
    from zmpmpc.qp import solve_problem

    one = f6.F6Formulation(two_steps=False).build(ctx)
    two = f6.F6Formulation().build(ctx)
    assert not one.data.two_steps and two.data.two_steps
    assert one.problem.P.shape == (5, 5) and two.problem.P.shape == (9, 9)
    x1 = solve_problem(one.problem, "quadprog").x
    x2 = solve_problem(two.problem, "quadprog").x
    assert np.max(np.abs(x1[3:5] - x2[3:5])) > 1e-4


def test_f6_implements_the_formulation_protocol_and_the_registry_name():
    """F6Formulation is a :class:`Formulation`; ``get_adjuster("qp-2step")`` is the QPAdjuster with f6 and
    no 0-80 % window (qp.TWO_STEP_SETTINGS)."""
    from zmpmpc.adjusters import get_adjuster
    from zmpmpc.formulations.base import Formulation

    assert isinstance(f6.F6Formulation(), Formulation)
    a = get_adjuster("qp-2step")
    assert a.formulation == "f6" and a.window == (0.0, 1.0)
    assert isinstance(a.formulation_impl, f6.F6Formulation)


def test_base_none_means_the_foot_itself(ctx):
    """``F6Input.base1 = None`` (and base2) means the foot position (k = 1): the same QP as the base
    given as x1[:2] / x2[:2]; fails if a None base reaches a solver (TypeError) or means anything else."""
    inp = _inp(ctx)
    assert inp.two_steps and inp.k1 == 1.0 and inp.k2 == 1.0  # walking steps: base is the foot itself
    np.testing.assert_array_equal(inp.base1, inp.x1[:2])
    bare = dataclasses.replace(inp, base1=None, base2=None)
    np.testing.assert_array_equal(bare.base1, inp.x1[:2])
    np.testing.assert_array_equal(bare.base2, inp.x2[:2])
    iv = f6.e0_intervals(inp)[0]
    a, b = (f6.build_problem(x, 0.0, f6.F6Weights(), iv) for x in (inp, bare))
    np.testing.assert_array_equal(a.P, b.P)
    np.testing.assert_array_equal(a.q, b.q)
