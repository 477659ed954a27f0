"""Footstep plans and the designed reference ZMP, Eqs. (12)-(14).

A plan is the sequence of stance feet x_f^n = (x, y) with heading theta_n (R_f^n = Rot(theta_n)),
step start times t_n (each step starts in the *middle* of the dual support phase, Sec. V-A-2),
durations T_n = t_{n+1} - t_n and the dual support duration T_dl. The designed reference ZMP is::

    p_ref(t) = x_f^n + R_f^n p_l^n(t),                       t_n + T_dl/2 <= t <= t_{n+1} - T_dl/2   (12)
    p_ref(t) = (1 - r)(x_f^n + R_f^n p_l^n(t_{n+1} - T_dl/2))
             +      r (x_f^{n+1} + R_f^{n+1} p_l^{n+1}(t_{n+1} + T_dl/2)),   |t - t_{n+1}| <= T_dl/2  (13)
    r = (t - (t_{n+1} - T_dl/2)) / T_dl                                                              (14)

with p_l^n the reference in the stance foot frame: constant (``zmp_local``) by default, or any
function of (n, time since t_n) (``zmp_local_fn``). Before t_0 and after the last step the
reference holds the first / last stance value.

Walking semantics: during step n the stance foot is footsteps[n] and the swing foot travels from
footsteps[n-1] (``initial_swing`` for n = 0) to footsteps[n+1]. A step whose swing foot starts and
ends at the same pose is a double-support step (standing at the start or end of a plan; the plans
built here put the ZMP between the feet during it).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from zmpmpc._deprecated import legacy_arguments, warn
from zmpmpc._validate import finite, finite_array, integer_in, nonnegative, positive
from zmpmpc.geometry import Sole, rotation, to_local, to_world

# Sole, rotation, to_local, to_world live in zmpmpc.geometry; re-exported here, where the plan uses them.
__all__ = ["FootstepPlan", "GaitTiming", "Sole", "ZmpLocalFn", "plan_from_body_path", "rotation", "step_in_place",
           "to_local", "to_world", "walk_forward", "walk_sideways", "walk_turning"]

ZmpLocalFn = Callable[[int, np.ndarray], np.ndarray]
"""p_l^n(tau): (step index n, times since t_n of shape (k,)) -> (k, 2) local ZMP."""

_TIME_EPS = 1e-9  # samples at k T that fall a rounding error before a boundary belong after it


def single_support_fraction(t_n: float, t_next: float, T_dl: float, t: float) -> float | None:
    """Fraction in [0, 1] of the single support [t_n + T_dl/2, t_{n+1} - T_dl/2] of a step (Eq. 12) elapsed at
    ``t`` [s], or None outside it (1e-9 s of tolerance at both ends). On Python floats: the pattern controller's
    20 ms cycle and the QP adjuster's preparation call it with the plan's cached step times."""
    half = T_dl / 2.0
    a, b = t_n + half, t_next - half
    if t < a - 1e-9 or t > b + 1e-9:
        return None
    return float(min(max((t - a) / (b - a), 0.0), 1.0))


class FootstepPlan:
    """Stance footsteps, timing and local ZMP: the designed reference ZMP of Eqs. (12)-(14).

    Args:
        footsteps: (n_steps, 3) stance foot pose (x, y, theta) of each step, world frame.
        sides: 'left' or 'right' for each footstep.
        durations: (n_steps,) T_n [s], each > 0 and >= T_dl.
        T_dl: dual leg support duration [s], >= 0.
        t0: start time t_0 of step 0 [s].
        zmp_local: (n_steps, 2) constant p_l^n in the stance frame [m]; default zeros (ankle). Or a
            function p_l^n(tau) (:data:`ZmpLocalFn`), a time-varying local ZMP; then the attribute
            ``zmp_local`` holds zeros and ``zmp_local_fn`` the function.
        initial_swing: (3,) pose of the other foot at t_0; default footsteps[1] (standing start). Keyword only.
        standing: (n_steps,) bools, True for double-support steps in which no foot swings. Default:
            the first and the last step, if their swing foot does not move (a plan starts and ends
            standing); every other step swings, stepping in place included. Keyword only.

    The 0.1 forms ``FootstepPlan(..., zmp_local_fn=fn)`` and ``initial_swing`` / ``standing`` by position
    (``FootstepPlan(f, s, d, T_dl, t0, zl, fn, init, standing)``) still work and warn (deprecated in 0.2).

    The plan is edited in place by the online loop through :meth:`move_step` and
    :meth:`extend_step`; its arrays are read-only otherwise (so that the cached step times and
    ZMP anchors cannot go stale), and a failed edit leaves the plan as it was.
    """

    def __init__(
        self,
        footsteps: np.ndarray,
        sides: Sequence[str],
        durations: np.ndarray,
        T_dl: float,
        t0: float = 0.0,
        zmp_local: np.ndarray | ZmpLocalFn | None = None,
        *legacy: Any,
        initial_swing: np.ndarray | None = None,
        standing: Sequence[bool] | np.ndarray | None = None,
        **legacy_kw: Any,
    ) -> None:
        zmp_local_fn: ZmpLocalFn | None = None
        if callable(zmp_local):
            zmp_local_fn, zmp_local = zmp_local, None
        if legacy or legacy_kw:
            old = legacy_arguments("FootstepPlan", ("zmp_local_fn", "initial_swing", "standing"), legacy, legacy_kw,
                                   "FootstepPlan(..., zmp_local=fn) for a time-varying local ZMP, and initial_swing= "
                                   "and standing= by keyword")
            if "zmp_local_fn" in old and old["zmp_local_fn"] is not None:
                zmp_local_fn = old["zmp_local_fn"]
            initial_swing = old.get("initial_swing", initial_swing)
            standing = old.get("standing", standing)
        self.footsteps = finite_array("footsteps", footsteps, (None, 3)).copy()
        n = self.footsteps.shape[0]
        if n < 1:
            raise ValueError("footsteps must hold at least one stance foot")
        self.sides = tuple(sides)
        if len(self.sides) != n or any(s not in ("left", "right") for s in self.sides):
            raise ValueError(f"sides must be {n} entries, each 'left' or 'right', got {self.sides!r}")
        self.T_dl = nonnegative("T_dl", T_dl)
        self.t0 = float(finite_array("t0", t0, ()))
        self.durations = finite_array("durations", durations, (n,)).copy()
        self._check_durations()
        self.zmp_local = (
            np.zeros((n, 2)) if zmp_local is None else finite_array("zmp_local", zmp_local, (n, 2)).copy()
        )
        self.zmp_local_fn = zmp_local_fn
        if initial_swing is None:
            initial_swing = self.footsteps[1] if n > 1 else self.footsteps[0]
        self.initial_swing = finite_array("initial_swing", initial_swing, (3,)).copy()
        if standing is None:
            ends = {0, n - 1} if n > 1 else set()
            standing = [i in ends and self._swing_is_still(i) for i in range(n)]
        self.standing = np.array(standing, dtype=bool)
        if self.standing.shape != (n,):
            raise ValueError(f"standing must have n_steps = {n} entries, got {self.standing.shape}")
        self._freeze()

    def _freeze(self) -> None:
        """Arrays are read-only outside the edit methods, so the cached timing/anchors stay valid."""
        for a in (self.footsteps, self.durations, self.zmp_local, self.initial_swing, self.standing):
            a.setflags(write=False)
        self._ts: np.ndarray | None = None
        self._anchors: np.ndarray | None = None
        self.revision = getattr(self, "revision", -1) + 1  # counts the edits: caches compare it

    @classmethod
    def from_start_times(
        cls, footsteps: np.ndarray, sides: Sequence[str], start_times: np.ndarray, T_dl: float, **kwargs
    ) -> "FootstepPlan":
        """Build from t_0 < t_1 < ... < t_{n_steps} (the last entry ends the last step)."""
        t = finite_array("start_times", start_times, (None,))
        if t.size != len(footsteps) + 1:
            raise ValueError(f"start_times must have n_steps + 1 = {len(footsteps) + 1} entries, got {t.size}")
        if np.any(np.diff(t) <= 0.0):
            bad = int(np.argmax(np.diff(t) <= 0.0))
            raise ValueError(f"start_times must increase strictly; t[{bad + 1}] = {t[bad + 1]} <= t[{bad}] = {t[bad]}")
        return cls(footsteps, sides, np.diff(t), T_dl, t0=float(t[0]), **kwargs)

    def _check_durations(self) -> None:
        if np.any(self.durations <= 0.0):
            i = int(np.argmax(self.durations <= 0.0))
            raise ValueError(f"durations[{i}] must be > 0 (step times must increase), got {self.durations[i]}")
        if np.any(self.durations < self.T_dl):
            i = int(np.argmax(self.durations < self.T_dl))
            raise ValueError(
                f"T_dl must be <= every step duration; T_dl = {self.T_dl} > durations[{i}] = {self.durations[i]}"
            )

    # -- timing ---------------------------------------------------------------------------------
    @property
    def n_steps(self) -> int:
        """Number of steps of the plan (stance footsteps, standing steps included). The gait
        builders count *walking* steps instead: ``walk_forward(n_walking_steps=4).n_steps == 7``."""
        return self.footsteps.shape[0]

    def step_start_times(self) -> np.ndarray:
        """t_n for n = 0..n_steps; the last entry is the end of the last step (read-only)."""
        if self._ts is None:
            ts = self.t0 + np.concatenate(([0.0], np.cumsum(self.durations)))
            ts.setflags(write=False)
            self._ts = ts
        return self._ts

    def anchors(self) -> np.ndarray:
        """x_f^n + R_f^n p_l^n for the constant local ZMP, shape (n_steps, 2) (read-only)."""
        if self._anchors is None:
            a = to_world(self.footsteps, self.zmp_local)
            a.setflags(write=False)
            self._anchors = a
        return self._anchors

    @property
    def t_end(self) -> float:
        return float(self.t0 + self.durations.sum())

    def step_index(self, t: float) -> int:
        """n with t_n <= t < t_{n+1}, clamped to [0, n_steps - 1]; ``t`` [s] must be finite."""
        t = finite("t", t)
        idx = np.searchsorted(self.step_start_times(), t + _TIME_EPS, side="right") - 1
        return int(np.clip(idx, 0, self.n_steps - 1))

    def single_support_interval(self, n: int) -> tuple[float, float]:
        """[t_n + T_dl/2, t_{n+1} - T_dl/2]: the single-support phase of step n (Eq. 12)."""
        n = integer_in("n", n, 0, self.n_steps - 1)
        t = self.step_start_times()
        return float(t[n] + self.T_dl / 2.0), float(t[n + 1] - self.T_dl / 2.0)

    # -- geometry -------------------------------------------------------------------------------
    def stance_pose(self, n: int) -> np.ndarray:
        """(x, y, theta) of the stance foot of step n, n in [0, n_steps - 1] (no negative indexing)."""
        n = integer_in("n", n, 0, self.n_steps - 1)
        return self.footsteps[n].copy()

    def swing_foot(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(pose_from, pose_to) of the foot that swings during step n."""
        if not (type(n) is int and 0 <= n < self.footsteps.shape[0]):  # fast path for plain ints
            n = integer_in("n", n, 0, self.n_steps - 1)
        start = self.initial_swing if n == 0 else self.footsteps[n - 1]
        end = self.footsteps[n + 1] if n + 1 < self.n_steps else start
        return start.copy(), end.copy()

    def _swing_is_still(self, n: int) -> bool:
        start = self.initial_swing if n == 0 else self.footsteps[n - 1]
        end = self.footsteps[n + 1] if n + 1 < self.n_steps else start
        return bool(np.allclose(start, end, atol=1e-12))

    def is_double_support_step(self, n: int) -> bool:
        """True if step n is a standing step (both feet down throughout; see ``standing``)."""
        if not (type(n) is int and 0 <= n < self.footsteps.shape[0]):  # fast path for plain ints
            n = integer_in("n", n, 0, self.n_steps - 1)
        return bool(self.standing[n])

    def zmp_anchor(self, n: int, tau: np.ndarray) -> np.ndarray:
        """x_f^n + R_f^n p_l^n(tau) for times ``tau`` since t_n, shape (len(tau), 2); n in
        [0, n_steps - 1], ``tau`` finite."""
        if not (type(n) is int and 0 <= n < self.footsteps.shape[0]):  # fast path for plain ints
            n = integer_in("n", n, 0, self.n_steps - 1)
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        if tau.ndim != 1 or not np.isfinite(tau).all():
            tau = finite_array("tau", tau, (None,))
        if self.zmp_local_fn is None:
            return np.repeat(self.anchors()[n][None, :], tau.size, axis=0)
        else:
            p_l = np.asarray(self.zmp_local_fn(n, tau), dtype=float).reshape(tau.size, 2)
        return to_world(self.footsteps[n], p_l)

    # -- the designed reference ZMP ---------------------------------------------------------------
    def reference_zmp(self, t: np.ndarray) -> np.ndarray:
        """Designed reference ZMP at times ``t`` [s] (finite, scalar or 1-d), Eqs. (12)-(14);
        shape (len(t), 2)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if t.ndim != 1 or not np.isfinite(t).all():
            t = finite_array("t", t, (None,))
        ts = self.step_start_times()
        last = self.n_steps - 1
        te = t + _TIME_EPS
        n = np.clip(np.searchsorted(ts, te, side="right") - 1, 0, last)
        tau = np.clip(t, ts[n], ts[n + 1]) - ts[n]
        if self.zmp_local_fn is None:
            anchors = self.anchors()
            out = anchors[n]
        else:
            out = np.empty((t.size, 2))
            for step in np.unique(n):
                sel = n == step
                out[sel] = self.zmp_anchor(step, tau[sel])
        if self.T_dl == 0.0 or last == 0:
            return out
        # Eq. (13): constant velocity across the boundary t_b, from t_b - T_dl/2 to t_b + T_dl/2.
        # A sample belongs to the transition into step n (b = n) or out of it (b = n + 1).
        half = self.T_dl / 2.0
        into = (te - ts[n] < half) & (n > 0)
        out_of = (ts[n + 1] - te <= half) & (n < last) & ~into
        blend = into | out_of
        if not blend.any():
            return out
        b = np.where(into, n, n + 1)[blend]
        lo, hi = ts[b] - half, ts[b] + half
        r = np.clip((t[blend] - lo) / self.T_dl, 0.0, 1.0)[:, None]
        if self.zmp_local_fn is None:
            p_from, p_to = anchors[b - 1], anchors[b]
        else:
            p_from = np.array([self.zmp_anchor(k - 1, np.array([l - ts[k - 1]]))[0] for k, l in zip(b, lo)])
            p_to = np.array([self.zmp_anchor(k, np.array([h - ts[k]]))[0] for k, h in zip(b, hi)])
        out[blend] = (1.0 - r) * p_from + r * p_to
        return out

    def sample(self, t_start: float, n_samples: int, T: float) -> np.ndarray:
        """The designed reference at t_start + i T, i < n_samples; shape (n_samples, 2)."""
        t_start = finite("t_start", t_start)
        n_samples = integer_in("n_samples", n_samples, 1)
        T = positive("T", T)
        return self.reference_zmp(t_start + T * np.arange(n_samples))

    def sample_grid(self, k0: int, n_samples: int, T: float) -> np.ndarray:
        """The designed reference on the global sample grid: p_ref(k) at t = k T for
        k = k0 .. k0 + n_samples - 1 (Eqs. 12-14); shape (n_samples, 2). The same function as
        :meth:`sample` at other times: there sample i is at t_start + i T, whose rounding depends on
        t_start, here sample k is at k T whichever window contains it, so the windows of successive
        generation cycles overlap exactly (:class:`zmpmpc.control.reference_window.ReferenceWindow`)."""
        k0 = integer_in("k0", k0, -(2**53))
        n_samples = integer_in("n_samples", n_samples, 1)
        T = positive("T", T)
        return self.reference_zmp(T * (k0 + np.arange(n_samples)))

    # -- online edits (in place) ----------------------------------------------------------------
    def move_step(self, n: int, delta_xy: np.ndarray, shift_following: bool = True) -> None:
        """x_f^n += delta_xy (world frame). With ``shift_following`` every later footstep moves too,
        so that only the transition into step n changes (the assumption of Eq. 15).

        A standing step whose designed ZMP was midway between its two feet (the gait builders' final
        and initial stand) keeps it midway between them after the move: moving only the closing
        footstep would otherwise leave the final ZMP beside the moved foot instead of between the feet."""
        n = integer_in("n", n, 0, self.n_steps - 1)
        d = finite_array("delta_xy", delta_xy, (2,))
        stop = self.n_steps if shift_following else n + 1
        midway = [i for i in range(max(n, 1), min(stop + 1, self.n_steps)) if self._zmp_midway(i)]
        feet = self.footsteps.copy()
        feet[n:stop, :2] += d
        self.footsteps = feet
        if midway and self.zmp_local_fn is None:
            zl = self.zmp_local.copy()
            for i in midway:
                zl[i] = to_local(feet[i], 0.5 * (feet[i, :2] + feet[i - 1, :2]))
            self.zmp_local = zl
        self._freeze()

    def _zmp_midway(self, i: int) -> bool:
        """Standing step i (i >= 1) whose constant designed ZMP lies midway between footsteps i-1 and i."""
        if not self.standing[i] or self.zmp_local_fn is not None:
            return False
        mid = to_local(self.footsteps[i], 0.5 * (self.footsteps[i, :2] + self.footsteps[i - 1, :2]))
        return bool(np.allclose(mid, self.zmp_local[i], atol=1e-9))

    def extend_step(self, n: int, delta_t: float, shift_following: bool = True) -> None:
        """T_n += delta_t. With ``shift_following`` all later steps are delayed; without, T_{n+1}
        shrinks by delta_t so that t_{n+2} stays (the assumption of Eq. 21)."""
        n = integer_in("n", n, 0, self.n_steps - 1)
        dt = float(finite_array("delta_t", delta_t, ()))
        new = self.durations.copy()
        new[n] += dt
        if not shift_following and n + 1 < self.n_steps:
            new[n + 1] -= dt
        old, self.durations = self.durations, new
        try:
            self._check_durations()
        except ValueError:
            self.durations = old
            raise
        self._freeze()

    def copy(self) -> "FootstepPlan":
        plan = FootstepPlan(self.footsteps, self.sides, self.durations, self.T_dl, self.t0, self.zmp_local,
                            initial_swing=self.initial_swing, standing=self.standing)
        if self.zmp_local_fn is not None:  # the function beside the stored constant local ZMP, as the original
            plan.zmp_local_fn = self.zmp_local_fn
        return plan

    def __repr__(self) -> str:
        return (
            f"FootstepPlan(n_steps={self.n_steps}, t0={self.t0:.3f}, t_end={self.t_end:.3f}, "
            f"T_dl={self.T_dl:.3f}, first={self.sides[0]})"
        )


# -- plans ------------------------------------------------------------------------------------------
def _other(side: str) -> str:
    return "left" if side == "right" else "right"


def plan_from_body_path(
    body_poses: np.ndarray,
    first_swing: str = "right",
    step_width: float = 0.21,
    step_duration: float = 0.8,
    T_dl: float = 0.1,
    t_start: float = 1.0,
    t_final: float = 1.0,
    t0: float = 0.0,
) -> FootstepPlan:
    """A walking plan whose k-th swing lands at body_poses[k] offset by +-step_width/2 sideways.

    body_poses: (n_moves + 1, 3) poses (x, y, theta) of the point between the feet; entry 0 is the
    start. The swing feet alternate starting with ``first_swing``; a final step brings the
    feet together. The first step (duration ``t_start``) and the last (``t_final``) are
    double-support steps with the ZMP between the feet.
    """
    body = finite_array("body_poses", body_poses, (None, 3))
    if first_swing not in ("left", "right"):
        raise ValueError(f"first_swing must be 'left' or 'right', got {first_swing!r}")
    w = positive("step_width", step_width) / 2.0
    positive("step_duration", step_duration)

    def foot(pose: np.ndarray, side: str) -> np.ndarray:
        sign = 1.0 if side == "left" else -1.0
        return np.array([*to_world(pose, np.array([0.0, sign * w])), pose[2]])

    # Step 0 stands with its "swing" foot already at footsteps[1]; the first real swing is step 1's,
    # which moves footsteps[0] to footsteps[2]. So footsteps[0] is the foot that swings first.
    stance_side = _other(first_swing)
    feet = [foot(body[0], first_swing), foot(body[0], stance_side)]
    sides = [first_swing, stance_side]
    side = first_swing
    for k in range(1, body.shape[0]):
        feet.append(foot(body[k], side))
        sides.append(side)
        side = _other(side)
    # bring the feet together at the last body pose
    feet.append(foot(body[-1], side))
    sides.append(side)
    feet_arr = np.array(feet)
    n = feet_arr.shape[0]
    durations = np.full(n, float(step_duration))
    durations[0], durations[-1] = t_start, t_final
    zmp_local = np.zeros((n, 2))
    for i in (0, n - 1):  # standing steps: ZMP midway between the two feet
        j = 1 if i == 0 else n - 2
        mid = 0.5 * (feet_arr[i, :2] + feet_arr[j, :2])
        zmp_local[i] = to_local(feet_arr[i], mid)
    return FootstepPlan(feet_arr, sides, durations, T_dl, t0=t0, zmp_local=zmp_local, initial_swing=feet_arr[1])


@dataclass(frozen=True)
class GaitTiming:
    """The timing of a gait builder's plan [s] (one parameter object for :func:`walk_forward`,
    :func:`walk_sideways`, :func:`step_in_place`, :func:`walk_turning`).

    Attributes:
        step_duration: T_n of every walking step, > 0 (Fig. 8: 0.8 s).
        T_dl: the dual support duration of Eqs. (12)-(14), in [0, step_duration].
        t_start: the standing step at the start, >= T_dl and > 0.
        t_final: the standing step at the end, >= T_dl and > 0.

    ValueError naming the field, its value and the allowed range otherwise (the plan's own rule: every
    step lasts at least T_dl, :class:`FootstepPlan`)."""

    step_duration: float = 0.8
    T_dl: float = 0.1
    t_start: float = 1.0
    t_final: float = 1.0

    def __post_init__(self) -> None:
        for name in ("step_duration", "t_start", "t_final"):
            object.__setattr__(self, name, positive(f"GaitTiming.{name}", getattr(self, name)))
        object.__setattr__(self, "T_dl", nonnegative("GaitTiming.T_dl", self.T_dl))
        for name in ("step_duration", "t_start", "t_final"):
            if getattr(self, name) < self.T_dl:
                raise ValueError(f"GaitTiming.{name} must be >= T_dl = {self.T_dl} (a step lasts at least its dual "
                                 f"support), got {getattr(self, name)!r}")


#: the timing fields, in the order the 0.1 builders took them by position after their geometry
_TIMING = ("step_duration", "T_dl", "t_start", "t_final")


def _gait_arguments(fn: str, names: tuple[str, ...], legacy: tuple, legacy_kw: dict, timing: GaitTiming | None,
                    n_walking_steps: int | None, default: int) -> tuple[GaitTiming, dict[str, Any]]:
    """(timing, the other deprecated arguments) of a gait builder's call: the 0.1 positional and keyword forms
    (``names``: the old parameters after the ones kept; ``n_steps``: the deprecated name of ``n_walking_steps``)
    mapped onto :class:`GaitTiming` (one DeprecationWarning, :mod:`zmpmpc._deprecated`)."""
    n_steps = legacy_kw.pop("n_steps", None)
    old = legacy_arguments(fn, names, legacy, legacy_kw, f"{fn}(..., timing=GaitTiming(...))") \
        if legacy or legacy_kw else {}
    flat = {k: old.pop(k) for k in _TIMING if k in old}
    if flat:
        if timing is not None:
            raise ValueError(f"{fn}: give timing= or the deprecated {', '.join(flat)}, not both")
        timing = GaitTiming(**flat)
    old["n_walking_steps"] = _walking_steps(fn, n_walking_steps, n_steps, default)
    return timing or GaitTiming(), old


def _walking_steps(fn: str, n_walking_steps: int | None, n_steps: int | None, default: int) -> int:
    """The count of walking steps, accepting the deprecated keyword ``n_steps`` with a warning."""
    if n_steps is not None:
        if n_walking_steps is not None:
            raise ValueError(f"{fn}: give n_walking_steps only (n_steps is its deprecated name), got both "
                             f"n_walking_steps={n_walking_steps!r} and n_steps={n_steps!r}")
        warn(f"{fn}(n_steps=...) is deprecated: it counts walking steps, not the plan's steps "
             f"(plan.n_steps = n_walking_steps + 3: a standing step at each end and the step that closes "
             f"the feet); use {fn}(n_walking_steps=...)")
        n_walking_steps = n_steps
    return integer_in("n_walking_steps", default if n_walking_steps is None else n_walking_steps, 1)


def _from_body(body: np.ndarray, first_swing: str, step_width: float, timing: GaitTiming) -> FootstepPlan:
    return plan_from_body_path(body, first_swing, step_width, timing.step_duration, timing.T_dl, timing.t_start,
                               timing.t_final)


def walk_forward(
    n_walking_steps: int | None = None, step_length: float = 0.25, step_width: float = 0.21, *legacy: Any,
    timing: GaitTiming | None = None, first_swing: str = "right", **legacy_kw: Any,
) -> FootstepPlan:
    """Forward walking, ``step_length`` [m/step] between consecutive footholds (Fig. 8: 0.25 m/step),
    the feet ``step_width`` [m] apart, the step times of ``timing`` (default :class:`GaitTiming`: 0.8 s
    steps, 0.1 s dual support, 1 s standing at each end), the first swing foot ``first_swing``.

    ``n_walking_steps`` (default 8) counts the swings that advance the body (the first lands at
    ``step_length``, the last at ``n_walking_steps * step_length``). The plan adds a standing step
    at the start, the step that brings the feet together and a standing step at the end, so
    ``plan.n_steps == n_walking_steps + 3``. ``n_steps=`` is the deprecated name of
    ``n_walking_steps`` (a DeprecationWarning; it never meant the plan's step count).

    The 0.1 forms, the timing as flat keywords (``walk_forward(..., step_duration=0.6, T_dl=0.2)``) or by
    position after the geometry, still work and warn (deprecated in 0.2)."""
    timing, old = _gait_arguments("walk_forward", ("step_duration", "T_dl", "first_swing", "t_start", "t_final"),
                                  legacy, legacy_kw, timing, n_walking_steps, 8)
    first_swing = old.get("first_swing", first_swing)
    n = old["n_walking_steps"]
    step_length = finite("step_length", step_length)
    x = step_length * np.arange(n + 1)
    body = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    return _from_body(body, first_swing, step_width, timing)


def walk_sideways(
    n_cycles: int = 4, step_length: float = 0.10, step_width: float = 0.21, *legacy: Any,
    timing: GaitTiming | None = None, direction: str = "left", **legacy_kw: Any,
) -> FootstepPlan:
    """Sideways walking (Sec. VII-A), open/close: in each cycle the leading foot (on the side of
    ``direction``) opens by ``step_length`` [m], then the other foot closes to ``step_width``, so the
    feet never come closer than the neutral width. 2 ``n_cycles`` swings plus a standing step at
    each end, the step times of ``timing`` (default :class:`GaitTiming`).

    The 0.1 forms, the timing as flat keywords (``walk_sideways(..., step_duration=0.6, T_dl=0.2)``) or by
    position after the geometry, still work and warn (deprecated in 0.2)."""
    if "n_steps" in legacy_kw:
        raise TypeError("walk_sideways() got an unexpected keyword argument 'n_steps'")
    timing, old = _gait_arguments("walk_sideways", ("step_duration", "T_dl", "direction", "t_start", "t_final"),
                                  legacy, legacy_kw, timing, None, 1)
    direction = old.get("direction", direction)
    if direction not in ("left", "right"):
        raise ValueError(f"direction must be 'left' or 'right', got {direction!r}")
    n_cycles = integer_in("n_cycles", n_cycles, 1)
    step_length = positive("step_length", step_length)
    w = positive("step_width", step_width) / 2.0
    s = 1.0 if direction == "left" else -1.0
    lead, trail = direction, _other(direction)
    feet = [[0.0, s * w, 0.0], [0.0, -s * w, 0.0]]  # step 0 stands; the lead foot swings first
    sides = [lead, trail]
    y = 0.0
    for _ in range(n_cycles):
        y += s * step_length
        feet += [[0.0, y + s * w, 0.0], [0.0, y - s * w, 0.0]]
        sides += [lead, trail]
    feet.append(feet[-2])  # the final standing step, on the lead foot
    sides.append(lead)
    F = np.array(feet)
    n = F.shape[0]
    durations = np.full(n, float(timing.step_duration))
    durations[0], durations[-1] = timing.t_start, timing.t_final
    zmp_local = np.zeros((n, 2))
    zmp_local[0] = to_local(F[0], 0.5 * (F[0, :2] + F[1, :2]))
    zmp_local[-1] = to_local(F[-1], 0.5 * (F[-1, :2] + F[-2, :2]))
    return FootstepPlan(F, sides, durations, timing.T_dl, zmp_local=zmp_local, initial_swing=F[1])


def step_in_place(
    n_walking_steps: int | None = None, step_width: float = 0.21, *legacy: Any, timing: GaitTiming | None = None,
    first_swing: str = "right", **legacy_kw: Any,
) -> FootstepPlan:
    """Stepping in place (Sec. VII-B): ``n_walking_steps`` (default 8) swings that land where they
    started, plus the closing step and a standing step at each end (``plan.n_steps ==
    n_walking_steps + 3``, as :func:`walk_forward`; ``n_steps=`` is deprecated), the step times of
    ``timing`` (default :class:`GaitTiming`).

    The 0.1 forms, the timing as flat keywords (``step_in_place(..., step_duration=0.6, T_dl=0.2)``) or by
    position after the geometry, still work and warn (deprecated in 0.2)."""
    timing, old = _gait_arguments("step_in_place", ("step_duration", "T_dl", "first_swing", "t_start", "t_final"),
                                  legacy, legacy_kw, timing, n_walking_steps, 8)
    first_swing = old.get("first_swing", first_swing)
    body = np.zeros((old["n_walking_steps"] + 1, 3))
    return _from_body(body, first_swing, step_width, timing)


def walk_turning(
    n_walking_steps: int | None = None, step_length: float = 0.15, turn_per_step: float = np.deg2rad(10.0),
    step_width: float = 0.21, *legacy: Any, timing: GaitTiming | None = None, first_swing: str = "right",
    **legacy_kw: Any,
) -> FootstepPlan:
    """Walking along an arc: each of ``n_walking_steps`` (default 8) walking steps advances
    ``step_length`` [m] and turns ``turn_per_step`` [rad]; ``plan.n_steps == n_walking_steps + 3``
    as :func:`walk_forward` (``n_steps=`` is deprecated), the step times of ``timing`` (default
    :class:`GaitTiming`).

    The 0.1 forms, the timing as flat keywords (``walk_turning(..., step_duration=0.6, T_dl=0.2)``) or by
    position after the geometry, still work and warn (deprecated in 0.2)."""
    timing, old = _gait_arguments("walk_turning", ("step_duration", "T_dl", "first_swing", "t_start", "t_final"),
                                  legacy, legacy_kw, timing, n_walking_steps, 8)
    first_swing = old.get("first_swing", first_swing)
    n = old["n_walking_steps"]
    step_length = finite("step_length", step_length)
    turn_per_step = finite("turn_per_step", turn_per_step)
    body = np.zeros((n + 1, 3))
    for k in range(1, n + 1):
        th = body[k - 1, 2]
        body[k] = body[k - 1] + [step_length * np.cos(th), step_length * np.sin(th), turn_per_step]
    return _from_body(body, first_swing, step_width, timing)

