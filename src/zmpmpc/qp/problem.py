"""The quadratic program every formulation produces and every backend consumes.

Conventions are those of qpsolvers::

    minimise    1/2 x' P x + q' x
    subject to  G x <= h,   A x = b,   lb <= x <= ub

Matrices may be dense ``numpy`` arrays or ``scipy.sparse`` matrices; any of the constraint
blocks may be ``None``. ``lb``/``ub`` may hold ``-inf``/``+inf``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypedDict, overload

import numpy as np
import scipy.sparse as sp

from zmpmpc.qp.exceptions import ProblemError

if TYPE_CHECKING:  # pragma: no cover
    from numpy.typing import ArrayLike
    from typing_extensions import Unpack

Matrix = Any  # np.ndarray | scipy.sparse matrix


@overload
def _as_vec(name: str, v: None, n: int | None) -> None: ...
@overload
def _as_vec(name: str, v: ArrayLike, n: int | None) -> np.ndarray: ...


def _as_vec(name: str, v: ArrayLike | None, n: int | None) -> np.ndarray | None:
    """``v`` as a 1-D float array of length ``n`` (any length if ``n`` is None); None stays None."""
    if v is None:
        return None
    a = np.asarray(v, dtype=float).reshape(-1) if np.ndim(v) <= 1 else None
    if a is None:
        raise ProblemError(f"{name} must be a vector, got an array of shape {np.shape(v)}")
    if n is not None and a.shape[0] != n:
        raise ProblemError(f"{name} must have length {n}, got {a.shape[0]}")
    return a


def _as_mat(name: str, M: Matrix | None) -> Matrix | None:
    """``M`` as a CSC matrix (if sparse) or a 2-D float array (a 1-D one becomes a row); None stays None."""
    if M is None:
        return None
    if sp.issparse(M):
        return sp.csc_matrix(M, dtype=float)
    a = np.asarray(M, dtype=float)
    if a.ndim == 1:
        a = a.reshape(1, -1)
    if a.ndim != 2:
        raise ProblemError(f"{name} must be a 2-D matrix, got shape {a.shape}")
    return a


def _finite(name: str, M: Matrix | None, allow_inf: int = 0) -> None:
    """allow_inf: 0 none, +1 +inf allowed, -1 -inf allowed."""
    if M is None:
        return
    data = M.data if sp.issparse(M) else np.asarray(M)
    if np.any(np.isnan(data)):
        raise ProblemError(f"{name} contains NaN")
    if allow_inf == 0 and not np.all(np.isfinite(data)):
        raise ProblemError(f"{name} contains inf")
    if allow_inf == 1 and np.any(data == -np.inf):
        raise ProblemError(f"{name} contains -inf (only +inf means 'no bound')")
    if allow_inf == -1 and np.any(data == np.inf):
        raise ProblemError(f"{name} contains +inf (only -inf means 'no bound')")


def _short(v: Any) -> str:
    """A scalar for a repr: floats to 4 significant digits."""
    return f"{v:.4g}" if isinstance(v, (float, np.floating)) else repr(v)


class ProblemParts(TypedDict, total=False):
    """The fields of a :class:`Problem` besides P and q, as :meth:`Problem.unchecked` takes them by keyword."""

    G: Matrix | None
    h: np.ndarray | None
    A: Matrix | None
    b: np.ndarray | None
    lb: np.ndarray | None
    ub: np.ndarray | None
    name: str
    meta: dict[str, Any] | None


_PARTS = frozenset(ProblemParts.__annotations__)


@dataclass(repr=False)
class Problem:
    """A convex QP ``min 1/2 x'Px + q'x  s.t. Gx <= h, Ax = b, lb <= x <= ub``.

    Attributes:
        P: (n, n) symmetric positive semidefinite cost matrix (dense or sparse).
        q: (n,) linear cost.
        G, h: inequality constraints (m_in, n), (m_in,), or both None.
        A, b: equality constraints (m_eq, n), (m_eq,), or both None.
        lb, ub: (n,) box bounds or None; entries may be -inf / +inf.
        name: free label (formulation, sample, ...), stored with the problem.
        meta: free numeric metadata (kept in memory; scalars are saved by ``to_npz``).

    Construction validates shapes, NaN/inf and the symmetry of P, raising ``ValueError``
    naming the offending argument (:class:`~zmpmpc.qp.exceptions.ProblemError`, a ValueError).
    """

    P: Matrix
    q: np.ndarray
    G: Matrix | None = None
    h: np.ndarray | None = None
    A: Matrix | None = None
    b: np.ndarray | None = None
    lb: np.ndarray | None = None
    ub: np.ndarray | None = None
    name: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.P = _as_mat("P", self.P)
        if self.P is None or self.P.shape[0] != self.P.shape[1]:
            raise ProblemError(f"P must be a square matrix, got shape {None if self.P is None else self.P.shape}")
        n = self.P.shape[0]
        if n == 0:
            raise ProblemError("P must have at least one row (n >= 1 variables)")
        self.q = _as_vec("q", self.q, n)
        for Mn, vn in (("G", "h"), ("A", "b")):
            M, v = getattr(self, Mn), getattr(self, vn)
            if (M is None) != (v is None):
                raise ProblemError(f"{Mn} and {vn} must be given together (got {Mn}="
                                   f"{'None' if M is None else 'matrix'}, {vn}={'None' if v is None else 'vector'})")
            if M is None:
                continue
            M = _as_mat(Mn, M)
            assert M is not None  # _as_mat keeps None only for None
            if M.shape[1] != n:
                raise ProblemError(f"{Mn} must have {n} columns (the number of variables), got {M.shape[1]}")
            v = _as_vec(vn, v, M.shape[0])
            if M.shape[0] == 0:
                M, v = None, None
            setattr(self, Mn, M)
            setattr(self, vn, v)
        self.lb = _as_vec("lb", self.lb, n)
        self.ub = _as_vec("ub", self.ub, n)
        _finite("P", self.P)
        _finite("q", self.q)
        _finite("G", self.G)
        _finite("A", self.A)
        _finite("h", self.h, allow_inf=1)
        _finite("b", self.b)
        _finite("lb", self.lb, allow_inf=-1)
        _finite("ub", self.ub, allow_inf=1)
        D = self.P - self.P.T
        if sp.issparse(D):
            asym = float(abs(D).max()) if D.nnz else 0.0
            scale = max(1.0, float(abs(self.P).max()) if self.P.nnz else 0.0)
        else:
            asym = float(np.abs(D).max())
            scale = max(1.0, float(np.abs(self.P).max()))
        if asym > 1e-9 * scale:
            raise ProblemError(f"P must be symmetric (max |P - P'| = {asym:.3g})")
        if self.lb is not None and self.ub is not None and np.any(self.lb > self.ub):
            i = int(np.argmax(self.lb > self.ub))
            raise ProblemError(f"lb must be <= ub elementwise (index {i}: {self.lb[i]} > {self.ub[i]})")

    @classmethod
    def unchecked(cls, P: np.ndarray, q: np.ndarray, **parts: Unpack[ProblemParts]) -> "Problem":
        """A Problem from arrays already in canonical form (dense float arrays of consistent sizes,
        P symmetric, vectors 1-D), without the checks of the constructor. For builders that update
        cached, once-validated data every control cycle (the checks cost more than the solve there);
        everyone else uses ``Problem(...)``. The other fields by keyword (:class:`ProblemParts`: G, h, A, b, lb,
        ub default None, name "", meta {}); any other keyword is a TypeError."""
        if not parts.keys() <= _PARTS:
            raise TypeError(f"Problem.unchecked() got unexpected keyword arguments {sorted(parts.keys() - _PARTS)} "
                            f"(the fields are P, q, {', '.join(sorted(_PARTS))})")
        obj = cls.__new__(cls)
        obj.P, obj.q, obj.G, obj.h = P, q, parts.get("G"), parts.get("h")
        obj.A, obj.b, obj.lb, obj.ub = parts.get("A"), parts.get("b"), parts.get("lb"), parts.get("ub")
        meta = parts.get("meta")
        obj.name, obj.meta = parts.get("name", ""), {} if meta is None else meta
        return obj

    # ---------------------------------------------------------------- sizes
    def __repr__(self) -> str:
        kind = "sparse" if sp.issparse(self.P) else "dense"
        nnz = self.P.nnz if sp.issparse(self.P) else int(np.count_nonzero(self.P))
        parts = [f"name={self.name!r}" if self.name else None, f"n={self.n}", f"m_in={self.m_in}",
                 f"m_eq={self.m_eq}", "box" if self.has_box else None, f"P {kind} nnz={nnz}"]
        keys = [k for k, v in self.meta.items() if np.isscalar(v)][:4]
        if keys:
            parts.append("meta={" + ", ".join(f"{k}: {_short(self.meta[k])}" for k in keys) + "}")
        return "Problem(" + ", ".join(p for p in parts if p) + ")"

    @property
    def n(self) -> int:
        """Number of variables."""
        return int(self.P.shape[0])

    @property
    def m_in(self) -> int:
        return 0 if self.G is None else int(self.G.shape[0])

    @property
    def m_eq(self) -> int:
        return 0 if self.A is None else int(self.A.shape[0])

    @property
    def has_box(self) -> bool:
        return self.lb is not None or self.ub is not None

    def box(self) -> tuple[np.ndarray, np.ndarray]:
        """(lb, ub) with missing sides filled by -inf/+inf."""
        lb = np.full(self.n, -np.inf) if self.lb is None else self.lb
        ub = np.full(self.n, np.inf) if self.ub is None else self.ub
        return lb, ub

    # ---------------------------------------------------------------- conversions
    @staticmethod
    def dense_of(M: Matrix | None) -> np.ndarray | None:
        """``M`` as a dense array (a sparse one converted); None stays None."""
        if M is None:
            return None
        return M.toarray() if sp.issparse(M) else np.asarray(M)

    @staticmethod
    def sparse_of(M: Matrix | None) -> sp.csc_matrix | None:
        if M is None:
            return None
        return sp.csc_matrix(M)

    def two_sided(self, include_box: bool) -> tuple[sp.csc_matrix, np.ndarray, np.ndarray]:
        """(M, l, u) with l <= M x <= u stacking A x = b, G x <= h and, if ``include_box``,
        lb <= x <= ub (the form of OSQP and CasADi's conic interface)."""
        blocks, lo, up = [], [], []
        if self.A is not None:
            assert self.b is not None  # A and b come together (Problem.__post_init__)
            blocks.append(sp.csc_matrix(self.A))
            lo.append(self.b)
            up.append(self.b)
        if self.G is not None:
            assert self.h is not None  # G and h come together (Problem.__post_init__)
            blocks.append(sp.csc_matrix(self.G))
            lo.append(np.full(self.m_in, -np.inf))
            up.append(self.h)
        if include_box and self.has_box:
            lb, ub = self.box()
            blocks.append(sp.identity(self.n, format="csc"))
            lo.append(lb)
            up.append(ub)
        M = sp.vstack(blocks, format="csc") if blocks else sp.csc_matrix((0, self.n))
        M.sort_indices()
        return M, (np.concatenate(lo) if lo else np.zeros(0)), (np.concatenate(up) if up else np.zeros(0))

    def objective(self, x: np.ndarray) -> float:
        """1/2 x'Px + q'x."""
        x = np.asarray(x, float)
        return float(0.5 * x @ (self.P @ x) + self.q @ x)

    def primal_residual(self, x: np.ndarray) -> float:
        """Largest constraint violation max(Gx - h, |Ax - b|, lb - x, x - ub, 0) (inf norm)."""
        x = np.asarray(x, float)
        r = 0.0
        if self.G is not None:
            r = max(r, float((self.G @ x - self.h).max(initial=0.0)))
        if self.A is not None:
            r = max(r, float(np.abs(self.A @ x - self.b).max(initial=0.0)))
        if self.lb is not None:
            r = max(r, float((self.lb - x).max(initial=0.0)))
        if self.ub is not None:
            r = max(r, float((x - self.ub).max(initial=0.0)))
        return r

    def dual_residual(self, x: np.ndarray, y: np.ndarray | None, z: np.ndarray | None,
                      z_box: np.ndarray | None) -> float:
        """Stationarity residual ||Px + q + G'z + A'y + z_box||_inf (qpsolvers sign convention)."""
        r = self.P @ x + self.q
        if self.G is not None and z is not None:
            r = r + self.G.T @ z
        if self.A is not None and y is not None:
            r = r + self.A.T @ y
        if z_box is not None and self.has_box:
            r = r + z_box
        return float(np.abs(r).max())

    def duality_gap(self, x: np.ndarray, y: np.ndarray | None, z: np.ndarray | None,
                    z_box: np.ndarray | None) -> float:
        """|x'Px + q'x + h'z + b'y + lb'z_box^- + ub'z_box^+| (qpsolvers' definition)."""
        gap = float(x @ (self.P @ x) + self.q @ x)
        if self.G is not None and z is not None:
            assert self.h is not None  # G and h come together (Problem.__post_init__)
            gap += float(self.h[np.isfinite(self.h)] @ z[np.isfinite(self.h)])
        if self.A is not None and y is not None:
            gap += float(self.b @ y)
        if z_box is not None and self.has_box:
            lb, ub = self.box()
            zn, zp = np.minimum(z_box, 0.0), np.maximum(z_box, 0.0)
            fl, fu = np.isfinite(lb), np.isfinite(ub)
            gap += float(lb[fl] @ zn[fl] + ub[fu] @ zp[fu])
        return abs(gap)

    # ---------------------------------------------------------------- persistence
    def to_npz(self, path: str | Path) -> Path:
        """Save as an ``.npz`` with keys P, q, G, h, A, b, lb, ub (dense arrays; absent
        blocks stored as empty arrays of the right width) plus ``name`` and scalar ``meta_*``."""
        path = Path(path)
        n = self.n
        arrays: dict[str, Any] = {
            "P": self.dense_of(self.P),
            "q": self.q,
            "G": self.dense_of(self.G) if self.G is not None else np.zeros((0, n)),
            "h": self.h if self.h is not None else np.zeros(0),
            "A": self.dense_of(self.A) if self.A is not None else np.zeros((0, n)),
            "b": self.b if self.b is not None else np.zeros(0),
            "lb": self.lb if self.lb is not None else np.full(n, -np.inf),
            "ub": self.ub if self.ub is not None else np.full(n, np.inf),
            "name": np.array(self.name),
        }
        for k, v in self.meta.items():
            if np.isscalar(v) or (isinstance(v, np.ndarray) and v.size < 10000):
                arrays[f"meta_{k}"] = np.asarray(v)
        np.savez_compressed(path, **arrays)
        return path if path.suffix == ".npz" else path.with_suffix(path.suffix + ".npz")

    @classmethod
    def from_npz(cls, path: str | Path) -> "Problem":
        """Load what :meth:`to_npz` wrote (or any npz with at least P and q)."""
        with np.load(path, allow_pickle=False) as d:
            keys = set(d.files)
            if not {"P", "q"} <= keys:
                raise ProblemError(f"{path}: an npz problem needs at least keys P and q, has {sorted(keys)}")
            get = lambda k: d[k] if k in keys else None  # noqa: E731
            G, h, A, b = get("G"), get("h"), get("A"), get("b")
            lb, ub = get("lb"), get("ub")
            if G is not None and G.shape[0] == 0:
                G, h = None, None
            if A is not None and A.shape[0] == 0:
                A, b = None, None
            if lb is not None and np.all(np.isneginf(lb)):
                lb = None
            if ub is not None and np.all(np.isposinf(ub)):
                ub = None
            meta = {k[5:]: (d[k].item() if d[k].ndim == 0 else d[k]) for k in keys if k.startswith("meta_")}
            name = str(d["name"]) if "name" in keys else ""
            return cls(P=d["P"], q=d["q"], G=G, h=h, A=A, b=b, lb=lb, ub=ub, name=name, meta=meta)
