"""Physics steps per second and real-time factor of the bare HRP-2-class simulation.

    python bench/bench_sim.py [--seconds 10] [--repeat 3] [--out bench_sim.json]

Cases: ``passive`` (free fall of the model with the actuators off: gravity, contacts once it
lands; measures the bare integrator), ``servo`` (half-sitting, 30 position servos holding the
pose, 8 sole contacts), ``servo+zmp`` (the same, reading both F/T ZMPs every step), and the
raw ``mj_step`` loop without the Python wrapper. The real-time factor is simulated / wall time
at the 1 ms step.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402

from zmpmpc.plants.hrp2.sim import Hrp2Sim, measured_zmp  # noqa: E402


def _time(fn, n: int) -> float:
    t0 = time.perf_counter()
    fn(n)
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per case")
    ap.add_argument("--repeat", type=int, default=3, help="best of N")
    ap.add_argument("--out", default=None, help="write the results as JSON here")
    args = ap.parse_args()
    sim = Hrp2Sim()
    n = int(round(args.seconds / sim.dt))
    m, d = sim.model, sim.data

    def raw(k: int) -> None:
        for _ in range(k):
            mujoco.mj_step(m, d)

    def wrapped(k: int) -> None:
        sim.step(k)

    def with_zmp(k: int) -> None:
        for _ in range(k):
            sim.step()
            measured_zmp(sim)

    def passive(k: int) -> None:  # position servo: f = kp u - kp q - kv dq -> all zero
        m.actuator_gainprm[:, 0] = 0.0
        m.actuator_biasprm[:, 1:3] = 0.0
        raw(k)

    cases = {"servo (raw mj_step)": raw, "servo (Hrp2Sim.step)": wrapped, "servo + F/T ZMP every step": with_zmp}
    rows = []
    for name, fn in cases.items():
        best = min(_time(fn, n) for _ in [sim.reset() for _ in range(args.repeat)])
        rows.append({"case": name, "steps": n, "wall_s": best, "steps_per_s": n / best,
                     "real_time_factor": args.seconds / best, "fallen": sim.fallen()})
    # passive last: it zeroes the servo gains of this model instance
    gain, bias = m.actuator_gainprm.copy(), m.actuator_biasprm.copy()
    best = min(_time(passive, n) for _ in [sim.reset() for _ in range(args.repeat)])
    m.actuator_gainprm[:], m.actuator_biasprm[:] = gain, bias
    rows.append({"case": "passive (servos off, collapses)", "steps": n, "wall_s": best,
                 "steps_per_s": n / best, "real_time_factor": args.seconds / best, "fallen": True})

    print(f"MuJoCo {mujoco.__version__}, dt = {sim.dt*1e3:.1f} ms, nq = {m.nq}, nu = {m.nu}, "
          f"{platform.processor() or platform.machine()}, {os.cpu_count()} cpus")
    print(f"{'case':34s} {'steps/s':>10s} {'RTF':>7s} {'wall s':>8s}")
    for r in rows:
        print(f"{r['case']:34s} {r['steps_per_s']:10.0f} {r['real_time_factor']:7.1f} {r['wall_s']:8.3f}")
    if args.out:
        info = {"mujoco": mujoco.__version__, "dt": sim.dt, "seconds": args.seconds,
                "repeat": args.repeat, "machine": platform.machine(), "cpus": os.cpu_count(),
                "python": platform.python_version(), "rows": rows}
        with open(args.out, "w") as f:
            json.dump(info, f, indent=2)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
