"""The studies' deprecated keyword forms (0.2: they work, warn, and go in 0.3; CHANGELOG.md).

Each study's entry point takes one parameter object (a frozen dataclass such as
:class:`~zmpmpc.studies.push_table.PushTableSpec`) beside its execution settings (output folder,
workers, progress). Its 0.1 form, the object's fields as keyword arguments, is still accepted:
:func:`spec_from_keywords` builds the object from them and warns with a DeprecationWarning.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping, TypeVar

T = TypeVar("T")


def spec_from_keywords(cls: type[T], func: str, keywords: Mapping[str, Any]) -> T:
    """``cls(**keywords)`` for the deprecated keyword form of ``func`` (its fields as keywords), with a
    DeprecationWarning naming the keywords and the new form (:func:`warn_keywords`)."""
    warn_keywords(cls, func, keywords)
    return cls(**keywords)


def warn_keywords(cls: type, func: str, keywords: Mapping[str, Any]) -> None:
    """The DeprecationWarning of ``func``'s keyword form: ``keywords`` are fields of the parameter
    object ``cls`` given one by one (an unknown keyword is a TypeError, as for any function). The warning is
    the package's one (:func:`zmpmpc._deprecated.warn`): attributed to the first caller outside ``cls``'s module,
    where the study's entry point lives, and not given to a caller inside the package."""
    from zmpmpc._deprecated import warn

    fields = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(keywords) - fields)
    if unknown:
        raise TypeError(f"{func}() got an unexpected keyword argument {unknown[0]!r}")
    named = ", ".join(f"{k}=..." for k in keywords)
    warn(f"{func}({named}) is deprecated since 0.2 and goes in 0.3: pass the parameter object "
         f"{cls.__name__}({named})", home=cls.__module__)


def no_mixing(func: str, spec: Any, keywords: Mapping[str, Any], cls: type | None = None) -> None:
    """A TypeError when ``func`` is given its parameter object and deprecated keywords at once, or (with
    ``cls``) a parameter object that is not a ``cls``."""
    if cls is not None and spec is not None and not isinstance(spec, cls):
        raise TypeError(f"{func}(): expected a {cls.__name__}, got {type(spec).__name__} {spec!r}")
    if spec is not None and keywords:
        raise TypeError(f"{func}(): give the parameter object {type(spec).__name__} or the deprecated keywords "
                        f"({', '.join(sorted(keywords))}), not both")


def resolve_spec(cls: type[T], func: str, spec: Any, legacy: dict[str, Any]) -> T:
    """The parameter object of a table's entry point ``func``: the given ``spec``, the default ``cls()``, or the
    deprecated keywords' (:func:`spec_from_keywords`); a bool in the spec's place is 0.1's positional ``quick``."""
    if isinstance(spec, bool):
        legacy, spec = {"quick": spec, **legacy}, None
    no_mixing(func, spec, legacy, cls)
    if legacy:
        return spec_from_keywords(cls, func, legacy)
    return spec if spec is not None else cls()
