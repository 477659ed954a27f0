"""Perturbed draws of the robot's tables (issue 22: "the table holds under last-bit changes"; docs/experiments.md,
The terrain table; docs/wholebody.md, The push table): K copies of one table, copy k with every walk started at
(k * EPS, 0) m from the plan's origin (``--perturb``), k = 0 the unperturbed table, then their spread.

    python bench/table_draws.py terrain K DIR [--eps 1e-5] [TABLE FLAGS ...]
    python bench/table_draws.py push K DIR [--eps 1e-5] [TABLE FLAGS ...]      # --plant mujoco added
    python bench/table_draws.py terrain K DIR --summarise-only                  # only read the draws

e.g. ``python bench/table_draws.py terrain 5 out/draws --quick --workers 2`` or ``python bench/table_draws.py
push 3 out/push_draws --directions forward,outward --phases 0.5 --adjusters offline,shift,all --workers 2``.
Draw k runs ``zmpmpc terrain-table`` / ``zmpmpc push-table --plant mujoco`` with the TABLE FLAGS and
``--out DIR/draw_k --perturb=k*EPS,0`` (no ``--perturb`` for k = 0) in a child process; a draw resumes as its
table does (its checkpoint), so rerunning the command after an interruption, or with a larger K, runs only
what is missing. DIR/draws_args.json keeps the table, EPS and table flags of the folder (not ``--workers`` /
``--scheduler``): a rerun with others is refused. The table's progress bar is shown; its printed table goes
to DIR/draw_k/table.log.

Summaries (DIR/draws.md, DIR/draws.json):

* terrain: per (family, height, configuration) the layouts walked in each draw, whether each draw's rate lies
  in the k = 0 row's Wilson 95 % interval (:func:`zmpmpc.studies.terrain_table.wilson`, as the table's
  ``ci_low`` / ``ci_high``), and per draw how many layouts changed outcome (walked / fell) from k = 0.
* push: per cell (direction, phase, configuration) the K largest pushes survived, their min / median / max, and
  per (direction, phase) the paired per-draw differences ``shift - offline`` and ``all - offline`` [bw] with the
  number of draws where the difference is >= 0 (a value at the bisection's upper end is a lower bound, marked).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import time
from typing import Any

TABLES = {"terrain": ("terrain-table", "terrain_table.json"), "push": ("push-table", "push_table.json")}
#: the flags the bench sets itself (per draw)
OWN_FLAGS = ("--out", "--perturb")
#: how a table runs, not what it computes: left out of the folder's record (a rerun may change them)
EXECUTION_FLAGS = ("--workers", "--scheduler")
PAIRS = (("shift", "offline"), ("all", "offline"))


def offsets(k_draws: int, eps: float) -> list[float]:
    """The x offsets of the draws: k * eps, k = 0 .. K - 1; each within the tables' +-0.05 m."""
    if k_draws < 1:
        raise ValueError(f"K must be >= 1, got {k_draws}")
    if not (eps > 0 and (k_draws - 1) * eps <= 0.05):
        raise ValueError(f"--eps must be > 0 with (K - 1) * eps <= 0.05 m (the tables' --perturb range), got "
                         f"eps={eps!r}, K={k_draws}")
    return [k * eps for k in range(k_draws)]


def draw_command(table: str, out: pathlib.Path, dx: float, flags: list[str]) -> list[str]:
    """The command of one draw (module docstring)."""
    cmd = [sys.executable, "-m", "zmpmpc.cli", TABLES[table][0]]
    if table == "push" and not any(f == "--plant" or f.startswith("--plant=") for f in flags):
        cmd += ["--plant", "mujoco"]
    return cmd + ["--out", str(out)] + ([f"--perturb={dx!r},0.0"] if dx else []) + list(flags)


def table_flags(flags: list[str]) -> list[str]:
    """``flags`` without the execution flags (:data:`EXECUTION_FLAGS`) and their values."""
    out, skip = [], False
    for f in flags:
        if skip:
            skip = False
        elif f.split("=")[0] in EXECUTION_FLAGS:
            skip = "=" not in f
        else:
            out.append(f)
    return out


def check_folder(root: pathlib.Path, table: str, eps: float, flags: list[str]) -> None:
    """Refuse a folder written with another table, EPS or flags (its draws would not be copies of one table)."""
    for i, f in enumerate(flags):
        name = f.split("=")[0]
        if name in OWN_FLAGS:
            raise ValueError(f"{f}: the bench sets {' and '.join(OWN_FLAGS)} per draw; leave it out")
        value = f.split("=", 1)[1] if "=" in f else (flags[i + 1] if i + 1 < len(flags) else "")
        if table == "push" and name == "--plant" and value != "mujoco":
            raise ValueError(f"--plant {value}: push draws are of the MuJoCo table (--plant mujoco); the LIPM plant "
                             "has no start offset")
    record = {"table": table, "eps": eps, "flags": table_flags(flags)}
    path = root / "draws_args.json"
    if path.is_file():
        old = json.loads(path.read_text())
        if old != record:
            raise ValueError(f"{root} holds draws of {old}, not of {record}: use another DIR")
    root.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(record, indent=1) + "\n")


