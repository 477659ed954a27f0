"""The QP adjuster: formulation f5 (default), f3 or f4 through the same adjuster interface as
the analytic one, with a fallback to :class:`zmpmpc.adjusters.analytic.AnalyticAdjuster`.

Per cycle (Section IV/VI): outside the single-support window of the analytic flow (0-80 %) or
without a next step in the preview, keep the plan. Otherwise build the formulation from the
:class:`AdjustmentContext` and solve it with ``solver``:

* ``"f5"``: the small adjustment QP (footstep offset, duration extension, the freedom of the
  ZMP inside the permissible area), with alpha(m) and beta(m, nu) of the core; the permissible
  area is soft (exact L1 penalty, ``SOFT_AREA_WEIGHT``), so a push too large to be fully
  corrected still gets the closest correction instead of an infeasible QP.
* ``"f3"`` / ``"f4"``: the MPC with footsteps (and timing, linearised) over ``horizon`` samples,
  move-blocked and with every ``stride``-th sample constrained, soft ZMP constraints.
* ``"f6"``: the next two footsteps and their timing planned jointly on the capture point
  (:mod:`zmpmpc.formulations.f6_two_steps`); the first footstep and the current extension are applied.

Deadband (``deadband``, default on): while p_gen(k_s+1) of the unchanged plan lies inside the
permissible area, the plan is kept without a solve (the first test of Fig. 9). f4's extension is
linearised (``timing="linear"``) or re-solved exactly over a few integer candidates
(``timing="enumerated"``).

The continuous extension nu is rounded up (ceil) to samples, as the linear search of Sec. V-B
does. Fallback: when the solve is not ``found`` (infeasible, failed, inaccurate) or the
wall time of the solve exceeds ``time_budget_s``, the analytic adjuster decides;
``Adjustment.fallback`` carries the typed reason (:class:`zmpmpc.adjusters.fallback.FallbackReason`),
``Adjustment.info`` the detail text (``fallback_detail``) and the solver summary (``qp_solution``).
"""

from __future__ import annotations

import bisect
import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from zmpmpc.adjusters.base import Adjustment, AdjustmentContext, Strategy
from zmpmpc.adjusters.fallback import FallbackReason
from zmpmpc.formulations.base import Formulation, overrides
from zmpmpc.footsteps import single_support_fraction
from zmpmpc.formulations.f4_duration import enumeration_candidates  # noqa: F401 - public here since f4 (b)
from zmpmpc.qp.exceptions import SolveError

FORMULATIONS = ("f5", "f3", "f4", "f6")
#: f4's treatment of the extension: "linear" (f4 (a), the chord of beta inside the QP) or
#: "enumerated" (f4 (a) proposes nu; f3 is then re-solved with the exact extended reference for
#: the candidates ``enumeration_candidates(nu)`` and the least total cost wins, f4 (b)).
TIMINGS = ("linear", "enumerated")


#: Default solver per formulation where "gi" is not installed: quadprog (dual active set, exact) for the
#: small soft f5 and f6 QPs, DAQP for f3/f4 (why: docs/qp.md, "History"). The native backends ("quadprog",
#: "daqp") call the same libraries on the same arrays as the qpsolvers wrappers (same answers,
#: tests/test_qp_registry.py) without qpsolvers' per-call conversions.
DEFAULT_SOLVER = {"f5": "quadprog", "f3": "daqp", "f4": "daqp", "f6": "quadprog"}
#: Preferred default where it is installed (a C compiler): the compiled Goldfarb-Idnani solver "gi"
#: (:mod:`zmpmpc.qp.backends.gi_backend`), exact like quadprog and DAQP (the same decisions on the recorded
#: cycles, tests/test_qp_incremental.py) and cheaper per call on these small QPs (docs/qp.md, "History"); for
#: f3/f4 on a support phase seen before, the build, solve, check and decision are one compiled call.
PREFERRED_SOLVER = {"f5": "gi", "f3": "gi", "f4": "gi"}


