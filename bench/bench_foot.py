"""The foot presets on the MuJoCo HRP-2 (issue 22, section 1): flat gaits and the push-free paper layouts.

For each foot preset (``rigid``, ``stiff``, ``compliant``; ``--contact`` for the contact) and each case,
the configurations ``offline``, ``shift`` and ``all`` (``zmpmpc.studies.experiments.run_configuration``):

- the flat gaits of :mod:`zmpmpc.studies.gaits` (``forward_0.2``, ``sideways``, ``in_place``, 8 steps);
- the experiments ``fig11``, ``fig13``, ``fig15`` over their own terrain presets (no push).

One JSON line per run into ``--out`` (resumable: a rerun skips the keys it holds): walked or fell, the
median measured-vs-generated ZMP error, the largest footstep change, and the estimate's CoM error
against MuJoCo's truth (|c_est - c_true| in the estimator's world frame, median and p95, single and
double support). ``--summary`` prints the Markdown tables of docs/wholebody.md from the file.

    PYTHONPATH=src python bench/bench_foot.py --out docs/foot/foot_presets.jsonl --tag aware
    PYTHONPATH=src python bench/bench_foot.py --out docs/foot/foot_presets.jsonl --summary
    PYTHONPATH=src python bench/bench_foot.py --lag compliant 100:3500 50:3500   # demanded -> F/T ZMP lag
    PYTHONPATH=src python bench/bench_foot.py --estimate compliant --case forward_0.2 [--unaware]
    PYTHONPATH=src python bench/bench_foot.py --tune compliant forward_0.2 0.08:50:3500 0.033:25:800

``--lag FOOT D:DZ ...``: the first-order lag from the demanded to the measured ZMP of the standing robot
(steps of +-2 cm of p_d, feedback gains 0, ankle damping D and force difference D_z as given;
``zmpmpc.plants.hrp2.standing.fit_first_order_lag``, as ``bench/bench_stabilizer.py`` measures the
rigid model's). ``--estimate FOOT``: one ``all`` walk with the estimate's error against MuJoCo's
truth every 1 ms in contact: the CoM in the world frame (leg odometry drifts with the soles' slip),
the CoM relative to the supporting soles (f_z-weighted; what the support-anchored frame hands on),
its height above them, and (bush-aware) the bush deflection. ``--tune FOOT CASE LAG:D:DZ ...``: one
``all`` walk of the gait per stabiliser (``StabilizerConfig(zmp_lag=LAG, ankle_damping=(D, D),
force_difference_damping=DZ)`` given explicitly, so it is used as it is), the bush-aware estimator.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

CASES = ("forward_0.2", "sideways", "in_place", "fig11", "fig13", "fig15")
CONFIGS = ("offline", "shift", "all")
FEET = ("rigid", "stiff", "compliant")


def _key(rec: dict) -> str:
    return "|".join(str(rec[k]) for k in ("tag", "foot", "contact", "case", "config"))


def run_one(case: str, config: str, foot: str, contact: str, sims: dict, aware: bool = True,
            offset: float = 0.0) -> dict:
    from zmpmpc.plants.hrp2.sim import Hrp2Sim, preset
    from zmpmpc.studies.experiments import EXPERIMENTS, run_configuration
    from zmpmpc.studies.gaits import gait

    if case in EXPERIMENTS:
        exp = EXPERIMENTS[case]
        plan, terrain_name = exp.plan(False), exp.terrain
    else:
        plan, terrain_name = gait(case), "flat"
    key = (terrain_name, foot, contact)
    if key not in sims:
        sims[key] = Hrp2Sim(terrain=preset(terrain_name), foot=foot, contact=contact)
        if offset:  # every walk starts offset by this much along x on its terrain (a last-bit perturbation)
            import functools

            sims[key].reset = functools.partial(sims[key].reset, base_xy=(offset, 0.0))
    wc: dict = {} if (foot, contact) == ("rigid", "rigid") else {"foot": foot, "contact": contact}
    if not aware:
        wc["bush_aware"] = False
    t0 = time.perf_counter()
    res, _ = run_configuration(plan, sims[key].terrain, config, sim=sims[key], walk_config=wc or None)
    s = res.summary()
    est, true = res.signals["com_estimated"], res.signals["com_true"][:, :2]
    e = np.linalg.norm(est - true, axis=1)
    ok = np.isfinite(e)
    return {
        "walked": bool(res.survived), "t_end_s": round(float(res.t_end), 3), "reason": res.reason,
        "zmp_err_median_m": s["zmp_error_measured_vs_generated_m"]["median"],
        "zmp_err_p95_m": s["zmp_error_measured_vs_generated_m"]["p95"],
        "max_footstep_change_m": s["max_footstep_change_m"], "total_extension_s": s["total_extension_s"],
        "com_est_err_median_m": float(np.median(e[ok])) if ok.any() else math.nan,
        "com_est_err_p95_m": float(np.percentile(e[ok], 95)) if ok.any() else math.nan,
        "wall_s": round(time.perf_counter() - t0, 1),
    }


def lag(foot: str, specs: list[str]) -> list[dict]:
    from zmpmpc.plants.hrp2.ik import WholeBodyIK
    from zmpmpc.plants.hrp2.sim import Hrp2Sim
    from zmpmpc.plants.hrp2.stabilizer import StabilizerConfig
    from zmpmpc.plants.hrp2.standing import StandingSetup, fit_first_order_lag, run_standing, zmp_step

    ik, sim, out = WholeBodyIK(), Hrp2Sim(foot=foot), []
    for spec in specs:
        D, Dz = (float(v) for v in spec.split(":"))
        rec: dict = {"foot": foot, "ankle_damping": D, "force_difference_damping": Dz}
        for axis, name in ((0, "x"), (1, "y")):
            rows = []
            for size in (0.02, -0.02):
                cfg = StabilizerConfig(zmp_lag=0.04, gains=(0.0, 0.0, 0.0), ankle_damping=(D, D),
                                       force_difference_damping=Dz)
                log = run_standing(0.4, cfg, StandingSetup(reference=zmp_step(axis, size)), sim=sim, ik=ik)
                rows.append(fit_first_order_lag(log.t, log.zmp_true[:, axis], 0.1, size))
            rec[name] = {k: round(float(np.mean([r[k] for r in rows])), 4) for k in ("T_p", "peak", "t_peak")}
        out.append(rec)
        print(json.dumps(rec), flush=True)
    return out


def estimate_error(foot: str, case: str, aware: bool = True) -> dict:
    from zmpmpc.control.closed_loop import closed_loop
    from zmpmpc.control.controller import PatternController
    from zmpmpc.plants.hrp2.adapter import Hrp2Adapter, WalkConfig
    from zmpmpc.studies.gaits import gait
    from zmpmpc.studies.push_table import make_adjuster

    cfg = WalkConfig.of(foot=foot, bush_aware=aware)
    plan = gait(case)
    ctl = PatternController(plan, make_adjuster("all"), cfg.controller)
    ad = Hrp2Adapter(cfg)
    rows: dict[str, list] = {"com_world_mm": [], "com_rel_support_mm": [], "height_rel_support_mm": [],
                             "deflection_z_mm": [], "deflection_rot_mrad": []}

    def tick(k: int, t: float) -> None:
        e = getattr(ad, "est", None)
        if e is None or e.contact == "none":
            return
        sim = ad.sim
        c = sim.com()
        feet = [f for f in ("left", "right") if e.contact in ("both", f)]
        w = np.array([max(e.fz_left if f == "left" else e.fz_right, 1e-3) for f in feet])
        w = w / w.sum()
        pe = sum(wi * np.array(e.sole_position(f)) for wi, f in zip(w, feet))
        pt = sum(wi * sim.foot_pose(f)[0] for wi, f in zip(w, feet))
        rows["com_world_mm"].append(np.linalg.norm(e.com[:2] - c[:2]))
        rows["com_rel_support_mm"].append(np.linalg.norm((e.com[:2] - pe[:2]) - (c[:2] - pt[:2])))
        rows["height_rel_support_mm"].append(abs((e.com[2] - pe[2]) - (c[2] - pt[2])))
        if ad.estimator.models_bush:
            for f in feet:
                d = np.array(ad.estimator.deflection[f]) - sim.bush_deflection(f)
                rows["deflection_z_mm"].append(abs(d[0]))
                rows["deflection_rot_mrad"].append(float(np.max(np.abs(d[1:]))))

    res = closed_loop(ctl, ad, plan.t_end + cfg.settle_time, "mujoco", on_tick=tick)
    out: dict = {"foot": foot, "bush_aware": aware, "case": case, "status": str(res.status),
                 "t_end_s": round(float(res.t_end), 2)}
    for k, v in rows.items():
        if v:
            a = 1e3 * np.array(v)
            out[k] = {"median": round(float(np.median(a)), 2), "p95": round(float(np.percentile(a, 95)), 2)}
    print(json.dumps(out), flush=True)
    return out


def tune(foot: str, case: str, specs: list[str]) -> None:
    from zmpmpc.plants.hrp2.adapter import WalkConfig, walk
    from zmpmpc.plants.hrp2.stabilizer import StabilizerConfig
    from zmpmpc.studies.gaits import gait
    from zmpmpc.studies.push_table import make_adjuster

    for spec in specs:
        lag_s, D, Dz = (float(v) for v in spec.split(":"))
        st = StabilizerConfig(zmp_lag=lag_s, ankle_damping=(D, D), force_difference_damping=Dz)
        r = walk(gait(case), make_adjuster("all"), config=WalkConfig.of(foot=foot, stabilizer=st))
        e = np.linalg.norm(r.zmp_measured - r.zmp_generated, axis=1)
        print(json.dumps({"foot": foot, "case": case, "stabilizer": spec, "walked": bool(r.survived),
                          "t_end_s": round(float(r.t_end), 3), "zmp_err_median_m": float(np.nanmedian(e)),
                          "max_footstep_change_m": r.summary()["max_footstep_change_m"]}), flush=True)


def summary(path: Path) -> str:
    recs = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    lines = []
    for tag in dict.fromkeys(r["tag"] for r in recs):
        for contact in dict.fromkeys(r["contact"] for r in recs if r["tag"] == tag):
            for foot in FEET:
                rows = [r for r in recs if r["tag"] == tag and r["foot"] == foot and r["contact"] == contact]
                if not rows:
                    continue
                lines += [f"**{tag}, foot `{foot}`, contact `{contact}`**", "",
                          "| case | " + " | ".join(CONFIGS) + " |", "|---|" + "---|" * len(CONFIGS)]
                for case in CASES:
                    cells = []
                    for c in CONFIGS:
                        r = next((x for x in rows if x["case"] == case and x["config"] == c), None)
                        if r is None:
                            cells.append("")
                            continue
                        st = "walked" if r["walked"] else f"fell {r['t_end_s']:.1f} s"
                        cells.append(f"{st}; ZMP err {1e3 * r['zmp_err_median_m']:.1f} mm; "
                                     f"step change {r['max_footstep_change_m']:.3f} m; "
                                     f"CoM est err {1e3 * r['com_est_err_median_m']:.1f} mm")
                    lines.append(f"| {case} | " + " | ".join(cells) + " |")
                lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=None, help="JSON-lines file (appended, resumable)")
    ap.add_argument("--lag", nargs="+", default=None, metavar="ARG", help="FOOT D:DZ ...: the ZMP lag")
    ap.add_argument("--estimate", default=None, metavar="FOOT", help="the estimate's error on one walk")
    ap.add_argument("--case", default="forward_0.2", help="gait of --estimate")
    ap.add_argument("--tune", nargs="+", default=None, metavar="ARG", help="FOOT CASE LAG:D:DZ ...")
    ap.add_argument("--offset", type=float, default=0.0, help="start every walk offset by this along x [m]")
    ap.add_argument("--unaware", action="store_true", help="the loop left rigid (WalkConfig.bush_aware=False)")
    ap.add_argument("--tag", default="default", help="label of the loop variant measured")
    ap.add_argument("--feet", default=",".join(FEET))
    ap.add_argument("--contact", default="rigid")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--configs", default=",".join(CONFIGS))
    ap.add_argument("--summary", action="store_true", help="print the tables of --out and exit")
    a = ap.parse_args(argv)
    if a.lag:
        lag(a.lag[0], a.lag[1:])
        return 0
    if a.tune:
        tune(a.tune[0], a.tune[1], a.tune[2:])
        return 0
    if a.estimate:
        estimate_error(a.estimate, a.case, aware=not a.unaware)
        return 0
    if a.out is None:
        ap.error("--out is required")
    if a.summary:
        print(summary(a.out))
        return 0
    a.out.parent.mkdir(parents=True, exist_ok=True)
    done = set()
    if a.out.exists():
        done = {_key(json.loads(line)) for line in a.out.read_text().splitlines() if line.strip()}
    sims: dict = {}
    for foot in a.feet.split(","):
        for case in a.cases.split(","):
            for config in a.configs.split(","):
                rec = {"tag": a.tag, "foot": foot, "contact": a.contact, "case": case, "config": config}
                if _key(rec) in done:
                    continue
                try:
                    rec.update(run_one(case, config, foot, a.contact, sims, aware=not a.unaware, offset=a.offset))
                except Exception as exc:  # noqa: BLE001 - a failing run is recorded, the table goes on
                    rec.update(walked=False, error=f"{type(exc).__name__}: {exc}")
                with a.out.open("a") as f:
                    f.write(json.dumps(rec) + "\n")
                print(json.dumps(rec), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
