"""The LIPM 1 ms layer advanced per 20 ms block (LIPMAdapter.advance_block) against the per-tick path.

The block path runs the same floating-point operations in the same order as apply / step, so every
logged value must be equal bit for bit (np.array_equal, no tolerance), on runs where the block path is
taken for most blocks and where it must decline (saturation, impulses, falls, support changes).
"""

from __future__ import annotations

import numpy as np
import pytest

from zmpmpc.control.closed_loop import closed_loop
from zmpmpc.control.controller import PatternController
from zmpmpc.plants.lipm.adapter import LIPMAdapter, LoopConfig, run
from zmpmpc.plants.lipm.plant import CoMShift, PlantConfig, VelocityChange
from zmpmpc.studies.scenarios import PushSpec, push_plan, sideways_walk, stepping_in_place

LOGS = ("t", "com", "vel", "zmp_designed", "zmp_generated", "zmp_measured", "zmp_demanded", "capture_point")


def _cases():
    plan = push_plan()
    out = []
    for d in ("forward", "outward", "backward", "inward"):
        out.append((f"push-{d}", plan, "all", {"disturbances": [PushSpec(direction=d, fraction_bw=0.6).force(plan)]},
                    {}))
    out.append(("fall-forward", plan, "none", {"disturbances": [PushSpec(fraction_bw=1.2).force(plan)]}, {}))
    out.append(("lag-noise", plan, "all", {
        "plant_config": PlantConfig(zmp_lag=0.04, noise_com=1e-3, noise_vel=1e-3, noise_zmp=2e-3),
        "disturbances": [PushSpec(fraction_bw=0.5).force(plan)], "seed": 3}, {}))
    out.append(("zmp-noise-only", plan, "all", {"plant_config": PlantConfig(noise_zmp=2e-3), "seed": 5}, {}))
    out.append(("sideways", sideways_walk(), "all", {}, {}))
    out.append(("in-place-shift", stepping_in_place(), "all",
                {"disturbances": [CoMShift(t=3.0, delta=(0.03, 0.02)), VelocityChange(t=3.5, delta=(0.05, 0.0))]},
                {}))
    out.append(("offline", plan, "none", {"disturbances": [PushSpec(fraction_bw=0.3).force(plan)]},
                {"regenerate": False}))
    return out


@pytest.mark.parametrize("name,plan,adj,kw,loop_kw", _cases(), ids=[c[0] for c in _cases()])
def test_block_path_logs_equal_the_per_tick_path_bit_for_bit(name, plan, adj, kw, loop_kw):
    ref = run(plan, adj, loop=LoopConfig.of(block_steps=False, **loop_kw), **kw)
    blk = run(plan, adj, loop=LoopConfig.of(block_steps=True, **loop_kw), **kw)
    assert (blk.status, blk.reason, blk.t_end) == (ref.status, ref.reason, ref.t_end)
    for key in LOGS:
        assert np.array_equal(getattr(blk, key), getattr(ref, key), equal_nan=True), key
    assert np.array_equal(blk.signals["saturated"], ref.signals["saturated"])
    assert [(c.t, c.strategy, c.applied_delta.tolist(), c.extension_samples) for c in blk.cycles] == \
        [(c.t, c.strategy, c.applied_delta.tolist(), c.extension_samples) for c in ref.cycles]
    assert np.array_equal(blk.plan_final.footsteps, ref.plan_final.footsteps)
    assert np.array_equal(blk.plan_final.durations, ref.plan_final.durations)


def _counts(plan, adj, **kw):
    cfg = LoopConfig()
    ad = LIPMAdapter(cfg, PlantConfig(), kw.get("disturbances", ()))
    res = closed_loop(PatternController(plan, adj, cfg.controller), ad, plan.t_end + cfg.settle_time, "lipm")
    return res, ad.block_counts


def test_block_path_is_taken_where_the_layer_is_linear():
    """An unpushed walk never saturates: every block but those at support changes is advanced at once
    (a change of support polygon happens twice per step, 0.8 s = 40 blocks)."""
    plan = push_plan()
    res, c = _counts(plan, "all")
    assert res.survived and not res.signals["saturated"].any()
    n_blocks = sum(c.values())
    assert c["saturated"] == 0
    assert c["per tick"] <= 2 * plan.n_steps + 2, c
    assert c["linear"] >= 0.85 * n_blocks, c


def test_saturated_blocks_are_integrated_with_the_projections():
    """A push of 0.9 bw outward without adjustment pins the ZMP on the sole's edge: those blocks take
    the second pass with the projections (their samples are logged saturated), not the per-tick path;
    and the logs equal the per-tick path's (the parametrised test above covers the same case at 1.2 bw)."""
    plan = push_plan()
    dist = [PushSpec(direction="outward", fraction_bw=0.9).force(plan)]
    res, c = _counts(plan, "none", disturbances=dist)
    assert res.signals["saturated"].any()
    assert c["saturated"] >= 1, c
    ref = run(plan, "none", loop=LoopConfig.of(block_steps=False), disturbances=dist)
    assert np.array_equal(res.signals["saturated"], ref.signals["saturated"])
    assert np.array_equal(res.zmp_measured, ref.zmp_measured)
    assert (res.status, res.reason) == (ref.status, ref.reason)
