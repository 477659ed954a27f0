"""The deprecated names of the Opti references that moved out of the package in 0.2.

The readable CasADi ``Opti`` forms (``solve_opti``, f4's ``solve_nlp``) live in the repository's
top-level ``formulations/`` folder, beside the package (docs/ARCHITECTURE.md, "Layers"). The 0.1
names ``zmpmpc.formulations.fN_*.solve_opti`` still resolve for one release through each module's
``__getattr__``, which calls :func:`moved`: a ``DeprecationWarning`` and the top-level function.
This is the one place where the package reaches the top-level folder (tests/test_layers.py).
"""

from __future__ import annotations

import importlib
import warnings
from typing import Any


def moved(module: str, name: str, names: tuple[str, ...]) -> Any:
    """``formulations.<module's last part>.<name>`` for a deprecated ``name`` of ``names`` (warns);
    AttributeError for any other name, as a module without ``__getattr__`` would raise."""
    if name not in names:
        raise AttributeError(f"module {module!r} has no attribute {name!r}")
    target = "formulations." + module.rsplit(".", 1)[-1]
    warnings.warn(f"{module}.{name} moved to {target}.{name} (the readable references at the repository's top "
                  f"level); the old name goes in 0.3", DeprecationWarning, stacklevel=3)
    try:
        ref = importlib.import_module(target)
    except ImportError as exc:
        raise AttributeError(f"{module}.{name} moved to {target}.{name}, which does not import ({exc}); install the "
                             f"repository (pip install -e .) or put its top level on the path") from None
    return getattr(ref, name)
