"""Which foot is the default (issue 22): summaries of the perturbed figure runs, the flat gaits and the
push tables of two feet, as Markdown tables (docs/experiments.md, "Which foot is the default").

The runs themselves are the project's commands (docs/foot/default/README.md lists them):

    zmpmpc reproduce fig11 fig13 fig15 --no-video --configurations offline,shift,all --foot F \\
        --perturb D --out DRAWS/F_k<k>          # draw k: every walk starts D = k * 1e-9 m along x
    zmpmpc walk --gait G [--offline | --adjuster A] --foot F --out GAITS/F/G_A
    zmpmpc push-table --plant mujoco --foot F --adjusters offline,shift,all --directions ... --out PUSH/F

This script only reads their JSON/CSV:

    python bench/foot_default.py draws DRAWS [--out FILE.json]
    python bench/foot_default.py gaits GAITS
    python bench/foot_default.py push PUSH/rigid/push_table.csv PUSH/stiff/push_table.csv

Rates carry the Wilson 95 % interval (:func:`zmpmpc.studies.terrain_table.wilson`).
"""

from __future__ import annotations

import argparse
import csv
import json
import pathlib
import re
import statistics

FIGURES = ("fig11", "fig13", "fig15")
CONFIGS = ("offline", "shift", "all")


def _wilson(k: int, n: int) -> tuple[float, float]:
    from zmpmpc.studies.terrain_table import wilson

    return wilson(k, n)


def draws(root: pathlib.Path) -> dict:
    """Per (foot, figure, configuration): the draws walked, the interval, the fall times, the median and
    the range of the largest footstep change over the walked draws; ``runs`` every draw's outcome."""
    runs: dict = {}
    for d in sorted(root.iterdir()):
        m = re.fullmatch(r"(\w+?)_k(\d+)", d.name)
        if not m or not d.is_dir():
            continue
        foot, k = m.group(1), int(m.group(2))
        for fig in FIGURES:
            f = d / f"{fig}.json"
            if not f.is_file():
                continue
            js = json.loads(f.read_text())
            for conf, r in js["configurations"].items():
                runs.setdefault((foot, fig, conf), []).append({
                    "k": k, "start_offset_m": js.get("start_offset_m", 0.0), "walked": not r["fell"],
                    "t_end_s": r["t_end_s"], "max_footstep_change_m": r["max_footstep_change_m"],
                    "total_extension_s": r["total_extension_s"],
                    "zmp_outside": r["generated_zmp_outside_permissible"]})
    out = {}
    for (foot, fig, conf), rs in sorted(runs.items()):
        n, w = len(rs), sum(r["walked"] for r in rs)
        lo, hi = _wilson(w, n)
        ch = [r["max_footstep_change_m"] for r in rs if r["walked"]]
        out[f"{foot}|{fig}|{conf}"] = {
            "foot": foot, "figure": fig, "configuration": conf, "draws": n, "walked": w, "ci_low": lo, "ci_high": hi,
            "falls_t_s": sorted(r["t_end_s"] for r in rs if not r["walked"]),
            "median_max_footstep_change_m": statistics.median(ch) if ch else None,
            "min_max_footstep_change_m": min(ch) if ch else None, "max_max_footstep_change_m": max(ch) if ch else None,
            "distinct_changes": len({round(c, 9) for c in ch}),
            "runs": sorted(rs, key=lambda r: r["k"])}
    return out


