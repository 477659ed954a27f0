"""An optional compiled form of :meth:`zmpmpc.formulations.mpc_active_set.ActiveSetMPC._dual_loop`.

The dual-space loop of the full f4 (module docstring of :mod:`zmpmpc.formulations.mpc_active_set`, "Rows of
the condensed maps") spends most of its time in ~60 small numpy calls per solve and ~15 per iteration, not in
arithmetic. The same algorithm is one C function (``-O3``), called through ``ctypes``:

* the border: [B^-1; PvE B^-1] [P_vb,a  q_a] per axis a (the zero columns skipped), Z, S_b = P_bb - P_bv Z
  (inverted by Gauss-Jordan with partial pivoting), x_u = -P^-1 q by the block inversion;
* per row j (the ZMP rows, the landing rows, the bounds): U_j = G_v,j Z - G_b,j, r0_j = g_j x_u - h_j, and the
  columns K[:, j] = U S_b^-1 U_j' + (Es Es_j') K_pp[i, i_j] of the rows that enter;
* Lawson and Hanson's active-set method on the dual (the same steps, tests and tolerances as the Python
  loop), the |A| x |A| systems solved by LU with partial pivoting, and the Goldfarb-Idnani swap for a row
  dependent on the working set;
* x = x_u - P^-1 G_A' lambda once at the end.

The arithmetic is in a different order than numpy's (BLAS), so the answers agree with the Python loop to
rounding, not bit for bit; every answer is checked by the caller as any backend's. Without a C compiler (or
with ``ZMPMPC_NO_KERNEL=1``) :func:`load` returns None and the Python loop runs. The C is
``src/zmpmpc/_kernels/active_set.c``, built by the package's build (:mod:`zmpmpc._ckernel`).
"""

from __future__ import annotations


from zmpmpc import _ckernel


def work_sizes(n: int, H: int, hk: int, mall: int) -> tuple[int, int]:
    """(doubles, longs) of the work arrays of ``dual_loop`` (the layout in ``src/zmpmpc/_kernels/active_set.c``)."""
    c1 = n - 2 * hk + 1
    nbd = n - 2 * hk
    doubles = 2 * c1 * (hk + H) + 3 * mall * nbd + 2 * mall + 2 * mall * mall + 3 * mall + 2 * H + n
    return doubles, mall


def load() -> object | None:
    """The compiled ``dual_loop`` (a ctypes function, its signature set: :data:`zmpmpc._ckernel.KERNELS`), or None
    when disabled (``ZMPMPC_NO_KERNEL=1``) or not available (:func:`zmpmpc._ckernel.library`)."""
    return _ckernel.function("active_set")