def run_draws(table: str, root: pathlib.Path, xs: list[float], flags: list[str]) -> None:
    """Run (or resume) every draw, one after the other, printing the progress."""
    for k, dx in enumerate(xs):
        out = root / f"draw_{k}"
        out.mkdir(parents=True, exist_ok=True)
        cmd = draw_command(table, out, dx, flags)
        print(f"[draw {k + 1}/{len(xs)}] offset dx = {dx!r} m: {' '.join(cmd[2:])}", flush=True)
        t0 = time.perf_counter()
        with (out / "table.log").open("w") as log:
            rc = subprocess.run(cmd, stdout=log).returncode
        if rc != 0:
            raise SystemExit(f"draw {k} failed (exit {rc}); see {out / 'table.log'}; rerun to resume")
        print(f"[draw {k + 1}/{len(xs)}] done in {time.perf_counter() - t0:.1f} s", flush=True)


def load_draws(table: str, root: pathlib.Path, xs: list[float]) -> list[dict[str, Any]]:
    """Each draw's table JSON, its recorded offset checked against the draw's."""
    out = []
    for k, dx in enumerate(xs):
        path = root / f"draw_{k}" / TABLES[table][1]
        if not path.is_file():
            raise SystemExit(f"{path} missing: run the draws first (without --summarise-only)")
        js = json.loads(path.read_text())
        got = js["meta"].get("start_offset_m", [0.0, 0.0])
        if got != [dx, 0.0]:
            raise ValueError(f"{path}: start_offset_m {got}, expected [{dx!r}, 0.0] for draw {k}")
        out.append(js)
    return out


