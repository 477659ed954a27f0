"""The LIPM plant and its adapter.

- :mod:`~zmpmpc.plants.lipm.plant`: the LIPM plant at 1 ms (ZMP saturated on the support polygon,
  lag, noise, disturbances, fall detection).
- :mod:`~zmpmpc.plants.lipm.feedback`: Kajita's ZMP feedback (the law lives in :mod:`zmpmpc.zmp_feedback`).
- :mod:`~zmpmpc.plants.lipm.adapter`: ``LIPMAdapter`` (the 1 ms layer per 20 ms block), ``LoopConfig``,
  ``run()``, ``start_run()``.
- :mod:`~zmpmpc.plants.lipm._block_kernel`: the optional compiled 20 ms block.
"""
