"""The MuJoCo HRP-2-class model and its 1 ms layer.

- :mod:`~zmpmpc.plants.hrp2.model`: the parameter source and the MJCF/URDF generator.
- :mod:`~zmpmpc.plants.hrp2.sim`: the MuJoCo environment (sensors, pushes, terrain, rendering).
- :mod:`~zmpmpc.plants.hrp2.estimator`, :mod:`~zmpmpc.plants.hrp2.stabilizer`,
  :mod:`~zmpmpc.plants.hrp2.ik`: state estimator, stabiliser, PlaCo whole-body IK.
- :mod:`~zmpmpc.plants.hrp2.reactive`: ``ReactiveLayer``, the 1 ms layer as one object (estimator ->
  stabiliser -> CoM admittance -> IK), which the adapter and the standing harness both drive.
- :mod:`~zmpmpc.plants.hrp2.sole_targets`: the sole target heights on unknown ground and the swing
  sole's landing feedback.
- :mod:`~zmpmpc.plants.hrp2.adapter`: ``Hrp2Adapter``, ``WalkConfig``, ``walk()``.
- :mod:`~zmpmpc.plants.hrp2.standing`: standing balance on the same layer.
- :mod:`~zmpmpc.plants.hrp2.limits`: the robot's step limits for the controller.
- :mod:`~zmpmpc.plants.hrp2.torso_shift`: CoM shift of a trunk translation by IK (Fig. 8's question).

Importing this package imports nothing heavy.
"""

from typing import Any

_TORSO_SHIFT = ("TorsoShift", "com_shift_for_torso_shift", "torso_shift_ik")


def __getattr__(name: str) -> Any:
    # the 0.1 package zmpmpc.wholebody exported these (now zmpmpc.plants.hrp2.torso_shift)
    if name in _TORSO_SHIFT:
        from zmpmpc.plants.hrp2 import torso_shift

        return getattr(torso_shift, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
