"""Check that the built API reference documents every public name of the packages it covers.

``python docs/api/check_coverage.py DIR`` (run by ``.ci/docs`` after the build): for every module
under the covered packages (private modules, ``_*``, excluded), each name of its ``__all__`` (or,
without one, each public name it defines) must be an object of DIR/objects.inv, under the module
that defines it (a package's re-exports are documented once, where they are defined). Exit 1 with
the missing names listed.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import sys
from pathlib import Path

from sphinx.util.inventory import InventoryFile

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "src"))  # this tree's package, as conf.py

#: the packages of the reference (docs/api/*.rst); the core modules are listed one by one
COVERED = ("zmpmpc", "zmpmpc.adjusters", "zmpmpc.qp", "zmpmpc.formulations", "zmpmpc.control",
           "zmpmpc.plants.lipm", "zmpmpc.plants.hrp2")
CORE = ("cart_table", "preview", "generator", "footsteps", "sensitivity", "finite_differences", "geometry",
        "landing", "swing", "zmp_feedback")


def modules() -> list[str]:
    out = []
    for pkg in COVERED:
        if pkg == "zmpmpc":
            out += ["zmpmpc"] + [f"zmpmpc.{m}" for m in CORE]
            continue
        mod = importlib.import_module(pkg)
        out.append(pkg)
        for info in pkgutil.walk_packages(mod.__path__, pkg + "."):
            if not any(part.startswith("_") for part in info.name.split(".")):
                out.append(info.name)
    return out


def public_names(modname: str) -> list[tuple[str, object]]:
    mod = importlib.import_module(modname)
    names = getattr(mod, "__all__", None)
    if names is None:
        names = [n for n, o in vars(mod).items() if not n.startswith("_")
                 and (inspect.isclass(o) or inspect.isfunction(o)) and getattr(o, "__module__", None) == modname]
    return [(n, getattr(mod, n)) for n in names]


def main(out_dir: str) -> int:
    with open(Path(out_dir) / "objects.inv", "rb") as f:
        inv = InventoryFile.load(f, "", lambda base, uri: uri)
    documented = {name for kind in inv.data.values() for name in kind} if hasattr(inv, "data") else \
        {name for kind in inv.values() for name in kind}
    tails = {d.rsplit(".", 1)[-1] for d in documented}
    missing, n = [], 0
    for modname in modules():
        if f"{modname}" not in documented:
            missing.append(modname)
        for name, obj in public_names(modname):
            n += 1
            if inspect.isclass(obj) or inspect.isfunction(obj):
                target = f"{obj.__module__}.{obj.__qualname__}"
                ok = target in documented
            else:  # data: documented in the module that assigns it, found by its name
                ok = f"{modname}.{name}" in documented or name in tails or inspect.ismodule(obj)
            if not ok:
                missing.append(f"{modname}.{name}")
    if missing:
        print(f"API reference: {len(missing)} public name(s) not documented:\n  " + "\n  ".join(missing))
        return 1
    print(f"API reference: all {n} public names of {len(modules())} modules documented")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
