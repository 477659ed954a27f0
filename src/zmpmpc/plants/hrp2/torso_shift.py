"""Whole-body kinematics of the HRP-2-class model with PlaCo (imported only here).

For now one question the paper's Fig. 8 raises: the disturbance there "suddenly changed the torso
forward position by 0.05 m". With the feet fixed, the legs fold and only part of the mass moves
with the torso, so the CoM of the cart-table model moves less. :func:`com_shift_for_torso_shift`
answers how much, by whole-body inverse kinematics in PlaCo (feet as hard frame tasks, the trunk
position as a task with its orientation kept, arms/chest/head held at half-sitting).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from zmpmpc._validate import finite_array


def _half_sitting_robot():
    import placo

    from zmpmpc.plants.hrp2.model import JOINT_NAMES, model_path
    from zmpmpc.plants.hrp2.model.hrp2_params import half_sitting_q

    robot = placo.HumanoidRobot(str(model_path("urdf")))
    q0 = half_sitting_q()
    for name, value in zip(JOINT_NAMES, q0):
        robot.set_joint(name, float(value))
    robot.update_kinematics()
    return robot, dict(zip(JOINT_NAMES, map(float, q0)))


@dataclass(frozen=True)
class TorsoShift:
    """Result of :func:`torso_shift_ik`: joint angles [rad] by name and the CoM displacement [m]."""

    joint_angles: dict[str, float]
    p_world_com_shift: np.ndarray


def com_shift_for_torso_shift(delta_xyz: np.ndarray) -> np.ndarray:
    """CoM displacement [m] (world frame) when the trunk of the half-sitting HRP-2-class model is
    translated by ``delta_xyz`` with both feet fixed and its orientation kept."""
    return torso_shift_ik(delta_xyz).p_world_com_shift


def torso_shift_ik(delta_xyz: np.ndarray, iterations: int = 60) -> TorsoShift:
    """Whole-body IK for a trunk translation ``delta_xyz`` [m] from half-sitting, feet fixed.

    Raises ValueError if the IK does not reach the trunk target within 0.1 mm (out of reach).
    """
    import placo

    d = finite_array("delta_xyz", delta_xyz, (3,))
    robot, q0 = _half_sitting_robot()
    T_world_left = robot.get_T_world_frame("left_foot")
    T_world_right = robot.get_T_world_frame("right_foot")
    T_world_trunk = robot.get_T_world_frame("trunk")
    p_world_com0 = robot.com_world().copy()

    solver = placo.KinematicsSolver(robot)
    solver.mask_fbase(False)
    solver.add_frame_task("left_foot", T_world_left).configure("left_foot", "hard", 1.0, 1.0)
    solver.add_frame_task("right_foot", T_world_right).configure("right_foot", "hard", 1.0, 1.0)
    T_target = T_world_trunk.copy()
    T_target[:3, 3] += d
    solver.add_frame_task("trunk", T_target).configure("trunk", "soft", 1.0, 1.0)
    posture = solver.add_joints_task()
    posture.set_joints({n: v for n, v in q0.items() if not n.startswith(("RLEG", "LLEG"))})
    posture.configure("posture", "soft", 1e-3)
    for _ in range(iterations):
        robot.update_kinematics()
        solver.solve(True)
    robot.update_kinematics()
    miss = np.linalg.norm(robot.get_T_world_frame("trunk")[:3, 3] - T_target[:3, 3])
    if miss > 1e-4:
        raise ValueError(f"delta_xyz = {d.tolist()} is out of reach of the legs (trunk misses by {miss:.4f} m)")
    angles = {n: float(robot.get_joint(n)) for n in q0}
    return TorsoShift(joint_angles=angles, p_world_com_shift=robot.com_world() - p_world_com0)
