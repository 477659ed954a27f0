"""The reactive 1 ms layer of the MuJoCo HRP-2 as one object: estimator -> stabiliser -> CoM admittance -> IK.

The paper's Fig. 3 puts a "reactive sensor feedback control" with a cycle of 1 ms below the 20 ms
pattern generation (Sec. III). :class:`ReactiveLayer` is that layer on this robot, driven the same
way by the walking adapter (:class:`~zmpmpc.plants.hrp2.adapter.Hrp2Adapter`) and the standing
harness (:func:`~zmpmpc.plants.hrp2.standing.run_standing`). Each tick:

1. :meth:`ReactiveLayer.sense`: the measured joint angles, the chest IMU and the two ankle F/T
   wrenches (:class:`Sensors`) -> :class:`~zmpmpc.plants.hrp2.estimator.StateEstimator` (or its
   truth twin) -> :attr:`ReactiveLayer.estimate`; after a faulty sample the estimator's held wrenches
   replace the raw ones in :attr:`ReactiveLayer.wrenches` (what the stabiliser reads).
2. :meth:`ReactiveLayer.balance` on a :class:`~zmpmpc.plants.hrp2.stabilizer.StabilizerInput`:
   the :class:`~zmpmpc.plants.hrp2.stabilizer.Stabilizer` (Kajita et al., IROS 2010: ZMP feedback
   Eq. (26), distribution Sec. III-C, ankle damping Eqs. (16)-(17), force difference Eq. (18)) -> the
   demanded ZMP p_d and the corrected sole targets; without a stabiliser p_d = p_ref and the
   reference soles. Then the :class:`ComAdmittance` integrates the ZMP error into a CoM offset.
3. :meth:`ReactiveLayer.com_target` adds that offset (and a calibrated sag offset) to the CoM
   reference; :meth:`ReactiveLayer.track` solves the whole-body IK
   (:class:`~zmpmpc.plants.hrp2.ik.WholeBodyIK`) for the CoM target and the sole targets and sends
   the joint angles to MuJoCo's position servos. An IK failure keeps the previous targets (counted
   in :attr:`ReactiveLayer.ik_failed`) and never stops the loop.

What a caller adds between 2 and 3 (the adapter's swing-sole landing feedback, the ground heights)
works on the sole targets :meth:`balance` returns. The layer owns its state; callers read it through
the attributes documented on the class.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from zmpmpc._validate import positive
from zmpmpc.plants.hrp2.stabilizer import StabilizerInput, StabilizerOutput


class Sensors(NamedTuple):
    """One sample of what the robot measures (the estimator's inputs).

    Attributes:
        q: (30,) measured joint angles [rad], ``JOINT_NAMES`` order.
        imu_quat: chest IMU attitude (w, x, y, z), or None (gyro propagation).
        gyro: (3,) IMU angular velocity, IMU frame [rad/s].
        wrench_left, wrench_right: (force (3,), torque (3,)) of the ground on the foot at the ankle
            F/T sensor, sole frame, torque about the sole centre (``Hrp2Sim.ft``).
    """

    q: Any
    imu_quat: Any
    gyro: Any
    wrench_left: Any
    wrench_right: Any


class Balance(NamedTuple):
    """What :meth:`ReactiveLayer.balance` returns.

    Attributes:
        p_demanded: the demanded ZMP p_d (x, y) [m] (the stabiliser's, clipped to the support
            polygon; p_ref without a stabiliser).
        T_world_left, T_world_right: the sole targets for the IK (4x4 arrays): the stabiliser's
            corrected ones, or the reference ones (no stabiliser, or its sole corrections off).
        stabilizer: the stabiliser's full output of this tick, None without a stabiliser.
    """

    p_demanded: Any
    T_world_left: np.ndarray
    T_world_right: np.ndarray
    stabilizer: StabilizerOutput | None


class ComAdmittance:
    """CoM admittance: the demanded ZMP realised through the CoM target of the position-controlled body.

    Per horizontal axis, the offset dc of the CoM target integrates the ZMP error with a leak,

        d(dc)/dt = K (p_meas - p_d) - dc / T_leak,   |dc| <= dc_max,

    (explicit Euler over dt, then clipped). On a position-controlled body the CoM acceleration is the
    direct ZMP actuator, p = c - c'' / omega^2 (the LIPM / cart-table relation, the paper's Eq. (1)):
    a measured ZMP behind the demanded one (p_meas < p_d) moves the CoM target back, the body
    accelerates backward relative to its reference and its ZMP moves forward onto p_d. The leak
    T_leak returns dc to 0 so that a persistent ZMP offset (sensor bias, the servos' sag) does not
    drift the CoM away. Gains of the walk: K = 4 1/s, T_leak = 0.1 s, dc_max = 3 cm
    (``WalkConfig.zmp_feedback*``; docs/wholebody.md, the 1 ms layer).

    Args:
        gain: K [1/s], >= 0 (0 = off: dc stays 0).
        leak: T_leak [s], > 0.
        limit: dc_max [m], > 0.
        dt: the control period [s], > 0.
    """

    def __init__(self, gain: float, leak: float, limit: float, dt: float = 0.001) -> None:
        if not gain >= 0.0:
            raise ValueError(f"ComAdmittance.gain must be >= 0 1/s, got {gain!r}")
        positive("ComAdmittance.leak", leak)
        positive("ComAdmittance.limit", limit)
        positive("ComAdmittance.dt", dt)
        self.gain, self.leak, self.limit, self.dt = float(gain), float(leak), float(limit), float(dt)
        #: the CoM offset dc (x, y) [m]
        self.offset = np.zeros(2)

    def update(self, p_meas: Any, p_demanded: Any) -> None:
        """One step of d(dc)/dt = K (p_meas - p_d) - dc / T_leak, |dc| <= dc_max (python floats per axis);
        no change without a measured ZMP (``p_meas`` None) or with K = 0."""
        if self.gain <= 0.0 or p_meas is None:
            return
        lim, K, leak, dt = self.limit, self.gain, self.leak, self.dt
        d = self.offset
        out = []
        pr = p_meas if type(p_meas) is tuple else p_meas.tolist()
        for di, pm, pd in zip(d.tolist(), pr, p_demanded):
            v = di + dt * (K * (pm - pd) - di / leak)
            out.append(lim if v > lim else (-lim if v < -lim else v))
        d[0], d[1] = out


class ReactiveLayer:
    """The robot's 1 ms layer (module docstring): estimator -> stabiliser -> CoM admittance -> IK.

    Args:
        sim: the :class:`~zmpmpc.plants.hrp2.sim.Hrp2Sim` whose servos it commands.
        ik: the :class:`~zmpmpc.plants.hrp2.ik.WholeBodyIK`.
        estimator: a :class:`~zmpmpc.plants.hrp2.estimator.StateEstimator` (or
            :class:`~zmpmpc.plants.hrp2.truth.TruthEstimator`), or None (the caller estimates).
        stabilizer: a :class:`~zmpmpc.plants.hrp2.stabilizer.Stabilizer`, or None (p_d = p_ref).
        admittance: a :class:`ComAdmittance`, or None (no CoM offset).
        sole_corrections: apply the stabiliser's sole corrections (ankle damping, force difference);
            False: the IK gets the reference soles (p_d is still the stabiliser's).

    The attributes below are the layer's to change; others read them.

    Attributes:
        estimate: the last :class:`~zmpmpc.plants.hrp2.estimator.RobotStateEstimate` (None before
            the first :meth:`sense`).
        wrenches: (left, right) wrenches of the last sample as the stabiliser should read them.
        q_cmd: the joint angles last sent to the servos (30,).
        ik_failed: IK solves that failed (the previous targets were kept).
        sag: (2,) the calibrated offset subtracted from the CoM target (:meth:`com_target`) [m].
    """

    def __init__(self, sim: Any, ik: Any, estimator: Any = None, stabilizer: Any = None,
                 admittance: ComAdmittance | None = None, sole_corrections: bool = True) -> None:
        self.sim, self.ik = sim, ik
        self.estimator, self.stabilizer, self.admittance = estimator, stabilizer, admittance
        self.sole_corrections = bool(sole_corrections)
        self.estimate: Any = None
        self.wrenches: tuple = ((), ())
        self.q_cmd: np.ndarray | None = None
        self.ik_failed = 0
        self.sag = np.zeros(2)

    @property
    def com_offset(self) -> np.ndarray:
        """The CoM admittance's offset dc (x, y) [m] (zeros without one; a copy)."""
        return self.admittance.offset.copy() if self.admittance is not None else np.zeros(2)

    def sense(self, sensors: Sensors, T_world_left_ref: Any = None, T_world_right_ref: Any = None) -> Any:
        """Step 1: the estimator's update on ``sensors`` (the reference soles' heights are the ground
        height of a touchdown, :meth:`~zmpmpc.plants.hrp2.estimator.StateEstimator.update`); returns
        and keeps the estimate. After a sanitised sample :attr:`wrenches` are the held ones."""
        if self.estimator is None:
            raise ValueError("ReactiveLayer.sense: this layer has no estimator (its caller estimates)")
        est = self.estimator.update(q_meas=sensors.q, imu_quat=sensors.imu_quat, gyro=sensors.gyro,
                                    wrench_left=sensors.wrench_left, wrench_right=sensors.wrench_right,
                                    T_world_left_ref=T_world_left_ref, T_world_right_ref=T_world_right_ref)
        # a faulty sensor sample: the stabiliser gets the held wrenches too
        self.wrenches = est.wrenches if est.sanitized else (sensors.wrench_left, sensors.wrench_right)
        self.estimate = est
        return est

    def balance(self, inp: StabilizerInput) -> Balance:
        """Step 2: the stabiliser on ``inp`` (its reference soles, the estimate, the measured ZMP and
        wrenches), then the CoM admittance on (``inp.p_meas``, p_d)."""
        out = self.stabilizer.update(inp) if self.stabilizer is not None else None
        if out is None:
            p_dem: Any = inp.p_ref
            Tl, Tr = np.array(inp.T_world_left), np.array(inp.T_world_right)
        else:
            p_dem = out.p_demanded
            if self.sole_corrections:
                Tl, Tr = out.T_world_left, out.T_world_right
            else:
                Tl, Tr = np.array(inp.T_world_left), np.array(inp.T_world_right)
        if self.admittance is not None:
            self.admittance.update(inp.p_meas, p_dem)
        return Balance(p_dem, Tl, Tr, out)

    def com_target(self, x: float, y: float, z: float) -> np.ndarray:
        """The IK's CoM target (x + dc_x - s_x, y + dc_y - s_y, z) for the CoM reference (x, y), the
        admittance offset dc and the sag offset s (python floats: the same sums as per element)."""
        dc0, dc1 = self.admittance.offset.tolist() if self.admittance is not None else (0.0, 0.0)
        s0, s1 = self.sag.tolist()
        return np.array([x + dc0 - s0, y + dc1 - s1, z])

    def track(self, com_target: np.ndarray, T_world_left: np.ndarray, T_world_right: np.ndarray,
              stance: str | None = None) -> bool:
        """Step 3: declare the stance foot (None = both), solve the IK for the CoM target and the sole
        targets and send the joint angles to the servos. False (and :attr:`ik_failed` counted, the
        previous targets kept) if the IK fails or gives non-finite joint angles."""
        try:
            self.ik.set_swing(stance)
            q = self.ik.solve(com_target, T_world_left, T_world_right)
            self.sim.set_targets(q)  # raises (before q_cmd changes) on non-finite joint angles
        except Exception:  # noqa: BLE001 - an IK failure keeps the last targets, never stops the loop
            self.ik_failed += 1
            return False
        self.q_cmd = q
        return True
