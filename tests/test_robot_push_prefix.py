"""The robot push table's shared prefixes (zmpmpc.studies.robot_push, SHARE_PREFIX): a pushed rollout run from
a copy of the paused unpushed prefix equals the rollout run from the start, bit for bit, its fallback counts
included, for several magnitudes and directions of one (configuration, phase)."""

import hashlib

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("placo")

from zmpmpc.studies import robot_push  # noqa: E402
from zmpmpc.studies.push_table import Cell, make_adjuster  # noqa: E402


def _digest(r):
    m = hashlib.sha256()
    for a in (r.t, r.zmp_measured, r.zmp_designed, r.zmp_generated, r.com, r.vel, r.capture_point):
        m.update(np.ascontiguousarray(a).tobytes())
    for k in sorted(r.signals):
        v = r.signals[k]
        if isinstance(v, np.ndarray):
            m.update(k.encode())
            m.update(np.ascontiguousarray(v).tobytes())
    cycles = [(c.t, c.strategy) for c in r.cycles]
    return m.hexdigest(), str(r.status), r.reason, cycles, r.plan_final.footsteps.tobytes()


@pytest.mark.parametrize("name", ["all", "qp"])
def test_rollouts_from_the_shared_prefix_equal_fresh_ones(monkeypatch, name):
    runs = {}
    for share in (False, True):
        monkeypatch.setattr(robot_push, "SHARE_PREFIX", share)
        robot_push._PREFIXES.clear()
        out = []
        for direction, bw in (("outward", 0.5), ("outward", 0.25), ("backward", 0.3)):
            adj = make_adjuster(name)
            r = robot_push.survives_on_robot(Cell(direction, 0.5, name, plant="mujoco"), bw, adj)
            out.append((_digest(r), dict(getattr(adj, "fallbacks", {}))))
        runs[share] = out
    assert runs[True] == runs[False]
    assert {d[0][1] for d in runs[True]} == {"ok", "fallen"}  # both outcomes covered
    assert len(robot_push._PREFIXES) == 1  # one prefix served both directions