def _installed(name: str) -> bool:
    """Whether the solver ``name`` is installed (only its own family is probed, not every backend)."""
    from zmpmpc.qp.backends import family_of

    fam = family_of(name)
    return fam is not None and name in fam.names()


def default_solver(formulation: str) -> str:
    """The default solver of ``formulation``: ``PREFERRED_SOLVER``'s where installed, else ``DEFAULT_SOLVER``'s."""
    pref = PREFERRED_SOLVER.get(formulation)
    if pref is not None and _installed(pref):
        return pref
    return DEFAULT_SOLVER[formulation]

#: the settings of the adjuster name ``"qp-2step"`` (``get_adjuster``): f6, the next two footsteps and
#: their timing on the capture point, without the paper's 0-80 % window (docs/bound.md)
TWO_STEP_SETTINGS: dict[str, Any] = dict(formulation="f6", window=(0.0, 1.0))

#: f5's exact-penalty weight on leaving the permissible area [1/m] (the multipliers seen are < 1):
#: with it f5 is always feasible and answers with the change that gets p' closest to the area.
SOFT_AREA_WEIGHT = 100.0


@dataclass(frozen=True)
class QPSettings:
    """The options of :class:`QPAdjuster`, in one object (checked here: ValueError naming the field).

    Attributes:
        formulation: "f5" (default), "f3", "f4" or "f6".
        solver: any name of :func:`zmpmpc.qp.available_solvers` (checked here: ValueError);
            None: :func:`default_solver` (``"gi"`` for f3/f4/f5 where it compiles, else ``DEFAULT_SOLVER``).
        time_budget_s: wall-time budget of one solve [s], > 0 (default 2 ms, a tenth of the
            20 ms cycle); an overrun falls back.
        horizon, n_blocks, stride: MPC size for f3/f4 (samples, move-blocking blocks, constrained
            sample stride).
        nu_max: largest extension per cycle [samples].
        weights: f5: :class:`zmpmpc.formulations.f5_adjustment.F5Weights`; f3/f4:
            :class:`zmpmpc.formulations.mpc.MPCWeights` (default soft ZMP constraints).
        analytic_settings: settings of the fallback (and the shared window, margin, landing area).
        soft_area: f5 only, when ``weights`` is None: soft permissible area (default) or hard.
        deadband: keep the plan (no solve) while p_gen(k_s+1) of the unchanged plan lies inside
            the permissible area (the sole shrunk by ``analytic_settings.margin``), as the first
            test of Fig. 9 does (default True). Without it the MPC (f3/f4) re-decides the step
            and the timing every window cycle, also on an undisturbed walk.
        delay_following: f4's model of the extension (``InputSettings.delay_following`` of ``mpc_input_from_plan``
            and the enumerated table): True (default) delays every later step by nu, which is
            what the online loop's plan edit (``FootstepPlan.extend_step``) does; False keeps
            t_{n+2} (Eq. 21's assumption, T_{n+1} shrinks).
        timing: f4 only, ``TIMINGS``: "linear" (default) or "enumerated".
        cached: update instead of rebuild (default True): the formulation keeps what does not
            change between cycles and updates the rest (``MPCFormulation.cached``,
            ``F5Formulation.cached``); False rebuilds everything each cycle (the reference path;
            the same decisions, a test compares them on recorded cycles).
        window: (start, end) fractions of the single support in which the QP may change the plan;
            None (default): the controller's ``StepLimits.adjust_window`` (Sec. VI: 0-80 %), else the
            analytic settings'. (0, 1) drops the paper's window: the swing redesign
            (:mod:`zmpmpc.swing`) then limits a late change to what the foot can still reach.
        prepare_plan: let :meth:`prepare` make, before a walk, what its deciding cycles will look up (default True:
            the first deciding cycles of a walk then cost what later ones do; once per plan and process).
            False: the walk builds it at its deciding cycles (less work in total for many short walks on
            different plans, e.g. a soak over random gaits).
        solver_settings: keyword settings passed to every solve (``solve_problem(..., **solver_settings)``;
            with any, the fused build-and-solve path is not used).
    """

    formulation: str = "f5"
    solver: str | None = None
    time_budget_s: float = 2e-3
    horizon: int = 160
    n_blocks: int = 16
    stride: int = 5
    nu_max: int = 40
    weights: Any = None
    analytic_settings: Any = None
    soft_area: bool = True
    deadband: bool = True
    delay_following: bool = True
    timing: str = "linear"
    cached: bool = True
    window: tuple[float, float] | None = None
    prepare_plan: bool = True
    solver_settings: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.formulation not in FORMULATIONS:
            raise ValueError(f"formulation must be one of {FORMULATIONS}, got {self.formulation!r}")
        if not self.time_budget_s > 0:
            raise ValueError(f"time_budget_s must be > 0, got {self.time_budget_s}")
        if self.timing not in TIMINGS:
            raise ValueError(f"timing must be one of {TIMINGS}, got {self.timing!r}")
        norm: dict[str, Any] = dict(time_budget_s=float(self.time_budget_s), horizon=int(self.horizon),
                                    n_blocks=int(self.n_blocks), stride=int(self.stride), nu_max=int(self.nu_max),
                                    soft_area=bool(self.soft_area), deadband=bool(self.deadband),
                                    delay_following=bool(self.delay_following), cached=bool(self.cached),
                                    prepare_plan=bool(self.prepare_plan), solver_settings=dict(self.solver_settings))
        if self.window is not None:
            w = tuple(float(v) for v in self.window)
            if len(w) != 2 or not 0.0 <= w[0] <= w[1] <= 1.0:
                raise ValueError(f"window must be (start, end) with 0 <= start <= end <= 1, got {self.window!r}")
            norm["window"] = w
        for k, v in norm.items():
            object.__setattr__(self, k, v)

    @classmethod
    def of(cls, base: "QPSettings | None" = None, **options: Any) -> "QPSettings":
        """``base`` (default: the defaults) with ``options`` set: the names of the fields set those fields, any
        other name is a solver setting (added to ``solver_settings``), as :class:`QPAdjuster`'s keywords."""
        base = base if base is not None else cls()
        names = {f.name for f in dataclasses.fields(cls)}
        known = {k: v for k, v in options.items() if k in names}
        extra = {k: v for k, v in options.items() if k not in names}
        if extra:
            known["solver_settings"] = {**known.get("solver_settings", base.solver_settings), **extra}
        return dataclasses.replace(base, **known) if known else base


