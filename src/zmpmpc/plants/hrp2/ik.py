"""Whole-body inverse kinematics of the HRP-2-class model in PlaCo: CoM and feet -> joint angles.

The walking pattern of the paper is a CoM trajectory p_world_com(t) (x, y from the preview
generator of Eq. 8, z constant at the cart-table height h) and two foot trajectories
T_world_left(t), T_world_right(t) (stance feet from the footstep plan x_f^n, swing foot from
the swing trajectory). :class:`WholeBodyIK` maps one sample of them onto the 30 joint angles
(``zmpmpc.plants.hrp2.model.JOINT_NAMES`` order) that the MuJoCo position servos track.

The problem solved by PlaCo's ``KinematicsSolver`` each call is a weighted QP in the joint
velocity dq (free-flyer included; one Gauss-Newton step per iteration, warm started from the
previous solution)::

    min_dq   w_com |J_com dq - (c* - c(q))|^2 + w_trunk |J_rot dq - log(R* R(q)^T)|^2
           + w_post |dq_upper - (q_upper* - q_upper)|^2 + w_reg |dq|^2
    s.t.     J_foot dq = log(T_foot* T_foot(q)^-1)   for each foot task declared "hard"
             q_min <= q + dq <= q_max                 (joint limits)

with c* = ``p_world_com`` (x, y and height), R* = identity (trunk upright, yaw of the mean
foot heading), q_upper* = half-sitting for the chest, head and arms. The feet are hard
equality tasks by default (stance *and* swing: the swing foot must follow its trajectory to
land where the plan, possibly changed by an adjuster, says); ``swing_hard=False`` makes the
swing foot soft (weight ``w_swing``) so that an unreachable swing target degrades the swing
rather than the CoM.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from zmpmpc._validate import finite_array, positive

#: Joints held at half-sitting by the posture task (everything above the hips).
UPPER_PREFIXES = ("CHEST", "HEAD", "RARM", "LARM", "RHAND", "LHAND")


@dataclass(frozen=True)
class IKWeights:
    """Task weights (soft tasks) of :class:`WholeBodyIK`.

    Attributes:
        com: CoM position task (x, y, z) weight.
        trunk: trunk (waist) orientation task weight.
        posture: half-sitting posture task of chest / head / arms.
        regularization: damping of dq (keeps the QP strictly convex).
        swing: swing-foot frame task weight when the swing foot is soft.
    """

    com: float = 1.0
    trunk: float = 1.0
    posture: float = 1e-2
    regularization: float = 1e-6
    swing: float = 10.0

    def __post_init__(self) -> None:
        for n in ("com", "trunk", "posture", "regularization", "swing"):
            positive(f"IKWeights.{n}", getattr(self, n))


def yaw_rotation(theta: float) -> np.ndarray:
    """R_z(theta), 3x3."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def foot_transform(p_world: np.ndarray, yaw: float = 0.0) -> np.ndarray:
    """T_world_foot (4x4) of a flat foot at ``p_world`` (3,) with heading ``yaw`` [rad]."""
    return np.array(foot_rows(p_world, yaw))


def foot_rows(p_world: np.ndarray, yaw: float = 0.0) -> list[list[float]]:
    """:func:`foot_transform` as nested lists of python floats (what the stabiliser works on)."""
    p = np.asarray(p_world, dtype=float)
    if p.shape != (3,):
        p = finite_array("p_world", p_world, (3,))
    x, y, z = p.tolist()  # python floats: the 4x4 is built without numpy scalars (the 1 ms path)
    if not math.isfinite(x + y + z) or not math.isfinite(yaw):
        finite_array("p_world", p_world, (3,))
        if not math.isfinite(yaw):
            raise ValueError(f"yaw must be finite, got {yaw!r}")
    c, s = math.cos(yaw), math.sin(yaw)
    return [[c, -s, 0.0, x], [s, c, 0.0, y], [0.0, 0.0, 1.0, z], [0.0, 0.0, 0.0, 1.0]]