def draws_markdown(s: dict) -> str:
    lines = ["| figure | foot | " + " | ".join(f"`{c}` walked (95 % CI)" for c in CONFIGS)
             + " | `all` largest footstep change, median (range) [m] | falls: time range [s] (count) |",
             "|---|---|" + "---|" * len(CONFIGS) + "---|---|"]
    feet = sorted({v["foot"] for v in s.values()}, key=lambda f: (f != "rigid", f))
    for fig in FIGURES:
        for foot in feet:
            if not any(f"{foot}|{fig}|{c}" in s for c in CONFIGS):
                continue
            cells, falls = [], []
            for c in CONFIGS:
                v = s.get(f"{foot}|{fig}|{c}")
                if v is None:
                    cells.append("")
                    continue
                cells.append(f"{v['walked']}/{v['draws']} ({100 * v['ci_low']:.0f}-{100 * v['ci_high']:.0f} %)")
                if v["falls_t_s"]:
                    ts = v["falls_t_s"]
                    falls.append(f"{c} {ts[0]:.2f}" + (f"-{ts[-1]:.2f}" if ts[-1] != ts[0] else "")
                                 + f" ({len(ts)})")
            a = s.get(f"{foot}|{fig}|all")
            ch = "" if a is None or a["median_max_footstep_change_m"] is None else (
                f"{a['median_max_footstep_change_m']:.3f} ({a['min_max_footstep_change_m']:.3f}-"
                f"{a['max_max_footstep_change_m']:.3f})")
            lines.append(f"| {fig} | {foot} | " + " | ".join(cells) + f" | {ch} | {'; '.join(falls)} |")
    return "\n".join(lines)


def gaits(root: pathlib.Path) -> str:
    """One line per (foot, gait): per configuration walked/fell, median / p95 |measured - generated| ZMP, changes."""
    rows: dict = {}
    for f in sorted(root.glob("*/*/*.json")):
        foot, name = f.parent.parent.name, f.parent.name
        gait, conf = name.rsplit("_", 1)
        js = json.loads(f.read_text())
        e = js["zmp_error_measured_vs_generated_m"]
        ok = js.get("survived", js.get("status") == "ok")
        rows.setdefault((foot, gait), {})[conf] = (
            f"{'walked' if ok else 'fell %.2f s' % js.get('t_end', float('nan'))}, "
            f"{1000 * e['median']:.1f} / {1000 * e['p95']:.1f} mm, {js.get('max_footstep_change_m', 0.0):.3f} m")
    lines = ["| gait | foot | " + " | ".join(f"`{c}`" for c in CONFIGS) + " |", "|---|---|" + "---|" * len(CONFIGS)]
    for (foot, gait), v in sorted(rows.items(), key=lambda kv: (kv[0][1], kv[0][0] != "rigid")):
        lines.append(f"| {gait} | {foot} | " + " | ".join(v.get(c, "") for c in CONFIGS) + " |")
    return "\n".join(lines)


def push(paths: list[str]) -> str:
    """The push tables side by side: one line per (configuration, direction, phase), a column per table."""
    tabs = []
    for p in paths:
        with open(p, newline="") as fh:
            tabs.append({(r["adjuster"], r["direction"], float(r["phase"])): float(r["max_push_bw"])
                         for r in csv.DictReader(fh)})
    rows = list(dict.fromkeys(k[0] for k in tabs[-1]))  # the last table's configurations, in its order
    dirs = ("forward", "backward", "outward", "inward")
    keys = sorted((k for k in set().union(*tabs) if k[0] in rows),
                  key=lambda k: (rows.index(k[0]), dirs.index(k[1]) if k[1] in dirs else 9, k[2]))
    names = [pathlib.Path(p).parent.name for p in paths]
    lines = ["| configuration | direction @ phase | " + " | ".join(names) + " |", "|---|---|" + "---:|" * len(names)]
    for k in keys:
        lines.append(f"| {k[0]} | {k[1]} @{k[2]:g} | " + " | ".join(
            "" if k not in t else f"{t[k]:.3f}" for t in tabs) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True)
    d = sub.add_parser("draws")
    d.add_argument("root", type=pathlib.Path)
    d.add_argument("--out", type=pathlib.Path, default=None, help="also write the summary as JSON")
    g = sub.add_parser("gaits")
    g.add_argument("root", type=pathlib.Path)
    p = sub.add_parser("push")
    p.add_argument("csv", nargs="+")
    a = ap.parse_args()
    if a.what == "draws":
        s = draws(a.root)
        if a.out is not None:
            a.out.write_text(json.dumps(s, indent=1, sort_keys=True) + "\n")
        print(draws_markdown(s))
    elif a.what == "gaits":
        print(gaits(a.root))
    else:
        print(push(a.csv))


if __name__ == "__main__":
    main()
