"""Two terrain tables of the same layouts side by side (issue 22: does a perturbed copy agree within the
intervals?): per row whether the second table's rate lies in the first one's Wilson 95 % interval, the runs
whose outcome (walked / fell) flipped, and the paper's heights' rows.

    python bench/compare_terrain_tables.py BASE OTHER      # folders of zmpmpc terrain-table (layouts.jsonl[.gz])
"""
import collections
import csv
import gzip
import json
import pathlib
import sys


def rows(d: pathlib.Path) -> dict:
    table = csv.DictReader(open(d / "terrain_table.csv"))
    return {(r["family"], int(float(r["height_mm"])), r["adjuster"]): r for r in table}


def outcomes(d: pathlib.Path) -> dict:
    p = d / "layouts.jsonl"
    lines = open(p) if p.exists() else gzip.open(d / "layouts.jsonl.gz", "rt")
    out = {}
    for line in lines:
        r = json.loads(line)
        t = r["task"]
        out[(t["family"], int(t["height_mm"]), t["adjuster"], t["seed"])] = (r["walked"], r["max_footstep_change_m"])
    return out


def fmt(x: str) -> str:
    return f"{float(x):.3f}" if x not in ("", None) else "-"


def main(base: str, other: str) -> None:
    b, o = pathlib.Path(base), pathlib.Path(other)
    B, P = rows(b), rows(o)
    inside = 0
    for k, r in B.items():
        q = P[k]
        if float(r["ci_low"]) - 1e-9 <= float(q["success_rate"]) <= float(r["ci_high"]) + 1e-9:
            inside += 1
        else:
            print(f"outside the interval: {k}: {r['walked']} -> {q['walked']} of {r['layouts']}")
    ob, op = outcomes(b), outcomes(o)
    flips = collections.Counter(k[:3] for k in ob if k in op and ob[k][0] != op[k][0])
    renum = sum(1 for k in ob if k in op and ob[k][0] == op[k][0] and abs(ob[k][1] - op[k][1]) > 1e-9)
    print(f"rows {len(B)}: the second table's rate inside the first one's interval in {inside}")
    print(f"runs {len(ob)}: outcome flipped in {sum(flips.values())}, "
          f"same outcome with another footstep change in {renum}")
    print("flips per row:", dict(flips))
    print("\n| family, height | row | walked | walked (other) | median change [m] | (other) | ZMP outside | (other) |")
    print("|---|---|---|---|---|---|---|---|")
    for fam, h in (("sideways", 14), ("in_place", 28), ("forward", 14), ("forward", 28)):
        for a in sorted({k[2] for k in B if k[:2] == (fam, h)}):
            r, q = B[(fam, h, a)], P[(fam, h, a)]
            print(f"| {fam} {h} mm | {a} | {r['walked']}/{r['layouts']} | {q['walked']}/{q['layouts']} | "
                  f"{fmt(r['median_max_footstep_change_m'])} | {fmt(q['median_max_footstep_change_m'])} | "
                  f"{fmt(r['zmp_outside_share'])} | {fmt(q['zmp_outside_share'])} |")


if __name__ == "__main__":
    main(*sys.argv[1:3])
