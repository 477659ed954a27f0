"""Issue 23's goals, counted on robot push tables from their exact values (docs/wholebody.md):

    python bench/push_goals.py TABLE [TABLE ...] [--offline-from TABLE] [--json OUT.json]

TABLE: a ``zmpmpc push-table --plant mujoco`` output folder (its ``push_table.json``). Per table and regenerating
row (every adjuster but ``offline``), over the table's (direction, phase) cells:

* the mean largest push survived [bw];
* ``>= offline``: the cells where the row survives at least ``offline``'s push, and the cells below;
* ``>= 1.3x``: the cells at phases < 0.7 (the grid's 0.2 and 0.5) where it survives 1.3 times ``offline``'s;
* ``>= offline @0.8``: the same as the second at the phases >= 0.7;
* for the QP rows (names starting with ``qp``): the cells where they are at least ``all``.

The counts read the JSON's ``max_push_bw`` (exact bisection values such as 0.40625), not the CSV's four
decimals: 0.4062 / 0.3125 < 1.3 although the bisection's 0.40625 is exactly 1.3 x 0.3125. ``--offline-from``:
the ``offline`` cells of another table, for tables run without that row (the regenerating options do not reach
``offline``, whose walk does not regenerate).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
from typing import Any


def load(folder: pathlib.Path) -> dict[tuple[str, float, str], float]:
    """(direction, phase, adjuster) -> largest push survived [bw], from ``folder/push_table.json``."""
    js = json.loads((folder / "push_table.json").read_text())
    return {(c["direction"], float(c["phase"]), c["adjuster"]): float(c["max_push_bw"]) for c in js["cells"]}


def goals(table: dict[tuple[str, float, str], float],
          offline: dict[tuple[str, float, str], float] | None = None) -> dict[str, dict[str, Any]]:
    """Per regenerating row the counts of the module docstring. ``offline``: where the ``offline`` cells come
    from when ``table`` has none (ValueError naming the missing cell otherwise)."""
    cells = list(dict.fromkeys(k[:2] for k in table))
    ref = {c: table.get((*c, "offline"), (offline or {}).get((*c, "offline"))) for c in cells}
    missing = [c for c, v in ref.items() if v is None]
    if missing:
        raise ValueError(f"no offline cell for {missing[0]}: run the table with offline or pass --offline-from")
    rows = [a for a in dict.fromkeys(k[2] for k in table) if a != "offline"]
    out: dict[str, dict[str, Any]] = {}
    for row in rows:
        v = {c: table[(*c, row)] for c in cells if (*c, row) in table}
        early = [c for c in v if c[1] < 0.7]
        late = [c for c in v if c[1] >= 0.7]
        r: dict[str, Any] = {
            "cells": len(v), "mean_bw": sum(v.values()) / len(v),
            "ge_offline": sum(v[c] >= ref[c] for c in v),
            "below_offline": [f"{c[0]}@{c[1]}" for c in v if v[c] < ref[c]],
            "ge_1.3x_offline_early": sum(v[c] >= 1.3 * ref[c] - 1e-12 for c in early), "early_cells": len(early),
            "ge_offline_late": sum(v[c] >= ref[c] for c in late), "late_cells": len(late)}
        if row.startswith("qp") and all((*c, "all") in table for c in v):
            r["ge_all"] = sum(v[c] >= table[(*c, "all")] for c in v)
        out[row] = r
    return out


def markdown(name: str, g: dict[str, dict[str, Any]]) -> str:
    lines = [f"**{name}**", "", "| row | mean [bw] | >= offline | below | >= 1.3x offline (0.2, 0.5) | "
             ">= offline (0.8) | >= all |", "|---|---|---|---|---|---|---|"]
    for row, r in g.items():
        lines.append(f"| {row} | {r['mean_bw']:.3f} | {r['ge_offline']} / {r['cells']} | "
                     f"{', '.join(r['below_offline']) or '-'} | {r['ge_1.3x_offline_early']} / {r['early_cells']} | "
                     f"{r['ge_offline_late']} / {r['late_cells']} | "
                     f"{'%d / %d' % (r['ge_all'], r['cells']) if 'ge_all' in r else '-'} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("tables", nargs="+", type=pathlib.Path)
    ap.add_argument("--offline-from", type=pathlib.Path, default=None)
    ap.add_argument("--json", type=pathlib.Path, default=None)
    a = ap.parse_args(argv)
    off = load(a.offline_from) if a.offline_from is not None else None
    every = {}
    for t in a.tables:
        g = goals(load(t), off)
        every[str(t)] = g
        print(markdown(str(t), g))
    if a.json is not None:
        a.json.write_text(json.dumps(every, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
