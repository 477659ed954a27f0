"""alpha/beta validated against the MPC formulations' own models (f3 for the footstep, f4 for the
timing): an independent code path (the condensed preview-law closed loop of zmpmpc.formulations.common
and the re-planned reference of the core's FootstepPlan) instead of f5, which is built from
alpha and beta. Tolerances are derived, not tuned: solver tolerance where the paper's
assumptions hold, and the gap the linearisation predicts (finite differences through the core's
preview generator with the same plan options) where they do not."""

import math

import numpy as np
import pytest

from zmpmpc.finite_differences import beta_fd
from zmpmpc.preview import preview_gains
from zmpmpc.sensitivity import alpha, beta, extension_for
from zmpmpc.validation.sensitivities import (
    STEP_DURATION, alpha_expected_gap, alpha_mpc_decision, beta_mpc_decision, mpc_summary, mpc_sweep,
)

G = preview_gains()
SOLVER_REL = 1e-8   # DAQP's answer on a 3-variable QP, relative (measured ~1e-9)


@pytest.mark.parametrize("m", [20, 45, 75])
@pytest.mark.parametrize("delta", [1e-3, 5e-3])
def test_alpha_paper_setting_equals_eq26_to_solver_tolerance(m, delta):
    r = alpha_mpc_decision(G, m, delta, "paper")
    assert r["found"] and not r["landing_active"]
    assert r["alpha_mpc"] == pytest.approx(alpha(G, m), rel=1e-10)     # f3's model = Eq. (19)
    assert abs(r["d_qp"] - r["d_an"]) <= SOLVER_REL * abs(r["d_an"])
    assert abs(r["d_qp_y"]) <= 1e-9


@pytest.mark.parametrize("setting", ["paper_tdl", "realistic"])
@pytest.mark.parametrize("m", [25, 60])
def test_alpha_parts_from_eq26_by_the_derived_gap(setting, m):
    delta = 3e-3
    r = alpha_mpc_decision(G, m, delta, setting)
    gap = alpha_expected_gap(G, m, setting)
    assert r["found"] and not r["landing_active"]
    # the QP answers with the exact derivative (finite differences through the core generator)
    d_exact = -delta / gap["alpha_fd"]
    assert abs(r["d_qp"] - d_exact) <= SOLVER_REL * abs(d_exact)
    # ... and so differs from Eq. (26)/(19) by the predicted gap, no more, no less
    rel = abs(r["d_qp"] - r["d_an"]) / abs(r["d_an"])
    assert abs(rel - gap["gap"]) <= 2 * SOLVER_REL
    assert gap["gap"] > 1e-3  # it really parts (T_dl and, realistic, the n+2 transition)
    if setting == "paper_tdl":  # later footsteps move with the next one: only Eq. 18 vs 19 remains
        assert gap["gap"] == pytest.approx(gap["gap_tdl"], rel=1e-6)
    else:
        assert gap["gap"] > gap["gap_tdl"] + 0.03


def test_alpha_landing_area_clips():
    r = alpha_mpc_decision(G, 60, 0.05, "paper")
    assert r["landing_active"] and r["d_qp"] == pytest.approx(0.15, abs=1e-7) and r["d_an"] > 0.15


@pytest.mark.parametrize("m", [20, 40, 75])
def test_beta_paper_setting_same_integer_as_linear_search(m):
    for delta in np.geomspace(2e-4, 0.03, 9):
        r = beta_mpc_decision(G, m, delta, "paper")
        if not r["reachable"] or r["nu_linear_search"] >= r["nu_top"]:
            continue
        assert r["nu_exact"] == r["nu_linear_search"] == extension_for(G, m, delta / 0.21)
        nu = r["nu_exact"]
        assert r["beta_mpc_at_exact"] == pytest.approx(beta(G, m, nu), rel=1e-10, abs=1e-14)
    r = beta_mpc_decision(G, m, 1e-3, "paper")
    assert r["beta_chord"] == pytest.approx(beta(G, m, 1), rel=1e-10)   # f4 (a) = the chord beta(m, 1)


def test_beta_realistic_model_is_the_exact_derivative_and_the_mismatch_is_bounded():
    m, delta = 30, 0.02
    r = beta_mpc_decision(G, m, delta, "realistic")
    nu = r["nu_exact"]
    # f4's exact-reference model = the core's FD with every later step delayed (sagittal axis,
    # which beta_fd measures; laterally the n+2 transfer goes back the other way)
    for k in (1, nu, nu + 5):
        assert r["beta_mpc_x"][k] == pytest.approx(
            beta_fd(G, m, k, T_dl=0.1, shift_following=True, step_duration=STEP_DURATION), rel=1e-9)
    assert r["beta_mpc_at_exact"] < beta(G, m, nu)  # the delayed n+2 transfer costs lateral beta
    # the linear search (Eq. 25, t_{n+2} kept, T_dl = 0) lands short: beta_exact < beta_25 there
    assert r["nu_exact"] >= r["nu_linear_search"]
    # continuous timing (c): ceil of the root is the enumerated integer
    assert math.ceil(r["nu_continuous"] - 1e-9) == r["nu_exact"]
    # derived bound: the mismatch is the extra samples needed to make up the beta deficit at nu_ls
    nu_ls = r["nu_linear_search"]
    deficit = beta(G, m, nu_ls) - r_beta(m, nu_ls, delta)
    slope = r_beta(m, nu_ls + 1, delta) - r_beta(m, nu_ls, delta)
    assert r["nu_exact"] - nu_ls <= math.ceil(deficit / slope) + 1


def r_beta(m, nu, delta):
    return beta_mpc_decision(G, m, delta, "realistic")["beta_mpc"][nu]


def test_summary_keys_and_paper_agreement():
    sw = mpc_sweep(G, ms=(30,), deltas=np.geomspace(1e-3, 0.05, 4))
    s = mpc_summary(sw)
    for k in ("alpha_qp_max_rel_err", "beta_qp_max_rel_err", "beta_qp_nu_matches_linear_search",
              "alpha_realistic_rel_gap_max", "beta_realistic_nu_mismatch_rate"):
        assert k in s
    assert s["alpha_qp_max_rel_err"] <= SOLVER_REL
    assert s["beta_qp_nu_matches_linear_search"] == 1.0
    assert abs(s["alpha_realistic_rel_gap_max"] - s["alpha_realistic_expected_gap_max"]) <= 2 * SOLVER_REL


def test_bad_arguments():
    with pytest.raises(ValueError, match="delta"):
        alpha_mpc_decision(G, 30, 0.0)
    with pytest.raises(ValueError, match="m must be"):
        beta_mpc_decision(G, 95, 0.01)
    with pytest.raises(ValueError, match="setting"):
        alpha_mpc_decision(G, 30, 0.01, "nope")
