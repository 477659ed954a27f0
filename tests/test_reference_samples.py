"""The reference samples and blocks a plant reads instead of the controller (issue 21: adapters that take
samples, as PlaCo's Trajectory is queried by time).

A sample's support, phase, feet and un-reset reference must be what the controller's own queries give at
that time (identical objects or bits); a ReferenceBlock's arrays must equal the per-tick samples bit for
bit; the LIPM adapter must hold no controller; the first form of the plant protocol (start(controller, n),
end_reason()) must still run, with a DeprecationWarning, to the same logs.
"""

from __future__ import annotations

import numpy as np
import pytest

from zmpmpc.control.closed_loop import LoopRun, PlantSetup, SampleNeeds, closed_loop, configure_for
from zmpmpc.control.controller import PatternController
from zmpmpc.control.reference_block import constant_jerk, designed_between
from zmpmpc.generator import CoMState
from zmpmpc.plants.lipm.adapter import LIPMAdapter, LoopConfig, start_run
from zmpmpc.plants.lipm.plant import PlantConfig
from zmpmpc.studies.scenarios import PushSpec, push_plan


def _paused(t_pause: float, adjuster: str = "all", **kw) -> LoopRun:
    plan = push_plan()
    r = start_run(plan, adjuster, disturbances=[PushSpec(fraction_bw=0.4).force(plan)], **kw)
    r.advance(r.tick_of(t_pause))
    return r


def _bits(a) -> bytes:
    return np.ascontiguousarray(np.asarray(a, dtype=float)).tobytes()


def test_sample_support_phase_and_footstep_equal_the_controllers_queries():
    """Over a whole offline pattern (every phase: dual, single, standing), each sample carries the
    controller's support polygon and fall region (the same objects), phase, single-support flag and
    footstep at its time."""
    plan = push_plan()
    ctl = PatternController(plan, None, LoopConfig.of(regenerate=False).controller)
    c0 = plan.reference_zmp(np.array([plan.t0]))[0]
    ctl.start(CoMState(q=np.array([c0, [0.0, 0.0], [0.0, 0.0]]), u_prev=np.zeros(2)), plan.t_end + 1.0)
    phases = set()
    for t in np.arange(plan.t0, plan.t_end + 0.5, 0.007):
        t = float(t)
        s = ctl.sample(t)
        sup, reg, ph = ctl.support(t, s.step)
        assert s.step == ctl.step_index(t)
        assert s.support is sup and s.region is reg and s.phase == ph
        assert s.single_support == ctl.in_single_support(t, s.step)
        assert _bits(s.footstep) == _bits(ctl.plan.footsteps[s.step])
        phases.add(ph)
    assert phases == {"dual", "single", "standing"}


def test_sample_feet_equal_controller_feet_and_carry_the_swing():
    """The sample's feet are PatternController.feet at its time (bitwise), with the step's swing trajectory
    (the controller's swing of that step; None outside swing steps)."""
    r = _paused(3.0)
    ctl = r.controller
    ctl.configure_samples(feet=True)
    n_swing = 0
    for j in range(20):
        t = float(r.ts[r.k] + 0.001 * j)
        s = ctl.sample(t)
        f = ctl.feet(t, s.step)
        assert s.feet is not None
        for side in ("left", "right"):
            assert _bits(s.feet.position[side]) == _bits(f.position[side])
            assert s.feet.yaw[side] == f.yaw[side]
        assert s.feet.stance == f.stance
        assert s.feet.swing is ctl.swings.get(s.step)
        n_swing += s.feet.swing is not None
    assert n_swing > 0  # t = 3.0 s lies in a swing


def test_lipm_samples_omit_the_feet_it_did_not_ask_for():
    """The LIPM adapter declares SampleNeeds(feet=False): the driver's samples carry no feet."""
    r = _paused(2.0)
    assert r.plant.sample_needs(True) == SampleNeeds(feet=False)
    assert r.controller.sample(float(r.ts[r.k])).feet is None


