"""Bench of the 1 ms layer on the standing MuJoCo HRP-2-class model: ZMP lag, pole placement,
damping of the sway after a push with the stabiliser off / on, estimator error, cost per update.

    .venv/bin/python bench/bench_stabilizer.py [--out docs/stabilizer.json] [--quick]
    .venv/bin/python bench/bench_stabilizer.py --figure docs/img/stabilizer_push.png

Everything runs in one process, side by side (same machine load for every row); the numbers go
to docs/stabilizer.md. Harness: :func:`zmpmpc.plants.hrp2.standing.run_standing` (feet fixed, IK
holding the CoM reference, the stabiliser between the reference and the IK, servo targets into
the sim at 1 ms).
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from zmpmpc.plants.lipm.feedback import feedback_gains
from zmpmpc.plants.hrp2.sim import Hrp2Sim, Push
from zmpmpc.plants.hrp2.ik import WholeBodyIK
from zmpmpc.plants.hrp2.stabilizer import StabilizerConfig
from zmpmpc.plants.hrp2.standing import (damping_ratio, fit_first_order_lag, lift_right_foot, log_decrement,
                                       StandingSetup, run_standing, shift_to_left_foot, sway, zmp_step)

#: hrpsys-base rtc/Stabilizer defaults (eefm_k1..3 before the 0.9 k_ratio): Kajita et al.'s HRP-2 gains.
KAJITA_GAINS = (-1.41429, -0.404082, -0.18)
PUSH = dict(magnitude=50.0, duration=0.1, start=0.2)
#: white sensor noise of the noisy rows: encoders 1e-4 rad, F/T 2 N and 0.2 N m (ours; HRP-2's
#: encoders are finer, a 6-axis F/T of its class is specified at about 1 % of 400 N full scale).
NOISE = (1e-4, 2.0, 0.2)


def lag(sim, ik, size: float = 0.02) -> dict:
    """ZMP lag from steps of the demanded ZMP (gains 0, distribution + ankle damping on)."""
    out = {}
    for axis, name in ((0, "x"), (1, "y")):
        rows = []
        for s in (size, -size):
            cfg = StabilizerConfig(zmp_lag=0.04, gains=(0.0, 0.0, 0.0))
            log = run_standing(0.4, cfg, StandingSetup(reference=zmp_step(axis, s)), sim=sim, ik=ik)
            rows.append(fit_first_order_lag(log.t, log.zmp_true[:, axis], 0.1, s))
        out[name] = {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}
        out[name]["T_p_each"] = [r["T_p"] for r in rows]
    return out


def push_case(sim, ik, cfg, direction: float, seconds: float, feedback_from: str = "estimate",
              noise=None) -> dict:
    axis = 0 if direction == 0.0 else 1
    log = run_standing(seconds, cfg, StandingSetup(pushes=(Push(direction=direction, **PUSH),),
                                                  feedback_from=feedback_from, sensor_noise=noise), sim=sim, ik=ik)
    m = log.t >= PUSH["start"] + PUSH["duration"]
    c, z = log.com_true[m, axis], log.zmp_true[m, axis]
    base = log.com_true[0, axis]
    dev = np.abs(log.com_true[:, axis] - base)
    ipk = int(np.argmax(dev))
    back = np.nonzero(dev[ipk:] < np.exp(-1.0) * dev[ipk])[0]
    return {"return_time_s": float(back[0] * 0.001) if back.size else math.nan,
            "fallen": log.fallen, "com": damping_ratio(c, 0.001), "zmp": damping_ratio(z, 0.001),
            "logdec_com": log_decrement(c, 0.001),
            "com_peak_mm": float(1e3 * np.max(np.abs(log.com_true[:, axis] - base))),
            "com_final_offset_mm": float(1e3 * (log.com_true[-1, axis] - base)),
            "zmp_peak_mm": float(1e3 * np.nanmax(np.abs(log.zmp_true[:, axis] - log.zmp_true[0, axis]))),
            "estimation": log.estimation_error(), "max_rotation_deg": float(np.degrees(np.nanmax(np.abs(
                np.r_[log.rotation_left.ravel(), log.rotation_right.ravel()]))) if cfg is not None else 0.0)}


def filter_tuning(sim) -> dict:
    """Replay one recorded push (servos only, 50 N x 0.1 s forward) through estimators with
    several sigma_acc, with and without sensor noise; beside them the velocity of walk.py's kind,
    the kinematic CoM differentiated and low-passed with 20 ms."""
    from zmpmpc.plants.hrp2.estimator import EstimatorConfig, StateEstimator
    from zmpmpc.plants.hrp2.standing import sole_pose

    sim.reset()
    sim.add_push(Push(direction=0.0, **PUSH))
    rec = []
    for _ in range(2000):
        sim.step()
        imu = sim.imu()
        rec.append((sim.q, imu.quat, imu.gyro, sim.ft("left"), sim.ft("right"), sim.com(), sim.com_velocity()))
    Tl, Tr = sole_pose(sim, "left"), sole_pose(sim, "right")
    sim.reset()
    out = {}
    for sa in (0.3, 1.0, 3.0, 10.0):
        for noisy in (False, True):
            rng = np.random.default_rng(0)
            est = StateEstimator(EstimatorConfig(sigma_acc=sa))
            est.reset(rec[0][0], Tl, Tr, rec[0][1])
            E, vlp, cprev = [], np.zeros(2), None
            for q, qu, g, wl, wr, c, v in rec:
                if noisy:
                    q = q + rng.normal(0, NOISE[0], q.shape)
                    wl = (wl[0] + rng.normal(0, NOISE[1], 3), wl[1] + rng.normal(0, NOISE[2], 3))
                    wr = (wr[0] + rng.normal(0, NOISE[1], 3), wr[1] + rng.normal(0, NOISE[2], 3))
                e = est.update(q_meas=q, imu_quat=qu, gyro=g, wrench_left=wl, wrench_right=wr)
                ck = np.asarray(e.com_kinematic[:2])
                if cprev is not None:
                    vlp += (0.001 / 0.02) * ((ck - cprev) / 0.001 - vlp)
                cprev = ck
                E.append(np.r_[e.com[:2] - c[:2], e.com_velocity[:2] - v[:2], e.dcm - c[:2] - v[:2] / est.omega,
                               vlp - v[:2]])
            E = np.array(E)[200:]
            r = np.sqrt(np.mean(np.sum(E.reshape(len(E), 4, 2) ** 2, axis=2), axis=0))
            key = f"sigma_acc {sa} | {'noise' if noisy else 'exact'}"
            out[key] = {"com": r[0], "vel": r[1], "dcm": r[2], "vel_lowpass_difference": r[3]}
            print(f"filter {key:26s} CoM {1e3 * r[0]:.3f} mm vel {1e3 * r[1]:.2f} mm/s DCM {1e3 * r[2]:.3f} mm"
                  f" | difference quotient + 20 ms low-pass: vel {1e3 * r[3]:.2f} mm/s")
    return out


def figure(path: str, seconds: float = 3.0) -> None:
    """CoM and F/T ZMP after the forward and the lateral push, stabiliser off and on."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sim, ik = Hrp2Sim(), WholeBodyIK()
    fig, ax = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
    for col, (d, dn) in enumerate(((0.0, "forward"), (90.0, "lateral"))):
        axis = 0 if d == 0.0 else 1
        for name, cfg in (("off", None), ("on", StabilizerConfig(zmp_lag=0.037))):
            log = run_standing(seconds, cfg, StandingSetup(pushes=(Push(direction=d, **PUSH),)), sim=sim, ik=ik)
            ax[0, col].plot(log.t, 1e3 * (log.com_true[:, axis] - log.com_true[0, axis]), label=f"stabiliser {name}")
            ax[1, col].plot(log.t, 1e3 * (log.zmp_true[:, axis] - log.zmp_true[0, axis]), label=f"stabiliser {name}")
        ax[0, col].set_title(f"50 N x 0.1 s {dn} push at t = {PUSH['start']} s")
        ax[0, col].set_ylabel(f"CoM {'xy'[axis]} [mm]")
        ax[1, col].set_ylabel(f"F/T ZMP {'xy'[axis]} [mm]")
        ax[1, col].set_xlabel("t [s]")
        for a in ax[:, col]:
            a.grid(True)
            a.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=80)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="write the numbers as JSON here")
    ap.add_argument("--quick", action="store_true", help="shorter runs (smoke test of the bench)")
    ap.add_argument("--figure", default=None, help="only draw the push responses into this PNG")
    args = ap.parse_args()
    if args.figure:
        figure(args.figure)
        return
    seconds = 1.5 if args.quick else 3.0
    sim, ik = Hrp2Sim(), WholeBodyIK()
    t_wall = time.perf_counter()
    res: dict = {}

    # -- 1. ZMP lag and pole placement ------------------------------------------------------------
    res["lag"] = lag(sim, ik)
    Tp = round(res["lag"]["x"]["T_p"], 3)
    omega = math.sqrt(9.81 / 0.81)
    res["T_p_used"] = Tp
    res["gains"] = {"ours (T_p measured, poles -13, -4, -omega, h 0.81)": feedback_gains(omega, Tp, (-13, -4, -omega)),
                    "same poles, Kajita's T_p 0.04, h 0.8": feedback_gains(math.sqrt(9.8 / 0.8), 0.04,
                                                                          (-13, -4, -math.sqrt(9.8 / 0.8))),
                    "published (hrpsys-base eefm_k1..3)": KAJITA_GAINS}
    print("ZMP lag (fit to the first peak):", json.dumps(res["lag"], indent=1))
    for k, g in res["gains"].items():
        print(f"  gains {k}: k1 {g[0]:+.4f} k2 {g[1]:+.4f} k3 {g[2]:+.4f}")

    # -- 2. damping after a 5 N s push ----------------------------------------------------------------
    base = StabilizerConfig(zmp_lag=Tp)
    cases = {"off (IK + servos only)": None,
             "stabiliser (all parts)": base,
             "stabiliser, truth feedback": base,
             "stabiliser, sensor noise": base,
             "stabiliser, no force difference": StabilizerConfig(zmp_lag=Tp, enable_force_difference=False),
             "stabiliser, D = 50": StabilizerConfig(zmp_lag=Tp, ankle_damping=(50.0, 50.0)),
             "stabiliser, T = T_z = 0.5 s": StabilizerConfig(zmp_lag=Tp, ankle_time_constant=0.5,
                                                             force_difference_time_constant=0.5),
             "Kajita's published gains": StabilizerConfig(zmp_lag=Tp, gains=KAJITA_GAINS),
             "ankle damping only (no ZMP feedback)": StabilizerConfig(zmp_lag=Tp, enable_zmp_feedback=False)}
    res["push"] = {}
    for name, cfg in cases.items():
        for d, dn in ((0.0, "forward"), (90.0, "lateral")):
            fb = "truth" if "truth" in name else "estimate"
            r = push_case(sim, ik, cfg, d, seconds, fb, NOISE if "noise" in name else None)
            res["push"][f"{name} | {dn}"] = r
            print(f"{name:40s} {dn:8s} fallen={r['fallen']!s:5s} zeta(com) {r['com']['zeta']:.3f} "
                  f"f {r['com']['frequency']:.2f} Hz least {r['com']['zeta_least']:.3f} "
                  f"@ {r['com']['frequency_least']:.2f} | zeta(zmp) {r['zmp']['zeta']:.3f} "
                  f"least {r['zmp']['zeta_least']:.3f} | logdec {r['logdec_com']['zeta']:.3f}"
                  f" | CoM peak {r['com_peak_mm']:.1f} mm final {r['com_final_offset_mm']:+.1f} mm"
                  f" back to 1/e in {r['return_time_s']:.2f} s"
                  f" ZMP peak {r['zmp_peak_mm']:.1f} mm rot {r['max_rotation_deg']:.2f} deg")

    # -- 2b. single support: CoM onto the left foot (1.5 s), right foot lifted 3 cm at 1.7 s,
    #        30 N x 0.1 s on the chest at 2.5 s -------------------------------------------------------
    res["single_support"] = {}
    for name, cfg in (("off (IK + servos only)", None), ("stabiliser (all parts)", base)):
        for d, dn in ((0.0, "forward"), (90.0, "lateral")):
            axis = 0 if d == 0.0 else 1
            log = run_standing(4.5, cfg, StandingSetup(reference=shift_to_left_foot(1.5), feet=lift_right_foot(1.7),
                                                     pushes=(Push(30.0, d, 0.1, 2.5),)), sim=sim, ik=ik)
            m = log.t >= 2.6
            r = {"fallen": log.fallen, "com": damping_ratio(log.com_true[m, axis], 0.001),
                 "zmp": damping_ratio(log.zmp_true[m, axis], 0.001),
                 "com_ptp_mm": float(1e3 * np.ptp(log.com_true[m, axis])),
                 "zmp_ptp_mm": float(1e3 * np.nanmax(log.zmp_true[m, axis]) - 1e3 * np.nanmin(log.zmp_true[m, axis])),
                 "contact_at_2.4s": log.contact[2400], "fz_right_at_2.4s": float(log.fz_true[2400, 1]),
                 "estimation_single_support": log.estimation_error(log.t >= 2.0)}
            res["single_support"][f"{name} | {dn}"] = r
            e = r["estimation_single_support"]
            print(f"single support {name:24s} {dn:8s} fallen={r['fallen']!s:5s} zeta(com) {r['com']['zeta']:.3f} "
                  f"@ {r['com']['frequency']:.2f} Hz decay {r['com']['decay_rate']:.2f} 1/s | zeta(zmp) "
                  f"{r['zmp']['zeta']:.3f} | CoM ptp {r['com_ptp_mm']:.1f} mm ZMP ptp {r['zmp_ptp_mm']:.1f} mm | "
                  f"contact {r['contact_at_2.4s']} | est CoM {1e3 * e['com']:.3f} mm DCM {1e3 * e['dcm']:.3f} mm")

    # -- 3. estimator error -------------------------------------------------------------------------------
    res["estimator"] = {}
    runs = {"standing (stabiliser on)": dict(cfg=base),
            "standing (stabiliser off)": dict(cfg=None),
            "push 50 N x 0.1 s forward (off)": dict(cfg=None, pushes=(Push(direction=0.0, **PUSH),)),
            "push 50 N x 0.1 s forward (on)": dict(cfg=base, pushes=(Push(direction=0.0, **PUSH),)),
            "push 50 N x 0.1 s lateral (off)": dict(cfg=None, pushes=(Push(direction=90.0, **PUSH),)),
            "sway +-3 cm 0.5 Hz lateral (on)": dict(cfg=base, reference=lambda c0: sway(c0, 0.03, 0.5, axis=1)),
            "sway +-3 cm 0.5 Hz lateral (off)": dict(cfg=None, reference=lambda c0: sway(c0, 0.03, 0.5, axis=1)),
            "push forward (on), sensor noise": dict(cfg=base, pushes=(Push(direction=0.0, **PUSH),), noise=NOISE),
            "sway (on), sensor noise": dict(cfg=base, reference=lambda c0: sway(c0, 0.03, 0.5, axis=1), noise=NOISE)}
    timing = None
    for name, kw in runs.items():
        secs = seconds + (2.0 if "sway" in name and not args.quick else 0.0)
        log = run_standing(secs, kw["cfg"], StandingSetup(
            pushes=kw.get("pushes", ()), reference=kw.get("reference"),
            timing=(name == "sway +-3 cm 0.5 Hz lateral (on)"), sensor_noise=kw.get("noise")), sim=sim, ik=ik)
        e = log.estimation_error()
        e["fallen"] = log.fallen
        e["zmp_vs_truth_rms"] = float(np.sqrt(np.nanmean(np.sum((log.zmp_est - log.zmp_true) ** 2, axis=1))))
        if "sway" in name:
            yerr = log.com_true[:, 1] - log.c_ref[:, 1]
            e["tracking_rms_y"] = float(np.sqrt(np.mean(yerr[log.t > 1.0] ** 2)))
        res["estimator"][name] = e
        print(f"estimator {name:40s} CoM {1e3 * e['com']:.3f} mm  vel {1e3 * e['vel']:.2f} mm/s  "
              f"DCM {1e3 * e['dcm']:.3f} mm"
              f"  (sway std {1e3 * e['sway_std']:.2f} mm; commanded-joint CoM {1e3 * e['commanded']:.2f} mm)"
              f"  ZMP {1e3 * e['zmp_vs_truth_rms']:.3f} mm" + (f"  tracking y {1e3 * e['tracking_rms_y']:.2f} mm"
                                                              if "tracking_rms_y" in e else ""))
        if log.est_time:
            timing = log

    res["filter_tuning"] = filter_tuning(sim)

    # -- 4. cost per update (same run, side by side) ----------------------------------------------------
    def stats(v: list) -> dict:
        a = np.asarray(v) * 1e3
        return {"median_ms": float(np.median(a)), "p10_ms": float(np.percentile(a, 10)),
                "p90_ms": float(np.percentile(a, 90))}

    n = 3000
    t0 = time.perf_counter()
    for _ in range(n):
        sim.step()
    step_ms = (time.perf_counter() - t0) / n * 1e3
    res["cost"] = {"estimator": stats(timing.est_time), "stabilizer": stats(timing.stab_time),
                   "ik": stats(timing.ik_time), "sim_step_ms": step_ms}
    ik_med = res["cost"]["ik"]["median_ms"]
    for k in ("estimator", "stabilizer", "ik"):
        c = res["cost"][k]
        print(f"cost {k:10s} median {c['median_ms']:.4f} ms (p10 {c['p10_ms']:.4f}, p90 {c['p90_ms']:.4f}); "
              f"ratio to the IK {c['median_ms'] / ik_med:.2f}")
    print(f"cost sim step {step_ms:.4f} ms")
    res["wall_s"] = time.perf_counter() - t_wall
    print(f"wall {res['wall_s']:.0f} s")
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            json.dump(res, f, indent=1, default=float)


if __name__ == "__main__":
    main()
