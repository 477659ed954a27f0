"""The robot's 1 ms layer as one object (zmpmpc.plants.hrp2.reactive): the CoM admittance's law, the
layer against the explicit estimator -> stabiliser -> IK path on a recorded tick, and standing and
walking driving the same layer class."""

from __future__ import annotations

import math

import numpy as np
import pytest

from zmpmpc.plants.hrp2.reactive import ComAdmittance, ReactiveLayer, Sensors


# --------------------------------------------------------------------------------------- admittance
def test_admittance_settles_on_its_leaky_integral_fixed_point():
    """d(dc)/dt = K e - dc / T_leak has the fixed point dc = K T_leak e; the Euler steps converge with
    the factor (1 - dt / T_leak)^n = 0.99^2000 ~ 2e-9, so after 2 s dc is there to 1e-10 m."""
    a = ComAdmittance(4.0, 0.1, 0.03, 0.001)
    for _ in range(2000):
        a.update((0.01, -0.005), (0.0, 0.0))
    assert a.offset == pytest.approx([4.0 * 0.1 * 0.01, 4.0 * 0.1 * -0.005], abs=1e-10)


def test_admittance_sign_clip_and_no_measurement():
    """A measured ZMP ahead of the demanded one moves the CoM target ahead (dc grows with p_meas - p_d);
    K T_leak e beyond dc_max stays at dc_max; without a measured ZMP dc is unchanged; K = 0 is off."""
    a = ComAdmittance(4.0, 0.1, 0.03)
    a.update(np.array([0.02, -0.02]), (0.0, 0.0))
    assert a.offset[0] == pytest.approx(0.001 * 4.0 * 0.02) and a.offset[1] == pytest.approx(-0.001 * 4.0 * 0.02)
    for _ in range(3000):
        a.update((0.1, -0.1), (0.0, 0.0))  # K T e = 0.04 > 0.03
    assert a.offset.tolist() == [0.03, -0.03]
    a.update(None, (0.0, 0.0))
    assert a.offset.tolist() == [0.03, -0.03]
    off = ComAdmittance(0.0, 0.1, 0.03)
    off.update((0.1, 0.1), (0.0, 0.0))
    assert off.offset.tolist() == [0.0, 0.0]


@pytest.mark.parametrize("args, field", [((-1.0, 0.1, 0.03), "gain"), ((4.0, 0.0, 0.03), "leak"),
                                         ((4.0, 0.1, -0.01), "limit"), ((4.0, 0.1, 0.03, 0.0), "dt")])
def test_admittance_rejects_bad_settings(args, field):
    with pytest.raises(ValueError, match=field):
        ComAdmittance(*args)


# --------------------------------------------------------------------------------------- the robot
pytest.importorskip("mujoco")
pytest.importorskip("placo")
pytest.importorskip("pinocchio")


def _settled(stabilized: bool = True):
    from zmpmpc.plants.hrp2.ik import WholeBodyIK
    from zmpmpc.plants.hrp2.sim import Hrp2Sim
    from zmpmpc.plants.hrp2.stabilizer import StabilizerConfig
    from zmpmpc.plants.hrp2.standing import standing_layer

    sim, ik = Hrp2Sim(), WholeBodyIK()
    layer, c0, soles = standing_layer(sim, ik, StabilizerConfig(zmp_lag=0.037) if stabilized else None)
    for _ in range(50):  # let the servos move a little: a tick with non-trivial inputs
        sim.step()
    return sim, ik, layer, c0, soles


def test_layer_equals_the_explicit_path_on_a_recorded_tick():
    """One tick through ReactiveLayer (sense -> balance -> com_target -> track) and the same tick written
    out as the adapter did it before the layer (StateEstimator.update, Stabilizer.update, the admittance
    per axis on floats, c + dc - sag, WholeBodyIK.solve) on a twin robot in the same state: the same bits."""
    from zmpmpc.plants.hrp2.stabilizer import StabilizerInput

    sim_a, _, layer, c0, (Tl, Tr) = _settled()
    sim_b, ik_b, twin, _, _ = _settled()  # the twin's estimator, stabiliser and IK, driven by hand
    layer.admittance = ComAdmittance(4.0, 0.1, 0.03)
    layer.sag = np.array([0.001, -0.0005])
    assert np.array_equal(sim_a.data.qpos, sim_b.data.qpos)
    imu = sim_a.imu()
    sensors = Sensors(sim_a.q, imu.quat, imu.gyro, sim_a.ft("left"), sim_a.ft("right"))
    c_ref, v_ref, p_ref = c0[:2] + 0.004, np.array([0.01, -0.02]), c0[:2] + 0.006
    # the layer
    e = layer.sense(sensors, Tl, Tr)
    bal = layer.balance(StabilizerInput(c_ref, v_ref, p_ref, e.com, e.com_velocity, e.zmp, "both", Tl, Tr,
                                        *layer.wrenches))
    c_t = layer.com_target(float(c_ref[0]), float(c_ref[1]), 0.81)
    assert layer.track(c_t, bal.T_world_left, bal.T_world_right)
    # the explicit path
    e_b = twin.estimator.update(q_meas=sensors.q, imu_quat=sensors.imu_quat, gyro=sensors.gyro,
                                wrench_left=sensors.wrench_left, wrench_right=sensors.wrench_right,
                                T_world_left_ref=Tl, T_world_right_ref=Tr)
    out = twin.stabilizer.update(StabilizerInput(c_ref, v_ref, p_ref, e_b.com, e_b.com_velocity, e_b.zmp, "both",
                                                 Tl, Tr, sensors.wrench_left, sensors.wrench_right))
    d = []
    for pm, pd in zip(e_b.zmp.tolist(), out.p_demanded):
        v = 0.0 + 0.001 * (4.0 * (pm - pd) - 0.0 / 0.1)
        d.append(min(0.03, max(-0.03, v)))
    c_b = np.array([float(c_ref[0]) + d[0] - 0.001, float(c_ref[1]) + d[1] + 0.0005, 0.81])
    q_b = ik_b.solve(c_b, out.T_world_left, out.T_world_right)
    assert e.floats == e_b.floats
    assert np.array_equal(bal.p_demanded, out.p_demanded)
    assert np.array_equal(bal.T_world_left, out.T_world_left) and np.array_equal(bal.T_world_right, out.T_world_right)
    assert layer.com_offset.tolist() == d and np.array_equal(c_t, c_b)
    assert np.array_equal(layer.q_cmd, q_b) and np.array_equal(sim_a.targets, q_b)
    assert abs(d[0]) > 0.0  # the tick exercised the admittance


