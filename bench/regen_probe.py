"""Probe of the un-reset reference pattern (issue 23, docs/wholebody.md "Regeneration ... session 3").

One walk of a robot experiment (fig11 / fig13 / fig15, optionally a terrain-table layout) or a push
cell, with WalkConfig fields from the command line and an optional perturbation of the initial state
(the robot's base shifted by EPS metres along x, e.g. 1e-9), recording per tick what the 1 ms layer
takes from the regenerated pattern and from the un-reset reference pattern:

    python bench/regen_probe.py fig13 all --set tracking_reference=com --eps 1e-9 --out /tmp/x.npz

prints the status, the fall time, the footstep / duration changes and the gap |c_ref - c_regen|.
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np


def parse_value(s: str):
    for conv in (int, float):
        try:
            return conv(s)
        except ValueError:
            pass
    if s in ("True", "False"):
        return s == "True"
    return s


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("what", help="fig11, fig13, fig15, gait:<name>, or push:<direction>:<phase>:<bw>")
    ap.add_argument("configuration", help="offline, shift, all, qp")
    ap.add_argument("--set", action="append", default=[], help="WalkConfig field=value")
    ap.add_argument("--eps", type=float, default=0.0, help="initial base offset along x [m]")
    ap.add_argument("--layout-seed", type=int, default=None)
    ap.add_argument("--out", default=None, help="npz of the per-tick probe")
    ap.add_argument("--json", default=None, help="append one JSON line with the outcome to this file")
    a = ap.parse_args(argv)
    over = {}
    for kv in a.set:
        k, v = kv.split("=", 1)
        over[k] = parse_value(v)

    from zmpmpc.plants.hrp2 import adapter as A
    from zmpmpc.plants.hrp2.sim import env as E

    if a.eps:
        orig_reset = E.Hrp2Sim.reset

        def reset(self, q=None, base_xy=(0.0, 0.0), foot_heights=None, settle=2.0):
            return orig_reset(self, q, (base_xy[0] + a.eps, base_xy[1]), foot_heights, settle)

        E.Hrp2Sim.reset = reset

    rows: list = []
    orig_apply = A.Hrp2Adapter.apply

    def apply(self, k, ref):
        orig_apply(self, k, ref)
        # the un-reset reference pattern as the sample carries it (None without one)
        rc = ref.reference[0] if ref.reference is not None else (np.nan, np.nan)
        rows.append((ref.t, *ref.com, *rc, *self._c_xy, *self.delta.tolist(), *ref.zmp_generated,
                     *self.d_com.tolist()))

    A.Hrp2Adapter.apply = apply

    from zmpmpc.studies import experiments as X

    if a.what.startswith("fig"):
        exp = X.experiment(a.what)
        plan = exp.plan(False)
        from zmpmpc.plants.hrp2.sim import preset

        if a.layout_seed is not None:
            from zmpmpc.studies import terrain_table as TT

            fam = {"fig11": "sideways", "fig13": "in_place", "fig15": "forward"}[a.what]
            hgt = {"fig11": 14, "fig13": 28, "fig15": 14}[a.what]
            lay = TT.draw_layout(fam, a.layout_seed)
            terrain = lay.terrain(hgt / 1000.0)
            plan = TT._plan(fam, False)
        else:
            terrain = preset(exp.terrain)
        res, _ = X.run_configuration(plan, terrain, a.configuration, walk_config=over)
    elif a.what.startswith("gait:"):
        from zmpmpc.studies.gaits import gait

        plan = gait(a.what[5:])
        res, _ = X.run_configuration(plan, None, a.configuration, walk_config=over)
    else:
        _, d, ph, bw = a.what.split(":")
        from zmpmpc.studies.robot_push import survives_on_robot
        from zmpmpc.studies.push_table import grid, make_adjuster, MUJOCO_TOL
        from zmpmpc.plants.hrp2.adapter import WalkConfig

        cells = [c for c in grid(phases=[float(ph)], adjusters=[a.configuration], tol=MUJOCO_TOL, upper=1.0,
                                 plant="mujoco") if c.direction == d]
        cfg = WalkConfig.of(contact_log_every=0, **over)
        res = survives_on_robot(cells[0], float(bw), make_adjuster(a.configuration), config=cfg)
    pos = sum(1 for r in res.cycles if np.any(np.asarray(r.applied_delta) != 0))
    dur = sum(1 for r in res.cycles if r.extension_samples > 0)
    P = np.array(rows)
    gap = np.hypot(P[:, 3] - P[:, 1], P[:, 4] - P[:, 2]) if len(P) else np.array([np.nan])
    out = {"what": a.what, "conf": a.configuration, "set": over, "eps": a.eps, "layout_seed": a.layout_seed,
           "status": str(res.status), "t_end": round(float(res.t_end), 3), "reason": res.reason,
           "position_changes": pos, "duration_changes": dur,
           "gap_max_mm": round(float(np.nanmax(gap)) * 1e3, 1) if np.any(np.isfinite(gap)) else None}
    print(json.dumps(out))
    if a.json:
        with open(a.json, "a") as f:
            f.write(json.dumps(out) + "\n")
    if a.out:
        sig = res.signals
        np.savez(a.out, probe=P, t=res.t, zmp_measured=res.zmp_measured, zmp_demanded=res.zmp_demanded,
                 zmp_generated=res.zmp_generated, zmp_designed=res.zmp_designed,
                 com_true=sig["com_true"], com_target=sig["com_target"],
                 feet_target=sig["feet_target"], feet_actual=sig["feet_actual"],
                 cycles=np.array([(r.t, r.step, *np.asarray(r.applied_delta), r.extension_samples)
                                  for r in res.cycles]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
