"""Old module paths kept importable for one release (deprecated; see CHANGELOG.md).

The package was laid out by layer in 0.2.0 (docs/ARCHITECTURE.md): the controller in
:mod:`zmpmpc.control`, the plants in :mod:`zmpmpc.plants`, the runs that study them in
:mod:`zmpmpc.studies`. Code written against the 0.1 paths (``zmpmpc.online.loop``,
``zmpmpc.wholebody.walk``, ``zmpmpc.sim``, ``zmpmpc.robot``, ...) still imports: a finder on
``sys.meta_path`` answers an old name with the *same module object* as its new name (classes
compare identical, nothing is imported twice) and emits one :class:`DeprecationWarning` naming the
new path. The finder imports nothing until an old name is asked for.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings
from types import ModuleType
from typing import Any

#: old dotted name -> new dotted name (modules and packages)
MOVED: dict[str, str] = {
    "zmpmpc.online": "zmpmpc.control",
    "zmpmpc.online.config": "zmpmpc.control.config",
    "zmpmpc.online.controller": "zmpmpc.control.controller",
    "zmpmpc.online.reference_window": "zmpmpc.control.reference_window",
    "zmpmpc.online.swing": "zmpmpc.swing",
    "zmpmpc.online.support": "zmpmpc.control.support",
    "zmpmpc.online.closed_loop": "zmpmpc.control.closed_loop",
    "zmpmpc.online.plant": "zmpmpc.plants.lipm.plant",
    "zmpmpc.online.feedback": "zmpmpc.plants.lipm.feedback",
    "zmpmpc.online.loop": "zmpmpc.plants.lipm.adapter",
    "zmpmpc.online._lipm_kernel": "zmpmpc.plants.lipm._block_kernel",
    "zmpmpc.online.push_table": "zmpmpc.studies.push_table",
    "zmpmpc.online.bound": "zmpmpc.studies.bound",
    "zmpmpc.online.soak": "zmpmpc.studies.soak",
    "zmpmpc.online.scenarios": "zmpmpc.studies.scenarios",
    "zmpmpc.wholebody": "zmpmpc.plants.hrp2",
    "zmpmpc.wholebody.walk": "zmpmpc.plants.hrp2.adapter",
    "zmpmpc.wholebody.estimator": "zmpmpc.plants.hrp2.estimator",
    "zmpmpc.wholebody.stabilizer": "zmpmpc.plants.hrp2.stabilizer",
    "zmpmpc.wholebody.ik": "zmpmpc.plants.hrp2.ik",
    "zmpmpc.wholebody.standing": "zmpmpc.plants.hrp2.standing",
    "zmpmpc.wholebody.experiments": "zmpmpc.studies.experiments",
    "zmpmpc.wholebody.demo": "zmpmpc.studies.demo",
    "zmpmpc.wholebody.gaits": "zmpmpc.studies.gaits",
    "zmpmpc.wholebody.diagnose": "zmpmpc.studies.diagnose",
    "zmpmpc.wholebody.push": "zmpmpc.studies.robot_push",
    "zmpmpc.sim": "zmpmpc.plants.hrp2.sim",
    "zmpmpc.sim.env": "zmpmpc.plants.hrp2.sim.env",
    "zmpmpc.sim.zmp": "zmpmpc.plants.hrp2.sim.zmp",
    "zmpmpc.sim.disturbances": "zmpmpc.plants.hrp2.sim.disturbances",
    "zmpmpc.sim.terrain": "zmpmpc.plants.hrp2.sim.terrain",
    "zmpmpc.sim.render": "zmpmpc.plants.hrp2.sim.render",
    "zmpmpc.robot": "zmpmpc.plants.hrp2.model",
    "zmpmpc.robot.build": "zmpmpc.plants.hrp2.model.build",
    "zmpmpc.robot.hrp2_params": "zmpmpc.plants.hrp2.model.hrp2_params",
}


class _AliasLoader(importlib.abc.Loader):
    """Hands the import system the already-imported new module under the old name."""

    def __init__(self, old: str, new: str) -> None:
        self.old, self.new = old, new
        self._spec: Any = None

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        warnings.warn(f"{self.old} is deprecated: it moved to {self.new} (zmpmpc 0.2.0; the old path goes in 0.3)",
                      DeprecationWarning, stacklevel=2)
        module = importlib.import_module(self.new)
        self._spec = module.__spec__
        return module

    def exec_module(self, module: ModuleType) -> None:
        # the import system set __spec__ to the alias spec: give the module its own back
        module.__spec__ = self._spec


class _MovedFinder(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> importlib.machinery.ModuleSpec | None:
        new = MOVED.get(fullname)
        if new is None:
            return None
        return importlib.machinery.ModuleSpec(fullname, _AliasLoader(fullname, new),
                                              is_package=hasattr(sys.modules.get(new), "__path__") or None)


def install() -> None:
    """Put the finder first on ``sys.meta_path`` (once)."""
    if not any(isinstance(f, _MovedFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _MovedFinder())
