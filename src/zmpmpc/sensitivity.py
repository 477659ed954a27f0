"""How a change of the future designed reference ZMP moves the next generated ZMP (Section V).

Through the preview law (Eqs. 9-11) a change of the reference increment l samples ahead moves the
next generated ZMP by

    delta p_gen(k_s + 1) = -C B G_p(l) delta dp_ref(k_s + l).                              (11)

The step ends (its ZMP transition is centred) m samples after k_s, i.e. at t_{n+1} = (k_s + m) T.

alpha: the next footstep x_f^{n+1} moves by delta x_f^{n+1} (and, as Eq. 15 assumes, the reference
after the transition moves with it):

    alpha(m) = -C B sum_{j = m^- + 1}^{m^+} G_p(j) / n_dl,   m^-+ = m -+ n_dl/2,  n_dl = T_dl/T   (18)
    alpha(m) = -C B G_p(m)                                   (T_dl = 0)                            (19)

beta: the current step is extended by nu samples (the (n+2)-th start kept, as Eq. 21 assumes), with
Delta x_f^{n+1} = x_f^{n+1} - x_f^n the designed ZMP jump at the step change (Eq. 22):

    beta(m, nu) = -C B sum_{j=1}^{N} G_p(j) (g(m + nu, n_dl, j) - g(m, n_dl, j)) / n_dl          (24)
    beta(m, nu) = -C B (G_p(m + nu) - G_p(m))                (T_dl = 0)                            (25)

Signs, in the convention of Eq. (8) (G_p < 0, C B < 0; see docs/conventions.md): alpha < 0 (stepping
further forward pulls the next generated ZMP backward, because the CoM must accelerate forward), and
beta > 0 for nu > 0 (delaying the transition lets the generated ZMP stay further toward the next
step). Both are physical derivatives delta p_gen(k_s+1) / delta(...), validated by regenerating the
pattern with a perturbed plan (tests/test_sensitivity.py).

Eq. (24) in the paper labels beta as delta dp_ref(k_s) / Delta x_f^{n+1}; its right-hand side and the
use in Sec. VI are those of delta p_gen(k_s + 1) / Delta x_f^{n+1}, which is what is computed here.

The reference already moving (m < n_dl / 2). Eqs. (15)-(18) assume the ramp of Eq. (13) starts
after k_s (m^- >= 0). When the generation starts inside it, two things change: the increments
before k_s + 1 are in the past (the sum's lower limit is clipped at j = 1), and the part of the
ramp already travelled has moved the current reference p_ref(k_s) by r_0 delta x_f^{n+1}, with
r_0 = (n_dl/2 - m) / n_dl (Eq. 14 at k_s). That value enters du(k_s) through the tracking error of
Eq. (8), e(k_s) = p(k_s) - p_ref(k_s), with gain -G_x(1) (the first entry of G_x). With the
state at k_s given (the estimated actual state), Eq. (10) gives

    alpha(m) = -C B ( sum_{j = max(1, m^- + 1)}^{m^+} G_p(j) / n_dl  -  G_x(1) r_0(m) ),
    r_0(c)   = max(0, (n_dl/2 - c) / n_dl),                                                    (18')

which is Eq. (18) for m >= n_dl/2, and in the same way

    beta(m, nu) = -C B ( sum_{j=1}^{N} G_p(j) (g(m + nu, n_dl, j) - g(m, n_dl, j)) / n_dl
                         - G_x(1) (r_0(m + nu) - r_0(m)) ).                                  (24')

Both are exact derivatives (tests/test_sensitivity.py compares them with
:mod:`zmpmpc.finite_differences` for every m of the ramp). Eqs. (19)/(25) (T_dl = 0) have no ramp,
so no such term.
"""

from __future__ import annotations

from typing import overload

import numpy as np

from zmpmpc._validate import finite_array, integer_in, nonnegative
from zmpmpc.preview import PreviewGains


def _gains(gains: PreviewGains) -> PreviewGains:
    if not isinstance(gains, PreviewGains):
        raise ValueError(f"gains must be PreviewGains (zmpmpc.preview_gains(...)), got {type(gains).__name__}")
    return gains


def _n_dl(gains: PreviewGains, T_dl: float) -> int:
    """n_dl = T_dl / T, which Eqs. (18) and (24) need to be an even integer (T_dl a multiple of 2T);
    0 for T_dl = 0 (Eqs. 19/25)."""
    if T_dl == 0 and type(T_dl) in (int, float):  # the common case, without the checks below
        return 0
    T_dl = nonnegative("T_dl", T_dl)
    ratio = T_dl / gains.T
    n = int(round(ratio))
    if abs(ratio - n) > 1e-9 or n % 2:
        raise ValueError(
            f"T_dl must be 0 or an integer multiple of 2T = {2 * gains.T} for Eqs. (18)/(24), got T_dl = {T_dl}"
        )
    return n


