"""Cost of one PlaCo IK solve, of one 20 ms generation cycle, and the real-time factor of the
whole closed loop on the MuJoCo HRP-2 (physics, estimator, stabiliser and IK at 1 ms; generation and
adjuster every 20 ms; logging), with the split per component per 1 ms tick, beside the bare MuJoCo
step measured in the same run.  ``python bench/bench_wholebody.py [--out FILE.json]``

Rows: ``closed_loop`` (the default: regeneration from the measured state, stabiliser),
``closed_loop_light`` (the same without the contact-polygon log, as the push tables run it),
``commanded`` (the former loop: regeneration from the commanded state, ZMP feedback on the CoM) and
``offline``.

``floor``: what the 1 ms layer cannot go below with MuJoCo and PlaCo at 1 ms, from the
``closed_loop_light`` walk: MuJoCo's own stage timers of ``mj_step`` inside the walk (contacts,
constraint solve; ``data.timer``) and the PlaCo solve
alone (``update_kinematics`` + ``solve``, no Python task updates) on the same moving targets;
``ceiling_x`` = 1 ms / (mj_step in the walk + PlaCo solve), the real-time factor with everything
else free.

``cpu_ms_per_tick`` (every walk row): the process's CPU time per tick (``time.process_time``), less
disturbed than the wall time when other processes share the cores.

``--base DIR [--rounds N]``: the ``closed_loop`` row side by side with another checkout (``DIR/src``,
e.g. ``git archive <commit> | tar -x -C DIR``): both run as subprocesses of this script (``--row``),
alternately, N rounds each; the medians and their ratio base / this go under ``side_by_side``."""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

from zmpmpc.plants.hrp2.ik import WholeBodyIK, foot_transform
from zmpmpc.plants.hrp2.adapter import WalkConfig, walk, walk_plan


def _mujoco_stages(sim) -> dict:
    """Mean cost [ms] of mj_step and its stages over the steps of a finished walk (MuJoCo's timers)."""
    import mujoco

    d = sim.data
    out = {}
    for key, tid in (("mj_step_ms", mujoco.mjtTimer.mjTIMER_STEP), ("position_ms", mujoco.mjtTimer.mjTIMER_POSITION),
                     ("collision_ms", mujoco.mjtTimer.mjTIMER_POS_COLLISION),
                     ("constraint_ms", mujoco.mjtTimer.mjTIMER_CONSTRAINT),
                     ("velocity_ms", mujoco.mjtTimer.mjTIMER_VELOCITY),
                     ("advance_ms", mujoco.mjtTimer.mjTIMER_ADVANCE)):
        tm = d.timer[int(tid)]
        out[key] = tm.duration / max(1, tm.number) * 1e3
    return out


ROWS = ("closed_loop", "closed_loop_light", "commanded", "offline")


def _row_config(name: str):
    return {"closed_loop": (WalkConfig(), "all"), "closed_loop_light": (WalkConfig.of(contact_log_every=0), "all"),
            "commanded": (WalkConfig.of(estimator="commanded", stabilizer=None), "all"),
            "offline": (WalkConfig.of(regenerate=False), "none")}[name]


def _walk_row(name: str, sim_w) -> tuple[dict, object]:
    """One walk of row ``name`` on ``sim_w``: its numbers and the result."""
    cfg, adj = _row_config(name)
    c0 = time.process_time()
    r = walk(walk_plan(), adj, config=cfg, sim=sim_w)
    cpu = time.process_time() - c0
    ticks = max(1, r.t.size)
    split = {k: v / ticks * 1e3 for k, v in r.timings.items()}
    split["generation"] = float(np.sum(r.cycle_times)) / ticks * 1e3
    split["rest"] = r.wall_time / ticks * 1e3 - sum(split.values())
    return {"status": str(r.status), "sim_time_s": r.sim_time, "wall_time_s": r.wall_time,
            "real_time_factor": r.sim_time / r.wall_time, "wall_ms_per_tick": r.wall_time / ticks * 1e3,
            "cpu_ms_per_tick": cpu / ticks * 1e3,
            "cycle_ms_median": float(np.median(r.cycle_times) * 1e3) if r.cycle_times.size else None,
            "ms_per_tick": split}, r