def test_layer_without_a_stabiliser_passes_the_reference_and_counts_ik_failures():
    """No stabiliser: p_d = p_ref and the IK gets the reference soles. A non-finite CoM target is an IK
    failure: counted, the previous joint targets kept, no exception."""
    from zmpmpc.plants.hrp2.stabilizer import StabilizerInput

    sim, _, layer, c0, (Tl, Tr) = _settled(stabilized=False)
    imu = sim.imu()
    e = layer.sense(Sensors(sim.q, imu.quat, imu.gyro, sim.ft("left"), sim.ft("right")))
    p_ref = c0[:2] + 0.01
    bal = layer.balance(StabilizerInput(c0[:2], np.zeros(2), p_ref, e.com, e.com_velocity, e.zmp, "both", Tl, Tr,
                                        *layer.wrenches))
    assert bal.stabilizer is None and bal.p_demanded is p_ref
    assert np.array_equal(bal.T_world_left, Tl) and np.array_equal(bal.T_world_right, Tr)
    before = sim.targets.copy()
    assert not layer.track(np.array([math.nan, 0.0, 0.81]), Tl, Tr)
    assert layer.ik_failed == 1 and np.array_equal(sim.targets, before)


def test_layer_hands_the_stabiliser_the_held_wrenches_after_a_dropout():
    """A non-finite F/T sample is sanitised by the estimator; the layer's wrenches are then its held
    ones (the last good sample), not the NaNs."""
    sim, _, layer, _, _ = _settled()
    imu = sim.imu()
    good = Sensors(sim.q, imu.quat, imu.gyro, sim.ft("left"), sim.ft("right"))
    layer.sense(good)
    assert layer.wrenches == (good.wrench_left, good.wrench_right)
    nan = (np.full(3, np.nan), np.zeros(3))
    layer.sense(good._replace(wrench_left=nan))
    (f, _), _ = layer.wrenches
    assert "ft_left" in layer.estimate.sanitized and all(math.isfinite(v) for v in f)
    assert list(f) == pytest.approx(good.wrench_left[0].tolist())


def test_standing_and_walking_drive_the_same_layer_class(monkeypatch):
    """run_standing and the walking adapter both run their ticks through ReactiveLayer.track (counted)
    and the adapter's layer is a ReactiveLayer with the walk's estimator, stabiliser and admittance."""
    from zmpmpc.control.closed_loop import closed_loop
    from zmpmpc.control.controller import PatternController
    from zmpmpc.plants.hrp2.adapter import Hrp2Adapter, WalkConfig, walk_plan
    from zmpmpc.plants.hrp2.estimator import StateEstimator
    from zmpmpc.plants.hrp2.stabilizer import Stabilizer, StabilizerConfig
    from zmpmpc.plants.hrp2.standing import StandingSetup, run_standing

    calls = {"n": 0}
    track = ReactiveLayer.track

    def counted(self, *a, **kw):
        calls["n"] += 1
        return track(self, *a, **kw)

    monkeypatch.setattr(ReactiveLayer, "track", counted)
    run_standing(0.02, StabilizerConfig(zmp_lag=0.037), StandingSetup(warmup=0.01))
    assert calls["n"] == 30  # 10 warm-up + 20 logged ticks
    cfg = WalkConfig.of(calibration=0.01)
    plan = walk_plan(1)
    adapter = Hrp2Adapter(cfg)
    closed_loop(PatternController(plan, "all", cfg.controller), adapter, plan.t0 + 0.05, "mujoco")
    assert calls["n"] > 30 + 40
    layer = adapter.layer
    assert type(layer) is ReactiveLayer and isinstance(layer.estimator, StateEstimator)
    assert isinstance(layer.stabilizer, Stabilizer) and isinstance(layer.admittance, ComAdmittance)
    assert adapter.estimator is layer.estimator and adapter.q_cmd is layer.q_cmd
