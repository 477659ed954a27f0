"""The ZMP MPC family f2 / f3 / f4 as one readable CasADi ``Opti`` problem (the shared reference).

Per axis a in {x, y}, from the estimated state q(k_s) = [c, c', c''] and the previous jerk
u(k_s - 1), over H samples i = 0 .. H-1 (T the sample time; A, B, C the exact discretisation of the
cart-table model, Eqs. (1)-(5)):

    dynamics        q(i+1) = A q(i) + B u(i),    p(i+1) = C q(i+1)                     Eqs. (4), (5)
    input           u(i) = u(i-1) + du(i)                                              Eq. (6)
    preview law     du(i) = -G_x q*(i) - sum_{j=1}^{N'} G_p(j) (p_ref(i+j) - p_ref(i+j-1)) + v(i)
                    q*(i) = [C q(i) - p_ref(i); q(i) - q(i-1)],  N' = min(N, H - i)      Eqs. (6), (8)
    correction      v = E w_a (E: move blocking, ``blocks``; E = I without)

The decision is the correction v of the preview law, not du itself: the change of variables
du <-> v is unit lower triangular, hence exact, and with v = 0 the MPC is the paper's generator.
The designed reference (Eqs. 12-15, 21) moves with the decision variables:

    p_ref(i; d, nu) = p_ref(i) + s(i) d + g(i) nu
    s(i) = d p_ref(i) / d x_f^{n+1} (0 before the transition, the ramp r of Eqs. 13-14, then 1)
    g(i) = p_ref(i; nu = 1) - p_ref(i; 0) (the one-sample delay of the transition; f4)

Cost (Eq. 7 divided by 2 R1; its first term R1 e(k_s)^2 is a constant):

    J = 1/2 sum_{i=1}^{H-1} ||p(i) - p_ref(i)||^2 + 1/2 (R2/R1) sum_{i=0}^{H-1} ||du(i)||^2
        + 1/2 q*(H)' (P / R1) q*(H)                  (the tail of Eq. 7 after the horizon: the
                                                      DARE cost-to-go of the preview law, ``gains.P``)
        + 1/2 w_step ||d||^2 + 1/2 w_nu nu^2 + 1/2 w_slack s^2 + w_slack_l1 s

With the DARE tail and H >= N the unconstrained problem is the preview law of Eq. (8) exactly
(Katayama et al. 1985). Constraints (every ``inp.supports`` row: a constrained single-support
sample, x_f / R_f the stance foot of Eq. (12) there, ``half`` the sole shrunk by the 0.03 m margin
of Sec. VI):

    -half - s <= R_f' (p(i) - x_f - [foot moves with d] d) <= half + s   (ZMP in the support polygon)
    G_d d <= h_d                                                       (landing area, Fig. 10 right)
    0 <= nu <= nu_max,   s >= 0                                        (f4; soft constraints)

Which variables exist: f2 (Wieber 2006) has w only, f3 (Herdt et al. 2010) adds d, f4 adds nu
(``footstep`` / ``duration``); s exists when ``MPCWeights.w_slack`` is set. The fast form of the
same problem is the dense condensed QP of :func:`zmpmpc.formulations.mpc.build_problem` (the
states eliminated through the maps of :func:`zmpmpc.formulations.common.closed_loop`); the tests
(tests/test_formulations_mpc.py) hold the two equal.

References: P.-B. Wieber, "Trajectory free linear model predictive control for stable walking in
the presence of strong perturbations", Humanoids 2006; A. Herdt, H. Diedam, P.-B. Wieber,
D. Dimitrov, K. Mombaur, M. Diehl, "Online walking motion generation with automatic foot step
placement", Advanced Robotics 24(5-6), 2010; T. Katayama, T. Ohki, T. Inoue, T. Kato, "Design of an
optimal controller for a discrete-time system subject to previewable demand", Int. J. Control 41(3), 1985.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from zmpmpc.formulations.common import MPCInput, blocking_matrix
from zmpmpc.formulations.mpc import (
    PREPARE_MAX_PHASES, CondensedMaps, Flags, Layout, MPCFormulation, MPCWeights, build_problem,
    build_problem_cached, condensed_maps, first_zmp, unpack,
)
from zmpmpc.footsteps import rotation as rot
from zmpmpc.landing import StepOffsetBox

#: the package's fast forms (re-exported for code written against the 0.1 layout) and the oracle
__all__ = ["PREPARE_MAX_PHASES", "CondensedMaps", "Flags", "Layout", "MPCFormulation", "MPCWeights", "build_problem",
           "build_problem_cached", "condensed_maps", "first_zmp", "unpack", "OptiSettings", "RefBuilder",
           "solve_opti"]

#: ``ref_builder(d, nu, axis) -> H + 1 expressions p_ref(k_s + i; d, nu)`` (f4 (c): the exact timing)
RefBuilder = Callable[[Any, Any, int], list]


@dataclass(frozen=True)
class OptiSettings:
    """What :func:`solve_opti` adds to the package's ``build_problem`` keywords: ipopt's tolerance ``tol`` (> 0)
    and ``ref_builder`` (:data:`RefBuilder`), which replaces the linear reference model p_ref + s d + g nu
    (f4 (c): the exact timing); None keeps it."""

    tol: float = 1e-12
    ref_builder: RefBuilder | None = None

    def __post_init__(self) -> None:
        from zmpmpc._validate import positive

        positive("OptiSettings.tol", self.tol)
        if self.ref_builder is not None and not callable(self.ref_builder):
            raise ValueError(f"OptiSettings.ref_builder must be callable or None, got {self.ref_builder!r}")


def _legacy_opti(inp: MPCInput, settings: OptiSettings, legacy: dict[str, Any]) -> tuple[MPCInput, OptiSettings]:
    """:func:`solve_opti`'s 0.1 keywords (``p_ref_override``, ``tol``, ``ref_builder``) as its input and settings
    (a DeprecationWarning, :mod:`zmpmpc._deprecated`)."""
    from zmpmpc._deprecated import legacy_arguments

    old = legacy_arguments("solve_opti", ("p_ref_override", "tol", "ref_builder"), (), legacy,
                           "solve_opti(inp.with_reference(p_ref), ..., settings=OptiSettings(tol=, ref_builder=))")
    p_over = old.pop("p_ref_override", None)
    if p_over is not None:
        inp = inp.with_reference(p_over)
    if old:
        settings = OptiSettings(**{"tol": settings.tol, "ref_builder": settings.ref_builder, **old})
    return inp, settings


def solve_opti(inp: MPCInput, gains, *, footstep: bool, duration: bool, weights: MPCWeights = MPCWeights(),
               blocks: tuple[int, ...] | None = None, landing: StepOffsetBox = StepOffsetBox(),
               settings: OptiSettings = OptiSettings(), **legacy: Any) -> dict:
    """The MPC of the module docstring in CasADi ``Opti``: states q(0..H), inputs du and the correction
    v = E w as variables, the dynamics (Eq. 4), the ZMP (Eq. 5) and the preview law (Eq. 8) + v as
    equality constraints; solved by ipopt at ``settings.tol``; ``settings.ref_builder`` replaces the linear
    reference model p_ref + s d + g nu (f4 (c)); another designed reference: ``inp.with_reference(p_ref)``.
    Returns :func:`zmpmpc.formulations.mpc.unpack`'s dict of x plus ``x``, ``stats`` (ipopt's),
    ``p_opti`` (the ZMP of the Opti states, (H, 2)) and ``cost`` (J at the optimum).

    The 0.1 keywords ``p_ref_override``, ``tol`` and ``ref_builder`` still work and warn (deprecated in 0.2)."""
    if legacy:
        inp, settings = _legacy_opti(inp, settings, legacy)
    tol, ref_builder = settings.tol, settings.ref_builder
    import casadi as ca

    cart = gains.cart
    A, B, C = ca.DM(cart.A), ca.DM(cart.B), ca.DM(cart.C).T
    Ainv = ca.DM(np.linalg.inv(cart.A))
    Gx, Gp, N = ca.DM(gains.Gx).T, gains.Gp, gains.N
    H = inp.H
    E = blocking_matrix(H, blocks)
    nb = E.shape[1]
    soft = weights.w_slack is not None
    p_ref = inp.p_ref
    opti = ca.Opti()
    w = [opti.variable(nb), opti.variable(nb)]
    d = opti.variable(2) if footstep else ca.DM.zeros(2)
    nu = opti.variable() if duration else 0.0
    s = opti.variable() if soft else 0.0
    J: ca.MX | float = 0
    p = []
    for a in range(2):
        v = ca.mtimes(ca.DM(E), w[a])
        if ref_builder is not None:
            ref = ref_builder(d, nu, a)
        else:
            ref = [p_ref[i, a] + (inp.s_step[i] * d[a] if footstep else 0) + (inp.g_time[i, a] * nu if duration else 0)
                   for i in range(H + 1)]                  # designed reference, Eqs. (12)-(15), (21)
        q = opti.variable(3, H + 1)
        du = opti.variable(H)
        opti.subject_to(q[:, 0] == inp.q0[:, a])
        q_prev: ca.MX | ca.DM = ca.mtimes(Ainv, ca.DM(inp.q0[:, a]) - B * float(inp.u_prev[a]))
        u: ca.MX | float = float(inp.u_prev[a])
        pa = []
        for i in range(H):
            qstar = ca.vertcat(ca.mtimes(C, q[:, i]) - ref[i], q[:, i] - q_prev)      # Eq. (6)
            f = sum(Gp[j - 1] * (ref[i + j] - ref[i + j - 1]) for j in range(1, min(N, H - i) + 1))
            opti.subject_to(du[i] == -ca.mtimes(Gx, qstar) - f + v[i])                # Eq. (8) + v
            u = u + du[i]
            opti.subject_to(q[:, i + 1] == ca.mtimes(A, q[:, i]) + B * u)              # Eq. (4)
            pa.append(ca.mtimes(C, q[:, i + 1]))                                       # Eq. (5)
            q_prev = q[:, i]
            J += 0.5 * weights.w_du * du[i] ** 2                                       # Eq. (7) / R1
            if i < H - 1:
                J += 0.5 * (pa[i] - ref[i + 1]) ** 2
        # tail of Eq. (7) after the horizon (reference held): the DARE cost-to-go q*' (P/R1) q*
        qstar_H = ca.vertcat(ca.mtimes(C, q[:, H]) - ref[H], q[:, H] - q_prev)
        J += 0.5 * ca.mtimes([qstar_H.T, ca.DM(gains.P / gains.R1), qstar_H])
        p.append(pa)
    if footstep:
        J += 0.5 * weights.w_step * ca.sumsqr(d)
        Gd, hd = landing.rows(float(inp.stance[2]), inp.next_side)
        opti.subject_to(ca.mtimes(ca.DM(Gd), d) <= hd)
    if duration:
        J += 0.5 * weights.w_nu * nu ** 2
        opti.subject_to(opti.bounded(0, nu, inp.nu_max))
    if weights.w_slack is not None:  # = soft
        J += 0.5 * weights.w_slack * s ** 2 + weights.w_slack_l1 * s
        opti.subject_to(s >= 0)
    for sr in inp.supports:
        R = rot(sr.theta)
        pi = ca.vertcat(p[0][sr.i - 1], p[1][sr.i - 1])
        c = sr.center + (d if (footstep and sr.moves_with_step) else 0)
        loc = ca.mtimes(ca.DM(R.T), pi - c)
        opti.subject_to(opti.bounded(-sr.half - s, loc, sr.half + s))
    opti.minimize(J)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "tol": tol, "sb": "yes", "max_iter": 3000})
    sol = opti.solve()
    parts = [np.atleast_1d(sol.value(w[0])).reshape(-1), np.atleast_1d(sol.value(w[1])).reshape(-1)]
    if footstep:
        parts.append(np.atleast_1d(sol.value(d)).reshape(-1))
    if duration:
        parts.append(np.atleast_1d(sol.value(nu)))
    if soft:
        parts.append(np.atleast_1d(sol.value(s)))
    x = np.concatenate(parts)
    out = unpack(x, inp, gains, footstep=footstep, duration=duration, weights=weights, blocks=blocks)
    out["x"] = x
    out["stats"] = opti.stats()
    out["p_opti"] = np.stack([np.array([float(sol.value(pp)) for pp in p[0]]),
                              np.array([float(sol.value(pp)) for pp in p[1]])], axis=1)
    out["cost"] = float(sol.value(J))
    return out
