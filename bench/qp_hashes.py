"""Hashes of what the QP side computes, for a bitwise before/after check of a refactoring (issue 21).

Run it on two trees and compare the lines (nothing is asserted here):

    PYTHONPATH=<old tree>/src python bench/qp_hashes.py > before.txt
    PYTHONPATH=src python bench/qp_hashes.py > after.txt && diff before.txt after.txt

walks:      36 pushed LIPM walks (the push-table plan, 4 directions) with f3, f4 (linear, enumerated, active set,
            uncached), f5 (gi, quadprog), f6 and the analytic flow: the logs, the final plan, every cycle's strategy
phase:      every PhaseMaps array and the QP of ~300 phase-map cycles (f3/f4, hard and soft) of a pushed f4 walk
active_set: the full f4's structured solver on recorded problems; the general loop on the same problems without
            their structure (row indices, tuple keys, integer codes); the Python rows'-space loop (kernel off)
sparse:     P, q, G, h, A, b, bounds and the CSC index arrays of 24 sparse f3/f4 problems (hard and soft)
Set ZMPMPC_NO_KERNEL=1 to hash the Python paths of the compiled kernels.
"""

from __future__ import annotations

import dataclasses
import hashlib
import warnings

import numpy as np

from zmpmpc.adjusters import get_adjuster
from zmpmpc.adjusters.qp import QPAdjuster
from zmpmpc.formulations.common import mpc_input_from_plan, nominal_state
from zmpmpc.formulations.mpc import MPCFormulation, MPCWeights
from zmpmpc.formulations.mpc_active_set import ActiveSetMPC, codes_of
from zmpmpc.formulations.sparse_mpc import build_sparse_problem
from zmpmpc.footsteps import walk_forward
from zmpmpc.plants.lipm.adapter import run
from zmpmpc.preview import preview_gains
from zmpmpc.qp.problem import Problem
from zmpmpc.studies.scenarios import PushSpec, push_plan

warnings.simplefilter("ignore")


def _update(m, *arrays) -> None:
    for a in arrays:
        if a is None:
            continue
        if hasattr(a, "toarray"):
            m.update(a.indices.tobytes())
            m.update(a.indptr.tobytes())
            a = a.toarray()
        m.update(np.ascontiguousarray(a).tobytes())


def walks() -> None:
    cases = [("qp", dict(formulation="f5")), ("qp", dict(formulation="f5", solver="quadprog")),
             ("qp", dict(formulation="f3")), ("qp", dict(formulation="f4")),
             ("qp", dict(formulation="f4", timing="enumerated", solver="daqp")),
             ("qp", dict(formulation="f4", solver="active_set")),
             ("qp", dict(formulation="f4", cached=False, solver="daqp")), ("qp-2step", {}), ("all", {})]
    for direction, frac in (("forward", 0.8), ("backward", 1.0), ("outward", 0.6), ("inward", 0.5)):
        plan = push_plan()
        spec = PushSpec(step=3, phase=0.4, duration_fraction=0.1, fraction_bw=frac, direction=direction)
        for name, kw in cases:
            kw = dict(kw)
            if name.startswith("qp"):
                kw.setdefault("time_budget_s", 1.0)  # no wall-time fallback: the decisions only
            res = run(plan, get_adjuster(name, **kw), disturbances=[spec.force(plan)])
            m = hashlib.sha256()
            _update(m, res.com, res.vel, res.zmp_generated, res.zmp_designed, res.zmp_demanded, res.capture_point,
                    res.plan_final.footsteps, res.plan_final.durations)
            m.update(repr([(c.t, str(c.strategy)) for c in res.cycles]).encode())
            m.update(repr(res.faults).encode())
            print("walk", direction, name, sorted(kw.items()), res.status, m.hexdigest()[:16])


def contexts() -> list:
    got: list = []

    class Capture(QPAdjuster):
        def adjust(self, ctx):
            if len(got) < 400:
                got.append(dataclasses.replace(ctx, plan=ctx.plan.copy()))
            return super().adjust(ctx)

    plan = push_plan()
    spec = PushSpec(step=3, phase=0.4, duration_fraction=0.1, fraction_bw=0.8, direction="backward")
    run(plan, Capture("f4", time_budget_s=1.0), disturbances=[spec.force(plan)])
    return got


