"""Hash the robot logs of 3 gaits and one pushed walk (``python bench/robot_hash.py OUT.json``): the bit-identity
check of a speed change. SHA-256 (first 16 hex digits) over ``t``, ``zmp_measured``, ``zmp_designed``,
``zmp_generated`` and every numeric array of ``signals`` (sorted by name), with the run's status, for the gaits
forward_0.2, sideways and in_place (4 steps, ``all``) and forward_0.2 pushed with 0.3 m g for 0.1 s at 2.65 s.
Run it with PYTHONPATH at each tree and compare the two files."""

import hashlib
import json
import sys

import numpy as np

from zmpmpc.plants.hrp2.adapter import MODEL_MASS, WalkConfig, walk
from zmpmpc.plants.hrp2.sim import Push
from zmpmpc.studies.gaits import gait


def digest(res) -> tuple[str, str]:
    m = hashlib.sha256()
    for name in ("t", "zmp_measured", "zmp_designed", "zmp_generated"):
        m.update(np.ascontiguousarray(getattr(res, name)).tobytes())
    for k in sorted(res.signals):
        v = res.signals[k]
        if isinstance(v, np.ndarray) and v.dtype != object:
            m.update(k.encode())
            m.update(np.ascontiguousarray(v).tobytes())
    return m.hexdigest()[:16], str(res.status)


def main() -> None:
    out = {}
    for name in ("forward_0.2", "sideways", "in_place"):
        out[name] = digest(walk(gait(name, 4), "all", config=WalkConfig()))
    out["push"] = digest(walk(gait("forward_0.2", 4), "all", config=WalkConfig(),
                              pushes=(Push(0.3 * MODEL_MASS * 9.81, 0.0, 0.1, 2.65),)))
    with open(sys.argv[1], "w", encoding="utf-8") as f:
        json.dump(out, f, indent=1)
    print(out)


if __name__ == "__main__":
    main()
