"""Shared building blocks of the ZMP formulations (condensed cart-table maps, horizons, blocks).

Notation (per axis, cart-table model of Eqs. (4)-(5), sample period T)::

    q(i+1) = A q(i) + B u(i),   p(i) = C q(i),   u(i) = u(i-1) + du(i)         (Eqs. 4-6)

Condensed over a horizon of H samples from the generation start k_s (i = 0)::

    p(1..H) = p_free + D du(0..H-1),
    p_free  = Pq q(0) + Pu 1 u(-1),      D = Pu L,

with Pq[i] = C A^(i+1), Pu[i, j] = C A^(i-j) B (j <= i) and L the lower-triangular ones matrix
(u = 1 u(-1) + L du). ``D`` is lower-triangular Toeplitz. Move blocking: du = E w with E (H, n_b)
holding one column of ones per block of consecutive samples.

All costs are those of Eq. (7) divided by R1 (the minimiser is unchanged; the numbers are O(1)
in metres): sum_i (p(i) - p_ref(i))^2 + (R2/R1) du(i)^2.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from zmpmpc.cart_table import CartTable


@lru_cache(maxsize=32)
def _condensed(T: float, h: float, g: float, H: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    cart = CartTable(T=T, h=h, g=g)
    A, B, C = cart.A, cart.B, cart.C
    Pq = np.empty((H, 3))
    cab = np.empty(H)  # C A^i B, i = 0..H-1
    Ai = np.eye(3)
    for i in range(H):
        cab[i] = C @ Ai @ B
        Ai = A @ Ai
        Pq[i] = C @ Ai
    idx = np.subtract.outer(np.arange(H), np.arange(H))
    Pu = np.where(idx >= 0, cab[np.clip(idx, 0, None)], 0.0)
    ones = Pu.sum(axis=1)  # Pu @ 1
    D = np.cumsum(Pu[:, ::-1], axis=1)[:, ::-1]  # Pu @ L: D[i, j] = sum_{l >= j} Pu[i, l]
    for a in (Pq, ones, D, Pu):
        a.setflags(write=False)
    return Pq, ones, D, Pu


def condensed(cart: CartTable, H: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Pq (H,3), pu1 (H,), D (H,H)) with p(1..H) = Pq q0 + pu1 u_prev + D du (cached)."""
    if int(H) != H or H < 1:
        raise ValueError(f"H must be an integer >= 1, got {H!r}")
    Pq, ones, D, _ = _condensed(float(cart.T), float(cart.h), float(cart.g), int(H))
    return Pq, ones, D


def blocking_matrix(H: int, blocks: tuple[int, ...] | None) -> np.ndarray:
    """E (H, n_b): du = E w with du constant over each block. ``blocks`` are block lengths
    summing to H (None: no blocking, E = I)."""
    if blocks is None:
        return np.eye(H)
    b = [int(x) for x in blocks]
    if any(x < 1 for x in b) or sum(b) != H:
        raise ValueError(f"blocks must be positive lengths summing to H = {H}, got {blocks!r} (sum {sum(b)})")
    E = np.zeros((H, len(b)))
    start = 0
    for j, L in enumerate(b):
        E[start:start + L, j] = 1.0
        start += L
    return E


def geometric_blocks(H: int, n_blocks: int, first: int = 1) -> tuple[int, ...]:
    """Block lengths growing geometrically from ``first`` and summing to H (finer near k_s,
    where the first inputs and p_gen(k_s+1) are decided)."""
    if not 1 <= n_blocks <= H:
        raise ValueError(f"n_blocks must be in [1, H = {H}], got {n_blocks}")
    if n_blocks == H:
        return (1,) * H
    lo, hi = 1.0, 2.0
    while sum(max(1, round(first * hi**k)) for k in range(n_blocks)) < H:
        hi *= 2
    for _ in range(60):
        r = 0.5 * (lo + hi)
        if sum(max(1, round(first * r**k)) for k in range(n_blocks)) < H:
            lo = r
        else:
            hi = r
    L = [max(1, round(first * hi**k)) for k in range(n_blocks)]
    L[-1] += H - sum(L)
    while L[-1] < 1:  # pragma: no cover - rounding corner
        i = int(np.argmax(L[:-1]))
        L[i] -= 1
        L[-1] += 1
    return tuple(L)


