"""The compiled kernel of the LIPM 1 ms block (plants/lipm/_block_kernel.py) against the Python block path.

The kernel runs the operations of LIPMAdapter.advance_block in their order in C (no fused
multiply-add), so every log must be equal bit for bit (np.array_equal, no tolerance) to the Python
form (``LoopConfig.of(compiled=False)``), which tests/test_block_loop.py compares with the per-tick
path. The cases cover linear blocks, saturated blocks (the projections), falls (the kernel declines
and the per-tick path detects them), a ZMP lag with its feedforward, offline tracking, sideways and
in-place plans with impulses.
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from zmpmpc.plants.lipm import _block_kernel as _lipm_kernel
from zmpmpc.control.closed_loop import closed_loop
from zmpmpc.control.controller import PatternController
from zmpmpc.plants.lipm.adapter import LIPMAdapter, LoopConfig, run
from zmpmpc.plants.lipm.plant import CoMShift, PlantConfig, VelocityChange
from zmpmpc.studies.scenarios import PushSpec, push_plan, sideways_walk, stepping_in_place

LOGS = ("t", "com", "vel", "zmp_designed", "zmp_generated", "zmp_measured", "zmp_demanded", "capture_point")
HAVE_CC = shutil.which("cc") is not None or shutil.which("gcc") is not None


def test_the_kernel_builds_where_a_c_compiler_exists():
    if not HAVE_CC:
        pytest.skip("no C compiler: the Python form runs (nothing to compare)")
    assert _lipm_kernel.load() is not None


def _cases():
    plan = push_plan()
    out = [(f"push-{d}-{f}", plan, a, {"disturbances": [PushSpec(direction=d, fraction_bw=f, phase=ph).force(plan)]},
            {}) for d, f, a, ph in (("forward", 0.6, "all", 0.5), ("outward", 0.55, "all", 0.2),
                                    ("backward", 0.9, "shift+position", 0.5), ("inward", 0.7, "all", 0.8),
                                    ("outward", 0.9, "none", 0.5), ("forward", 1.2, "none", 0.5))]
    out.append(("lag", plan, "all", {"plant_config": PlantConfig(zmp_lag=0.04),
                                     "disturbances": [PushSpec(fraction_bw=0.4).force(plan)]}, {}))
    out.append(("offline", plan, "none", {"disturbances": [PushSpec(fraction_bw=0.3).force(plan)]},
                {"regenerate": False}))
    out.append(("sideways", sideways_walk(), "all", {}, {}))
    out.append(("in-place-impulses", stepping_in_place(), "all",
                {"disturbances": [CoMShift(t=3.0, delta=(0.03, 0.02)), VelocityChange(t=3.5, delta=(0.05, 0.0))]},
                {}))
    return out


@pytest.mark.skipif(not HAVE_CC, reason="no C compiler")
@pytest.mark.parametrize("name,plan,adj,kw,loop_kw", _cases(), ids=[c[0] for c in _cases()])
def test_compiled_blocks_equal_the_python_blocks_bit_for_bit(name, plan, adj, kw, loop_kw):
    py = run(plan, adj, loop=LoopConfig.of(compiled=False, **loop_kw), **kw)
    cc = run(plan, adj, loop=LoopConfig.of(compiled=True, **loop_kw), **kw)
    assert (cc.status, cc.reason, cc.t_end) == (py.status, py.reason, py.t_end)
    for key in LOGS:
        assert np.array_equal(getattr(cc, key), getattr(py, key), equal_nan=True), key
    assert np.array_equal(cc.signals["saturated"], py.signals["saturated"])
    assert [(c.t, c.strategy, c.applied_delta.tolist(), c.extension_samples) for c in cc.cycles] == \
        [(c.t, c.strategy, c.applied_delta.tolist(), c.extension_samples) for c in py.cycles]
    assert np.array_equal(cc.plan_final.footsteps, py.plan_final.footsteps)


@pytest.mark.skipif(not HAVE_CC, reason="no C compiler")
def test_the_kernel_takes_the_linear_and_the_saturated_blocks():
    """Counts of the block kinds: the kernel advances both the linear and the saturated blocks (a push
    of 0.9 bw outward without adjustment pins the ZMP on the sole's edge) and also the blocks in which
    the support changes (in segments), which the Python form steps per tick: it declines only the
    blocks of the fall (a fall check that fires)."""
    plan = push_plan()
    dist = [PushSpec(direction="outward", fraction_bw=0.9).force(plan)]
    counts = {}
    for compiled in (False, True):
        cfg = LoopConfig.of(compiled=compiled)
        ad = LIPMAdapter(cfg, PlantConfig(), dist)
        closed_loop(PatternController(plan, "none", cfg.controller), ad, plan.t_end + cfg.settle_time, "lipm")
        assert (ad._kpacked is not None) == compiled
        counts[compiled] = dict(ad.block_counts)
    assert counts[True]["saturated"] >= 1 and counts[True]["linear"] >= 100, counts
    assert counts[True]["per tick"] < counts[False]["per tick"], counts
    assert counts[True]["per tick"] <= 3, counts  # the falling blocks
    assert sum(counts[True].values()) == sum(counts[False].values())


@pytest.mark.skipif(not HAVE_CC, reason="no C compiler")
def test_an_unpushed_walk_needs_no_per_tick_block():
    """Support changes (twice per step) are advanced by the kernel in segments of constant support."""
    plan = push_plan()
    cfg = LoopConfig()
    ad = LIPMAdapter(cfg, PlantConfig(), ())
    res = closed_loop(PatternController(plan, "all", cfg.controller), ad, plan.t_end + cfg.settle_time, "lipm")
    assert res.survived and ad.block_counts["per tick"] == 0, ad.block_counts


def test_noise_keeps_the_python_form():
    """With sensor noise the estimator is not the plant state: the kernel is not used."""
    plan = push_plan()
    cfg = LoopConfig()
    ad = LIPMAdapter(cfg, PlantConfig(noise_zmp=1e-3), ())
    closed_loop(PatternController(plan, "all", cfg.controller), ad, 2.0, "lipm")
    assert ad.noisy and ad.block_counts["linear"] + ad.block_counts["saturated"] > 0
