"""The QP adjusters decide as the rebuild-every-cycle code did, on recorded closed-loop cycles.

``tests/data/qp_cycles.npz`` was written by ``bench/record_qp_cycles.py`` from the code before
the cached/updated QP path (commit 1b80f34): pushed push-table walks, every cycle of the Sec. VI
window, with the context and the decision. Each test replays one configuration's contexts through
a fresh :class:`QPAdjuster` (default: the cached path) and requires the same decision: the same
integer extension and strategy, the same fallback reason, and the footstep change and predicted
p_gen(k_s+1) within 1e-7 m (the adjuster zeroes |d| < 1e-7 m; the solvers are active-set
methods, exact for a given active set, so a difference above that means another active set).
"""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest

DATA = pathlib.Path(__file__).parent / "data" / "qp_cycles.npz"
CONFIGS = {
    "f5": dict(formulation="f5"),
    "f5_hard": dict(formulation="f5", soft_area=False),
    "f3": dict(formulation="f3"),
    "f4": dict(formulation="f4"),
    "f4_enum": dict(formulation="f4", timing="enumerated"),
}
TOL_M = 1e-7


def _cycles(name: str):
    from zmpmpc.adjusters.base import AdjustmentContext
    from zmpmpc.footsteps import FootstepPlan, Sole
    from zmpmpc.generator import CoMState, PreviewGenerator
    from zmpmpc.preview import preview_gains

    gains = preview_gains()
    gen = PreviewGenerator(gains)
    with np.load(DATA) as d:
        a = {k.split("/", 1)[1]: d[k] for k in d.files if k.startswith(f"{name}/")}
    out = []
    for i in range(len(a["t"])):
        plan = FootstepPlan(a["footsteps"][i], json.loads(str(a["sides"][i])), a["durations"][i], float(a["T_dl"][i]),
                            t0=float(a["t0"][i]), zmp_local=a["zmp_local"][i], initial_swing=a["initial_swing"][i],
                            standing=a["standing"][i])
        ctx = AdjustmentContext(t=float(a["t"][i]), state=CoMState(q=a["q"][i], u_prev=a["u_prev"][i]), plan=plan,
                                gains=gains, generator=gen, step=int(a["step"][i]), m=int(a["m"][i]),
                                single_support_phase=float(a["phase"][i]), p_gen_next=a["p_gen_next"][i],
                                sole=Sole())
        want = dict(delta=a["delta"][i], nu=int(a["nu"][i]), strategy=str(a["strategy"][i]),
                    predicted=a["predicted"][i], fallback=str(a["fallback"][i]), solved=bool(a["solved"][i]))
        out.append((ctx, want))
    return out


def _recorded_class(reason: str) -> str:
    """The push-table label of a recorded reason text (what ``fallback_key`` parsed before the
    typed ``Adjustment.fallback``): "QP <status>", "time budget" or "build error"."""
    if not reason:
        return ""
    if reason.startswith("solve overran"):
        return "time budget"
    if reason.startswith("formulation could not be built"):
        return "build error"
    return reason.split(":")[0].strip()


@pytest.mark.parametrize("name", list(CONFIGS))
def test_decisions_equal_the_recorded_ones(name):
    from zmpmpc.adjusters.qp import QPAdjuster

    adj = QPAdjuster(time_budget_s=np.inf, **CONFIGS[name])
    cycles = _cycles(name)
    n_solved = 0
    for ctx, want in cycles:
        got = adj.adjust(ctx)
        where = f"{name} t = {ctx.t:.3f} s"
        assert got.extension_samples == want["nu"], where
        assert got.strategy == want["strategy"], where
        assert np.max(np.abs(got.delta_next_step - want["delta"])) <= TOL_M, where
        assert np.max(np.abs(got.predicted_p_gen_next - want["predicted"])) <= TOL_M, where
        assert ("" if got.fallback is None else got.fallback.value) == _recorded_class(want["fallback"]), where
        n_solved += want["solved"]
    # the set exercises the solving path, not only the deadband
    assert n_solved >= 50, f"{name}: only {n_solved} recorded cycles solved a QP"
