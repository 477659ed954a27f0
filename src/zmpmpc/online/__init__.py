"""Online walking control (Section IV) on a cart-table / LIPM plant at 1 ms.

- :mod:`zmpmpc.online.plant`: the LIPM plant, ZMP saturation on the support polygon, ZMP lag,
  sensor noise, disturbances, fall detection.
- :mod:`zmpmpc.online.support`: support polygons and the projection that saturates the ZMP.
- :mod:`zmpmpc.online.swing`: swing-foot trajectories redesigned under velocity/acceleration limits.
- :mod:`zmpmpc.online.loop`: the controller (20 ms generation from the estimated state, 1 ms
  feedback), :func:`~zmpmpc.online.loop.run` and :class:`~zmpmpc.online.loop.RunResult`.
- :mod:`zmpmpc.online.scenarios`: the default gaits and disturbances.
- :mod:`zmpmpc.online.push_table`: push-recovery tables by bisection, process pool or Dask.

Import the submodules directly; this package imports nothing heavy.
"""