# ------------------------------------------------------------------------------------------ terrain
def terrain_summary(draws: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (family, height, configuration) of draw 0: walked per draw, each draw inside draw 0's interval,
    the layouts whose outcome differs from draw 0's, per draw."""
    from zmpmpc.studies.terrain_table import wilson

    def outcome(js: dict[str, Any]) -> dict[tuple, bool]:
        return {(o["task"]["family"], float(o["task"]["height_mm"]), o["task"]["adjuster"], o["task"]["seed"]):
                bool(o["walked"]) for o in js["runs"]}

    runs = [outcome(js) for js in draws]
    rows = []
    for r0 in draws[0]["rows"]:
        group = (r0["family"], float(r0["height_mm"]), r0["adjuster"])
        lo, hi = wilson(int(r0["walked"]), int(r0["layouts"]))
        per = [next((r for r in js["rows"] if (r["family"], float(r["height_mm"]), r["adjuster"]) == group), None)
               for js in draws]
        if any(p is None or p["layouts"] != r0["layouts"] for p in per):
            raise ValueError(f"{group}: the draws do not hold the same layouts (same table flags?)")
        rates = [p["walked"] / p["layouts"] for p in per]  # type: ignore[index]
        inside = [lo - 1e-12 <= v <= hi + 1e-12 for v in rates]
        keys = [key for key in runs[0] if key[:3] == group]
        rows.append({
            "family": group[0], "height_mm": group[1], "adjuster": group[2], "layouts": r0["layouts"],
            "walked": [p["walked"] for p in per],  # type: ignore[index]
            "rate": rates, "k0_ci_low": lo, "k0_ci_high": hi, "inside_k0_ci": inside,
            "draws_inside": sum(inside), "draws": len(draws),
            "layouts_changed_from_k0": [sum(run[key] != runs[0][key] for key in keys) for run in runs]})
    return rows


def terrain_markdown(rows: list[dict[str, Any]]) -> str:
    lines = ["| family | h [mm] | configuration | walked per draw (k = 0, 1, ...) | k = 0: rate (95 % CI) | "
             "draws inside k = 0's CI | layouts changed outcome from k = 0, per draw |",
             "|---|---:|---|---|---|---:|---|"]
    for r in rows:
        lines.append(f"| {r['family']} | {r['height_mm']:g} | {r['adjuster']} | "
                     f"{', '.join(str(w) for w in r['walked'])} of {r['layouts']} | "
                     f"{100 * r['rate'][0]:.0f} % ({100 * r['k0_ci_low']:.0f}-{100 * r['k0_ci_high']:.0f}) | "
                     f"{r['draws_inside']}/{r['draws']} | {', '.join(map(str, r['layouts_changed_from_k0']))} |")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------- push
def push_summary(draws: list[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    """Per cell the K largest pushes survived and their min / median / max; per (direction, phase) and pair
    the per-draw differences and the draws where the difference is >= 0."""
    def values(js: dict[str, Any]) -> dict[tuple, tuple[float, bool]]:
        return {(c["direction"], float(c["phase"]), c["adjuster"]): (float(c["max_push_bw"]),
                                                                     c["upper_failed_bw"] is None)
                for c in js["cells"]}

    per = [values(js) for js in draws]
    cells = []
    for key in per[0]:
        if any(key not in p for p in per):
            raise ValueError(f"{key}: not in every draw (same table flags?)")
        v = [p[key][0] for p in per]
        cells.append({"direction": key[0], "phase": key[1], "adjuster": key[2], "max_push_bw": v,
                      "at_upper": [p[key][1] for p in per], "min": min(v), "median": statistics.median(v),
                      "max": max(v)})
    pairs = []
    for d, ph in dict.fromkeys(k[:2] for k in per[0]):
        for a, b in PAIRS:
            if (d, ph, a) in per[0] and (d, ph, b) in per[0]:
                diff = [p[d, ph, a][0] - p[d, ph, b][0] for p in per]
                pairs.append({"direction": d, "phase": ph, "pair": f"{a} - {b}", "difference_bw": diff,
                              "draws_nonnegative": sum(x >= 0 for x in diff), "draws": len(per)})
    return {"cells": cells, "pairs": pairs}


def push_markdown(s: dict[str, list[dict[str, Any]]]) -> str:
    def bw(v: float, capped: bool) -> str:
        return ("≥" if capped else "") + f"{v:.4f}"

    lines = ["| cell | configuration | largest push survived per draw (k = 0, 1, ...) [bw] | min / median / max |",
             "|---|---|---|---|"]
    for c in s["cells"]:
        lines.append(f"| {c['direction']} @{c['phase']:g} | {c['adjuster']} | "
                     f"{', '.join(bw(v, u) for v, u in zip(c['max_push_bw'], c['at_upper']))} | "
                     f"{c['min']:.4f} / {c['median']:.4f} / {c['max']:.4f} |")
    if s["pairs"]:
        lines += ["", "| cell | pair | difference per draw [bw] | draws >= 0 |", "|---|---|---|---:|"]
        for p in s["pairs"]:
            lines.append(f"| {p['direction']} @{p['phase']:g} | {p['pair']} | "
                         f"{', '.join(f'{x:+.4f}' for x in p['difference_bw'])} | "
                         f"{p['draws_nonnegative']}/{p['draws']} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog="Any other flag is passed to the table command (e.g. --quick --workers 2).")
    ap.add_argument("table", choices=tuple(TABLES))
    ap.add_argument("K", type=int, help="draws: k = 0 .. K-1, draw k started at (k * EPS, 0) m")
    ap.add_argument("dir", type=pathlib.Path, help="DIR: the draws go to DIR/draw_k/, the summary to DIR/draws.*")
    ap.add_argument("--eps", type=float, default=1e-5, help="the base offset magnitude EPS [m] (default 1e-5)")
    ap.add_argument("--summarise-only", action="store_true", help="only read the draws and write the summary")
    args, flags = ap.parse_known_args(argv)
    try:
        xs = offsets(args.K, args.eps)
        check_folder(args.dir, args.table, args.eps, flags)
    except ValueError as exc:
        print(f"table_draws.py: error: {exc}", file=sys.stderr)
        return 2
    if not args.summarise_only:
        run_draws(args.table, args.dir, xs, flags)
    draws = load_draws(args.table, args.dir, xs)
    head = {"table": args.table, "K": args.K, "eps_m": args.eps, "offsets_x_m": xs, "table_flags": flags,
            "command": "python bench/table_draws.py " + " ".join(sys.argv[1:] if argv is None else argv),
            "draw_commands": [" ".join(draw_command(args.table, args.dir / f"draw_{k}", dx, flags)[2:])
                              for k, dx in enumerate(xs)]}
    if args.table == "terrain":
        summary: Any = terrain_summary(draws)
        md = terrain_markdown(summary)
    else:
        summary = push_summary(draws)
        md = push_markdown(summary)
    text = (f"# {args.K} draws of the {TABLES[args.table][0]}\n\n`{head['command']}`: draw k starts every walk at "
            f"(k * {args.eps!r}, 0) m (k = 0: the unperturbed table); table flags `{' '.join(flags)}`.\n\n" + md)
    (args.dir / "draws.md").write_text(text)
    (args.dir / "draws.json").write_text(json.dumps({**head, "summary": summary}, indent=1) + "\n")
    print(text)
    print(f"wrote {args.dir / 'draws.md'}, {args.dir / 'draws.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
