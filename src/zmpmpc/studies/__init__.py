"""Studies: runs that drive the controller on a plant and tabulate what it survives.

- :mod:`~zmpmpc.studies.scenarios`: the embedded LIPM scenarios.
- :mod:`~zmpmpc.studies.push_table`: largest push survived by bisection (LIPM or MuJoCo).
- :mod:`~zmpmpc.studies.bound`: the recovery bound beside the push table.
- :mod:`~zmpmpc.studies.soak`: randomized rollouts against ground truth.
- :mod:`~zmpmpc.studies.gaits`, :mod:`~zmpmpc.studies.robot_push`, :mod:`~zmpmpc.studies.demo`,
  :mod:`~zmpmpc.studies.experiments`, :mod:`~zmpmpc.studies.diagnose`: the robot's gaits, its
  push protocol, the demo, the paper's HRP-2 experiments, the terrain diagnosis.

Import the submodules directly; this package imports nothing.
"""