def _ramp_weight(gains: PreviewGains, center: np.ndarray, n_dl: int) -> np.ndarray:
    """The bracket of Eqs. (18')/(24') for each ``center`` c (the step end, samples after k_s):
    sum_j G_p(j) g(c, n_dl, j) / n_dl over j in [1, N] (g the window of Eq. 20), minus
    G_x(1) r_0(c) for the part of the ramp already travelled at k_s (c < n_dl / 2)."""
    c = np.atleast_1d(center)
    if n_dl == 0:
        return np.asarray(gains.Gp_at(c))
    offsets = np.arange(-n_dl // 2 + 1, n_dl // 2 + 1)  # j in (c - n_dl/2, c + n_dl/2]
    window = np.asarray(gains.Gp_at(c[:, None] + offsets[None, :])).sum(axis=1) / n_dl  # 0 for j < 1
    r0 = np.maximum(0.0, (n_dl / 2 - c) / n_dl)  # Eq. (14) at k_s: the reference already moved
    return window - gains.Gx[0] * r0


def alpha(gains: PreviewGains, m: int, T_dl: float = 0.0) -> float:
    """alpha(m) = d p_gen(k_s+1) / d x_f^{n+1}: Eq. (19), or Eq. (18) for ``T_dl`` > 0 (Eq. (18')
    of the module docstring when k_s is inside the dual-support ramp, m < T_dl / (2T)).

    Args:
        gains: preview gains (Eq. 8 convention).
        m: samples from the generation start k_s to the end of the current step, in [1, N].
        T_dl: dual support duration for the full form of Eq. (18) [s]; 0 or a multiple of 2T.
    """
    m = integer_in("m", m, 1, _gains(gains).N)
    n_dl = _n_dl(gains, T_dl)
    if n_dl == 0:  # Eq. (19)
        return float(-gains.CB * gains.Gp[m - 1])
    return float(-gains.CB * _ramp_weight(gains, np.array([m]), n_dl)[0])


@overload
def beta(gains: PreviewGains, m: int, nu: int, T_dl: float = 0.0) -> float: ...
@overload
def beta(gains: PreviewGains, m: int, nu: np.ndarray, T_dl: float = 0.0) -> np.ndarray: ...
def beta(gains: PreviewGains, m: int, nu: int | np.ndarray, T_dl: float = 0.0) -> float | np.ndarray:
    """beta(m, nu) = d p_gen(k_s+1) / Delta x_f^{n+1} for an extension of nu samples: Eq. (25),
    or Eq. (24) for ``T_dl`` > 0 (Eq. (24') inside the dual-support ramp). ``nu`` may be an array
    (vectorised over extensions).

    Args:
        m: samples to the end of the current step, in [1, N].
        nu: extension in samples, in [0, N - m] (beyond, the preview sees no change).
        T_dl: dual support duration [s] for Eq. (24); 0 (Eq. 25) or a multiple of 2T.
    """
    m = integer_in("m", m, 1, _gains(gains).N)
    try:
        nus = np.atleast_1d(np.asarray(nu, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"nu must be integers in [0, N - m] = [0, {gains.N - m}], got {nu!r}") from None
    if (nus.ndim != 1 or nus.size == 0 or not np.all(np.isfinite(nus)) or np.any(nus != np.round(nus))
            or np.any(nus < 0) or np.any(nus > gains.N - m)):
        raise ValueError(f"nu must be integers in [0, N - m] = [0, {gains.N - m}], got {nu!r}")
    n_dl = _n_dl(gains, T_dl)
    if n_dl == 0:  # Eq. (25): m + nu <= N, plain indexing
        w = gains.Gp[m - 1 + nus.astype(int)] - gains.Gp[m - 1]
    else:
        w = _ramp_weight(gains, m + nus.astype(int), n_dl) - _ramp_weight(gains, np.array([m]), n_dl)[0]
    out = -gains.CB * w
    return float(out[0]) if np.ndim(nu) == 0 else out


def footstep_change(
    gains: PreviewGains, m: int, dp_desired: np.ndarray | float, T_dl: float = 0.0
) -> np.ndarray | float:
    """delta x_f^{n+1} = delta p_gen(k_s+1) / alpha(m), Eq. (26); scalar or per-axis (2,) vector.

    ``T_dl`` selects alpha as in :func:`alpha`: 0 is Eq. (19) (what the paper uses for any T_dl),
    the plan's T_dl gives the exact Eq. (18)/(18'), consistent with ``alpha(gains, m, T_dl)``.
    """
    a = alpha(gains, m, T_dl)
    dp = finite_array("dp_desired", dp_desired)
    if dp.ndim > 1 or (dp.ndim == 1 and dp.shape != (2,)):
        raise ValueError(f"dp_desired must be a number or an (x, y) pair of shape (2,), got shape {dp.shape}")
    out = dp / a
    return float(out) if out.ndim == 0 else out


def extension_for(gains: PreviewGains, m: int, beta_desired: float, T_dl: float = 0.0) -> int:
    """The extension nu (samples) that realises ``beta_desired``, by the linear search of Sec. V-B.

    Searches nu = 0, 1, ..., N - m for the first nu with beta(m, nu, T_dl) >= beta_desired; for
    T_dl = 0 (Eq. 25, the paper's choice) that is the first G_p(m + nu) at or past
    G_p(m) - beta_desired / (C B). If no nu reaches it (the preview cannot see a longer step),
    nu = N - m. beta_desired <= 0 needs no extension and gives 0 (an extension never moves the
    ZMP that way once G_p is monotone). ``T_dl`` as in :func:`beta` (Eq. 24/24').
    """
    m = integer_in("m", m, 1, _gains(gains).N)
    b = float(finite_array("beta_desired", beta_desired, ()))
    n_dl = _n_dl(gains, T_dl)
    if b <= 0.0:
        return 0
    if n_dl == 0:
        betas = -gains.CB * (gains.Gp[m - 1 :] - gains.Gp[m - 1])  # beta(m, 0..N-m), Eq. (25)
    else:
        w = _ramp_weight(gains, np.arange(m, gains.N + 1), n_dl)  # Eq. (24/24')
        betas = -gains.CB * (w - w[0])
    reached = betas >= b
    first = int(np.argmax(reached))
    return first if reached[first] else gains.N - m
