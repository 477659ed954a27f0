"""The designed reference ZMP window of the generation cycle on the global sample grid, kept and
shifted from one 20 ms cycle to the next (Eqs. 12-14 sampled every T), equal to
``FootstepPlan.sample_grid`` bit for bit."""

from __future__ import annotations

import bisect

import numpy as np

from zmpmpc.footsteps import _TIME_EPS, FootstepPlan


class ReferenceWindow:
    """The designed reference ZMP window p_ref(k_s + i), i < n, of the current generation cycle
    (Eqs. 12-14 sampled every T), kept from one cycle to the next.

    The samples lie on the global grid t = k T (``FootstepPlan.sample_grid(k_s, n, T)``): sample
    k has the same time, hence the same value, in every window that contains it. Between plan
    edits the window of the cycle at k_s + s is therefore the previous one shifted by s samples
    with s new samples at its end; only those are evaluated, with the scalar form of Eqs. (12)-(14)
    below (written with the operations of :meth:`FootstepPlan.reference_zmp`, so the window equals
    ``plan.sample_grid`` bit for bit; ``tests/test_reference_window.py`` checks every cycle).

    The window lives in a ring of ``4 n`` rows: a shift moves the start, and the rows are copied
    back to the front only when the end is reached. :meth:`at` returns a view of the ring, valid
    until the next call (copy what must be kept longer).

    A plan edit (another plan object, new step times or anchors), a time-varying local ZMP
    (``zmp_local_fn``) or a jump of the cycle time resample the whole window; a cycle time off the
    grid (more than 1e-9 s from k T) is sampled with ``plan.sample(t, n, T)`` and not kept.
    """

    def __init__(self, n: int, T: float) -> None:
        self.n = int(n)
        self.T = float(T)
        self._ring = np.empty((4 * self.n, 2))
        self._flat = self._ring.reshape(-1)  # a view: element writes without row indexing
        self.invalidate()

    def __getstate__(self) -> dict:
        """Copies and pickles carry the ring, not its flat view (a copied view would no longer
        alias the copied ring): :meth:`__setstate__` rebuilds it."""
        state = self.__dict__.copy()
        del state["_flat"]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._flat = self._ring.reshape(-1)

    def invalidate(self) -> None:
        """Forget the window (the next :meth:`at` resamples it whole)."""
        self.k: int | None = None
        self._start = 0
        self._plan: FootstepPlan | None = None
        self.resampled = 0  # cycles that resampled the whole window
        self.evaluated = 0  # samples evaluated by the scalar form (shifted cycles)

    @property
    def values(self) -> np.ndarray | None:
        """The current window (a view of the ring), or None before the first :meth:`at`."""
        return None if self.k is None else self._ring[self._start : self._start + self.n]

    def resample(self, plan: FootstepPlan, t: float) -> np.ndarray:
        """The whole window of the cycle at t = k_s T sampled anew from ``plan`` (e.g. after an
        edit) and kept; returns it (a view)."""
        T, n = self.T, self.n
        k = int(round(t / T))
        self.resampled += 1
        if abs(t - k * T) > 1e-9:  # off the grid: sampled at t + i T, not kept
            self.k = None
            return plan.sample(t, n, T)
        self._start = 0
        self._ring[:n] = plan.sample_grid(k, n, T)
        self.k = k
        self._plan, self._T_dl, self._revision = plan, plan.T_dl, plan.revision
        self._ts_l = [float(v) for v in plan.step_start_times()]
        self._a_l = [(float(x), float(y)) for x, y in plan.anchors()]
        return self._ring[:n]

    def at(self, plan: FootstepPlan, t: float) -> np.ndarray:
        """p_ref(k_s + i) at (k_s + i) T, i < n, for the cycle at t = k_s T, shape (n, 2), equal to
        ``plan.sample_grid(k_s, n, T)`` (a view, valid until the next call)."""
        T, n = self.T, self.n
        k_old = self.k
        k = int(round(t / T))
        s = 0 if k_old is None else k - k_old
        if (k_old is None or not 0 < s < n or abs(t - k * T) > 1e-9 or plan is not self._plan
                or plan.revision != self._revision or plan.T_dl != self._T_dl or plan.zmp_local_fn is not None):
            # not the plan the window was built from, or edited since (every edit goes through
            # FootstepPlan._freeze, which counts plan.revision): the whole window anew
            return self.resample(plan, t)
        ring, keep = self._ring, n - s
        start = self._start + s
        if start + n > ring.shape[0]:  # the end of the ring: the kept rows back to its front
            ring[:keep] = ring[start : start + keep]
            start = 0
        self._start, self.k = start, k
        ts, A, flat = self._ts_l, self._a_l, self._flat
        T_dl = self._T_dl
        half, last = T_dl / 2.0, len(ts) - 2
        for i in range(keep, n):
            j = 2 * (start + i)
            flat[j], flat[j + 1] = _reference_point(T * (k + i), ts, A, half, T_dl, last)
        self.evaluated += s
        return ring[start : start + n]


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