class WholeBodyIK:
    """PlaCo whole-body IK: CoM task, upright trunk, two foot frame tasks, upper-body posture.

    Args:
        urdf: URDF path (default: the committed HRP-2-class model).
        weights: soft-task weights.
        swing_hard: keep both feet as hard tasks (default) or make the non-stance foot soft.
        iterations: QP iterations per :meth:`solve` (warm started; 1 suffices for a 1 ms
            stream of targets, 3 converge a 5 cm jump to 1e-7 m).

    The free-flyer of the IK model starts at the half-sitting pose with the soles' midpoint at
    the world origin; :meth:`set_state` places it anywhere (e.g. at MuJoCo's settled pose).
    """

    def __init__(self, urdf: str | None = None, weights: IKWeights | None = None, swing_hard: bool = True,
                 iterations: int = 1) -> None:
        import placo

        from zmpmpc.plants.hrp2.model import JOINT_NAMES, model_path
        from zmpmpc.plants.hrp2.model.hrp2_params import half_sitting_q

        if int(iterations) != iterations or iterations < 1:
            raise ValueError(f"iterations must be an integer >= 1, got {iterations!r}")
        self.iterations = int(iterations)
        self.weights = weights if weights is not None else IKWeights()
        self.swing_hard = bool(swing_hard)
        self.joint_names = JOINT_NAMES
        self.robot = placo.HumanoidRobot(str(urdf) if urdf is not None else str(model_path("urdf")))
        self.q_half_sitting = half_sitting_q()
        self._qidx = np.array([self.robot.get_joint_offset(n) for n in JOINT_NAMES])
        self._set_joints(self.q_half_sitting)
        self.robot.update_kinematics()
        # soles' midpoint at the origin, waist upright
        mid = 0.5 * (self.robot.get_T_world_frame("left_foot")[:3, 3]
                     + self.robot.get_T_world_frame("right_foot")[:3, 3])
        T_fb = self.robot.get_T_world_fbase().copy()
        T_fb[:3, 3] -= mid
        self.robot.set_T_world_fbase(T_fb)
        self.robot.update_kinematics()

        w = self.weights
        s = placo.KinematicsSolver(self.robot)
        s.mask_fbase(False)
        s.enable_joint_limits(True)
        s.enable_velocity_limits(False)
        self.solver = s
        self._left = s.add_frame_task("left_foot", self.robot.get_T_world_frame("left_foot"))
        self._right = s.add_frame_task("right_foot", self.robot.get_T_world_frame("right_foot"))
        self._left.configure("left_foot", "hard", 1.0, 1.0)
        self._right.configure("right_foot", "hard", 1.0, 1.0)
        self._com = s.add_com_task(self.robot.com_world().copy())
        self._com.configure("com", "soft", w.com)
        self._trunk = s.add_orientation_task("trunk", np.eye(3))
        self._trunk.configure("trunk", "soft", w.trunk)
        posture = s.add_joints_task()
        posture.set_joints({n: float(v) for n, v in zip(JOINT_NAMES, self.q_half_sitting)
                            if n.startswith(UPPER_PREFIXES)})
        posture.configure("posture", "soft", w.posture)
        s.add_regularization_task(w.regularization)
        self._stance: str | None = None
        # the trunk's target rotation R_z(yaw), rewritten by every solve
        self._R_yaw = np.eye(3)

    # ---------------------------------------------------------------------------------- state
    def _set_joints(self, q: np.ndarray) -> None:
        for n, v in zip(self.joint_names, q):
            self.robot.set_joint(n, float(v))

    def set_state(self, q: np.ndarray, T_world_waist: np.ndarray) -> None:
        """Set the IK model's joint angles ``q`` (JOINT_NAMES order) and waist pose (4x4)."""
        q = finite_array("q", q, (len(self.joint_names),))
        T = finite_array("T_world_waist", T_world_waist, (4, 4))
        self._set_joints(q)
        self.robot.set_T_world_fbase(T)
        self.robot.update_kinematics()

    def joint_angles(self) -> np.ndarray:
        """Current joint angles of the IK model, JOINT_NAMES order."""
        return self.robot.state.q[self._qidx]

    def p_world_com(self) -> np.ndarray:
        return self.robot.com_world().copy()

    def T_world_frame(self, frame: str) -> np.ndarray:
        """World pose of a model frame (e.g. 'left_foot', 'right_foot', 'trunk', 'imu')."""
        return self.robot.get_T_world_frame(frame).copy()

    @property
    def stance(self) -> str | None:
        """The declared stance foot ('left' / 'right'; None = both feet support), :meth:`set_swing`."""
        return self._stance

    def set_swing(self, stance: str | None) -> None:
        """Declare the stance foot ('left' / 'right'; None = both feet support). With
        ``swing_hard=False`` the other foot's task becomes soft."""
        if stance not in (None, "left", "right"):
            raise ValueError(f"stance must be 'left', 'right' or None, got {stance!r}")
        if stance == self._stance or self.swing_hard:
            self._stance = stance
            return
        self._stance = stance
        for side, task in (("left", self._left), ("right", self._right)):
            if stance is None or side == stance:
                task.configure(f"{side}_foot", "hard", 1.0, 1.0)
            else:
                task.configure(f"{side}_foot", "soft", self.weights.swing, self.weights.swing)

    # ---------------------------------------------------------------------------------- solve
    def solve(self, p_world_com: np.ndarray, T_world_left: np.ndarray, T_world_right: np.ndarray,
              trunk_yaw: float | None = None, iterations: int | None = None) -> np.ndarray:
        """Joint angles (JOINT_NAMES order, rad) that put the CoM at ``p_world_com`` (3,) and the
        sole frames at ``T_world_left`` / ``T_world_right`` (4x4), trunk upright with heading
        ``trunk_yaw`` (default: the mean heading of the feet)."""
        c = np.asarray(p_world_com, dtype=float)
        Tl = np.asarray(T_world_left, dtype=float)
        Tr = np.asarray(T_world_right, dtype=float)
        if c.shape != (3,) or Tl.shape != (4, 4) or Tr.shape != (4, 4):
            finite_array("p_world_com", p_world_com, (3,))
            finite_array("T_world_left", T_world_left, (4, 4))
            finite_array("T_world_right", T_world_right, (4, 4))
        # one cheap finiteness test on the 1 ms path, on python floats (a sum is finite only if every
        # term is); the full check names the culprit
        lf, rf = Tl.ravel().tolist(), Tr.ravel().tolist()
        if not math.isfinite(sum(c.tolist()) + sum(lf) + sum(rf)):
            finite_array("p_world_com", p_world_com, (3,))
            finite_array("T_world_left", T_world_left, (4, 4))
            finite_array("T_world_right", T_world_right, (4, 4))
        if trunk_yaw is None:
            yl = math.atan2(lf[4], lf[0])  # T[1, 0], T[0, 0]
            yr = math.atan2(rf[4], rf[0])
            trunk_yaw = math.atan2(math.sin(yl) + math.sin(yr), math.cos(yl) + math.cos(yr))
        # R_z(yaw) (yaw_rotation) written into one array (its 2x2 block), the task copies it
        cy, sy = math.cos(trunk_yaw), math.sin(trunk_yaw)
        R = self._R_yaw
        R[0, 0], R[0, 1], R[1, 0], R[1, 1] = cy, -sy, sy, cy
        self._com.target_world = c
        self._left.T_world_frame = Tl
        self._right.T_world_frame = Tr
        self._trunk.R_world_frame = R
        for _ in range(self.iterations if iterations is None else int(iterations)):
            self.robot.update_kinematics()
            self.solver.solve(True)
        self.robot.update_kinematics()
        return self.joint_angles()

    def errors(self, p_world_com: np.ndarray, T_world_left: np.ndarray, T_world_right: np.ndarray) -> dict[str, float]:
        """Position errors [m] of the CoM and both soles w.r.t. the given targets."""
        def err(frame: str, T: np.ndarray) -> float:
            return float(np.linalg.norm(self.robot.get_T_world_frame(frame)[:3, 3] - np.asarray(T)[:3, 3]))

        return {
            "com": float(np.linalg.norm(self.robot.com_world() - np.asarray(p_world_com))),
            "left": err("left_foot", T_world_left),
            "right": err("right_foot", T_world_right),
        }
