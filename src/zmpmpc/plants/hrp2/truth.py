"""The perfect estimate of the MuJoCo HRP-2: MuJoCo's own state in the estimator's interface.

``WalkConfig(estimator='truth')`` (:mod:`zmpmpc.plants.hrp2.adapter`) runs the walk with this
estimator instead of :class:`~zmpmpc.plants.hrp2.estimator.StateEstimator`. It is the experiment
that separates the estimator's share of a result from the loop's (issue 23): everything after the
estimate (the support-frame shift, the pattern's regeneration, the stabiliser, the ground adaptation
and the landing correction) is the same code as with the measured estimate; only the numbers differ.

Each update runs the measured estimator (so its contact decision, F/T forces and the base pose that
:meth:`~zmpmpc.plants.hrp2.estimator.StateEstimator.sole_position_commanded` needs stay what the
robot would have) and then replaces, in the :class:`~zmpmpc.plants.hrp2.estimator.RobotStateEstimate`:

* the CoM c by MuJoCo's whole-body CoM (``subtree_com`` of the root body) and its velocity v by the
  subtree linear momentum / mass (``mj_subtreeVel``); the DCM xi = c + v / omega (omega = sqrt(g/h));
* the soles' positions and attitudes by MuJoCo's sole frames (``Hrp2Sim.foot_pose``);
* the ZMP, while a foot is in contact, by the two-foot F/T formula at the *true* sole poses
  (:func:`zmpmpc.plants.hrp2.sim.measured_zmp`: Kajita et al., Introduction to Humanoid Robotics,
  Sec. 3.2.2; MuJoCo's F/T sensors are exact, so this is the ZMP of the contact forces up to the sole
  plates' inertia).

All of it is in MuJoCo's world frame, as the measured estimate is in its leg-odometry world frame;
the adapter then expresses both in the controller's frame, the plan's frame anchored at the
supporting feet (``WalkConfig.estimate_frame = 'support'``): c + delta with
delta = sum_f w_f (p_plan,f - p_f) over the feet in contact, w_f = f_z,f / sum f_z (here p_f the
true sole positions). MuJoCo's values are those of the start of the last ``mj_step`` (the state its
sensors read), 1 ms old, like the measured estimate's inputs.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from zmpmpc.plants.hrp2.estimator import EstimatorConfig, RobotStateEstimate, StateEstimator


class TruthEstimator(StateEstimator):
    """:class:`StateEstimator` whose CoM, velocity, DCM, ZMP and soles are MuJoCo's (module docstring).

    Args:
        sim: the :class:`~zmpmpc.plants.hrp2.sim.Hrp2Sim` the robot runs in.
        config: settings of the underlying measured estimator (its ``com_height`` gives omega).
    """

    def __init__(self, sim: Any, config: EstimatorConfig | None = None) -> None:
        import mujoco

        super().__init__(config)
        self.sim = sim
        self._subtree_vel = mujoco.mj_subtreeVel
        self._root = sim.trunk_id

    def update(self, **sensors: Any) -> RobotStateEstimate:
        """The measured estimator's update on the same sensors, then MuJoCo's state (module docstring)."""
        from zmpmpc.plants.hrp2.sim import measured_zmp

        est = super().update(**sensors)
        sim = self.sim
        d = sim.data
        c = d.subtree_com[self._root].tolist()
        self._subtree_vel(sim.model, d)
        v = d.subtree_linvel[self._root].tolist()
        w = self.omega
        soles = {}
        for f in ("left", "right"):
            p, R = sim.foot_pose(f)
            soles[f] = (R.tolist(), p.tolist())
        zmp = None
        if est.zmp is not None:
            z = measured_zmp(sim).combined
            zmp = None if z is None else (float(z[0]), float(z[1]))
        vals = (c[0], c[1], c[2], v[0], v[1], v[2], c[0] + v[0] / w, c[1] + v[1] / w,
                zmp[0] if zmp is not None else 0.0, zmp[1] if zmp is not None else 0.0)
        buf = np.array(vals)
        return RobotStateEstimate(
            com=buf[0:3], com_velocity=buf[3:6], dcm=buf[6:8], zmp=None if zmp is None else buf[8:10],
            contact=est.contact, com_kinematic=list(c), zmp_bias=[0.0, 0.0], fz_left=est.fz_left,
            fz_right=est.fz_right, _soles=soles, floats=vals)