def eq8_du(gains, q: np.ndarray, u_prev: float, p_ref: np.ndarray) -> float:
    """Eq. (8) for one axis: du(k) = -G_x q*(k) - sum_j G_p(j) dp_ref(k+j), with
    q*(k) = [p(k) - p_ref(k); q(k) - q(k-1)], q(k-1) = A^-1 (q(k) - B u(k-1)).
    ``p_ref`` holds p_ref(k .. k+N) (N + 1 samples)."""
    cart = gains.cart
    q = np.asarray(q, float)
    q_prev = np.linalg.solve(cart.A, q - cart.B * u_prev)
    qs = np.concatenate(([cart.C @ q - p_ref[0]], q - q_prev))
    return float(-gains.Gx @ qs - gains.Gp @ np.diff(p_ref[: gains.N + 1]))


@dataclass
class SupportRow:
    """ZMP at horizon sample i (1-based: p(k_s + i)) must lie in the rectangle of half extents
    ``half`` centred at ``center`` with orientation ``theta``; if ``moves_with_step`` the
    rectangle is that of footstep n+1 or later and moves with the footstep offset d."""

    i: int
    center: np.ndarray
    theta: float
    half: np.ndarray
    moves_with_step: bool


@dataclass
class SupportArrays:
    """The constrained samples of :class:`SupportRow` as arrays (K entries), and a read-only
    sequence of SupportRow (so code iterating ``MPCInput.supports`` takes either form).

    Attributes: i (K,) 1-based sample indices, center (K, 2), theta (K,), half (K, 2),
    moves (K,) bool (the rectangle moves with the footstep offset d)."""

    i: np.ndarray
    center: np.ndarray
    theta: np.ndarray
    half: np.ndarray
    moves: np.ndarray

    @classmethod
    def of(cls, supports) -> "SupportArrays":
        """``supports`` as arrays (itself if it already is)."""
        if isinstance(supports, SupportArrays):
            return supports
        rows = list(supports)
        return cls(i=np.array([r.i for r in rows], int),
                   center=np.array([r.center for r in rows], float).reshape(-1, 2),
                   theta=np.array([r.theta for r in rows], float),
                   half=np.array([r.half for r in rows], float).reshape(-1, 2),
                   moves=np.array([r.moves_with_step for r in rows], bool))

    def __len__(self) -> int:
        return int(self.i.shape[0])

    def __getitem__(self, k: int) -> SupportRow:
        return SupportRow(i=int(self.i[k]), center=self.center[k].copy(), theta=float(self.theta[k]),
                          half=self.half[k].copy(), moves_with_step=bool(self.moves[k]))

    def __iter__(self):
        return (self[k] for k in range(len(self)))


@dataclass
class MPCInput:
    """Everything an MPC formulation (f2-f4) needs about one generation cycle.

    Attributes:
        q0: (3, 2) CoM state at k_s; u_prev: (2,) jerk u(k_s - 1).
        p_ref: (H + 1, 2) designed reference p_ref(k_s + i), i = 0..H.
        s_step: (H + 1,) d p_ref(k_s+i) / d x_f^{n+1} (0 before the transition, the ramp of Eq. 13,
            then 1: the later footsteps move with it as Eq. 15 assumes).
        g_time: (H + 1, 2) p_ref(i; nu = 1) - p_ref(i; nu = 0): the exact effect of a one-sample
            extension of step n with t_{n+2} kept (Eq. 21); the linearisation used in f4 (a).
        supports: constrained samples (a list of :class:`SupportRow` or a :class:`SupportArrays`).
        stance: (3,) pose of foot n; next_pose: (3,) planned pose of foot n+1.
        next_side: side of foot n+1 ('left' / 'right').
        m: samples from k_s to the end of step n (t_{n+1} = (k_s + m) T).
        delta_x_next: (2,) Delta x_f^{n+1} = x_f^{n+1} - x_f^n (Eq. 22), world frame.
        nu_max: largest admissible extension [samples].
        meta: provenance.
    """

    q0: np.ndarray
    u_prev: np.ndarray
    p_ref: np.ndarray
    s_step: np.ndarray
    g_time: np.ndarray
    supports: list[SupportRow] | SupportArrays
    stance: np.ndarray
    next_pose: np.ndarray
    next_side: str
    m: int
    delta_x_next: np.ndarray
    nu_max: int
    meta: dict = field(default_factory=dict)

    @property
    def H(self) -> int:
        return int(self.p_ref.shape[0]) - 1

    def with_reference(self, p_ref: np.ndarray) -> "MPCInput":
        """This input with the designed reference replaced by ``p_ref`` (H + 1, 2) (f4 (b)'s exact extended
        references, :func:`zmpmpc.formulations.f4_duration.solve_enumerated`); a plain :class:`MPCInput` sharing
        every other array (and ``meta``) with this one."""
        p = np.asarray(p_ref, float)
        if p.shape != (self.H + 1, 2):
            raise ValueError(f"p_ref must have shape (H + 1, 2) = ({self.H + 1}, 2), got {p.shape}")
        return MPCInput(q0=self.q0, u_prev=self.u_prev, p_ref=p, s_step=self.s_step, g_time=self.g_time,
                        supports=self.supports, stance=self.stance, next_pose=self.next_pose, next_side=self.next_side,
                        m=self.m, delta_x_next=self.delta_x_next, nu_max=self.nu_max, meta=self.meta)


