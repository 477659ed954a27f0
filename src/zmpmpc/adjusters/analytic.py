"""The analytic adjuster: the decision flow of Section VI (Figs. 9 and 10).

Every generation cycle, with p_gen = p^gen((k_s + 1) T) generated from the estimated actual
state and the current plan (which already contains earlier changes):

0. Changes of the step position and duration are considered only while the generation starts
   between ``window_start`` and ``window_end`` (paper: 0 % and 80 %) of the single leg support
   phase; "A 20 % margin is arranged for designing smooth free leg trajectories".
1. p_gen is transformed to the stance foot frame. If it lies inside the sole rectangle shrunk by
   ``margin`` (paper: 0.03 m; the grey *permissible region* of Fig. 10), it is adopted:
   strategy (a), the shift of the ZMP inside the sole that preview control already made.
2. If it lies beyond the line l_o (the edge of the permissible region on the side *opposite* the
   next step, in the local y axis; e.g. p^o in Fig. 10), the current step is extended (strategy c):
   beta = p^l_{y,e} / Delta y^l_f with p^l_{y,e} the local-y move that brings p_gen back onto l_o
   and Delta y^l_f the local-y jump of the designed reference ZMP at the step change; nu follows by
   the linear search of Sec. V-B (:func:`zmpmpc.sensitivity.extension_for`); nu >= 0 always.
3. Otherwise the next footstep moves (strategy b): p^g_e = p'' - p' (the vector from p_gen to the
   nearest point of the permissible region, world frame) and, Eq. (26),
   delta x_f^{n+1} = p^g_e / alpha(m) in both axes, clipped into the landing area of Fig. 10
   (right): a rectangle relative to the stance foot given by kinematic limits, whose inner
   lateral edge is the neutral position (the swing foot never steps inside it).

Every parameter is a named field of :class:`AnalyticSettings` with the paper's value as default;
strategies (b) and (c) can each be switched off (strategy (a) is the regeneration from the
actual state itself; switching it off is the loop's ``offline`` mode).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from zmpmpc._validate import nonnegative, positive
from zmpmpc.adjusters.base import Adjustment, AdjustmentContext, Strategy
from zmpmpc.geometry import Pose2
from zmpmpc.landing import LandingArea
from zmpmpc.sensitivity import alpha, beta, extension_for, footstep_change


@dataclass(frozen=True)
class AnalyticSettings:
    """Settings of the Section VI decision flow; defaults are the paper's values.

    Attributes:
        margin: the permissible ZMP region is the sole rectangle shrunk by this [m] (paper 0.03).
        window_start, window_end: fractions of the single-support phase between which the
            generation may change step position / duration (paper 0.0 and 0.8).
        landing_area: permissible landing area of the next footstep (Fig. 10, right), used when the
            context carries none (the controller passes its step limits' landing area).
        enable_duration: strategy (c), extending the current step (beyond l_o).
        enable_position: strategy (b), moving the next footstep.
        max_extension: cap on one cycle's extension [s], None = the paper's nu <= N - m.
        use_dual_support_alpha: use Eq. (18) with the plan's T_dl instead of Eq. (19) (the paper
            uses Eq. 19, i.e. T_dl = 0, for any T_dl).
    """

    margin: float = 0.03
    window_start: float = 0.0
    window_end: float = 0.8
    landing_area: LandingArea = field(default_factory=LandingArea)
    enable_duration: bool = True
    enable_position: bool = True
    max_extension: float | None = None
    use_dual_support_alpha: bool = False

    def __post_init__(self) -> None:
        nonnegative("margin", self.margin)
        if not (0.0 <= self.window_start <= self.window_end <= 1.0):
            raise ValueError(
                "window_start and window_end must satisfy 0 <= window_start <= window_end <= 1, "
                f"got {self.window_start}, {self.window_end}"
            )
        if not isinstance(self.landing_area, LandingArea):
            raise ValueError(f"landing_area must be a LandingArea, got {self.landing_area!r}")
        if self.max_extension is not None:
            positive("max_extension", self.max_extension)


class AnalyticAdjuster:
    """Section VI decision flow (module docstring). ``name`` reports the enabled strategies."""

    def __init__(self, settings: AnalyticSettings | None = None, name: str | None = None, **overrides) -> None:
        s = settings if settings is not None else AnalyticSettings()
        if overrides:
            try:
                s = replace(s, **overrides)
            except TypeError as exc:
                raise ValueError(f"unknown analytic adjuster setting: {exc}") from None
        self.settings = s
        if name is None:
            parts = ["shift"] + (["duration"] if s.enable_duration else []) + (
                ["position"] if s.enable_position else []
            )
            name = "all" if len(parts) == 3 else "+".join(parts)
        self.name = name
        self._alpha_cache: dict[tuple[int, int, float], np.ndarray] = {}

    # alpha(m) of the core, tabulated once per gains object (the common path stays cheap)
    def _alpha(self, ctx: AdjustmentContext, m: int) -> float:
        T_dl = ctx.plan.T_dl if self.settings.use_dual_support_alpha else 0.0
        key = (id(ctx.gains), ctx.gains.N, T_dl)
        tab = self._alpha_cache.get(key)
        if tab is None:
            tab = np.array([alpha(ctx.gains, j, T_dl) for j in range(1, ctx.gains.N + 1)])
            self._alpha_cache[key] = tab
        return float(tab[m - 1])

    def adjust(self, ctx: AdjustmentContext) -> Adjustment:
        s = self.settings
        p = np.asarray(ctx.p_gen_next, dtype=float)
        keep = Adjustment(strategy=Strategy.SHIFT, predicted_p_gen_next=p.copy())
        phase = ctx.single_support_phase
        n = ctx.step
        plan = ctx.plan
        w0, w1 = ctx.adjust_window if ctx.adjust_window is not None else (s.window_start, s.window_end)
        if phase is None or not (w0 <= phase <= w1):
            keep.info["reason"] = "outside the single-support window"
            return keep
        if n + 1 >= plan.n_steps or ctx.m < 1 or ctx.m > ctx.gains.N:
            keep.info["reason"] = "no next step within the preview"
            return keep
        if ctx.sole.contains_world(plan.footsteps[n], p, s.margin, tol=0.0):
            return keep  # (1) inside the permissible region: adopt p_gen (most cycles end here)
        stance = Pose2.of(plan.footsteps[n])
        p_local = stance.to_local(p)
        yl = float(p_local[1])
        a_half, b_half = ctx.sole.half_extents(s.margin)
        next_xy = plan.footsteps[n + 1, :2]
        side_next = 1.0 if plan.sides[n + 1] == "left" else -1.0  # next step's side in local y
        # designed ZMP jump at the step change, Eq. (22), world and stance-local y
        ts = plan.step_start_times()
        half = plan.T_dl / 2.0
        z_from = plan.zmp_anchor(n, np.array([ts[n + 1] - half - ts[n]]))[0]
        z_to = plan.zmp_anchor(n + 1, np.array([half]))[0]
        jump = z_to - z_from
        dyf_l = float(stance.vector_to_local(jump)[1])
        beyond_lo = side_next * yl < -b_half  # (2) opposite the next step, past l_o
        if beyond_lo and s.enable_duration and abs(dyf_l) > 1e-6:
            y_line = -side_next * b_half
            p_ye = y_line - yl
            b_des = p_ye / dyf_l
            nu = extension_for(ctx.gains, ctx.m, b_des)
            if s.max_extension is not None:
                nu = min(nu, int(math.floor(s.max_extension / ctx.gains.T + 1e-9)))
            if nu <= 0:
                keep.info["reason"] = "beyond l_o but no extension helps"
                return keep
            b = float(beta(ctx.gains, ctx.m, nu, plan.T_dl if s.use_dual_support_alpha else 0.0))
            return Adjustment(
                extension_samples=int(nu),
                strategy=Strategy.DURATION,
                predicted_p_gen_next=p + b * jump,
                info={"beta_desired": b_des, "beta": b, "p_ye_local": p_ye, "dyf_local": dyf_l},
            )
        if not s.enable_position:
            keep.info["reason"] = "outside the permissible region; position strategy disabled"
            return keep
        # (3) move the next footstep: p_e^g = p'' - p', Eq. (26)
        pe_g = stance.vector_to_world(ctx.sole.clamp(p_local, s.margin) - p_local)
        a = self._alpha(ctx, ctx.m)
        if s.use_dual_support_alpha:
            dxf = pe_g / a
        else:
            dxf = np.asarray(footstep_change(ctx.gains, ctx.m, pe_g), dtype=float)
        area = ctx.landing_area if ctx.landing_area is not None else s.landing_area
        target = area.clip(plan.footsteps[n], next_xy + dxf, plan.sides[n + 1])
        applied = target - next_xy
        if not np.any(np.abs(applied) > 1e-9):
            keep.info["reason"] = "landing area allows no change in the needed direction"
            keep.info["requested_delta"] = dxf
            return keep
        return Adjustment(
            delta_next_step=applied,
            strategy=Strategy.POSITION,
            predicted_p_gen_next=p + a * applied,
            info={"p_e_g": pe_g, "alpha": a, "requested_delta": dxf, "clipped": bool(np.any(applied != dxf))},
        )
