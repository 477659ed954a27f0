"""Objects own their state (issue 21's goal: at most 20 reads of another object's underscore attributes in the
package; it is 0 now and held there): no ``x._name`` in src/zmpmpc where x is not ``self`` or ``cls``, read from
the source. An object's own private state is ``self._name``; what others need is a public attribute or method."""

from __future__ import annotations

import ast
import pathlib

PKG = pathlib.Path(__file__).resolve().parents[1] / "src" / "zmpmpc"


def foreign_private_reads(root: pathlib.Path = PKG) -> list[str]:
    out = []
    for f in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__")
                    and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"))):
                out.append(f"{f.relative_to(root).as_posix()}:{node.lineno}: {ast.unparse(node)}")
    return out


def test_no_module_reads_another_objects_private_attributes():
    assert foreign_private_reads() == []


def test_the_walk_finds_a_foreign_read(tmp_path):
    """The same walk over a module that reads another object's private attribute reports it (and not its own)."""
    (tmp_path / "m.py").write_text("class A:\n    def f(self, other):\n        return self._x + other._y\n")
    assert foreign_private_reads(tmp_path) == ["m.py:3: other._y"]
