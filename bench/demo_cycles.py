"""The demo walk's deciding cycles beside an unpushed walk of the same plan (docs/wholebody.md,
"Why the demo sidesteps"): every cycle that changed the plan, and the CoM, generated / demanded /
measured ZMP around the push. Run: ``MUJOCO_GL=egl python bench/demo_cycles.py``."""

import numpy as np

from zmpmpc.plants.hrp2.adapter import WalkConfig, walk
from zmpmpc.plants.hrp2.sim import Hrp2Sim, preset
from zmpmpc.studies.demo import DemoScenario, demo_plan
from zmpmpc.studies.push_table import make_adjuster
from zmpmpc.studies.robot_push import robot_push
from zmpmpc.studies.scenarios import PushSpec


def main() -> None:
    sc = DemoScenario()
    plan = demo_plan(sc)
    spec = PushSpec(step=sc.push_step, phase=sc.push_phase, fraction_bw=sc.push_bw, direction=sc.push_direction)
    push = robot_push(spec, plan)
    print("scenario", sc, "\npush", push)
    res = walk(plan, make_adjuster("all"), config=WalkConfig(), pushes=[push],
               sim=Hrp2Sim(terrain=preset(sc.terrain)))
    res0 = walk(plan, make_adjuster("all"), config=WalkConfig(), sim=Hrp2Sim(terrain=preset(sc.terrain)))
    print("pushed:", res.status, "unpushed:", res0.status,
          "unpushed plan changes:", [c.t for c in res0.cycles if c.strategy.name not in ("NONE", "SHIFT")])
    for c in res.cycles:
        changed = np.any(np.abs(c.applied_delta) > 1e-9) or c.extension_samples
        if changed or c.strategy.name not in ("NONE", "SHIFT"):
            phase = c.phase if c.phase is None else round(c.phase, 2)
            print(f"t={c.t:.2f} step={c.step} m={c.m} phase={phase} "
                  f"p_gen_next={np.round(c.p_gen_next, 4)} {c.strategy.name} "
                  f"requested={np.round(c.requested_delta, 4)} "
                  f"applied={np.round(c.applied_delta, 4)} nu={c.extension_samples}")
    for n in (3, 4, 5):
        print("stance", n, np.round(res.plan_initial.stance_pose(n), 3),
              "final", np.round(res.plan_final.stance_pose(n), 3))
    for t in np.arange(3.20, 3.62, 0.04):
        i, i0 = np.searchsorted(res.t, t), np.searchsorted(res0.t, t)
        print(f"t={t:.2f} single={res.signals['single_support'][i]} measured={np.round(res.zmp_measured[i], 3)} "
              f"demanded={np.round(res.zmp_demanded[i], 3)} generated={np.round(res.zmp_generated[i], 3)} "
              f"designed={np.round(res.zmp_designed[i], 3)} com={np.round(res.com[i], 3)} vy={res.vel[i][1]:+.3f} | "
              f"unpushed measured={np.round(res0.zmp_measured[i0], 3)} com={np.round(res0.com[i0], 3)} "
              f"vy={res0.vel[i0][1]:+.3f}")


if __name__ == "__main__":
    main()
