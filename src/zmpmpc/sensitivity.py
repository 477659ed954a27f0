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
"""

from __future__ import annotations

import numpy as np

from zmpmpc._validate import finite_array, integer_in, nonnegative
from zmpmpc.preview import PreviewGains


def _n_dl(gains: PreviewGains, T_dl: float) -> int:
    """n_dl = T_dl / T, which Eqs. (18) and (24) need to be an even integer (T_dl a multiple of 2T)."""
    T_dl = nonnegative("T_dl", T_dl)
    ratio = T_dl / gains.T
    n = int(round(ratio))
    if abs(ratio - n) > 1e-9 or n % 2:
        raise ValueError(
            f"T_dl must be an integer multiple of 2T = {2 * gains.T} for Eqs. (18)/(24), got T_dl = {T_dl}"
        )
    return n


def _ramp_weight(gains: PreviewGains, center: np.ndarray, n_dl: int) -> np.ndarray:
    """sum_j G_p(j) g(center, n_dl, j) / n_dl for each center, with g the window of Eq. (20)."""
    if n_dl == 0:
        return gains.Gp_at(center)
    c = np.atleast_1d(center)
    offsets = np.arange(-n_dl // 2 + 1, n_dl // 2 + 1)  # j in (c - n_dl/2, c + n_dl/2]
    return gains.Gp_at(c[:, None] + offsets[None, :]).sum(axis=1) / n_dl


def alpha(gains: PreviewGains, m: int, T_dl: float = 0.0) -> float:
    """alpha(m) = d p_gen(k_s+1) / d x_f^{n+1}: Eq. (19), or Eq. (18) for ``T_dl`` > 0.

    Args:
        gains: preview gains (Eq. 8 convention).
        m: samples from the generation start k_s to the end of the current step, in [1, N].
        T_dl: dual support duration for the full form of Eq. (18) [s]; a multiple of 2T.
    """
    m = integer_in("m", m, 1, gains.N)
    if not T_dl:  # Eq. (19)
        return float(-gains.CB * gains.Gp[m - 1])
    n_dl = _n_dl(gains, T_dl)
    return float(-gains.CB * _ramp_weight(gains, np.array([m]), n_dl)[0])


def beta(gains: PreviewGains, m: int, nu: int | np.ndarray, T_dl: float = 0.0) -> float | np.ndarray:
    """beta(m, nu) = d p_gen(k_s+1) / Delta x_f^{n+1} for an extension of nu samples: Eq. (25),
    or Eq. (24) for ``T_dl`` > 0. ``nu`` may be an array (vectorised over extensions).

    Args:
        m: samples to the end of the current step, in [1, N].
        nu: extension in samples, in [0, N - m] (beyond, the preview sees no change).
    """
    m = integer_in("m", m, 1, gains.N)
    nus = np.atleast_1d(np.asarray(nu))
    if nus.size == 0 or np.any(nus != np.round(nus)) or np.any(nus < 0) or np.any(nus > gains.N - m):
        raise ValueError(f"nu must be integers in [0, N - m] = [0, {gains.N - m}], got {nu!r}")
    n_dl = _n_dl(gains, T_dl) if T_dl else 0
    if n_dl == 0:  # Eq. (25): m + nu <= N, plain indexing
        w = gains.Gp[m - 1 + nus.astype(int)] - gains.Gp[m - 1]
    else:
        w = _ramp_weight(gains, m + nus.astype(int), n_dl) - _ramp_weight(gains, np.array([m]), n_dl)[0]
    out = -gains.CB * w
    return float(out[0]) if np.ndim(nu) == 0 else out


def footstep_change(gains: PreviewGains, m: int, dp_desired: np.ndarray | float) -> np.ndarray | float:
    """delta x_f^{n+1} = delta p_gen(k_s+1) / alpha(m), Eq. (26); scalar or per-axis vector."""
    a = alpha(gains, m)
    dp = finite_array("dp_desired", dp_desired)
    out = dp / a
    return float(out) if out.ndim == 0 else out


def extension_for(gains: PreviewGains, m: int, beta_desired: float) -> int:
    """The extension nu (samples) that realises ``beta_desired``, by the linear search of Sec. V-B.

    Searches nu = 0, 1, ..., N - m for the first nu with beta(m, nu) >= beta_desired, i.e. the
    first G_p(m + nu) at or past G_p(m) - beta_desired / (C B). If no nu reaches it (the desired
    G_p(m + nu) lies beyond G_p(N): the preview cannot see a longer step), nu = N - m.
    beta_desired <= 0 needs no extension and gives 0 (an extension never moves the ZMP that way
    once G_p is monotone).
    """
    m = integer_in("m", m, 1, gains.N)
    b = float(finite_array("beta_desired", beta_desired, ()))
    if b <= 0.0:
        return 0
    betas = -gains.CB * (gains.Gp[m - 1 :] - gains.Gp[m - 1])  # beta(m, 0..N-m), Eq. (25)
    reached = betas >= b
    first = int(np.argmax(reached))
    return first if reached[first] else gains.N - m