def test_sample_carries_the_unreset_reference_only_when_kept():
    """keep_reference on: the sample's reference equals sample_reference at its time; off: None."""
    plan = push_plan()
    for keep in (False, True):
        cfg = LoopConfig()
        ctl = PatternController(plan, "all", cfg.controller)
        if keep:
            ctl.keep_reference(True)
        ad = LIPMAdapter(cfg, PlantConfig(), [PushSpec(fraction_bw=0.4).force(plan)])
        r = LoopRun(ctl, ad, plan.t_end + cfg.settle_time, "lipm")
        r.advance(r.tick_of(3.1))
        t = float(r.ts[r.k]) + 0.013
        s = ctl.sample(t)
        if keep:
            assert s.reference == ctl.sample_reference(t)
            assert s.reference[0] != s.com  # the pushed pattern was reset on the estimate, the reference not
        else:
            assert s.reference is None


@pytest.mark.parametrize("t_pause", [1.0, 2.45, 3.02, 4.8])
def test_reference_block_samples_equal_per_tick_samples_bit_for_bit(t_pause):
    """ReferenceBlock.samples (arrays) and PatternController.sample (floats) at the block's ticks, online
    after a push, including blocks across a support change: equal bit for bit; the block's support
    lookup is the samples' support."""
    r = _paused(t_pause)
    ctl = r.controller
    k = r.k
    ts = r.ts[k:k + r.gen_every]
    ctl.cycle(float(ts[0]), r.plant.estimate())  # the block's own cycle (the run paused before it)
    block = ctl.block(ts)
    com, vel, pg, dp, pdes = block.samples()
    for j, t in enumerate(ts.tolist()):
        s = ctl.sample(t)
        assert _bits(com[j]) == _bits(s.com) and _bits(vel[j]) == _bits(s.vel)
        assert _bits(pg[j]) == _bits(s.zmp_generated) and _bits(dp[j]) == _bits(s.zmp_generated_rate)
        assert _bits(pdes[j]) == _bits(s.zmp_designed)
        n = block.step_index(t)
        assert n == s.step
        assert block.support(t, n) == (s.support, s.region, s.phase)
        assert _bits(block.footsteps[n]) == _bits(s.footstep)
    assert ctl.sample_block(ts)[5] == (ctl.step_index(float(ts[0])), ctl.step_index(float(ts[-1])))


def test_constant_jerk_on_arrays_equals_floats_and_ends_on_the_next_state():
    """constant_jerk elementwise on arrays equals the float form bit for bit, and at tau = T it lands on the
    generator's next state q(i + 1) (Eq. 4 integrates the same constant jerk exactly; rounding only)."""
    r = _paused(2.0)
    ctl = r.controller
    q, u, T, h_g = ctl.trajectory.q, ctl.trajectory.u, ctl.config.pattern.T, ctl.h_g
    rng = np.random.default_rng(0)
    tau = rng.uniform(0.0, T, size=(u.shape[0], 1))
    arr = constant_jerk(q[:-1, 0], q[:-1, 1], q[:-1, 2], u, tau, h_g)
    for i in range(u.shape[0]):
        for ax in range(2):
            fl = constant_jerk(float(q[i, 0, ax]), float(q[i, 1, ax]), float(q[i, 2, ax]), float(u[i, ax]),
                               float(tau[i, 0]), h_g)
            assert [float(a[i, ax]) for a in arr] == list(fl)
        c_end, v_end, _, _ = constant_jerk(q[i, 0], q[i, 1], q[i, 2], u[i], T, h_g)
        scale = 1.0 + float(np.max(np.abs(q[i])))
        assert np.max(np.abs(c_end - q[i + 1, 0])) < 1e-12 * scale
        assert np.max(np.abs(v_end - q[i + 1, 1])) < 1e-12 * scale
    assert designed_between(1.0, 3.0, 0.25) == 1.5


def test_lipm_adapter_holds_no_controller():
    """After a run (online, pushed, block path and per tick), no attribute of the adapter (nor of its
    plant) is the controller."""
    r = _paused(20.0)
    assert r.ended
    for obj in (r.plant, r.plant.plant):
        assert not hasattr(obj, "controller")
        assert not any(v is r.controller or isinstance(v, PatternController) for v in vars(obj).values())


def test_end_reason_judges_the_final_support_it_is_given():
    """end_reason takes the final support polygon from the driver: the run's own passes, a polygon 1 m
    away fails with the capture point's distance in the message."""
    r = _paused(20.0)
    assert r.result().survived
    ctl, ad = r.controller, r.plant
    sup = ctl.support(ad.time, ctl.plan.n_steps - 1)[0]
    assert ad.end_reason(sup) is None
    far = type(sup)(sup.vertices + np.array([1.0, 0.0]))
    why = ad.end_reason(far)
    assert why is not None and "did not end standing" in why