class QPAdjuster:
    """Adjust the plan by solving a QP; fall back to the analytic flow when the QP cannot answer.

    ``QPAdjuster(settings=QPSettings(...))``, or the fields of :class:`QPSettings` as keywords
    (``QPAdjuster("f4", horizon=120)``; ``formulation`` may be the first positional argument), which set
    those fields of ``settings`` (default :class:`QPSettings()`); any other keyword is a solver setting.
    The resolved options are ``config`` (a :class:`QPSettings`) and, for reading, the attributes of the
    same names (``formulation``, ``solver`` resolved to the installed default, ``horizon``, ...).
    """

    name = "qp"

    def __init__(self, formulation: str | None = None, *, settings: QPSettings | None = None,
                 **options: Any) -> None:
        from zmpmpc.qp import resolve_solver

        if formulation is not None:
            options["formulation"] = formulation
        cfg = self.config = QPSettings.of(settings, **options)
        self.formulation = cfg.formulation
        self.solver = resolve_solver(cfg.solver if cfg.solver is not None else default_solver(cfg.formulation))
        self.time_budget_s = cfg.time_budget_s
        self.horizon, self.n_blocks, self.stride, self.nu_max = cfg.horizon, cfg.n_blocks, cfg.stride, cfg.nu_max
        self.weights = cfg.weights
        self.soft_area = cfg.soft_area
        self.deadband = cfg.deadband
        self.delay_following = cfg.delay_following
        self.timing = cfg.timing
        self.cached = cfg.cached
        self.window = cfg.window
        self.prepare_plan = cfg.prepare_plan
        self.solver_settings = cfg.solver_settings
        from zmpmpc.adjusters.analytic import AnalyticAdjuster, AnalyticSettings

        self.settings = cfg.analytic_settings if cfg.analytic_settings is not None else AnalyticSettings()
        self.fallback = AnalyticAdjuster(settings=self.settings)
        self.stats = dict(solves=0, fallbacks=0)
        #: the :class:`zmpmpc.formulations.base.Formulation` that poses and decodes the QP
        self.formulation_impl = self._make_formulation()

    # ------------------------------------------------------------------ helpers
    def _fallback(self, ctx: AdjustmentContext, reason: FallbackReason, detail: str, sol: Any = None) -> Adjustment:
        self.stats["fallbacks"] += 1
        adj = self.fallback.adjust(ctx)
        adj.fallback = reason
        adj.info["fallback_detail"] = detail
        adj.info["qp_formulation"] = self.formulation
        if sol is not None:
            adj.info["qp_solution"] = sol.summary()
        return adj  # strategy: what the analytic flow decided; ``fallback`` says the QP handed over

    def _make_formulation(self) -> Formulation:
        s = self.settings
        if self.formulation == "f5":
            from zmpmpc.formulations import f5_adjustment as f5

            w = self.weights if self.weights is not None else f5.F5Weights(
                w_area=SOFT_AREA_WEIGHT if self.soft_area else None)
            return f5.F5Formulation(weights=w, landing_area=s.landing_area, margin=s.margin, nu_max=self.nu_max,
                                    cached=self.cached)
        if self.formulation == "f6":
            from zmpmpc.formulations import f6_two_steps as f6

            w = self.weights if self.weights is not None else f6.F6Weights()
            return f6.F6Formulation(weights=w, landing_area=s.landing_area, margin=s.margin)
        from zmpmpc.formulations import f3_footsteps as f3, f4_duration as f4
        from zmpmpc.formulations.mpc import MPCWeights

        w = self.weights if self.weights is not None else MPCWeights(w_slack=1e4)
        size = dict(horizon=self.horizon, n_blocks=self.n_blocks, stride=self.stride, nu_max=self.nu_max,
                    margin=s.margin, delay_following=self.delay_following, cached=self.cached)
        if self.formulation == "f3":
            return f3.F3Formulation(w, s.landing_area, **size)
        return f4.F4Formulation(w, s.landing_area, timing=self.timing, **size)

    # ------------------------------------------------------------------ the interface
    def prepare(self, plan: Any, gains: Any, sole: Any, times: Any,
                adjust_window: tuple[float, float] | None = None) -> int:
        """Before a walk: let the formulation make what its deciding cycles on ``plan`` will look up (f3/f4: the
        phase maps, f5: the templates per m; :meth:`zmpmpc.formulations.mpc.MPCFormulation.prepare`), for the
        generation cycles at ``times`` [s] that fall in the adjustment window (this adjuster's ``window``, else
        ``adjust_window``, else the analytic settings'), so that the walk's first deciding cycles cost what later
        ones do. The decisions are the same (the cached data depend on the phase alone). The pattern controller
        calls it at the start of an online run (:meth:`zmpmpc.control.controller.PatternController.start`).
        Returns the number of phases (templates) made."""
        impl = self.formulation_impl
        if not (self.cached and self.prepare_plan and overrides(impl, "prepare")):
            return 0  # nothing to make (f6 has no preparation: the Formulation default)
        s = self.settings
        w0 = (self.window if self.window is not None else
              (adjust_window if adjust_window is not None else (s.window_start, s.window_end)))[0]
        ts = plan.step_start_times().tolist()
        n_steps, standing = plan.n_steps, plan.standing.tolist()
        times = [float(t) for t in times]
        # an extension of nu samples delays the later steps: the keys of the extended plan at a cycle t are the
        # designed plan's at t - nu T, on the cycle grid for even nu and between it for odd nu; f4 decides
        # extensions itself, so its preparation covers every sample of the grid (f5's templates are made for every
        # m instead, and f3 does not extend)
        n_sub = max(1, int(round((times[1] - times[0]) / gains.T))) if (len(times) > 1 and self.formulation == "f4") \
            else 1
        cycles = []
        for t0 in times:
            for j in range(n_sub):
                t = t0 + j * gains.T
                n = min(max(bisect.bisect_right(ts, t + 1e-9) - 1, 0), n_steps - 1)   # plan.step_index(t)
                if n + 1 >= n_steps or standing[n]:
                    continue
                # from the window's start to the end of the single support (a step the walk extends reaches a given
                # time to its end at a smaller phase; the formulation keeps only the cycles its fast path serves)
                phase = single_support_fraction(ts[n], ts[n + 1], plan.T_dl, t)
                if phase is not None and phase >= w0:
                    cycles.append((t, n))
        return int(impl.prepare(plan, gains, sole, cycles))

    def adjust(self, ctx: AdjustmentContext) -> Adjustment:
        """One cycle's decision (see the module docstring)."""
        s = self.settings
        p = np.asarray(ctx.p_gen_next, float)
        phase = ctx.single_support_phase

        def keep(reason: str) -> Adjustment:  # the plan unchanged (built only when the cycle keeps it)
            adj = Adjustment(strategy=Strategy.SHIFT, predicted_p_gen_next=p.copy())
            adj.info["reason"] = reason
            return adj

        if self.window is not None:
            w0, w1 = self.window
        else:
            w0, w1 = ctx.adjust_window if ctx.adjust_window is not None else (s.window_start, s.window_end)
        if phase is None or not (w0 <= phase <= w1):
            return keep("outside the single-support window")
        if ctx.step + 1 >= ctx.plan.n_steps or ctx.m < 1 or ctx.m > ctx.gains.N:
            return keep("no next step within the preview")
        # the analytic flow's test 1 (Fig. 10, grey), the one permissible-area test of the package
        if self.deadband and ctx.sole.contains_world(ctx.plan.footsteps[ctx.step], p, s.margin, tol=0.0):
            return keep("p_gen inside the permissible area (deadband)")
        t0 = time.perf_counter()
        impl = self.formulation_impl
        try:  # build and solve in one compiled call where the formulation has one (f3/f4 with "gi"), else build
            got = impl.build_and_solve(ctx, self.solver) if not self.solver_settings else None
            posed = got[0] if got is not None else impl.build(ctx)
        except ValueError as exc:
            return self._fallback(ctx, FallbackReason.BUILD_ERROR, f"formulation could not be built: {exc}")
        if got is not None:
            sol = got[1]
            t_build = time.perf_counter() - t0 - sol.solve_time_s
        else:
            t_build = time.perf_counter() - t0
            sol = impl.solve(posed, self.solver, **self.solver_settings)  # a formulation may precondition its QP
        self.stats["solves"] += 1
        if not sol.found:
            return self._fallback(ctx, FallbackReason.of_status(sol.status), f"QP {sol.status}", sol)
        if sol.solve_time_s > self.time_budget_s:
            return self._fallback(ctx, FallbackReason.TIME_BUDGET,
                                  f"solve overran the budget ({1e6 * sol.solve_time_s:.0f} us > "
                                  f"{1e6 * self.time_budget_s:.0f} us)", sol)
        try:
            adj = self.formulation_impl.decode(ctx, posed, sol, self.solver)
        except SolveError as exc:  # the further solves of the decision (f4 enumerated) all failed
            return self._fallback(ctx, FallbackReason.ENUMERATION_FAILED, f"enumerated timing: {exc}", sol)
        sol = posed.info.get("solution", sol)
        adj.info.update(qp_formulation=self.formulation, solver=self.solver, status=sol.status,
                        solve_time_s=sol.solve_time_s, build_time_s=t_build,
                        primal_residual=sol.primal_residual)
        return adj
