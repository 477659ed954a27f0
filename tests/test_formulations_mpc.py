"""Formulations: f1 -> Eq. (8); the readable references (CasADi Opti, the top-level ``formulations/``)
vs the package's fast matrices for f1-f5; f4 variants."""

import numpy as np
import pytest

import formulations.f1_preview_qp as ref1
import formulations.f2_zmp_mpc as ref2
import formulations.f3_footsteps as ref3
import formulations.f4_duration as ref4
import formulations.f5_adjustment as ref5
from zmpmpc.formulations import f1_preview_qp as f1, f2_zmp_mpc as f2, f3_footsteps as f3, f4_duration as f4
from zmpmpc.formulations import f5_adjustment as f5
from zmpmpc.formulations.common import InputSettings, eq8_du, mpc_input_from_plan, nominal_state
from zmpmpc.footsteps import walk_forward
from zmpmpc.preview import preview_gains
from zmpmpc.qp import solve_problem


@pytest.fixture(scope="module")
def gains():
    return preview_gains()


def test_f1_first_input_tends_to_eq8(gains):
    q0, up = np.array([0.02, 0.1, -0.3]), 0.5
    p_ref = np.where(np.arange(161) > 40, 0.1, 0.0) + 0.01
    ref = eq8_du(gains, q0, up, p_ref)
    errs = [abs(f1.first_input(gains, q0, up, p_ref, H) - ref) for H in (160, 240, 320, 480)]
    assert all(b < a for a, b in zip(errs, errs[1:])), errs
    assert errs[-1] < 1e-5 * max(1.0, abs(ref))


def test_f1_oracle_matches_condensed(gains):
    q0, up = np.array([0.0, 0.05, 0.1]), -0.2
    p_ref = np.where(np.arange(161) > 10, 0.05, 0.0)
    pr = f1.build_problem(gains, q0, up, p_ref, 25)
    du = np.linalg.solve(pr.P, -pr.q)
    np.testing.assert_allclose(ref1.solve_opti(gains, q0, up, p_ref, 25), du, atol=1e-8 * max(1, np.abs(du).max()))


def _case(gains, push=(0.15, 0.0), H=30, nu_max=10):
    plan = walk_forward(4)
    t = plan.step_start_times()[2] + 0.3
    st = nominal_state(plan, gains, t, push)
    return plan, t, mpc_input_from_plan(plan, st, t, gains, H, InputSettings(stride=2, nu_max=nu_max))


# Tolerance: ipopt at tol 1e-12 vs an active-set solver on a strictly convex QP: the ZMP (metres)
# agrees to ~1e-8; footstep offsets / extensions are held to 1e-5 (interior-point bounds).
@pytest.mark.parametrize("mod, ref", [(f2, ref2), (f3, ref3), (f4, ref4)])
def test_mpc_oracle_matches_fast(gains, mod, ref):
    _, _, inp = _case(gains)
    pr = mod.build_problem(inp, gains)
    sol = solve_problem(pr, "qpsolvers:daqp").raise_if_failed()
    fast = mod.unpack(sol.x, inp, gains)
    orc = ref.solve_opti(inp, gains)
    np.testing.assert_allclose(orc["p"], fast["p"], atol=1e-6)
    np.testing.assert_allclose(orc["p_opti"], orc["p"], atol=1e-10)  # the condensed maps equal the dynamics
    np.testing.assert_allclose(orc["d"], fast["d"], atol=1e-5)
    assert abs(orc["nu"] - fast["nu"]) < 1e-3  # samples (10 us); ipopt keeps ~1e-4 off an active bound


def test_mpc_solvers_agree(gains):
    _, _, inp = _case(gains)
    pr = f3.build_problem(inp, gains)
    xs = [solve_problem(pr, s).raise_if_failed().x
          for s in ("qpsolvers:daqp", "osqp", "proxqp_dense", "qpsolvers:clarabel")]
    for x in xs[1:]:
        np.testing.assert_allclose(f3.unpack(x, inp, gains)["p"], f3.unpack(xs[0], inp, gains)["p"], atol=1e-5)


def test_f4_enumeration_and_nlp(gains):
    plan, t, inp = _case(gains, push=(0.0, -0.12))
    tab = f4.timing_table(plan, t, gains, inp.H, inp.nu_max)
    np.testing.assert_allclose(tab[0], inp.p_ref)
    np.testing.assert_allclose(tab[1] - tab[0], inp.g_time, atol=1e-12)
    er = f4.solve_enumerated(inp, gains, tab)
    assert 0 <= er.nu <= inp.nu_max and np.all(np.isfinite(er.total_costs))
    nl = ref4.solve_nlp(inp, gains, plan, t)
    lin = f4.unpack(solve_problem(f4.build_problem(inp, gains), "qpsolvers:daqp").raise_if_failed().x, inp, gains)
    # the three timing treatments agree on this small case (nu rounds to the same sample)
    assert abs(nl["nu"] - lin["nu"]) < 1.0 and abs(round(nl["nu"]) - er.nu) <= 1


