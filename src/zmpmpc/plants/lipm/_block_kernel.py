"""An optional compiled kernel of the LIPM 1 ms layer over one 20 ms block (no sensor noise).

:meth:`zmpmpc.plants.lipm.adapter.LIPMAdapter.advance_block` advances the 1 ms layer one generation period
at a time; its Python form spends most of its time in interpreter overhead (about 20 small numpy calls
and a scalar loop of ~40 float operations per tick). This module compiles the same computation, in
the same operation order, as a C function (``cc -O2 -ffp-contract=off``: IEEE double, no fused
multiply-add, no reassociation) and calls it through ``ctypes``; per tick j of the block:

* the reference sample (:meth:`PatternController.sample_block`, constant jerk u within a preview
  sample of T, Eq. 4 in continuous time): i = min(floor((t_j - t_s) / T + 1e-9), n_u - 1),
  tau = (t_j - t_s) - i T, c = x + tau (v + tau (a / 2 + (tau u) / 6)), v_c = v + tau (a + (tau u) / 2),
  p_gen = c - (h/g) (a + tau u), dp_gen = v_c - (h/g) u, p_des = (1 - f) d_i + f d_{i+1}, f = tau / T;
* Kajita's feedback p_d = p_gen + tau_l dp_gen + k1 (c_gen - c) + k2 (v_gen - v) + k3 (p_gen - p);
* the plant (:meth:`LIPMPlant.step`): s = proj_S(p_d), p <- proj_S(p + k_lag (s - p)), e = p - F / (M w^2),
  c <- e + (c - e) cosh(w dt) + (v / w) sinh(w dt), v <- (c - e) w sinh(w dt) + v cosh(w dt), with
  proj_S the nearest point of the support polygon S (the point itself inside:
  n . p - d <= 1e-12 on every half-plane), computed as :func:`zmpmpc.plants.lipm.adapter.project_fast`;
* the fall checks every ``fall_every`` ticks (capture point xi = c + v / w against the fall region,
  the CoM against the stance foot).

Python evaluates ``a + b * c + d`` as ((a + (b c)) + d) and so does C; ``x ** 2`` is the C library's
``pow(x, 2)`` in both; ``max``/``min`` are written out as Python's (first argument kept on ties).
Only ``math.hypot`` (Python's own algorithm) is not reproduced: the kernel uses the C library's
``hypot`` for the two fall thresholds only and declines the block (returns -1, the caller then steps
it per tick in Python) when a distance lies within 1e-9 of its threshold, so every decision is the
Python one. The kernel declines, too, whenever a fall check fires or a value is not finite.

Without a C compiler (or with ``ZMPMPC_NO_KERNEL=1``) :func:`load` returns None and the Python form
runs; both give the same logs bit for bit (tests/test_lipm_kernel.py). The C is
``src/zmpmpc/_kernels/lipm_block.c``, built by the package's build (:mod:`zmpmpc._ckernel`: the flags, where the
library is looked for).
"""

from __future__ import annotations

from zmpmpc import _ckernel

#: the compiler flags (zmpmpc._ckernel.LIBRARIES): no contraction into FMA, no fast math (module docstring)
FLAGS = _ckernel.LIBRARIES["zmpmpc_lipm_block"].flags


def load() -> object | None:
    """The compiled ``lipm_block`` (a ctypes function, its 19 pointer arguments declared), or None when disabled
    (``ZMPMPC_NO_KERNEL=1``) or not available (:func:`zmpmpc._ckernel.library`)."""
    lib = _ckernel.library("zmpmpc_lipm_block")
    return None if lib is None else lib.lipm_block


def load_packed() -> object | None:
    """``lipm_block_packed`` (the addresses of :func:`load`'s function in one int64 array of 19), or None
    when :func:`load` gives None."""
    return _ckernel.function("lipm_block")
