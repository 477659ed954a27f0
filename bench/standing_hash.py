"""Hash the logs of :func:`zmpmpc.plants.hrp2.standing.run_standing` in six set-ups
(``python bench/standing_hash.py OUT.json``): the bit-identity check of a refactor of the standing
harness or of the 1 ms layer it drives. SHA-256 (first 16 hex digits) over every array of the
:class:`~zmpmpc.plants.hrp2.standing.StandingLog` (sorted by name), its contact strings and ``fallen``.
Set-ups: still; a sway with sensor noise; a shift onto the left foot with the right foot lifted; a ZMP
step; a push with the feedback from MuJoCo's truth; the IK alone (no stabiliser) with ``support='left'``.
Run it with PYTHONPATH at each tree and compare the two files."""

import hashlib
import json
import sys
from dataclasses import fields

import numpy as np

from zmpmpc.plants.hrp2.ik import WholeBodyIK
from zmpmpc.plants.hrp2.sim import Hrp2Sim, Push
from zmpmpc.plants.hrp2.stabilizer import StabilizerConfig
from zmpmpc.plants.hrp2.standing import (StandingSetup, lift_right_foot, run_standing, shift_to_left_foot,
                                         sway, zmp_step)


def digest(log) -> str:
    m = hashlib.sha256()
    for f in sorted(fields(log), key=lambda f: f.name):
        if f.name.endswith("_time"):
            continue
        v = getattr(log, f.name)
        m.update(f.name.encode())
        if isinstance(v, np.ndarray):
            m.update(np.ascontiguousarray(v).tobytes())
        else:
            m.update(repr(v).encode())
    return m.hexdigest()[:16]


def main() -> None:
    sim, ik = Hrp2Sim(), WholeBodyIK()
    cfg = StabilizerConfig(zmp_lag=0.037)
    runs = {
        "still": (0.5, cfg, StandingSetup()),
        "sway_noise": (0.8, cfg, StandingSetup(reference=lambda c0: sway(c0, 0.03, 0.5, ramp=0.5),
                                               sensor_noise=(1e-4, 2.0, 0.2), seed=3)),
        "lift": (1.6, cfg, StandingSetup(reference=shift_to_left_foot(1.0), feet=lift_right_foot(1.2))),
        "zmp_step": (0.3, cfg, StandingSetup(reference=zmp_step(0, 0.02, 0.05), warmup=0.2)),
        "push_truth": (0.6, cfg, StandingSetup(pushes=(Push(40.0, 90.0, 0.1, 0.1),), feedback_from="truth")),
        "ik_only_left": (0.3, None, StandingSetup(support="left")),
    }
    out = {name: digest(run_standing(*args, sim=sim, ik=ik)) for name, args in runs.items()}
    with open(sys.argv[1], "w", encoding="utf-8") as f:
        json.dump(out, f, indent=1)
    print(out)


if __name__ == "__main__":
    main()
