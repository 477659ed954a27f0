"""Argument checks shared by the public API: every error names the argument, its value and what is
allowed ("<name> must be ..., got <value>"), and is a ValueError.

Numbers must be real numbers (int, float, numpy scalars or 0-d arrays): strings such as ``"160"``
and booleans are refused rather than converted, so a mistyped configuration fails where it is made.
"""

from __future__ import annotations

import math
import numbers

import numpy as np


def real(name: str, value) -> float:
    """``value`` as a float if it is a real number (not a string, not a bool), else ValueError.
    NaN and inf pass; the callers below decide whether they are allowed."""
    t = type(value)
    if t is float or t is int:  # the common case, without the ABC check below
        return float(value)
    if isinstance(value, (bool, np.bool_)) or not (
        isinstance(value, numbers.Real) or (isinstance(value, np.ndarray) and value.ndim == 0
                                            and value.dtype.kind in "iuf")
    ):
        raise ValueError(f"{name} must be a real number, got {value!r} ({type(value).__name__})")
    return float(value)


def finite(name: str, value) -> float:
    """``value`` as a float if it is a finite real number, else ValueError."""
    v = real(name, value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite number (no NaN or inf), got {value!r}")
    return v


def positive(name: str, value: float) -> float:
    """Return ``value`` as float if it is finite and > 0, else raise ValueError."""
    v = real(name, value)
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def nonnegative(name: str, value: float) -> float:
    """Return ``value`` as float if it is finite and >= 0, else raise ValueError."""
    v = real(name, value)
    if not math.isfinite(v) or v < 0.0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return v


def in_range(name: str, value: float, low: float, high: float, low_open: bool = True, unit: str = "") -> float:
    """Return ``value`` as float if it is finite and in (low, high] (``low_open``) or [low, high]."""
    v = real(name, value)
    ok = math.isfinite(v) and (v > low if low_open else v >= low) and v <= high
    if not ok:
        lo = "(" if low_open else "["
        raise ValueError(f"{name} must be a finite number in {lo}{low:g}, {high:g}]{unit}, got {value!r}")
    return v


def integer_in(name: str, value: int, low: int, high: int | None = None) -> int:
    """Return ``value`` as int if it is an integer (int, numpy integer, or an integral float) with
    low <= value <= high (high None: unbounded)."""
    upper = "inf" if high is None else str(high)
    try:
        v_f = real(name, value)
    except ValueError:
        raise ValueError(f"{name} must be an integer in [{low}, {upper}], got {value!r}") from None
    if not v_f.is_integer():  # NaN and inf are not integers either
        raise ValueError(f"{name} must be an integer in [{low}, {upper}], got {value!r}")
    v = int(v_f)
    if v < low or (high is not None and v > high):
        raise ValueError(f"{name} must be an integer in [{low}, {upper}], got {v}")
    return v


def finite_array(name: str, value, shape: tuple[int | None, ...] | None = None) -> np.ndarray:
    """Return ``value`` as a float array, checking finiteness and (None = any) dimensions."""
    if isinstance(value, (str, bytes)):
        raise ValueError(f"{name} must be an array of real numbers, got {value!r}")
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of real numbers, got {value!r}") from None
    if shape is not None:
        if a.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, a.shape)):
            dims = ", ".join("any" if s is None else str(s) for s in shape)
            want = f"({dims},)" if len(shape) == 1 else f"({dims})"
            raise ValueError(f"{name} must have shape {want}, got {a.shape}")
    if not np.isfinite(a).all():
        bad = float(a[~np.isfinite(a)].ravel()[0]) if a.ndim else float(a)
        raise ValueError(f"{name} must be finite (no NaN or inf), got {bad} in it")
    return a