@dataclass(frozen=True)
class InputSettings:
    """How the MPC input of a cycle is built (one parameter object for :func:`mpc_input_from_plan`,
    :func:`mpc_input_window` and :func:`zmpmpc.formulations.f5_adjustment.f5_input`).

    Attributes:
        stride: every ``stride``-th horizon sample is constrained (an integer >= 1).
        margin: the sole shrunk by ``margin`` [m] on every side is the support rectangle (0.03 m: Sec. VI's
            permissible area; ``Sole.half_extents`` bounds it by the sole).
        sole: the sole (:class:`zmpmpc.geometry.Sole`; None: the default HRP-2 sole).
        nu_max: the largest admissible extension of step n [samples], an integer >= 0 (the plan and the
            preview length N bound it further).
        constrain_dual_support: constrain the samples of the dual support phases too (default: single support only).
        shift_following: s_step moves footsteps n+2, ... with x_f^{n+1} (Eq. 15's assumption, default); False
            moves x_f^{n+1} alone.
        delay_following: g_time delays every later step by the extension (what extending a step on a robot
            does); False (default) keeps t_{n+2} (Eq. 21's assumption).

    ValueError naming the field, its value and the allowed range otherwise."""

    stride: int = 1
    margin: float = 0.03
    sole: Any = None
    nu_max: int = 40
    constrain_dual_support: bool = False
    shift_following: bool = True
    delay_following: bool = False

    def __post_init__(self) -> None:
        from zmpmpc._validate import finite, integer_in

        object.__setattr__(self, "stride", integer_in("InputSettings.stride", self.stride, 1))
        finite("InputSettings.margin", self.margin)
        object.__setattr__(self, "nu_max", integer_in("InputSettings.nu_max", self.nu_max, 0))
        if self.sole is not None and not callable(getattr(self.sole, "half_extents", None)):
            raise ValueError(f"InputSettings.sole must be a Sole or None, got {self.sole!r}")
        for name in ("constrain_dual_support", "shift_following", "delay_following"):
            object.__setattr__(self, name, bool(getattr(self, name)))

    def half_extents(self) -> np.ndarray:
        """(a, b): the half extents of the support rectangle, the sole shrunk by ``margin``."""
        from zmpmpc.geometry import Sole

        return (self.sole or Sole()).half_extents(self.margin)


#: the 0.1 keywords of the input builders, in InputSettings' field order
_INPUT_KEYWORDS = ("stride", "margin", "sole", "nu_max", "constrain_dual_support", "shift_following",
                   "delay_following")


def input_settings(fn: str, settings: InputSettings | None, legacy: dict[str, Any],
                   names: tuple[str, ...] = _INPUT_KEYWORDS, home: str = __name__) -> InputSettings:
    """``settings`` (default :class:`InputSettings`), or the deprecated flat keywords ``legacy`` of ``fn``'s 0.1 form
    (``names``) as one (a DeprecationWarning to the caller of ``fn``, defined in the module ``home``;
    :mod:`zmpmpc._deprecated`)."""
    if not legacy:
        return InputSettings() if settings is None else settings
    from zmpmpc._deprecated import legacy_arguments

    old = legacy_arguments(fn, names, (), legacy, f"{fn}(..., settings=InputSettings(...))", home)
    if settings is not None:
        raise ValueError(f"{fn}: give settings= or the deprecated {', '.join(old)}, not both")
    return InputSettings(**old)