def test_f5_oracle_and_alpha_beta(gains):
    from zmpmpc.sensitivity import extension_for, footstep_change

    stance, nxt = np.array([0.0, -0.105, 0.0]), np.array([0.25, 0.105, 0.0])
    # alpha: 1 cm beyond the front edge, duration off -> Eq. (26)
    p0 = np.array([0.0786 + 0.01, -0.105])
    ia = f5.f5_input(gains, p0, stance, nxt, "left", 50, settings=InputSettings(nu_max=0))
    x = solve_problem(f5.build_problem(ia), "qpsolvers:daqp").raise_if_failed().x
    d_an = footstep_change(gains, 50, np.array([-0.01, 0.0]))
    assert abs(x[0] - d_an[0]) <= 1e-6 * abs(d_an[0]) + 1e-9
    np.testing.assert_allclose(ref5.solve_opti(ia), x, atol=1e-6)
    # beta: 5 mm beyond l_o, footstep frozen -> the linear search's nu
    from zmpmpc.landing import StepOffsetBox

    p0 = np.array([0.0, -0.105 - 0.039 - 0.005])
    ib = f5.f5_input(gains, p0, stance, nxt, "left", 50, settings=InputSettings(nu_max=gains.N - 50))
    xb = solve_problem(f5.build_problem(ib, landing=StepOffsetBox(0, 0, 0, 0)), "qpsolvers:daqp").raise_if_failed().x
    b_des = 0.005 / 0.21
    assert abs(xb[3] - b_des) < 1e-6
    assert int(np.ceil(xb[2] - 1e-6)) == extension_for(gains, 50, b_des)


def test_f5_soft_area_is_an_exact_penalty(gains):
    """Feasible: the soft f5 (exact L1 penalty) has the hard f5's solution and s = 0. Infeasible
    (p0 far outside, footstep frozen, duration off): the hard QP is reported infeasible, the soft
    one returns the closest correction with s = the remaining distance to the area."""
    from zmpmpc.landing import StepOffsetBox

    stance, nxt = np.array([0.0, -0.105, 0.0]), np.array([0.25, 0.105, 0.0])
    soft = f5.F5Weights(w_area=100.0)
    p0 = np.array([0.0786 + 0.01, -0.105])
    ia = f5.f5_input(gains, p0, stance, nxt, "left", 50, settings=InputSettings(nu_max=20))
    hard_x = solve_problem(f5.build_problem(ia), "qpsolvers:daqp").raise_if_failed().x
    soft_x = solve_problem(f5.build_problem(ia, soft), "qpsolvers:daqp").raise_if_failed().x
    np.testing.assert_allclose(soft_x[:4], hard_x, atol=1e-7)
    assert abs(soft_x[4]) < 1e-8
    oracle = ref5.solve_opti(ia, soft)  # ipopt stays ~1e-4 samples off the bound nu = 0
    np.testing.assert_allclose(oracle[[0, 1, 3, 4]], soft_x[[0, 1, 3, 4]], atol=1e-5)
    assert abs(oracle[2] - soft_x[2]) < 1e-3
    p_far = np.array([0.0786 + 0.08, -0.105])
    i_far = f5.f5_input(gains, p_far, stance, nxt, "left", 50, settings=InputSettings(nu_max=0))
    frozen = StepOffsetBox(0.0, 0.0, 0.0, 0.0)
    assert not solve_problem(f5.build_problem(i_far, landing=frozen), "qpsolvers:clarabel").found
    x = solve_problem(f5.build_problem(i_far, soft, landing=frozen), "qpsolvers:daqp").raise_if_failed().x
    assert x[4] == pytest.approx(0.08, abs=1e-7)  # nothing can move p': s is the whole excess
    with pytest.raises(ValueError, match="w_area must be > 0"):
        f5.F5Weights(w_area=0.0)


def test_f4_enumerated_over_candidates_matches_the_full_batch():
    from zmpmpc.formulations import f4_duration as f4_
    from zmpmpc.formulations.common import mpc_input_from_plan, nominal_state
    from zmpmpc.footsteps import walk_forward
    from zmpmpc.preview import preview_gains

    g = preview_gains()
    plan = walk_forward(4)
    t = plan.step_start_times()[2] + 0.3
    inp = mpc_input_from_plan(plan, nominal_state(plan, g, t, (0.0, -0.3)), t, g, 60,
                              InputSettings(stride=5, nu_max=12))
    full = f4_.timing_table(plan, t, g, inp.H, inp.nu_max)
    cand = [0, 3, 7, 12]
    sub = f4_.timing_table(plan, t, g, inp.H, inp.nu_max, candidates=cand)
    np.testing.assert_allclose(sub, full[cand])
    er = f4_.solve_enumerated(inp, g, sub, candidates=cand)
    assert er.nu in cand
    np.testing.assert_allclose(er.total_costs, f4_.solve_enumerated(inp, g, full).total_costs[cand],
                               rtol=1e-4, atol=1e-7)
    with pytest.raises(ValueError, match="candidates"):
        f4_.solve_enumerated(inp, g, sub, candidates=[0, 1])
