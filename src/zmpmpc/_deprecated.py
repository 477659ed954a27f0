"""Deprecated call forms kept for one release (0.2; they go in 0.3; CHANGELOG.md, "Deprecated").

A function whose flat keyword settings moved into a parameter object (``walk_forward(step_duration=...)``
-> ``walk_forward(timing=GaitTiming(...))``) takes the old arguments through ``*args`` / ``**kwargs`` and
hands them to :func:`legacy_arguments`, which maps them onto the old names, raises Python's own
``TypeError`` for an unknown or repeated one, and warns with one :class:`DeprecationWarning` naming the
old names and the new form.

The warning goes to the first caller outside the module that defines the deprecated function. A caller
inside the ``zmpmpc`` package is not warned: the user cannot act on it (the package's own remaining old
call forms are the package's to move before 0.3).
"""

from __future__ import annotations

import inspect
import warnings
from typing import Any


def _in_package(module: str) -> bool:
    return module == "zmpmpc" or module.startswith("zmpmpc.")


def warn(message: str, home: str | None = None) -> None:
    """One :class:`DeprecationWarning` with ``message``, attributed to the first frame outside this module and
    ``home``, the module of the deprecated function (default: the module that called in; a helper in another
    module names it); nothing when that frame is in the ``zmpmpc`` package."""
    frame = inspect.currentframe()
    here = __name__
    level = 1
    while frame is not None and frame.f_globals.get("__name__") == here:
        frame, level = frame.f_back, level + 1
    if home is None:
        home = None if frame is None else frame.f_globals.get("__name__")
    while frame is not None and frame.f_globals.get("__name__") != home:  # a helper between: to the function
        frame, level = frame.f_back, level + 1
    while frame is not None and frame.f_globals.get("__name__") == home:
        frame, level = frame.f_back, level + 1
    caller = "" if frame is None else str(frame.f_globals.get("__name__", ""))
    del frame
    if _in_package(caller):
        return
    warnings.warn(message, DeprecationWarning, stacklevel=level)


def legacy_arguments(fn: str, names: tuple[str, ...], args: tuple[Any, ...], kwargs: dict[str, Any],
                     instead: str, home: str | None = None) -> dict[str, Any]:
    """The deprecated arguments of a call to ``fn``: ``args`` by position in the order ``names`` (the old
    signature's parameters after the ones the new signature keeps), ``kwargs`` by name (each in ``names``).

    Raises TypeError as Python does for too many positional arguments, an unexpected keyword, or a name given
    both ways. Warns once (:func:`warn`; ``home``: the module of ``fn`` when a helper elsewhere calls in) naming
    what was given and ``instead``, the new form, when anything was.
    """
    if len(args) > len(names):
        raise TypeError(f"{fn}() takes at most {len(names)} deprecated positional arguments after the current "
                        f"ones ({', '.join(names)}), got {len(args)}")
    got = dict(zip(names, args))
    for k, v in kwargs.items():
        if k not in names:
            raise TypeError(f"{fn}() got an unexpected keyword argument {k!r}")
        if k in got:
            raise TypeError(f"{fn}() got multiple values for argument {k!r}")
        got[k] = v
    if got:
        warn(f"{fn}({', '.join(f'{k}=...' for k in got)}) is deprecated (zmpmpc 0.2; the old form goes in 0.3): "
             f"use {instead}", home)
    return got
