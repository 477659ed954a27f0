"""The designed reference ZMP window of the generation cycle, kept and shifted from one 20 ms
cycle to the next (Eqs. 12-14 sampled every T), equal to ``FootstepPlan.sample`` bit for bit."""

from __future__ import annotations

import bisect

import numpy as np

from zmpmpc.footsteps import _TIME_EPS, FootstepPlan


class ReferenceWindow:
    """The designed reference ZMP window p_ref(k_s + i), i < n, of the current generation cycle
    (Eqs. 12-14 sampled every T), kept from one cycle to the next.

    Between plan edits the window of the cycle at k_s + s equals the previous one shifted by s
    samples, except (a) the s new samples at its end and (b) samples inside a dual-support
    transition (Eq. 13: p = (1 - r) p^{b-1} + r p^b, r = (t - t_b + T_dl / 2) / T_dl), whose value
    depends on the sample time t = k_s T + i T itself, and that time, recomputed from the new
    k_s, can differ from the old one in its last bit. Every other sample is the constant anchor
    x_f^n + R_f^n p_l^n of its step (Eq. 12) at either time, so it is shifted as it is; (a) and
    the samples of (b) whose time changed are evaluated with the scalar form of Eqs. (12)-(14)
    below, written with the operations of :meth:`FootstepPlan.reference_zmp`, so the window equals
    ``plan.sample(t, n, T)`` bit for bit (``tests/test_reference_window.py`` checks every cycle).

    A plan edit (another plan object, new step times or anchors), a time-varying local ZMP
    (``zmp_local_fn``) or a jump of the cycle time resample the whole window with ``plan.sample``.
    """

    #: samples closer than this to a transition or a step boundary are re-evaluated [s]
    ZONE_MARGIN = 1e-6

    def __init__(self, n: int, T: float) -> None:
        self.n = int(n)
        self.T = float(T)
        self._grid_l = (self.T * np.arange(self.n)).tolist()  # = plan.sample's T * arange(n)
        self.invalidate()

    def invalidate(self) -> None:
        """Forget the window (the next :meth:`at` resamples it whole)."""
        self.values: np.ndarray | None = None
        self.t: float | None = None
        self._plan: FootstepPlan | None = None
        self.resampled = 0  # cycles that resampled the whole window
        self.evaluated = 0  # samples evaluated by the scalar form (shifted cycles)

    def _same_plan(self, plan: FootstepPlan) -> bool:
        """The plan the window was built from, unedited (an edit replaces its cached step times or
        anchors: :meth:`FootstepPlan._freeze`)."""
        return (plan is self._plan and plan.step_start_times() is self._ts_src and plan.anchors() is self._a_src
                and plan.T_dl == self._T_dl and plan.zmp_local_fn is None)

    def set(self, plan: FootstepPlan, t: float, values: np.ndarray) -> None:
        """Take ``values`` = ``plan.sample(t, n, T)`` (e.g. after an edit) as the window at t."""
        self.values, self.t = values, t
        self._plan, self._T_dl = plan, plan.T_dl
        self._ts_src = ts = plan.step_start_times()
        self._ts_l = [float(v) for v in ts]
        self._a_src = A = plan.anchors()
        self._a_l = [(float(x), float(y)) for x, y in A]
        # the transitions' zones [t_b - T_dl / 2 - margin, t_b + T_dl / 2 + margin], b = 1 .. last
        half, m = plan.T_dl / 2.0, self.ZONE_MARGIN
        self._z_lo = [self._ts_l[b] - half - m for b in range(1, plan.n_steps)]
        self._z_hi = [self._ts_l[b] + half + m for b in range(1, plan.n_steps)]

    def at(self, plan: FootstepPlan, t: float) -> np.ndarray:
        """p_ref(t + i T), i < n, shape (n, 2), equal to ``plan.sample(t, n, T)``."""
        T, n = self.T, self.n
        old, t_old = self.values, self.t
        s = 0 if t_old is None else int(round((t - t_old) / T))
        if (old is None or not 0 < s < n or abs(t - (t_old + s * T)) > 1e-9 or not self._same_plan(plan)):
            self.resampled += 1
            self.set(plan, t, plan.sample(t, n, T))
            return self.values
        g = self._grid_l
        keep = n - s
        new = np.empty_like(old)
        new[:keep] = old[s:]
        ts, A = self._ts_l, self._a_l
        T_dl = self._T_dl
        half = T_dl / 2.0
        last = len(ts) - 2
        t_hi = t + g[keep - 1]
        z_lo, z_hi = self._z_lo, self._z_hi
        idx: list[int] = []
        for z in range(bisect.bisect_left(z_hi, t), len(z_lo)):
            lo = z_lo[z]
            if lo > t_hi:
                break
            i0 = max(0, int((lo - t) / T) - 1)
            i1 = min(keep, int((z_hi[z] - t) / T) + 2)
            for i in range(i0, i1):
                if t + g[i] != t_old + g[i + s]:
                    idx.append(i)
        idx.extend(range(keep, n))
        flat = new.reshape(-1)
        for i in idx:
            flat[2 * i], flat[2 * i + 1] = _reference_point(t + g[i], ts, A, half, T_dl, last)
        self.evaluated += len(idx)
        self.values, self.t = new, t
        return new


def _reference_point(t: float, ts: list[float], A: list[tuple[float, float]], half: float, T_dl: float,
                     last: int) -> tuple[float, float]:
    """The designed reference ZMP at one time t (Eqs. 12-14, constant local ZMP): the anchor A[n]
    of the step n with t_n <= t + eps < t_{n+1}, blended linearly across a dual-support transition
    at t_b, p = (1 - r) A[b - 1] + r A[b], r = clip((t - (t_b - T_dl / 2)) / T_dl, 0, 1), as in
    :meth:`FootstepPlan.reference_zmp` (same operations, same order)."""
    te = t + _TIME_EPS
    n = bisect.bisect_right(ts, te) - 1
    n = 0 if n < 0 else (last if n > last else n)
    if T_dl == 0.0 or last == 0:
        return A[n]
    into = (te - ts[n] < half) and n > 0
    if into or ((ts[n + 1] - te <= half) and n < last):
        b = n if into else n + 1
        r = (t - (ts[b] - half)) / T_dl
        r = 0.0 if r < 0.0 else (1.0 if r > 1.0 else r)
        pf, pt = A[b - 1], A[b]
        return ((1.0 - r) * pf[0] + r * pt[0], (1.0 - r) * pf[1] + r * pt[1])
    return A[n]
