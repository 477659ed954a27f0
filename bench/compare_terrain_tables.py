"""Two terrain tables of the same layouts side by side (issue 22: does a perturbed copy agree within the
intervals?): per row whether the second table's rate lies in the first one's Wilson 95 % interval and the runs
whose outcome (walked / fell) flipped (``bench/table_draws.py``'s terrain summary, for two folders of any
names), the runs that kept their outcome with another footstep change, and the paper's heights' rows.

    python bench/compare_terrain_tables.py BASE OTHER      # folders of zmpmpc terrain-table (terrain_table.json[.gz])
"""
import gzip
import json
import pathlib
import sys

from table_draws import terrain_summary


def load(d: pathlib.Path) -> dict:
    """The table's JSON (``terrain_table.json``, or gzipped as the committed tables keep it)."""
    p = d / "terrain_table.json"
    return json.loads(p.read_text() if p.exists() else gzip.open(d / "terrain_table.json.gz", "rt").read())


def fmt(x) -> str:
    return "-" if x is None else f"{float(x):.3f}"


def main(base: str, other: str) -> None:
    tables = [load(pathlib.Path(base)), load(pathlib.Path(other))]
    rows = terrain_summary(tables)
    for r in rows:
        if not r["inside_k0_ci"][1]:
            print(f"outside the interval: {(r['family'], int(r['height_mm']), r['adjuster'])}: "
                  f"{r['walked'][0]} -> {r['walked'][1]} of {r['layouts']}")
    flips = {(r["family"], int(r["height_mm"]), r["adjuster"]): r["layouts_changed_from_k0"][1]
             for r in rows if r["layouts_changed_from_k0"][1]}
    runs = [{(o["task"]["family"], o["task"]["height_mm"], o["task"]["adjuster"], o["task"]["seed"]): o
             for o in js["runs"]} for js in tables]
    renum = sum(1 for k, o in runs[0].items() if k in runs[1] and o["walked"] == runs[1][k]["walked"]
                and abs(o["max_footstep_change_m"] - runs[1][k]["max_footstep_change_m"]) > 1e-9)
    print(f"rows {len(rows)}: the second table's rate inside the first one's interval in "
          f"{sum(r['inside_k0_ci'][1] for r in rows)}")
    print(f"runs {len(runs[0])}: outcome flipped in {sum(flips.values())}, "
          f"same outcome with another footstep change in {renum}")
    print("flips per row:", flips)
    print("\n| family, height | row | walked | walked (other) | median change [m] | (other) | ZMP outside | (other) |")
    print("|---|---|---|---|---|---|---|---|")
    by = [{(r["family"], int(r["height_mm"]), r["adjuster"]): r for r in js["rows"]} for js in tables]
    for fam, h in (("sideways", 14), ("in_place", 28), ("forward", 14), ("forward", 28)):
        for a in sorted({k[2] for k in by[0] if k[:2] == (fam, h)}):
            r, q = by[0][(fam, h, a)], by[1][(fam, h, a)]
            print(f"| {fam} {h} mm | {a} | {r['walked']}/{r['layouts']} | {q['walked']}/{q['layouts']} | "
                  f"{fmt(r['median_max_footstep_change_m'])} | {fmt(q['median_max_footstep_change_m'])} | "
                  f"{fmt(r['zmp_outside_share'])} | {fmt(q['zmp_outside_share'])} |")


if __name__ == "__main__":
    main(*sys.argv[1:3])