class _FirstForm(LIPMAdapter):
    """A plant written to the first protocol: start(controller, n_ticks), end_reason()."""

    def start(self, controller, n_ticks):  # noqa: D102
        return LIPMAdapter.start(self, controller, n_ticks)

    def end_reason(self):  # noqa: D102
        return LIPMAdapter.end_reason(self)


def test_first_form_plant_still_runs_with_a_deprecation_warning_and_the_same_logs():
    plan = push_plan()
    cfg = LoopConfig()
    dist = [PushSpec(fraction_bw=0.5).force(plan)]
    new = closed_loop(PatternController(plan, "all", cfg.controller), LIPMAdapter(cfg, PlantConfig(), dist),
                      plan.t_end + cfg.settle_time, "lipm")
    with pytest.warns(DeprecationWarning, match="start"):
        old = closed_loop(PatternController(plan, "all", cfg.controller), _FirstForm(cfg, PlantConfig(), dist),
                          plan.t_end + cfg.settle_time, "lipm")
    assert (old.status, old.reason) == (new.status, new.reason)
    for key in ("t", "com", "zmp_measured", "zmp_demanded"):
        assert np.array_equal(getattr(old, key), getattr(new, key)), key


def test_plant_setup_is_what_the_controller_starts_from():
    """configure_for: the setup's plan is the designed one, the feet at t0 are the controller's (asked for),
    and the controller then samples as declared."""
    plan = push_plan()
    cfg = LoopConfig()
    ctl = PatternController(plan, "all", cfg.controller)
    setup = configure_for(ctl, LIPMAdapter(cfg, PlantConfig()))
    assert isinstance(setup, PlantSetup) and setup.feet is None and setup.regenerates
    assert np.array_equal(setup.plan.footsteps, plan.footsteps) and setup.pattern is cfg.pattern
    with_feet = PlantSetup.of(ctl, feet=True)
    f0 = ctl.feet(plan.t0, 0)
    assert with_feet.feet is not None
    assert _bits(with_feet.feet.position["left"]) == _bits(f0.position["left"])


def test_a_users_own_driver_calling_start_with_the_controller_still_walks():
    """LIPMAdapter.start(controller, n_ticks), the first form a user's own driver may call: it warns,
    configures the controller itself, and the run (per tick, end_reason() without argument) logs what
    closed_loop's run does, bit for bit."""
    plan = push_plan()
    cfg = LoopConfig.of(block_steps=False)
    t_stop = plan.t_end + cfg.settle_time
    ref = closed_loop(PatternController(plan, "all", cfg.controller), LIPMAdapter(cfg, PlantConfig()), t_stop, "lipm")
    ctl = PatternController(plan, "all", cfg.controller)
    ad = LIPMAdapter(cfg, PlantConfig())
    K = ref.t.size
    with pytest.warns(DeprecationWarning, match="LIPMAdapter.start"):
        state0 = ad.start(ctl, K)
    ts = plan.t0 + np.arange(K) * ad.dt
    ctl.start(state0, t_stop, cycle_times=ts[::20].tolist())
    for k, t in enumerate(ts.tolist()):
        if k % 20 == 0:
            ctl.cycle(t, ad.estimate())
        s = ctl.sample(t)
        ad.apply(k, s)
        ad.step(k)
    assert ad.end_reason() is None and ref.survived
    assert np.array_equal(ad.signals(K)["com"], ref.com)


def test_sample_is_the_frozen_dataclass_its_fields_give():
    """sample() sets the fields at once (the 1 ms path): the object equals ReferenceSample built from its
    fields by the dataclass's own __init__, and stays frozen."""
    import dataclasses

    from zmpmpc.control.controller import ReferenceSample

    r = _paused(3.0)
    s = r.controller.sample(float(r.ts[r.k]) + 0.004)
    fields = {f.name: getattr(s, f.name) for f in dataclasses.fields(ReferenceSample)}
    assert set(vars(s)) == set(fields)
    assert s == ReferenceSample(**fields)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.t = 0.0  # type: ignore[misc]
