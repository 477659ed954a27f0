"""The plant-agnostic pattern controller (Sec. IV): generation every 20 ms from the estimated
actual state, the adjusters' decisions, and the 1 ms reference samples a plant's layer follows.

- :mod:`~zmpmpc.control.config`: ``PatternConfig``, ``StepLimits``, ``ControllerConfig``.
- :mod:`~zmpmpc.control.controller`: ``PatternController`` (``cycle``, ``sample``), ``ReferenceSample``.
- :mod:`~zmpmpc.control.reference_block`: the constant-jerk interpolation and ``ReferenceBlock`` (one 20 ms period).
- :mod:`~zmpmpc.control.reference_window`: the designed reference of a cycle on the sample grid.

- :mod:`~zmpmpc.control.support`: support polygons; :mod:`~zmpmpc.swing`: swing trajectories.
- :mod:`~zmpmpc.control.closed_loop`: the ``Plant`` protocol, ``LoopRun``, ``closed_loop``, ``RunResult``.

No plant is imported here (the plants live in :mod:`zmpmpc.plants`). Import the submodules directly.
"""