def _side_by_side(base: str, rounds: int) -> dict:
    """The closed_loop row of ``base``/src and of this tree, alternately, as subprocesses of this script."""
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src")
    runs: dict[str, list] = {"base": [], "this": []}
    for _ in range(rounds):
        for tag, src in (("base", os.path.join(base, "src")), ("this", here)):
            env = dict(os.environ, PYTHONPATH=os.path.abspath(src))
            out = subprocess.run([sys.executable, os.path.abspath(__file__), "--row", "closed_loop"], env=env,
                                 capture_output=True, text=True, check=True)
            runs[tag].append(json.loads(out.stdout.strip().splitlines()[-1]))
    res: dict = {"base": os.path.abspath(base), "rounds": rounds}
    for key in ("wall_ms_per_tick", "cpu_ms_per_tick"):
        med = {tag: statistics.median(r[key] for r in rows) for tag, rows in runs.items()}
        res[key] = med
        res[f"{key}_ratio_base_over_this"] = med["base"] / med["this"]
    res["real_time_factor"] = {tag: statistics.median(r["real_time_factor"] for r in rows)
                               for tag, rows in runs.items()}
    res["load_average"] = os.getloadavg()
    return res


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=None)
    ap.add_argument("--row", choices=ROWS, default=None, help="only this walk row (one warm-up walk first), as JSON")
    ap.add_argument("--base", default=None, help="a checkout whose closed_loop row runs side by side with this one")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    if args.row is not None:
        from zmpmpc.plants.hrp2.sim import Hrp2Sim

        sim_w = Hrp2Sim()
        walk(walk_plan(n_steps=1), _row_config(args.row)[1], config=_row_config(args.row)[0], sim=sim_w)  # warm-up
        print(json.dumps(_walk_row(args.row, sim_w)[0]))
        return
    ik = WholeBodyIK()
    Tr = foot_transform(np.array([0.0, -0.095, 0.0]))
    n = 2000
    t0 = time.perf_counter()
    for i in range(n):  # a moving target, 1 iteration each (the walk's use)
        s = i / n
        ik.solve(np.array([0.02 * s, 0.05 * s, 0.81]), foot_transform(np.array([0.1 * s, 0.095, 0.03 * s])), Tr)
    ik_ms = (time.perf_counter() - t0) / n * 1e3
    from zmpmpc.plants.hrp2.sim import Hrp2Sim

    sim = Hrp2Sim()
    t0 = time.perf_counter()
    for _ in range(2000):
        sim.step()
    out = {"ik_solve_ms": ik_ms, "mj_step_ms": (time.perf_counter() - t0) / 2000 * 1e3}
    floor: dict = {}
    for name in ROWS:
        sim_w = Hrp2Sim()
        out[name], _ = _walk_row(name, sim_w)
        if name == "closed_loop_light":
            floor = _mujoco_stages(sim_w)
    solve_s = 0.0
    for i in range(n):  # the PlaCo solve alone (the targets set outside the timing) on the same targets
        s = i / n
        ik.solve(np.array([0.02 * s, 0.05 * s, 0.81]), foot_transform(np.array([0.1 * s, 0.095, 0.03 * s])), Tr,
                 iterations=0)
        t1 = time.perf_counter()
        ik.robot.update_kinematics()
        ik.solver.solve(True)
        solve_s += time.perf_counter() - t1
    floor["placo_solve_ms"] = solve_s / n * 1e3
    floor["ceiling_x"] = 1.0 / (floor["mj_step_ms"] + floor["placo_solve_ms"])
    out["floor"] = floor
    if args.base is not None:
        out["side_by_side"] = _side_by_side(args.base, args.rounds)
    print(json.dumps(out, indent=2))
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