def mpc_input_from_plan(plan, state, t: float, gains, H: int, settings: InputSettings | None = None,
                        **legacy: Any) -> MPCInput:
    """Build an :class:`MPCInput` from a core ``FootstepPlan`` and ``CoMState`` at time t, over H samples, as
    ``settings`` says (:class:`InputSettings`; default its defaults).

    ``settings.shift_following`` (default True, Eq. 15's assumption): s_step moves footsteps n+2, ... with
    x_f^{n+1}; False moves x_f^{n+1} alone (the transfer into step n+2 then changes too).
    ``settings.delay_following`` (default False, Eq. 21's assumption): g_time keeps t_{n+2}; True delays
    every later step by the extension (what extending a step on a robot does).

    Constrained samples: every ``stride``-th sample i = stride, 2 stride, ... <= H that lies in a
    single-support phase, except, for footstep n+1, those closer than ``nu_max`` samples after the
    nominal transition (so the assignment stays right for any extension in [0, nu_max]).
    The support rectangle is the sole shrunk by ``margin`` (0.03 m: Sec. VI's permissible area).

    The 0.1 form, the settings as flat keywords (``mpc_input_from_plan(plan, st, t, gains, H, stride=5,
    nu_max=40)``), still works and warns (deprecated in 0.2).
    """
    cfg = input_settings("mpc_input_from_plan", settings, legacy)
    stride, nu_max = cfg.stride, cfg.nu_max
    constrain_dual_support, shift_following, delay_following = (cfg.constrain_dual_support, cfg.shift_following,
                                                                cfg.delay_following)
    T = gains.T
    n = plan.step_index(t)
    if n + 1 >= plan.n_steps:
        raise ValueError(f"no next footstep after step {n} (plan has {plan.n_steps} steps)")
    ts = plan.step_start_times()
    m = int(round((ts[n + 1] - t) / T))
    times = t + T * np.arange(0, H + 1)
    p_ref = plan.reference_zmp(times)
    moved = plan.copy()
    moved.move_step(n + 1, np.array([1.0, 0.0]), shift_following=bool(shift_following))
    s_step = moved.reference_zmp(times)[:, 0] - p_ref[:, 0]
    # longest extension the plan admits with t_{n+2} kept
    if n + 2 < plan.n_steps + 1 and n + 1 < plan.n_steps:
        room = int(np.floor((plan.durations[n + 1] - plan.T_dl) / T + 1e-9))
        nu_max = max(0, min(int(nu_max), room, gains.N))
    ext = plan.copy()
    if nu_max >= 1:
        ext.extend_step(n, T, shift_following=bool(delay_following))
        g_time = ext.reference_zmp(times) - p_ref
    else:
        g_time = np.zeros_like(p_ref)
    half = cfg.half_extents()
    supports: list[SupportRow] = []
    for i in range(stride, H + 1, stride):
        ti = times[i]
        k = plan.step_index(ti)
        lo, hi = plan.single_support_interval(k)
        in_ss = lo - 1e-9 <= ti <= hi + 1e-9
        if not in_ss and not constrain_dual_support:
            continue
        if k == n + 1 and ti < ts[n + 1] + plan.T_dl / 2 + nu_max * T + 1e-9:
            continue
        if k < n:
            continue
        pose = plan.footsteps[k]
        supports.append(SupportRow(i=i, center=pose[:2].copy(), theta=float(pose[2]), half=half.copy(),
                                   moves_with_step=k >= n + 1))
    return MPCInput(q0=np.array(state.q, float), u_prev=np.array(state.u_prev, float), p_ref=p_ref,
                    s_step=s_step, g_time=g_time, supports=supports, stance=plan.footsteps[n].copy(),
                    next_pose=plan.footsteps[n + 1].copy(), next_side=plan.sides[n + 1], m=m,
                    delta_x_next=plan.footsteps[n + 1, :2] - plan.footsteps[n, :2], nu_max=int(nu_max),
                    meta=dict(t=t, step=n, H=H, stride=stride))


def nominal_state(plan, gains, t: float, push_velocity: tuple[float, float] = (0.0, 0.0)):
    """CoM state at time ``t`` when the preview generator tracks ``plan`` from rest at t = plan.t0,
    with ``push_velocity`` [m/s] added to the CoM velocity (an impulsive push)."""
    from zmpmpc.generator import CoMState, PreviewGenerator

    T = gains.T
    n = int(round((t - plan.t0) / T))
    if n < 1:
        raise ValueError(f"t must be at least one sample after plan.t0 = {plan.t0}, got {t}")
    gen = PreviewGenerator(gains)
    p_ref = plan.sample(plan.t0, n + gains.N, T)
    traj = gen.generate(CoMState.at_rest(p_ref[0]), p_ref, n)
    st = traj.state(n)
    st.q[1] += np.asarray(push_velocity, float)
    return st


