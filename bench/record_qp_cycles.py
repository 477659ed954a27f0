"""Record QP-adjuster decisions on closed-loop cycles (the regression set of the incremental QP path).

    .venv/bin/python bench/record_qp_cycles.py --out tests/data/qp_cycles.npz

For each configuration (f5 soft, f5 hard, f3, f4 linear, f4 enumerated) and each push of
``PUSHES`` the LIPM loop (``zmpmpc.plants.lipm.adapter.run``, push-table gait ``push_plan``) is run with
that QP adjuster; every cycle inside the Sec. VI window (0-80 % of single support) in which the
adjuster was asked stores its context (plan arrays, CoM state, t, step, m, phase, p_gen(k_s+1))
and the decision (delta x_f^{n+1}, nu, strategy, predicted p_gen(k_s+1), fallback reason).
``tests/test_qp_incremental.py`` replays the contexts and requires the same decisions.
The committed file was recorded from the rebuild-every-cycle code (commit 1b80f34) before the
cached/updated path existed.
"""

from __future__ import annotations

import argparse
import json
import pathlib

import numpy as np

#: (name, QPAdjuster settings)
CONFIGS = (
    ("f5", dict(formulation="f5")),
    ("f5_hard", dict(formulation="f5", soft_area=False)),
    ("f3", dict(formulation="f3")),
    ("f4", dict(formulation="f4")),
    ("f4_enum", dict(formulation="f4", timing="enumerated")),
)
#: (direction, phase, fraction of body weight) of the pushed step 3
PUSHES = (("inward", 0.5, 0.5), ("backward", 0.2, 0.9), ("forward", 0.5, 0.8), ("outward", 0.5, 0.5))


class _Recorder:
    name = "recorder"

    def __init__(self, inner) -> None:
        self.inner = inner
        self.rows: list[dict] = []

    def adjust(self, ctx):
        adj = self.inner.adjust(ctx)
        ph = ctx.single_support_phase
        if ph is not None and 0.0 <= ph <= 0.8:
            p = ctx.plan
            fb = getattr(adj, "fallback", None)
            fb = adj.info.get("fallback") if fb is None else fb.value  # typed since the fallback enum
            self.rows.append(dict(
                footsteps=np.array(p.footsteps), sides=list(p.sides), durations=np.array(p.durations),
                T_dl=p.T_dl, t0=p.t0, zmp_local=np.array(p.zmp_local), initial_swing=np.array(p.initial_swing),
                standing=np.array(p.standing), t=ctx.t, q=np.array(ctx.state.q), u_prev=np.array(ctx.state.u_prev),
                step=ctx.step, m=ctx.m, phase=ph, p_gen_next=np.array(ctx.p_gen_next),
                delta=np.array(adj.delta_next_step, float), nu=int(adj.extension_samples), strategy=adj.strategy,
                predicted=np.array(adj.predicted_p_gen_next, float), fallback="" if fb is None else str(fb),
                solved=adj.info.get("status", "") != "" or fb is not None))
        return adj


def record() -> dict[str, list[dict]]:
    from zmpmpc.adjusters.qp import QPAdjuster
    from zmpmpc.plants.lipm.adapter import run
    from zmpmpc.studies.scenarios import PushSpec, push_plan

    out: dict[str, list[dict]] = {}
    for name, kw in CONFIGS:
        rows: list[dict] = []
        for direction, phase, bw in PUSHES:
            plan = push_plan()
            rec = _Recorder(QPAdjuster(time_budget_s=np.inf, **kw))
            push = PushSpec(step=3, phase=phase, fraction_bw=bw, direction=direction).force(plan)
            run(plan, rec, disturbances=[push])
            rows += rec.rows
        out[name] = rows
    return out


def save(data: dict[str, list[dict]], path: pathlib.Path) -> None:
    """One npz: per configuration ``<name>/<field>`` arrays stacked over cycles (plans padded to the
    longest by repeating nothing: every plan of ``push_plan`` has the same number of steps)."""
    arrays: dict[str, np.ndarray] = {}
    for name, rows in data.items():
        for k in rows[0]:
            vals = [r[k] for r in rows]
            if k in ("sides", "strategy", "fallback"):
                arrays[f"{name}/{k}"] = np.array([json.dumps(v) if k == "sides" else v for v in vals])
            else:
                arrays[f"{name}/{k}"] = np.array(vals)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **arrays)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=pathlib.Path, required=True)
    args = ap.parse_args(argv)
    data = record()
    save(data, args.out)
    for name, rows in data.items():
        print(f"{name}: {len(rows)} window cycles, {sum(r['solved'] for r in rows)} solved, "
              f"{sum(bool(r['fallback']) for r in rows)} fallbacks, "
              f"{sum(r['nu'] > 0 or bool(np.any(r['delta'] != 0)) for r in rows)} changes")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())


def load(path: pathlib.Path, name: str, solved_only: bool = True, with_decisions: bool = False) -> list:
    """The recorded contexts of configuration ``name`` as :class:`AdjustmentContext` (``solved_only``:
    the cycles in which the QP was solved); ``with_decisions``: (context, decision) pairs, the decision
    a dict of the recorded delta, nu, strategy, predicted p_gen(k_s+1), fallback reason and solved flag."""
    from zmpmpc.adjusters.base import AdjustmentContext
    from zmpmpc.footsteps import FootstepPlan, Sole
    from zmpmpc.generator import CoMState, PreviewGenerator
    from zmpmpc.preview import preview_gains

    gains = preview_gains()
    gen = PreviewGenerator(gains)
    with np.load(path) as d:
        a = {k.split("/", 1)[1]: d[k] for k in d.files if k.startswith(f"{name}/")}
    out: list = []
    for i in range(len(a["t"])):
        if solved_only and not bool(a["solved"][i]):
            continue
        plan = FootstepPlan(a["footsteps"][i], json.loads(str(a["sides"][i])), a["durations"][i], float(a["T_dl"][i]),
                            t0=float(a["t0"][i]), zmp_local=a["zmp_local"][i], initial_swing=a["initial_swing"][i],
                            standing=a["standing"][i])
        ctx = AdjustmentContext(t=float(a["t"][i]), state=CoMState(q=a["q"][i], u_prev=a["u_prev"][i]),
                                plan=plan, gains=gains, generator=gen, step=int(a["step"][i]), m=int(a["m"][i]),
                                single_support_phase=float(a["phase"][i]), p_gen_next=a["p_gen_next"][i],
                                sole=Sole())
        if with_decisions:
            want = dict(delta=a["delta"][i], nu=int(a["nu"][i]), strategy=str(a["strategy"][i]),
                        predicted=a["predicted"][i], fallback=str(a["fallback"][i]), solved=bool(a["solved"][i]))
            out.append((ctx, want))
        else:
            out.append(ctx)
    return out
