"""CPU per 1 ms tick of the robot loop with the default un-reset CoM reference (``tracking_reference='com'``, which
runs the preview law a second time every cycle and samples the reference every tick) against the former loop
(``'pattern'``), side by side in one process, alternating the order each round (``python bench/bench_tracking_ab.py
[ROUNDS]``): the push table's gait with `all`, unpushed; the median of each configuration's process CPU time per tick
(set-up and calibration included) and their ratio, as JSON."""

import json
import sys
import time

import numpy as np

from zmpmpc.plants.hrp2.adapter import WalkConfig, walk
from zmpmpc.studies.robot_push import robot_push_plan


def main(rounds: int = 6) -> dict:
    plan = robot_push_plan()
    cfgs = {"com": WalkConfig.of(contact_log_every=0),
            "pattern": WalkConfig.of(contact_log_every=0, tracking_reference="pattern")}
    cpu: dict[str, list[float]] = {k: [] for k in cfgs}
    for r in range(rounds):
        order = list(cfgs.items()) if r % 2 == 0 else list(reversed(list(cfgs.items())))
        for name, cfg in order:
            t0 = time.process_time()
            res = walk(plan, "all", config=cfg)
            cpu[name].append((time.process_time() - t0) / res.t.size * 1e3)
    out: dict = {f"cpu_ms_per_tick_{k}": round(float(np.median(v)), 4) for k, v in cpu.items()}
    out["ratio_com_over_pattern"] = round(out["cpu_ms_per_tick_com"] / out["cpu_ms_per_tick_pattern"], 3)
    out["rounds"] = rounds
    return out


if __name__ == "__main__":
    print(json.dumps(main(int(sys.argv[1]) if len(sys.argv) > 1 else 6)))