@lru_cache(maxsize=16)
def _closed_loop(T: float, h: float, g: float, R1: float, R2: float, N: int, H: int):
    from zmpmpc.preview import preview_gains

    gains = preview_gains(T=T, h=h, R1=R1, R2=R2, N=N, g=g)
    from zmpmpc.generator import error_state_map

    cart = gains.cart
    A, B, C = cart.A, cart.B, cart.C
    M = error_state_map(cart)
    kdu = -(gains.Gx @ M)
    gx_e = gains.Gx[0]
    Gp = gains.Gp
    # f(i) = sum_{j=1}^{min(N, H-i)} G_p(j) (p_ref(i+j) - p_ref(i+j-1)), linear in p_ref(0..H)
    Fref = np.zeros((H, H + 1))
    for i in range(H):
        J = min(N, H - i)
        j = np.arange(1, J + 1)
        Fref[i, i + j] += Gp[j - 1]
        Fref[i, i + j - 1] -= Gp[j - 1]
    Zz = np.eye(4)
    Zr = np.zeros((4, H + 1))
    Zv = np.zeros((4, H))
    Pz, Pr, Pv = np.zeros((H, 4)), np.zeros((H, H + 1)), np.zeros((H, H))
    Uz, Ur, Uv = np.zeros((H, 4)), np.zeros((H, H + 1)), np.zeros((H, H))
    for i in range(H):
        # du(i) = kdu z(i) + gx_e p_ref(i) - f(i) + v(i)
        uz, ur, uv = kdu @ Zz, kdu @ Zr, kdu @ Zv
        ur = ur.copy()
        ur[i] += gx_e
        ur -= Fref[i]
        uv = uv.copy()
        uv[i] += 1.0
        Uz[i], Ur[i], Uv[i] = uz, ur, uv
        # u(i) = u(i-1) + du(i);  q(i+1) = A q(i) + B u(i)
        u_z, u_r, u_v = Zz[3] + uz, Zr[3] + ur, Zv[3] + uv
        Zz = np.vstack([A @ Zz[:3] + np.outer(B, u_z), u_z])
        Zr = np.vstack([A @ Zr[:3] + np.outer(B, u_r), u_r])
        Zv = np.vstack([A @ Zv[:3] + np.outer(B, u_v), u_v])
        Pz[i], Pr[i], Pv[i] = C @ Zz[:3], C @ Zr[:3], C @ Zv[:3]
    # terminal error state q*(H) = M z(H) - [p_ref(H), 0, 0, 0] and the DARE cost-to-go
    # V = q*' (P / R1) q* of the tail problem (reference constant after the horizon)
    Tz, Tr, Tv = M @ Zz, M @ Zr, M @ Zv
    Tr = Tr.copy()
    Tr[0, H] -= 1.0
    lam, V = np.linalg.eigh(0.5 * (gains.P + gains.P.T) / gains.R1)
    Lt = (V * np.sqrt(np.clip(lam, 0.0, None))).T  # Lt' Lt = P / R1
    out = (Pz, Pr, Pv, Uz, Ur, Uv, Lt @ Tz, Lt @ Tr, Lt @ Tv)
    for a in out:
        a.setflags(write=False)
    return out


def closed_loop(gains, H: int):
    """Pre-stabilised condensing around the preview law of Eq. (8) (exact reparametrisation).

    With du(i) = -G_x q*(i) - sum_j G_p(j) dp_ref(i+j) + v(i) (the reference held constant after
    the horizon, so the preview sum is truncated at H), the stacked z = [q; u_prev] gives::

        p(1..H)  = Pz z0 + Pr p_ref(0..H) + Pv v,
        du(0..H-1) = Uz z0 + Ur p_ref(0..H) + Uv v,

    with Uv lower-triangular with a unit diagonal (so v <-> du is one-to-one: the QP over v is the
    QP over du, better conditioned because v = 0 is the preview law's answer).
    and the terminal cost-to-go of Eq. (7)'s tail, V(q*(H)) = ||Tz z0 + Tr p_ref + Tv v||^2 (the
    DARE solution P / R1, exact for a reference held constant after the horizon).
    Returns (Pz, Pr, Pv, Uz, Ur, Uv, Tz, Tr, Tv), cached per (gains, H).
    """
    if int(H) != H or H < 1:
        raise ValueError(f"H must be an integer >= 1, got {H!r}")
    return _closed_loop(float(gains.T), float(gains.h), float(gains.g), float(gains.R1), float(gains.R2),
                        int(gains.N), int(H))


