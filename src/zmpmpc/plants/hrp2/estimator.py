"""State estimator of the position-controlled HRP-2-class robot: the actual CoM as the robot knows it.

Inputs every 1 ms are what the real robot measures: the 30 *measured* joint angles q (encoders,
``zmpmpc.plants.hrp2.model.JOINT_NAMES`` order), the chest IMU (attitude quaternion and gyro) and the two
ankle 6-axis F/T sensors. MuJoCo's ground truth is never read here (the bench and the tests
compare against it). The paper's Sec. IV estimates "the actual posture of the robot in the absolute
coordinate system ... using the attitude sensor ... and the joint angles"; this module does that
with the *measured* angles (the commanded ones cannot see the servo deflection that makes the
~1.85 Hz sway of this model, docs/wholebody.md), and filters the sway with a LIPM Kalman filter.

1. **Kinematics** (Pinocchio, base frame B = the waist ``trunk``): from q, the sole poses
   T_B^L(q), T_B^R(q), the IMU frame's rotation R_B^I(q) and the CoM c_B(q) (the rigid-body
   model of ``zmpmpc.plants.hrp2.model.model_path("urdf")``; the same masses as the MJCF).
2. **Base attitude** from the IMU: R_W^B = R_W^I (R_B^I(q))^T. Without a quaternion (``imu_quat``
   None) the last attitude is propagated with the gyro, R_W^I <- R_W^I exp([w_I dt]x).
3. **Contact** from the F/T vertical forces f_z (sole plate weight added back, as
   :func:`zmpmpc.plants.hrp2.sim.measured_zmp` does), with hysteresis: a foot comes into contact when
   f_z > ``contact_on`` (50 N, hrpsys-base's ``contact_decision_threshold``, about 9 % of the
   570 N weight) and leaves it when f_z < ``contact_off`` (30 N).
4. **Anchor (leg odometry).** A foot in contact keeps the world position p_W^f it had when its
   anchor was confirmed; a foot that touches down is anchored where the kinematics put it (its z
   taken from ``T_world_*_ref`` when the caller knows the ground height), *provisionally*: while
   it carries less than ``anchor_confirm_fraction`` of the measured vertical load it is
   re-anchored every update where the kinematics from the confirmed feet put it and gives the
   base no weight (at first contact a sole is rarely flat and settled: a heel strike, a sole
   rolling onto a tile's edge, an early touchdown still sliding). The base position is the
   f_z-weighted mean over the confirmed anchored feet in contact (all anchored feet in contact if
   none is confirmed),
   p_W^B = sum_f w_f (p_W^f - R_W^B p_B^f(q)),  w_f = f_z,f / sum f_z,
   and the kinematic CoM is c_kin = p_W^B + R_W^B c_B(q). Without any contact the base keeps
   its last position.
5. **Sway filter**: per horizontal axis a steady-state Kalman filter on the LIPM with the
   measured ZMP p as input and a ZMP-offset bias b (angular momentum about the CoM, sensor
   offsets), state x = (c, v, b):
   c'' = omega^2 (c - p - b)   (the cart-table / LIPM relation, the paper's Eq. (1) with
   p + b the ZMP of the point-mass model),  b' = white noise,  measurement c_kin = c + noise.
   Discretised exactly (zero-order hold over dt), the gain from the discrete algebraic Riccati
   equation (scipy) once at construction. Velocity and the DCM xi = c + v / omega come from
   the filtered state, so the velocity has no differentiation lag. Vertical: c_z = c_kin,z,
   v_z a first-order low-pass of its difference quotient (``vz_tau``).
6. **Measured ZMP** from the F/T wrenches and the *estimated* sole poses (Kajita et al.,
   Introduction to Humanoid Robotics, Sec. 3.2.2, the two-foot formula of
   :mod:`zmpmpc.plants.hrp2.sim.zmp`), on the f_z-weighted sole plane.

7. **Foot bush** (``EstimatorConfig.foot_stiffness``; None = a rigid foot, the steps above unchanged).
   The F/T sensor sits above a rubber bush (docs/model.md): the kinematics give the sensor frame F,
   the sole S is below it by the bush's deflection delta = (delta_z, delta_r, delta_p), the model of
   the MJCF's bush joints, T_F^S = Trans(0, 0, delta_z) Rx(delta_r) Ry(delta_p) at the sole centre.
   The joint angles do not see it, the wrench does (LAAS's flexibility estimator,
   stack-of-tasks/state-observation, models the contact the same way as a spring-damper per axis):
   per axis b_i delta_i' + k_i delta_i = w_i with w = (f_z, tau_x + delta_z f_y, tau_y - delta_z f_x),
   the sensor's raw wrench (above the bush the sensor reads the bush's force) and its moment moved to
   the sole centre; integrated exactly over dt with w held (delta <- w/k + (delta - w/k) e^(-k dt/b);
   b = 0: delta = w/k, Hooke). Then the sole position used for the anchors and the base is
   p_B^S = p_B^F + R_B^F (0, 0, delta_z), the sole attitude R_W^F Rx(delta_r) Ry(delta_p), and the
   ZMP's moments are taken about the sole centre (tau_S = tau_F - d x f, d = R_W^F (0, 0, delta_z)):
   the anchor is the real sole on the ground, the kinematic sole F moves with the bush.
8. **Sensor faults** (sanitised, never propagated): a sample whose joint angles give a non-finite
   kinematic CoM (a NaN encoder) reuses the last good kinematics; a non-finite or zero IMU
   quaternion falls back to the gyro propagation of step 2 (with a non-finite gyro too, the last
   attitude is held); an F/T wrench with a non-finite component, or (``ft_zero_is_dropout``) exactly
   zero on all six axes (a working sensor always reads the plate weight and noise), is replaced by that
   foot's last good wrench. Each replaced sample is counted in :attr:`StateEstimator.sanitized`
   (``q``, ``imu``, ``ft_left``, ``ft_right``) and flagged in ``StateEstimate.sanitized``; the held
   wrenches are ``StateEstimate.wrenches`` (what a stabiliser should use instead of the raw ones).

Quaternions: MuJoCo's and this interface's order is (w, x, y, z); Pinocchio/PlaCo use
(x, y, z, w) internally (only the rotation matrix crosses the boundary here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from zmpmpc._validate import finite_array, positive

G = 9.81
_F64 = np.dtype(np.float64)


@dataclass(frozen=True)
class EstimatorConfig:
    """Settings of :class:`StateEstimator` (every field validated; unit in brackets).

    Attributes:
        com_height: h of the LIPM, omega = sqrt(g / h) [m]; the model's half-sitting CoM height
            0.81 m (docs/model.md).
        dt: update period [s] (the 1 ms servo loop).
        contact_on, contact_off: hysteresis thresholds on a foot's vertical force [N]
            (contact_on > contact_off >= 0; 50 N from hrpsys-base, 30 N ours).
        sigma_meas: std of the kinematic CoM measurement [m] (model / encoder error; 0.5 mm ours).
        sigma_acc: intensity of the white CoM-acceleration noise of the LIPM model
            [m/s^2/sqrt(Hz)] (what c'' = omega^2 (c - p - b) does not explain: angular momentum
            of the ~1.85 Hz sway). Ours: 1.0, the compromise of docs/stabilizer.md between the
            noise-free error (larger for small values) and the noise gain (larger for large ones).
        sigma_bias: intensity of the random walk of the ZMP bias b [m/sqrt(s)]; 0.1 (ours) gives
            the bias error a time constant of 0.8 s.
        vz_tau: low-pass time constant of the vertical CoM velocity [s].
        sole_plate_mass: mass below each F/T sensor [kg] (0.2, ``hrp2_params.Masses.sole_plate``).
        sole_plate_com: its CoM in the sole frame [m] ((0, 0, 0.005), the model's sole plate).
        anchor_confirm_fraction: share of the total measured f_z above which a foot's anchor is
            confirmed (step 4) in [0, 1); 0 = anchored for good at first contact. Ours: 0.5,
            reached in the middle of the dual-support load transfer.
        foot_stiffness: (k_z [N/m], k_roll, k_pitch [N m/rad]) of the foot bush below the F/T sensor
            (step 7), each > 0; None = a rigid foot (default). ``FootBush.stiffness`` of the model.
        foot_damping: (b_z [N s/m], b_roll, b_pitch [N m s/rad]), each >= 0 (0 = the static
            deflection w / k); None = no damping. Only with ``foot_stiffness``.
        ft_zero_is_dropout: an F/T wrench of exactly zero on all six axes is a sensor dropout (held,
            step 8) instead of an unloaded foot. True on the simulated robot (its sensors always
            carry the sole plate's weight and contact noise); False (default) for synthetic inputs.
    """

    com_height: float = 0.81
    dt: float = 0.001
    contact_on: float = 50.0
    contact_off: float = 30.0
    sigma_meas: float = 5e-4
    sigma_acc: float = 1.0
    sigma_bias: float = 0.1
    vz_tau: float = 0.02
    sole_plate_mass: float = 0.2
    sole_plate_com: tuple[float, float, float] = (0.0, 0.0, 0.005)
    anchor_confirm_fraction: float = 0.5
    foot_stiffness: tuple[float, float, float] | None = None
    foot_damping: tuple[float, float, float] | None = None
    ft_zero_is_dropout: bool = False

    def __post_init__(self) -> None:
        if not (0.3 <= float(self.com_height) <= 2.0):
            raise ValueError(f"EstimatorConfig.com_height must be in [0.3, 2] m, got {self.com_height!r}")
        if not (1e-4 <= float(self.dt) <= 0.02):
            raise ValueError(f"EstimatorConfig.dt must be in [1e-4, 0.02] s, got {self.dt!r}")
        for n in ("contact_on", "sigma_meas", "sigma_acc", "sigma_bias", "vz_tau"):
            positive(f"EstimatorConfig.{n}", getattr(self, n))
        if not (math.isfinite(self.contact_off) and 0.0 <= self.contact_off < self.contact_on):
            raise ValueError(f"EstimatorConfig.contact_off must be in [0, contact_on = {self.contact_on}) N, "
                             f"got {self.contact_off!r}")
        if not (math.isfinite(self.sole_plate_mass) and 0.0 <= self.sole_plate_mass <= 5.0):
            raise ValueError(f"EstimatorConfig.sole_plate_mass must be in [0, 5] kg, got {self.sole_plate_mass!r}")
        finite_array("EstimatorConfig.sole_plate_com", self.sole_plate_com, (3,))
        if self.foot_stiffness is not None:
            k = finite_array("EstimatorConfig.foot_stiffness", self.foot_stiffness, (3,))
            if not np.all(k > 0):
                raise ValueError(f"EstimatorConfig.foot_stiffness must be 3 values > 0, got {self.foot_stiffness!r}")
        if self.foot_damping is not None:
            if self.foot_stiffness is None:
                raise ValueError("EstimatorConfig.foot_damping needs foot_stiffness (a rigid foot has no bush)")
            b = finite_array("EstimatorConfig.foot_damping", self.foot_damping, (3,))
            if not np.all(b >= 0):
                raise ValueError(f"EstimatorConfig.foot_damping must be 3 values >= 0, got {self.foot_damping!r}")
        if not (math.isfinite(self.anchor_confirm_fraction) and 0.0 <= self.anchor_confirm_fraction < 1.0):
            raise ValueError(f"EstimatorConfig.anchor_confirm_fraction must be in [0, 1), "
                             f"got {self.anchor_confirm_fraction!r}")
        if not isinstance(self.ft_zero_is_dropout, bool):
            raise ValueError(f"EstimatorConfig.ft_zero_is_dropout must be a bool, got {self.ft_zero_is_dropout!r}")

    @property
    def omega(self) -> float:
        """LIPM natural frequency sqrt(g / h) [1/s]."""
        return math.sqrt(G / self.com_height)


@dataclass
class RobotStateEstimate:
    """One estimate of the robot's state, world frame (the controller's plan-frame estimate is
    :class:`zmpmpc.control.controller.StateEstimate`).

    Attributes:
        com: (3,) CoM [m] (x, y filtered, z kinematic).
        com_velocity: (3,) [m/s].
        dcm: (2,) xi = c + v / omega [m], from the filtered state.
        zmp: (2,) measured ZMP from the F/T sensors at the estimated sole poses [m]; None
            without contact.
        contact: 'both' | 'left' | 'right' | 'none' (F/T hysteresis, :class:`EstimatorConfig`).
        com_kinematic: (3,) the unfiltered kinematic CoM c_kin [m] (list).
        zmp_bias: (2,) the filter's ZMP bias b [m] (list).
        fz_left, fz_right: vertical foot forces (world z), sole plate compensated [N].

    :meth:`sole_pose` gives the estimated sole poses (built on demand: not needed every ms).
    """

    com: np.ndarray
    com_velocity: np.ndarray
    dcm: np.ndarray
    zmp: np.ndarray | None
    contact: str
    com_kinematic: list
    zmp_bias: list
    fz_left: float
    fz_right: float
    _soles: dict
    #: com (3), com_velocity (3), dcm (2), zmp (2; 0 without contact) as python floats (the arrays' values)
    floats: tuple = ()
    #: the sensor inputs replaced in this update (module docstring, step 8): () when none was
    sanitized: tuple = ()
    #: with ``sanitized``: the (left, right) wrenches the estimate used, ((f), (tau)) float tuples; else None
    wrenches: tuple | None = None

    @property
    def _floats(self) -> tuple:
        """The 0.2 name of :attr:`floats`."""
        return self.floats

    def sole_position(self, foot: str) -> list:
        """Estimated world position [x, y, z] of a sole centre (its anchor while in contact; a
        list, cheap on the 1 ms path)."""
        if foot not in ("left", "right"):
            raise ValueError(f"foot must be 'left' or 'right', got {foot!r}")
        return self._soles[foot][1]

    def sole_pose(self, foot: str) -> np.ndarray:
        """Estimated world pose (4x4) of the ``'left'`` or ``'right'`` sole (anchor position in
        contact, kinematics otherwise; attitude from the IMU and the joints)."""
        if foot not in ("left", "right"):
            raise ValueError(f"foot must be 'left' or 'right', got {foot!r}")
        R, p = self._soles[foot]
        return np.array([[*R[0], p[0]], [*R[1], p[1]], [*R[2], p[2]], [0.0, 0.0, 0.0, 1.0]])


def quat_wxyz_to_rot(q) -> np.ndarray:
    """Rotation matrix of a unit quaternion in (w, x, y, z) order (MuJoCo's; normalised here)."""
    w, x, y, z = (float(v) for v in q)
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if not (n > 1e-9 and math.isfinite(n)):
        raise ValueError(f"imu_quat must be a nonzero finite quaternion (w, x, y, z), got {q!r}")
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _floats3(v) -> tuple | list:
    """A 3-vector as python floats: a tuple of floats as it is, a float64 array by ``tolist``, anything
    else through ``np.asarray(v, dtype=float)`` (the same values in every case)."""
    if type(v) is tuple and len(v) == 3 and type(v[0]) is float and type(v[1]) is float and type(v[2]) is float:
        return v
    return (v if type(v) is np.ndarray and v.dtype is _F64 else np.asarray(v, dtype=float)).tolist()


def _quat_rows(q) -> list[list[float]]:
    """:func:`quat_wxyz_to_rot` as nested python lists (the 1 ms path)."""
    w, x, y, z = q.tolist() if isinstance(q, np.ndarray) else (float(v) for v in q)
    n2 = w * w + x * x + y * y + z * z
    if not (n2 > 1e-18 and math.isfinite(n2)):
        raise ValueError(f"imu_quat must be a nonzero finite quaternion (w, x, y, z), got {q!r}")
    s = 2.0 / n2
    return [[1 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y)],
            [s * (x * y + w * z), 1 - s * (x * x + z * z), s * (y * z - w * x)],
            [s * (x * z - w * y), s * (y * z + w * x), 1 - s * (x * x + y * y)]]


def _mm(A: list, B: list) -> list[list[float]]:
    """A B for 3x3 nested lists (B may be the rotation block of a 4x4)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = A[0][:3], A[1][:3], A[2][:3]
    b0, b1, b2 = B[0], B[1], B[2]
    return [[a00 * b0[0] + a01 * b1[0] + a02 * b2[0], a00 * b0[1] + a01 * b1[1] + a02 * b2[1],
             a00 * b0[2] + a01 * b1[2] + a02 * b2[2]],
            [a10 * b0[0] + a11 * b1[0] + a12 * b2[0], a10 * b0[1] + a11 * b1[1] + a12 * b2[1],
             a10 * b0[2] + a11 * b1[2] + a12 * b2[2]],
            [a20 * b0[0] + a21 * b1[0] + a22 * b2[0], a20 * b0[1] + a21 * b1[1] + a22 * b2[1],
             a20 * b0[2] + a21 * b1[2] + a22 * b2[2]]]


def _mv(A: list, x0: float, x1: float, x2: float) -> list[float]:
    """A x for a 3x3 nested list (or the rotation block of a 4x4)."""
    a0, a1, a2 = A[0], A[1], A[2]
    return [a0[0] * x0 + a0[1] * x1 + a0[2] * x2, a1[0] * x0 + a1[1] * x1 + a1[2] * x2,
            a2[0] * x0 + a2[1] * x1 + a2[2] * x2]


def _rodrigues(w: np.ndarray) -> np.ndarray:
    """exp([w]x), the rotation by the vector w [rad]."""
    th = math.sqrt(float(w @ w))
    K = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if th < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + (math.sin(th) / th) * K + ((1 - math.cos(th)) / th**2) * (K @ K)


def lipm_kalman(omega: float, dt: float, sigma_meas: float, sigma_acc: float,
                sigma_bias: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A_d, B_d, L): the exact zero-order-hold discretisation of x' = A x + B p,
    A = [[0, 1, 0], [omega^2, 0, -omega^2], [0, 0, 0]], B = (0, -omega^2, 0), x = (c, v, b),
    and the steady-state Kalman gain L (3,) of the measurement y = c (variance sigma_meas^2),
    process noise Q = diag(0, sigma_acc^2, sigma_bias^2) dt, from the DARE."""
    from scipy.linalg import expm, solve_discrete_are

    w2 = omega * omega
    A = np.array([[0.0, 1.0, 0.0], [w2, 0.0, -w2], [0.0, 0.0, 0.0]])
    B = np.array([[0.0], [-w2], [0.0]])
    M = np.zeros((4, 4))
    M[:3, :3], M[:3, 3:] = A * dt, B * dt
    E = expm(M)
    Ad, Bd = E[:3, :3], E[:3, 3]
    H = np.array([[1.0, 0.0, 0.0]])
    Q = np.diag([1e-14, sigma_acc**2, sigma_bias**2]) * dt
    R = np.array([[sigma_meas**2]])
    P = solve_discrete_are(Ad.T, H.T, Q, R)  # prior covariance
    L = (P @ H.T @ np.linalg.inv(H @ P @ H.T + R)).ravel()
    return Ad, Bd, L


class StateEstimator:
    """Measured joints + IMU + F/T -> CoM, CoM velocity, DCM, ZMP, contact (module docstring).

    Args:
        config: settings (default :class:`EstimatorConfig`).
        urdf: URDF path (default ``zmpmpc.plants.hrp2.model.model_path("urdf")``).
    """

    def __init__(self, config: EstimatorConfig | None = None, urdf: str | None = None) -> None:
        import pinocchio as pin

        from zmpmpc.plants.hrp2.model import JOINT_NAMES, model_path

        self.config = config if config is not None else EstimatorConfig()
        if not isinstance(self.config, EstimatorConfig):
            raise ValueError(f"config must be an EstimatorConfig, got {type(self.config).__name__}")
        self._pin = pin
        path = str(urdf) if urdf is not None else str(model_path("urdf"))
        self.model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        m = self.model
        self.joint_names = JOINT_NAMES
        try:
            self._qidx = np.array([m.joints[m.getJointId(n)].idx_q for n in JOINT_NAMES])
        except Exception as exc:  # pragma: no cover - a URDF without the layout
            raise ValueError(f"urdf {path}: does not hold the joints {JOINT_NAMES}") from exc
        if np.any(self._qidx < 7):
            missing = [n for n, i in zip(JOINT_NAMES, self._qidx) if i < 7]
            raise ValueError(f"urdf {path}: joints {missing} are missing")
        self._fid = {"left": m.getFrameId("left_foot"), "right": m.getFrameId("right_foot"),
                     "imu": m.getFrameId("imu")}
        # the joints' configuration entries as a slice when contiguous (the same elements, no fancy index)
        q0 = int(self._qidx[0])
        self._qsel = (slice(q0, q0 + len(self._qidx))
                      if np.array_equal(self._qidx, np.arange(q0, q0 + len(self._qidx))) else self._qidx)
        self._fids = (self._fid["left"], self._fid["right"], self._fid["imu"])
        self._q = pin.neutral(m)  # base at the origin, identity attitude: FK in the base frame
        cfg = self.config
        self.omega = cfg.omega
        self._Ad, self._Bd, self._L = lipm_kalman(self.omega, cfg.dt, cfg.sigma_meas, cfg.sigma_acc, cfg.sigma_bias)
        self._Ad_l, self._Bd_l, self._L_l = self._Ad.tolist(), self._Bd.tolist(), self._L.tolist()
        self._ms_g = cfg.sole_plate_mass * G
        self._cs = np.asarray(cfg.sole_plate_com, dtype=float)
        self._cs_l = tuple(self._cs.tolist())
        self._kz = min(1.0, cfg.dt / cfg.vz_tau)
        # the foot bush (step 7): stiffness and the per-axis decay e^(-k dt / b) (0 without damping)
        self._bush: tuple[tuple[float, ...], tuple[float, ...]] | None = None
        if cfg.foot_stiffness is not None:
            kb = tuple(float(v) for v in cfg.foot_stiffness)
            bb = tuple(float(v) for v in cfg.foot_damping) if cfg.foot_damping is not None else (0.0, 0.0, 0.0)
            self._bush = (kb, tuple(math.exp(-k * cfg.dt / b) if b > 0 else 0.0 for k, b in zip(kb, bb)))
        #: the bush deflection per foot (delta_z [m], delta_r, delta_p [rad]); zeros for a rigid foot
        self.deflection = {"left": [0.0, 0.0, 0.0], "right": [0.0, 0.0, 0.0]}
        self._initialised = False
        #: samples replaced by a last good value per input (module docstring, step 8)
        self.sanitized = {"q": 0, "imu": 0, "ft_left": 0, "ft_right": 0}
        self._last_kin: tuple | None = None
        self._last_wrench: dict = {}

    @property
    def models_bush(self) -> bool:
        """The estimator models a foot bush (``EstimatorConfig.foot_stiffness`` given, step 7)."""
        return self._bush is not None

    def shared_parts(self) -> list:
        """What a copy of this estimator may share with it (``copy.deepcopy`` memo): the rigid-body model
        and the Pinocchio module (neither changes after construction; the module cannot be copied)."""
        return [self.model, self._pin]

    # ----------------------------------------------------------------------------- kinematics
    def _kinematics(self, q_meas: np.ndarray) -> tuple[list, dict]:
        """c_B(q) and the base-frame homogeneous poses (4x4 nested lists) of the soles and the IMU
        frame (python floats: the 1 ms loop is dominated by per-call overhead, not arithmetic)."""
        pin = self._pin
        self._q[self._qsel] = q_meas
        m, d = self.model, self.data
        # forwardKinematics then centerOfMass on those kinematics: what centerOfMass(m, d, q, False) does
        # (the same floats), without the slower dispatch of the overload that takes q
        pin.forwardKinematics(m, d, self._q)
        c = pin.centerOfMass(m, d, False).tolist()
        upd = pin.updateFramePlacement
        fl, fr, fi = self._fids
        return c, {"left": upd(m, d, fl).homogeneous.tolist(),
                   "right": upd(m, d, fr).homogeneous.tolist(),
                   "imu": upd(m, d, fi).homogeneous.tolist()}

    def sole_position_commanded(self, foot: str, q_cmd: np.ndarray) -> list:
        """Where the ``foot``'s sole centre would be if its leg stood at the *commanded* joint angles
        ``q_cmd`` (30,) while the base is where the last :meth:`update` estimated it (world frame):
        x_pred = p_W^B + R_W^B p_B^f(q_cmd), with p_W^B and R_W^B from the measured joints, the IMU and
        the anchored feet (step 4 of the module docstring). p_B^f depends only on that leg's joints,
        so x_pred carries the real base's lean and the stance leg's servo deflection but not the
        swing leg's own tracking lag (q_meas - q_cmd of the swinging leg). With a foot bush (step 7)
        the sole is below the sensor frame by the foot's current deflection delta_z."""
        if foot not in ("left", "right"):
            raise ValueError(f"foot must be 'left' or 'right', got {foot!r}")
        if not self._initialised:
            raise ValueError("StateEstimator.sole_position_commanded before reset()")
        pin = self._pin
        qc = np.asarray(q_cmd, dtype=float)
        if qc.shape != (len(self.joint_names),):
            raise ValueError(f"q_cmd must have shape ({len(self.joint_names)},), got {qc.shape}")
        if not hasattr(self, "_data_cmd"):
            self._data_cmd = self.model.createData()
            self._q_cmd_full = pin.neutral(self.model)
        self._q_cmd_full[self._qidx] = qc
        pin.framesForwardKinematics(self.model, self._data_cmd, self._q_cmd_full)
        oMf = self._data_cmd.oMf[self._fid[foot]]
        pf = oMf.translation.tolist()
        if self._bush is not None:  # the real sole below the bush (step 7): + R_B^F(q_cmd) (0, 0, delta_z)
            dz = self.deflection[foot][0]
            ez = oMf.rotation[:, 2].tolist()
            pf = [pf[0] + ez[0] * dz, pf[1] + ez[1] * dz, pf[2] + ez[2] * dz]
        r = _mv(self._R_wb, pf[0], pf[1], pf[2])
        pb = self._p_b
        return [pb[0] + r[0], pb[1] + r[1], pb[2] + r[2]]

    def _bush_step(self, d: list, f: tuple | list, t: tuple | list, static: bool = False) -> list[float]:
        """One update of a foot's bush deflection d = (delta_z, delta_r, delta_p) from the sensor's raw
        wrench (f, t) (module docstring, step 7): delta_i <- u_i + (delta_i - u_i) e_i, u = w / k."""
        assert self._bush is not None
        (kz, kr, kp), (ez, er, ep) = self._bush
        if static:
            ez = er = ep = 0.0
        uz = f[2] / kz
        dz = uz + (d[0] - uz) * ez
        ur = (t[0] + dz * f[1]) / kr
        up = (t[1] - dz * f[0]) / kp
        return [dz, ur + (d[1] - ur) * er, up + (d[2] - up) * ep]

    # ----------------------------------------------------------------------------- API
    def reset(self, q_meas: np.ndarray, T_world_left: np.ndarray, T_world_right: np.ndarray,
              imu_quat: np.ndarray | None = None, wrench_left: tuple | None = None,
              wrench_right: tuple | None = None) -> None:
        """Start standing on both feet at the sole poses ``T_world_left`` / ``T_world_right``
        (4x4, the anchors). The base attitude is taken from ``imu_quat`` (w, x, y, z) when
        given, else from the feet (R_W^B = R_W^f (R_B^f)^T summed over both feet, projected
        on SO(3)). The filter starts at the kinematic CoM at rest with zero bias. With a foot bush
        (step 7) the wrenches (as :meth:`update` takes them) set the bushes' initial deflection to
        the static w / k (zero without them) and the soles are taken as below it."""
        q = finite_array("q_meas", q_meas, (len(self.joint_names),))
        Tl = finite_array("T_world_left", T_world_left, (4, 4))
        Tr = finite_array("T_world_right", T_world_right, (4, 4))
        c_b, fr = self._kinematics(q)
        self._last_kin = (c_b, fr)
        self._last_wrench = {}
        H = {k: np.array(v) for k, v in fr.items()}
        if imu_quat is not None:
            R_wi = quat_wxyz_to_rot(finite_array("imu_quat", imu_quat, (4,)))
            R_wb = R_wi @ H["imu"][:3, :3].T
        else:
            Rm = Tl[:3, :3] @ H["left"][:3, :3].T + Tr[:3, :3] @ H["right"][:3, :3].T
            U, _, Vt = np.linalg.svd(Rm)
            R_wb = U @ np.diag([1.0, 1.0, np.linalg.det(U @ Vt)]) @ Vt
        self._R_wi = (R_wb @ H["imu"][:3, :3]).tolist()
        self._R_wb = R_wb.tolist()
        self._anchor = {"left": Tl[:3, 3].tolist(), "right": Tr[:3, 3].tolist()}
        self.deflection = {"left": [0.0, 0.0, 0.0], "right": [0.0, 0.0, 0.0]}
        if self._bush is not None:
            for k, wr in (("left", wrench_left), ("right", wrench_right)):
                if wr is not None:
                    f, t = (_floats3(v) for v in wr)
                    self.deflection[k] = self._bush_step(self.deflection[k], f, t, static=True)
                # the real sole: the sensor frame's position plus R_B^F (0, 0, delta_z)
                H[k] = H[k].copy()
                H[k][:3, 3] = H[k][:3, 3] + H[k][:3, 2] * self.deflection[k][0]
        self._confirmed = {"left": True, "right": True}
        self._contact = {"left": True, "right": True}
        p_b = 0.5 * ((Tl[:3, 3] - R_wb @ H["left"][:3, 3]) + (Tr[:3, 3] - R_wb @ H["right"][:3, 3]))
        self._p_b = p_b.tolist()
        c = p_b + R_wb @ np.array(c_b)
        self._x = [[float(c[0]), float(c[1])], [0.0, 0.0], [0.0, 0.0]]
        self._cz, self._vz = float(c[2]), 0.0
        self._initialised = True

    def update(self, *, q_meas: np.ndarray, imu_quat: np.ndarray | None, gyro: np.ndarray,
               wrench_left: tuple[np.ndarray, np.ndarray], wrench_right: tuple[np.ndarray, np.ndarray],
               T_world_left_ref: np.ndarray | None = None,
               T_world_right_ref: np.ndarray | None = None) -> RobotStateEstimate:
        """One 1 ms estimate (module docstring, steps 1-8).

        Args:
            q_meas: (30,) measured joint angles [rad], JOINT_NAMES order.
            imu_quat: IMU attitude (w, x, y, z) in the world, or None (gyro propagation).
            gyro: (3,) IMU angular velocity in the IMU frame [rad/s].
            wrench_left, wrench_right: (force (3,), torque (3,)) of the ground on the robot at
                the ankle F/T sensor, sole frame, torque about the sole centre (``Hrp2Sim.ft``).
            T_world_left_ref, T_world_right_ref: reference sole poses (4x4); only their height is
                used, as the ground height of a foot that touches down.

        The arithmetic runs on python floats (3-vectors and 3x3 matrices as lists): on this
        1 ms path numpy's per-call overhead would cost more than the whole estimate.
        """
        if not self._initialised:
            raise ValueError("StateEstimator.update before reset(q_meas, T_world_left, T_world_right)")
        q = np.asarray(q_meas, dtype=float)
        if q.shape != (len(self.joint_names),):
            raise ValueError(f"q_meas must have shape ({len(self.joint_names)},), got {q.shape}")
        bad: list[str] = []
        c_b, fr = self._checked_kinematics(q, bad)  # step 1 (step 8: a non-finite encoder)
        Rwb = self._attitude(imu_quat, gyro, fr["imu"], bad)  # step 2
        feet = {k: self._foot(k, wr, fr[k], Rwb, bad)  # steps 3, 7
                for k, wr in (("left", wrench_left), ("right", wrench_right))}
        pos = self._anchor_soles(feet, T_world_left_ref, T_world_right_ref)  # step 4
        pbx, pby, pbz = self._p_b
        rc = _mv(Rwb, c_b[0], c_b[1], c_b[2])
        c_kin = [pbx + rc[0], pby + rc[1], pbz + rc[2]]
        zmp = self._zmp(feet, pos)  # step 6
        out = self._filter(c_kin, zmp)  # step 5
        cl, cr = self._contact["left"], self._contact["right"]
        contact = "both" if cl and cr else "left" if cl else "right" if cr else "none"
        w = self.omega
        # one array, four views (one allocation instead of four on the 1 ms path)
        vals = (out[0][0], out[0][1], c_kin[2], out[1][0], out[1][1], self._vz,
                out[0][0] + out[1][0] / w, out[0][1] + out[1][1] / w,
                zmp[0] if zmp is not None else 0.0, zmp[1] if zmp is not None else 0.0)
        buf = np.array(vals)
        held = tuple(bad)
        return RobotStateEstimate(
            com=buf[0:3], com_velocity=buf[3:6], dcm=buf[6:8], zmp=None if zmp is None else buf[8:10],
            contact=contact, com_kinematic=c_kin, zmp_bias=out[2], fz_left=feet["left"][1][2],
            fz_right=feet["right"][1][2], _soles={"left": (feet["left"][0], pos["left"]),
                                                  "right": (feet["right"][0], pos["right"])}, floats=vals,
            sanitized=held, wrenches=None if not held else tuple(
                (self._last_wrench.get(k, (0.0,) * 6)[:3], self._last_wrench.get(k, (0.0,) * 6)[3:])
                for k in ("left", "right")))

    def _checked_kinematics(self, q: np.ndarray, bad: list[str]) -> tuple[list, dict]:
        """Step 1 on q, or the last good kinematics when q gives a non-finite CoM (step 8, ``bad``
        gets ``'q'``)."""
        c_b, fr = self._kinematics(q)
        if not math.isfinite(c_b[0] + c_b[1] + c_b[2]):  # a non-finite encoder: the last good kinematics
            if self._last_kin is None:
                raise ValueError("q_meas must be finite (no earlier good sample to hold)")
            c_b, fr = self._last_kin
            self.sanitized["q"] += 1
            bad.append("q")
        else:
            self._last_kin = (c_b, fr)
        return c_b, fr

    def _attitude(self, imu_quat: Any, gyro: Any, Hi: list, bad: list[str]) -> list[list[float]]:
        """Step 2: R_W^I from the quaternion, else propagated with the gyro, R_W^I exp([w_I dt]x), else
        held (step 8); returns R_W^B = R_W^I (R_B^I)^T (and keeps both)."""
        Rwi = None
        if imu_quat is not None:
            try:
                Rwi = _quat_rows(imu_quat)
            except ValueError:  # a non-finite or zero quaternion: the gyro propagation below (step 8)
                self.sanitized["imu"] += 1
                bad.append("imu")
        if Rwi is None:
            g = np.asarray(gyro, dtype=float)
            if g.shape == (3,) and math.isfinite(float(g[0]) + float(g[1]) + float(g[2])):
                Rwi = _mm(self._R_wi, _rodrigues(g * self.config.dt).tolist())
            else:  # no usable attitude input: hold the last attitude
                if "imu" not in bad:
                    self.sanitized["imu"] += 1
                    bad.append("imu")
                Rwi = self._R_wi
        self._R_wi = Rwi
        Rwb = _mm(Rwi, [[Hi[0][0], Hi[1][0], Hi[2][0]], [Hi[0][1], Hi[1][1], Hi[2][1]],
                        [Hi[0][2], Hi[1][2], Hi[2][2]]])  # R_W^I (R_B^I)^T
        self._R_wb = Rwb
        return Rwb

    def _foot(self, k: str, wr: Any, H: list, Rwb: list, bad: list[str]) -> tuple[list, list, list, list]:
        """Steps 3 and 7 for foot ``k``: (R_W^S, world force, world torque about the sole centre,
        R_W^B p_B^S) from its wrench ``wr`` (a dropout held, step 8), the sole plate's weight added back
        (m g R^T e_z at the plate's CoM), and the contact hysteresis updated."""
        cfg = self.config
        R = _mm(Rwb, H)
        fx, fy, fzl = _floats3(wr[0])
        tx, ty, tz = _floats3(wr[1])
        if not math.isfinite(fx + fy + fzl + tx + ty + tz) or (
                cfg.ft_zero_is_dropout and not (fx or fy or fzl or tx or ty or tz)):
            # a dropout (non-finite, or exactly zero on every axis): the foot's last good wrench
            last = self._last_wrench.get(k)
            fx, fy, fzl, tx, ty, tz = last if last is not None else (0.0,) * 6
            self.sanitized["ft_" + k] += 1
            bad.append("ft_" + k)
        else:
            self._last_wrench[k] = (fx, fy, fzl, tx, ty, tz)
        if self._bush is not None:  # step 7: the deflection from the (held) wrench (the bush's force)
            self.deflection[k] = self._bush_step(self.deflection[k], (fx, fy, fzl), (tx, ty, tz))
        ms_g = self._ms_g
        if ms_g > 0.0:  # plate weight reversed, sole frame: R^T (0, 0, m g) = m g R[2, :]
            csx, csy, csz = self._cs_l
            wx, wy, wz = ms_g * R[2][0], ms_g * R[2][1], ms_g * R[2][2]
            fx, fy, fzl = fx + wx, fy + wy, fzl + wz
            tx, ty, tz = tx + csy * wz - csz * wy, ty + csz * wx - csx * wz, tz + csx * wy - csy * wx
        fw = _mv(R, fx, fy, fzl)
        tw = _mv(R, tx, ty, tz)
        rp = _mv(Rwb, H[0][3], H[1][3], H[2][3])  # R_W^B p_B^f
        on = self._contact[k]
        self._contact[k] = fw[2] > (cfg.contact_off if on else cfg.contact_on)
        if self._bush is not None:
            dz, dr, dp = self.deflection[k]
            dw = (R[0][2] * dz, R[1][2] * dz, R[2][2] * dz)  # d = R_W^F (0, 0, delta_z)
            rp = [rp[0] + dw[0], rp[1] + dw[1], rp[2] + dw[2]]  # R_W^B p_B^S, the real sole
            tw = [tw[0] - (dw[1] * fw[2] - dw[2] * fw[1]), tw[1] - (dw[2] * fw[0] - dw[0] * fw[2]),
                  tw[2] - (dw[0] * fw[1] - dw[1] * fw[0])]  # tau_S = tau_F - d x f
            cr, sr, cp, sp = math.cos(dr), math.sin(dr), math.cos(dp), math.sin(dp)
            R = _mm(R, [[cp, 0.0, sp], [sr * sp, cr, -sr * cp], [-cr * sp, sr, cr * cp]])  # R Rx Ry
        return R, fw, tw, rp

    def _anchor_soles(self, feet: dict, ref_left: Any, ref_right: Any) -> dict[str, list]:
        """Step 4: confirm the provisional anchors, the base position
        p_W^B = sum_f w_f (p_W^f - R_W^B p_B^f), w_f = f_z,f / sum f_z over the confirmed anchored feet
        in contact (all anchored ones if none is confirmed; kept without contact), then anchor the feet
        that touch down (their z from the reference pose when given). Returns each sole's world position."""
        frac = self.config.anchor_confirm_fraction
        fz_tot = max(feet["left"][1][2], 0.0) + max(feet["right"][1][2], 0.0)
        for k in ("left", "right"):
            if self._contact[k] and self._anchor[k] is not None and not self._confirmed[k]:
                self._confirmed[k] = feet[k][1][2] >= frac * fz_tot
        anchored = [k for k in ("left", "right") if self._contact[k] and self._anchor[k] is not None]
        base_feet = [k for k in anchored if self._confirmed[k]] or anchored
        cx = cy = cz = wsum = 0.0
        for k in base_feet:
            a = self._anchor[k]
            wk = max(feet[k][1][2], 1e-3)
            rp = feet[k][3]
            cx += wk * (a[0] - rp[0])
            cy += wk * (a[1] - rp[1])
            cz += wk * (a[2] - rp[2])
            wsum += wk
        if wsum > 0.0:
            self._p_b = [cx / wsum, cy / wsum, cz / wsum]
        pbx, pby, pbz = self._p_b
        refs = {"left": ref_left, "right": ref_right}
        pos = {}
        for k in ("left", "right"):
            rp = feet[k][3]
            kin = [pbx + rp[0], pby + rp[1], pbz + rp[2]]
            if self._contact[k]:
                if self._anchor[k] is None or (not self._confirmed[k] and k not in base_feet):
                    # touchdown, or still provisional: anchor where the kinematics put the sole
                    if refs[k] is not None:
                        kin[2] = float(np.asarray(refs[k])[2, 3])
                    if self._anchor[k] is None:
                        self._confirmed[k] = frac == 0.0
                    self._anchor[k] = kin
                pos[k] = self._anchor[k]
            else:
                self._anchor[k] = None
                self._confirmed[k] = False
                pos[k] = kin
        return pos

    def _zmp(self, feet: dict, pos: dict) -> tuple[float, float] | None:
        """Step 6: the two-foot ZMP (Kajita et al., Introduction to Humanoid Robotics, Sec. 3.2.2) on
        the plane z0 = sum f_z,f z_f / sum f_z over the loaded feet,
        p_x = sum (-tau_y,f - (z_f - z0) f_x,f + x_f f_z,f) / sum f_z (p_y likewise with tau_x, f_y);
        None without contact."""
        if not (self._contact["left"] or self._contact["right"]):
            return None
        loaded = [k for k in ("left", "right") if feet[k][1][2] > 0.0]
        Fz = sum(feet[k][1][2] for k in loaded)
        z0 = sum(feet[k][1][2] * pos[k][2] for k in loaded) / Fz
        nx = ny = 0.0
        for k in loaded:
            _, fw, tw, _ = feet[k]
            r = pos[k]
            hk = r[2] - z0
            nx += -tw[1] - hk * fw[0] + r[0] * fw[2]
            ny += tw[0] - hk * fw[1] + r[1] * fw[2]
        return (nx / Fz, ny / Fz)

    def _filter(self, c_kin: list, zmp: tuple[float, float] | None) -> list[list[float]]:
        """Step 5 per horizontal axis: x <- A_d x + B_d p (p = c - b without contact: c'' = 0), then
        x <- x + L (c_kin - c) (:func:`lipm_kalman`); c_z = c_kin,z, v_z low-passed. Returns the state
        as [[c_x, c_y], [v_x, v_y], [b_x, b_y]] (also kept)."""
        A0, A1, A2 = self._Ad_l
        B0, B1, B2 = self._Bd_l
        L0, L1, L2 = self._L_l
        (c0, c1), (v0, v1), (b0, b1) = self._x
        out = []
        for c, v, b, j in ((c0, v0, b0, 0), (c1, v1, b1, 1)):
            u = zmp[j] if zmp is not None else c - b  # no contact: c'' = 0
            cp = A0[0] * c + A0[1] * v + A0[2] * b + B0 * u
            vp = A1[0] * c + A1[1] * v + A1[2] * b + B1 * u
            bp = A2[0] * c + A2[1] * v + A2[2] * b + B2 * u
            e = c_kin[j] - cp
            out.append((cp + L0 * e, vp + L1 * e, bp + L2 * e))
        x = [[out[0][0], out[1][0]], [out[0][1], out[1][1]], [out[0][2], out[1][2]]]
        self._x = x
        vz_raw = (c_kin[2] - self._cz) / self.config.dt
        self._vz += self._kz * (vz_raw - self._vz)
        self._cz = c_kin[2]
        return x


def __getattr__(name: str):
    """``StateEstimate``, the 0.1 name of :class:`RobotStateEstimate` (a DeprecationWarning; goes in 0.3)."""
    if name == "StateEstimate":
        import warnings

        warnings.warn("zmpmpc.plants.hrp2.estimator.StateEstimate is now RobotStateEstimate (one name per class: "
                      "zmpmpc.control.controller.StateEstimate is the controller's); the old name goes in 0.3",
                      DeprecationWarning, stacklevel=2)
        return RobotStateEstimate
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