def phase(ctxs: list, la) -> None:
    m = hashlib.sha256()
    n_phase = 0
    for dur in (False, True):
        for soft in (1e4, None):
            f = MPCFormulation(duration=dur, weights=MPCWeights(w_slack=soft), landing_area=la)
            for ctx in ctxs[::3]:
                try:
                    posed = f.build(ctx)
                except ValueError as e:
                    m.update(str(e).encode())
                    continue
                pm = posed.data.meta.get("phase_maps")
                if pm is not None:
                    n_phase += 1
                    for k, v in sorted(vars(pm).items()):
                        if isinstance(v, np.ndarray):
                            m.update(k.encode())
                            _update(m, v)
                pr = posed.problem
                _update(m, pr.P, pr.q, pr.G, pr.h, pr.lb, pr.ub)
    print("phase maps", n_phase, m.hexdigest()[:16])


def active_set(ctxs: list, la) -> None:
    full = MPCFormulation(duration=True, weights=MPCWeights(w_slack=1e4), landing_area=la, n_blocks=160,
                          phase_cache=False)
    red = MPCFormulation(duration=True, weights=MPCWeights(w_slack=1e4), landing_area=la)
    m_s, m_g, m_p = hashlib.sha256(), hashlib.sha256(), hashlib.sha256()
    general: dict = {}
    for i, ctx in enumerate(ctxs[::2]):
        try:
            posed = full.build(ctx)
        except ValueError:
            continue
        pr = posed.problem
        if i % 4 == 0:
            sol = full._solve_active_set(pr)
            m_s.update(sol.solver.encode())
            _update(m_s, sol.x)
        if i % 2 == 0:
            k = 2 * pr.meta["nb"]
            for mode in ("index", "tuple", "code"):
                w = general.setdefault((mode, pr.n), ActiveSetMPC(pr.P[:k, :k], pr.n, kernel=False))
                assert pr.G is not None
                keys = (None if mode == "index" else [("r", 3 * j + 1) for j in range(pr.G.shape[0])]
                        if mode == "tuple" else np.arange(pr.G.shape[0], dtype=np.int64) * 7 + 3)
                res = w.solve(Problem(P=pr.P, q=pr.q, G=pr.G, h=pr.h, lb=pr.lb, ub=pr.ub), keys)
                m_g.update(f"{mode} {res.status} {w._active!r}".encode())
                _update(m_g, res.x, res.z, res.z_box)
    for form in (full, red):
        held: dict = {}
        for ctx in ctxs[::2]:
            try:
                pr = form.build(ctx).problem
            except ValueError:
                continue
            cm = pr.meta.get("P_vv_token")
            if cm is None or pr.meta.get("zmp_rows") is None:
                continue
            nb = cm.Pww.shape[0]
            w = held.get(pr.n)
            if w is None:
                P_vv = np.zeros((2 * nb, 2 * nb))
                P_vv[:nb, :nb] = P_vv[nb:, nb:] = cm.Pww
                w = held[pr.n] = ActiveSetMPC(P_vv, pr.n, block_token=cm, kernel=False)
            res = w.solve(pr, codes_of(pr))
            m_p.update(f"{res.status} {w._active!r} {w.last_iterations}".encode())
            _update(m_p, res.x, res.z, res.z_box)
    print("active set: structured", m_s.hexdigest()[:16], "general", m_g.hexdigest()[:16],
          "python rows' loop", m_p.hexdigest()[:16])


def sparse() -> None:
    g = preview_gains()
    plan = walk_forward(5)
    m = hashlib.sha256()
    for t_off in (0.1, 0.3, 0.5):
        t = plan.step_start_times()[2] + t_off
        for push in ((0.0, 0.0), (0.2, -0.1)):
            inp = mpc_input_from_plan(plan, nominal_state(plan, g, t, push), t, g, 40, stride=3, nu_max=8)
            for dur in (False, True):
                for w in (MPCWeights(), MPCWeights(w_slack=1e3)):
                    pr = build_sparse_problem(inp, g, duration=dur, weights=w)
                    _update(m, pr.P, pr.q, pr.G, pr.h, pr.A, pr.b, pr.lb, pr.ub)
    print("sparse", m.hexdigest()[:16])


def main() -> None:
    walks()
    ctxs = contexts()
    la = QPAdjuster().settings.landing_area
    phase(ctxs, la)
    active_set(ctxs, la)
    sparse()


if __name__ == "__main__":
    main()
