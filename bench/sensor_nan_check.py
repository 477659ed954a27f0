"""A 20 ms NaN in one sensor, written into MuJoCo's sensordata after each physics step (no adapter hook: it runs
on any tree), during the standing double support of a 2-step forward walk with `all` (t = 0.5-0.52 s):
``python bench/sensor_nan_check.py ft|tq|imu`` (the left F/T force, the left F/T torque, the IMU quaternion).
Prints the run's status and the rows of its logs with a NaN. Run it with PYTHONPATH at each tree
(docs/wholebody.md, Faults: the base fdc69ae crashes on ``tq`` and ends with 'error' on ``imu``)."""

import sys

import mujoco
import numpy as np

import zmpmpc.plants.hrp2.adapter as A
from zmpmpc.plants.hrp2.adapter import WalkConfig, walk
from zmpmpc.studies.gaits import gait

MODE = sys.argv[1] if len(sys.argv) > 1 else "tq"
_start = A.Hrp2Adapter.start
count = [0]


def start(self, setup, n):
    out = _start(self, setup, n)
    sim = self.sim
    fa, ta = sim._ft_adr[sim._foot["left"]]
    qa = sim._imu_adr[0][0]
    sl = {"ft": slice(fa, fa + 3), "tq": slice(ta, ta + 3), "imu": slice(qa, qa + 4)}[MODE]

    def step(m, d):
        mujoco.mj_step(m, d)
        if 0.5 <= self.time < 0.52:
            count[0] += 1
            d.sensordata[sl] = np.nan

    self._mj_step = step  # the adapter's step without pushes
    return out


A.Hrp2Adapter.start = start
try:
    r = walk(gait("forward_0.2", 2), "all", config=WalkConfig())
except Exception as exc:  # noqa: BLE001 - what the check reports
    print(MODE, "samples corrupted", count[0], "CRASH", f"{type(exc).__name__}: {exc}"[:160])
else:
    nan_rows = {k: int(np.isnan(np.asarray(v, float).reshape(len(v), -1)).any(axis=1).sum())
                for k, v in r.signals.items()
                if isinstance(v, np.ndarray) and v.dtype != bool and k != "support_margin"}
    print(MODE, "samples corrupted", count[0], "status", r.status, r.reason[:120], "NaN rows", nan_rows)