#: the sample-time tolerance of FootstepPlan.step_index (a sample a rounding error before a step
#: boundary belongs after it)
_STEP_EPS = 1e-9


def mpc_input_window(plan, state, t: float, gains, H: int, settings: InputSettings) -> MPCInput | None:
    """:func:`mpc_input_from_plan` with ``settings`` (``shift_following`` and ``delay_following`` True,
    ``constrain_dual_support`` False) from ONE
    evaluation of the designed reference, for a cycle inside the single support of step n before
    the transition ramp (the QP adjuster's window); None when that does not hold (or the plan has
    a time-varying local ZMP, or T_dl = 0, or other settings), and the caller uses :func:`mpc_input_from_plan`.

    With t_i = t + i T and r_i the ramp ratio of Eq. (14) into step n+1::

        s_step(i) = clip((t_i - (t_{n+1} - T_dl/2)) / T_dl, 0, 1)

    (moving x_f^{n+1}, n+2, ... by a unit moves Eq. (13)'s target by one, the later anchors by one)::

        g_time(i) = p_ref(t_{i-1}) - p_ref(t_i), i >= 1,  g_time(0) = 0

    (extending step n by T with the later steps delayed is the reference shifted by one sample
    after t_{n+1} - T_dl/2, and the anchor of step n, = p_ref(t_0), before it). Equal to the plan
    copies of :func:`mpc_input_from_plan` up to rounding (a test compares them)."""
    if plan.zmp_local_fn is not None or not plan.T_dl > 0:
        return None
    if settings.constrain_dual_support or not (settings.shift_following and settings.delay_following):
        return None
    stride = settings.stride
    T = gains.T
    ts = plan.step_start_times()
    n_steps = ts.shape[0] - 1
    n = min(max(int(np.searchsorted(ts, t + _STEP_EPS, side="right")) - 1, 0), n_steps - 1)  # step_index
    if n + 1 >= n_steps:
        raise ValueError(f"no next footstep after step {n} (plan has {n_steps} steps)")
    half_dl = plan.T_dl / 2
    if not (ts[n] + half_dl - 1e-9 <= t and t + T < ts[n + 1] - half_dl):
        return None
    m = int(round((ts[n + 1] - t) / T))
    times = t + T * np.arange(0, H + 1)
    p_ref = plan.reference_zmp(times)
    s_step = np.minimum(np.maximum((times - (ts[n + 1] - half_dl)) / plan.T_dl, 0.0), 1.0)
    room = int(np.floor((plan.durations[n + 1] - plan.T_dl) / T + 1e-9))
    nu_max = max(0, min(settings.nu_max, room, gains.N))
    g_time = np.zeros_like(p_ref)
    if nu_max >= 1:
        g_time[1:] = p_ref[:-1] - p_ref[1:]
    half = settings.half_extents()
    i_all = np.arange(stride, H + 1, stride)
    ti = times[i_all]
    k = np.minimum(np.maximum(np.searchsorted(ts, ti + _STEP_EPS, side="right") - 1, 0), n_steps - 1)
    lo, hi = ts[k] + half_dl, ts[k + 1] - half_dl
    keep = (lo - 1e-9 <= ti) & (ti <= hi + 1e-9) & (k >= n)
    keep &= ~((k == n + 1) & (ti < ts[n + 1] + half_dl + nu_max * T + 1e-9))
    feet = plan.footsteps
    kk = k[keep]
    halves = np.empty((kk.size, 2))
    halves[:] = half
    supports = SupportArrays(i=i_all[keep], center=feet[kk, :2], theta=feet[kk, 2].astype(float),
                             half=halves, moves=kk >= n + 1)
    return MPCInput(q0=np.array(state.q, float), u_prev=np.array(state.u_prev, float), p_ref=p_ref,
                    s_step=s_step, g_time=g_time, supports=supports, stance=feet[n].copy(),
                    next_pose=feet[n + 1].copy(), next_side=plan.sides[n + 1], m=m,
                    delta_x_next=feet[n + 1, :2] - feet[n, :2], nu_max=int(nu_max),
                    meta=dict(t=t, step=n, H=H, stride=stride))
