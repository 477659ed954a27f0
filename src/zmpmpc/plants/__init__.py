"""Plants the pattern controller (:mod:`zmpmpc.control`) drives: one adapter each, behind the
:class:`zmpmpc.control.closed_loop.Plant` protocol.

- :mod:`zmpmpc.plants.lipm`: the cart-table / LIPM plant at 1 ms (numpy only).
- :mod:`zmpmpc.plants.hrp2`: the MuJoCo HRP-2-class model with its 1 ms layer (estimator,
  stabiliser, PlaCo whole-body IK); MuJoCo and PlaCo are imported only by the modules that use them.

Import the submodules directly; this package imports nothing.
"""
