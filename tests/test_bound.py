"""The recovery bound (zmpmpc.studies.bound): exact LP dynamics, certified optimum, limits, dominance."""

from __future__ import annotations

import csv
import math
import pathlib

import numpy as np
import pytest

from zmpmpc.studies import bound as B
from zmpmpc.plants.lipm.plant import PlantConfig, LIPMPlant
from zmpmpc.studies.scenarios import PushSpec, push_plan
from zmpmpc.control.support import ConvexPolygon
from zmpmpc.swing import reachable_interval

ROOT = pathlib.Path(__file__).resolve().parents[1]
PC = PlantConfig()


@pytest.fixture(scope="module")
def forward():
    """forward @0.5, no extension: the problem, the fall-checked LP optimum and its polish."""
    lim = B.loop_limits()
    pr = B._Problem("forward", 0.5, 0.1, 3, (0.0, 0.0, 0.0), lim, PC)
    sol, _, cuts = B._solve_checked(pr, False, 1.5)
    pol, _ = B._polish(pr, False, 1.5, sol, cuts)
    return pr, sol, pol


def test_lp_dynamics_match_the_plant(forward):
    """The LP's capture point at the block edges is the plant's (same exact LIPM, Eq. (1)); rounding
    amplified by exp(omega (t_s - t_p)) ~ 2e3 over 2160 steps stays below 1e-8 m."""
    pr = forward[0]
    rng = np.random.default_rng(1)
    p = pr.xi0 + rng.uniform(-0.05, 0.05, (pr.nb, 2))
    s = 0.5
    xi = pr.xi_edges(p, s)
    nom = B.nominal()
    c0, v0 = nom.com[pr.Kp], nom.vel[pr.Kp]
    f = pr.force
    plant = LIPMPlant(PC, com=c0, vel=v0, zmp=p[0], t=f.t,
                      disturbances=[B.Force(f.t, f.duration, (f.force[0] * s, f.force[1] * s))])
    big = ConvexPolygon(np.array([[-50.0, -50.0], [50.0, -50.0], [50.0, 50.0], [-50.0, 50.0]]))
    err = 0.0
    for j in range(pr.nb):
        for _ in range(pr.edges[j + 1] - pr.edges[j]):
            plant.step((float(p[j, 0]), float(p[j, 1])), big)
        err = max(err, float(np.max(np.abs(plant.capture_point - xi[j + 1]))))
    assert err < 1e-8
    for m in (1, pr.nb // 2, pr.nb):  # the row form used by the fall cuts is the same affine map
        for ax in range(2):
            coef, const, sc = pr.xi_row(m, ax)
            assert coef @ p[:, ax] + const + sc * s == pytest.approx(xi[m, ax], abs=1e-9)


def test_optimum_replays_on_the_plant_and_is_tight(forward):
    """The polished optimum survives open loop on LIPMPlant without saturating the ZMP; the same
    trajectory under a 1 % larger push falls (the LP optimum is on the edge: xi(t_s) moves by
    ~ h exp(omega (t_s - t_p)) (1 - exp(-omega 0.07)) ~ 3e2 m per bw, i.e. ~3 m here)."""
    pr, sol, pol = forward
    assert pol.s >= sol.s - 1e-9  # the polish never loses
    status, reason, sat = B.replay(pr, pol)
    assert status == "ok", reason
    assert sat < 1e-7
    harder = B._LPSolution(pol.s * 1.01, pol.p, pol.feet, pol.xi_s)
    status, reason, _ = B.replay(pr, harder)
    assert status == "fallen"


def test_fall_criterion_enters_as_cuts():
    """With a plant whose fall margin is 0.1 m the LP optimum without the fall-check cuts lets the
    capture point leave the fall region (the replay falls on the plant's criterion); with the cuts
    (16-gon inside the 0.1 m disk, checked at every block edge) the optimum survives the replay."""
    pc = PlantConfig(fall_margin=0.1)
    pr = B._Problem("forward", 0.5, 0.1, 3, (0.0, 0.0, 0.0), B.loop_limits(), pc)
    raw = B._solve_lp(pr, False, 1.5)
    status, reason, _ = B.replay(pr, raw)
    assert status == "fallen" and "capture point" in reason and "reachable support" in reason
    sol, n_lp, cuts = B._solve_checked(pr, False, 1.5)
    assert cuts and n_lp >= 2
    assert sol.s <= raw.s + 1e-7
    status, reason, _ = B.replay(pr, sol)
    assert status == "ok", reason


def test_optimum_respects_the_loops_limits(forward):
    """Footholds inside the landing area relative to the moved stance and within the swing reach
    (from the nominal swing state at the first cycle after the push, later feet from rest)."""
    pr, _, pol = forward
    lim, F, n = pr.lim, pr.plan.footsteps, pr.step
    feet = {n: F[n, :2], n + 1: pol.feet[0], n + 2: pol.feet[1], n + 3: pol.feet[2]}
    for f in (n + 1, n + 2, n + 3):
        stance = np.array([*feet[f - 1], 0.0])
        assert lim.landing_area.contains(stance, feet[f], pr.plan.sides[f], tol=1e-6)
    lo, hi = pr.reach[0]
    assert np.all(pol.feet[0] >= lo - 1e-6) and np.all(pol.feet[0] <= hi + 1e-6)
    for f in (n + 2, n + 3):
        a, b = pr.plan.single_support_interval(f - 1)
        r_lo, r_hi = reachable_interval(0.0, 0.0, 0.0, b - a, lim.swing_limits)
        d = feet[f] - (F[f - 2, :2] if f - 2 <= n else feet[f - 2])
        assert np.all(d >= r_lo - 1e-6) and np.all(d <= r_hi + 1e-6)


def test_one_step_is_a_restriction(forward):
    """bound-1step's feasible set is inside bound's (same timing): its value is not larger, and its
    later footholds move with the next one (FootstepPlan.move_step(shift_following=True))."""
    pr, sol, _ = forward
    one, _, _ = B._solve_checked(pr, True, 1.5)
    assert one.s <= sol.s + 1e-7
    F = pr.plan.footsteps
    for i in (1, 2):
        np.testing.assert_allclose(one.feet[i] - one.feet[0], F[pr.step + 1 + i, :2] - F[pr.step + 1, :2], atol=1e-7)


def test_analytic_adjuster_does_not_beat_the_bound():
    """Above the upper bound the paper's adjuster ('all') falls (forward @0.5): no controller of the
    loop survives more than ``bound``."""
    from zmpmpc.studies.push_table import Cell, survives

    b = B.cell_bound("forward", 0.5, "bound", B.BoundSettings(polish=False))
    assert b.replay_status == "ok"
    ok, _ = survives(Cell("forward", 0.5, "all"), b.upper_bound + 0.01)
    assert not ok


def _table(path: pathlib.Path) -> dict[tuple[str, str, float], float]:
    with path.open() as fh:
        return {(r["adjuster"], r["direction"], float(r["phase"])): float(r["max_push_bw"]) for r in csv.DictReader(fh)}


def test_committed_bound_dominates_every_adjuster():
    """Over the whole committed LIPM table (docs/bound, and the QP rows of docs/adjusters): every
    push an adjuster, the attained trajectories or the plan in the loop survived is <= the upper
    bound of its cell, and bound-1step <= bound."""
    path = ROOT / "docs" / "bound" / "push_table.csv"
    if not path.exists():
        pytest.skip("docs/bound/push_table.csv not generated")
    t = _table(path)
    extra = ROOT / "docs" / "adjusters" / "push_table.csv"
    if extra.exists():
        for k, v in _table(extra).items():  # the QP rows (and the older analytic rows) of the QP engineer
            t.setdefault(k, v)
    cells = {(d, p) for a, d, p in t if a == "bound"}
    assert len(cells) == 12
    for (a, d, p), v in t.items():
        if a != "bound" and (d, p) in cells:
            assert v <= t[("bound", d, p)] + 1e-9, f"{a} survives {v} bw at {d}@{p} > bound {t[('bound', d, p)]}"
    for d, p in cells:
        assert t[("bound-1step-attained", d, p)] <= t[("bound-1step", d, p)] + 1e-9


def test_committed_upper_bound_contains_every_attained_value_and_states_its_gap():
    """docs/bound/bound.json: in every cell row the upper bound >= the certified attained value (a
    relaxation that lost an allowed trajectory would fall below it somewhere), the replay
    survived, and the gap is <= 1 % or stated as open (``bb_closed`` false)."""
    import json

    path = ROOT / "docs" / "bound" / "bound.json"
    if not path.exists():
        pytest.skip("docs/bound/bound.json not generated")
    rows = json.loads(path.read_text())
    assert len(rows) == 24
    for b in rows:
        assert b["replay"] == "ok"
        assert b["upper_bound_bw"] >= b["attained_bw"] - 1e-7, b
        gap = (b["upper_bound_bw"] - b["attained_bw"]) / b["upper_bound_bw"]
        assert gap == pytest.approx(b["gap"], abs=1e-9)
        assert gap <= 0.01 + 1e-9 or not b["bb_closed"], b


def test_bad_input_names_the_field():
    with pytest.raises(ValueError, match="row must be one of"):
        B.cell_bound("forward", 0.5, "bound-2")
    with pytest.raises(ValueError, match="direction must be one of"):
        B.cell_bound("up", 0.5)
    with pytest.raises(ValueError, match=r"phase must be in \[0, 1\)"):
        B.cell_bound("forward", 1.0)
    with pytest.raises(ValueError, match=r"extension of step 3 must be in \[0, 1.700\]"):
        B._Problem("forward", 0.5, 0.1, 3, (2.0, 0.0, 0.0), B.loop_limits(), PC)
    with pytest.raises(ValueError, match="workers must be >= 1"):
        B.bound_table(workers=0)
    for kw, words in (({"gap": 1.0}, r"gap must be in \(0, 1\), got 1.0"), ({"upper": 0.0}, "upper must be"),
                      ({"duration_fraction": -0.1}, "duration_fraction must be"),
                      ({"plant_config": PlantConfig(dt=0.002)}, "plant_config must be the push table's LIPM")):
        with pytest.raises(ValueError, match=words):
            B.BoundSettings(**kw)


def test_deprecated_keyword_form_warns_and_means_the_settings():
    """0.1's ``cell_bound(..., max_nodes=..., polish=...)`` still works for one release: a
    DeprecationWarning naming the keywords, and the same cell as the settings object (the branch and
    bound's node count and the attained value agree exactly); an unknown keyword is a TypeError;
    settings and keywords at once are refused."""
    new = B.cell_bound("forward", 0.5, "bound-1step", B.BoundSettings(polish=False, max_nodes=3))
    with pytest.warns(DeprecationWarning, match=r"cell_bound\(polish=\.\.\., max_nodes=\.\.\.\) is deprecated"):
        old = B.cell_bound("forward", 0.5, "bound-1step", polish=False, max_nodes=3)
    assert (old.max_push_bw, old.info["nodes"], old.upper_bound) == (new.max_push_bw, new.info["nodes"],
                                                                     new.upper_bound)
    with pytest.raises(TypeError, match="unexpected keyword argument 'grid'"):
        B.cell_bound("forward", 0.5, grid=3)
    with pytest.raises(TypeError, match="not both"):
        B.cell_bound("forward", 0.5, "bound", B.BoundSettings(), polish=False)
    assert math.isfinite(B.END_SPEED) and B.END_SPEED < 0.05 / math.sqrt(2)


def test_push_table_bound_rows_and_percentages(tmp_path):
    """The push-table integration: the CLI option, the LIPM-only hook, and the percentage table
    (0.6 / 0.8 = 75.0 %; '≤' where the bound is capped) with the fraction plot."""
    from zmpmpc.cli import build_parser
    from zmpmpc.studies.push_table import CellResult, PushTableSpec, bound_markdown, plot_bound_fraction

    args = build_parser().parse_args(["push-table", "--bound", "--quick"])
    assert args.bound is True
    with pytest.raises(ValueError, match="bound needs plant 'lipm'"):
        PushTableSpec(quick=True, bound=True, plant="mujoco")
    res = [CellResult("forward", 0.5, "bound", 0.8, 0.8, 30), CellResult("forward", 0.5, "all", 0.6, 0.605, 9),
           CellResult("inward", 0.5, "bound", 1.5, math.inf, 30), CellResult("inward", 0.5, "all", 0.75, 0.755, 9)]
    md = bound_markdown(res)
    assert "| all | 75.0 | ≤50.0 |" in md
    plot_bound_fraction(res, tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 1000


def _committed_bound(direction, phase, row="bound"):
    import json
    from types import SimpleNamespace

    path = ROOT / "docs" / "bound" / "bound.json"
    if not path.exists():
        pytest.skip("docs/bound/bound.json not generated")
    for b in json.loads(path.read_text()):
        if (b["direction"], b["phase"], b["row"]) == (direction, phase, row):
            return SimpleNamespace(direction=direction, phase=phase, max_push_bw=b["max_push_bw"],
                                   extensions=tuple(b["extensions_s"]), footholds=np.array(b["footholds"]))
    raise AssertionError(f"no committed bound for {direction}@{phase}")


def test_bound_plan_in_the_loop_lands_its_footholds_and_stays_below_the_bound():
    """The bound's step plan issued to the loop (BoundPlanAdjuster, forward @0.5): the next foot lands at
    the bound's foothold (the loop lets the whole change through), and the loop with it survives no more
    than the bound (a controller of this loop cannot beat it) - here less: the loop's ZMP is not the LP's."""
    from zmpmpc.plants.lipm.adapter import LoopConfig, run

    res = _committed_bound("forward", 0.5)
    plan = push_plan()
    spec = PushSpec(step=3, phase=0.5, duration_fraction=0.1, fraction_bw=0.8, direction="forward")
    t0, t1 = plan.single_support_interval(3)
    out = run(plan, B.BoundPlanAdjuster(res, t0 + 0.5 * (t1 - t0)), disturbances=[spec.force(plan)],
              loop=LoopConfig.of(log_cycles=True))
    assert out.survived
    np.testing.assert_allclose(out.plan_final.footsteps[4, :2], res.footholds[0], atol=1e-9)
    v = B.plan_in_loop(res, tol=0.02)
    assert 0.8 <= v <= res.max_push_bw


# -- the upper bound (zmpmpc.studies.bound_bb) ------------------------------------------------------
from zmpmpc.studies import bound_bb as BB  # noqa: E402


def test_kinematic_reach_is_the_bang_bang_limit_and_contains_the_loops_redesigns():
    """From rest over tau with |v| <= V, |a| <= A the farthest landing is V (tau - V / A) when the
    velocity saturates (tau >= 2 V / A), A tau^2 / 4 otherwise (the double integrator's time-optimal
    motion); the loop's redesign every 20 ms (loop_reach) and one quintic (reachable_interval) stay
    inside it."""
    lo, hi = BB.kinematic_reach(0.0, 0.0, 0.7, 2.0, 15.0)
    assert hi == pytest.approx(2.0 * (0.7 - 2.0 / 15.0), abs=1e-5) and lo == pytest.approx(-hi, abs=1e-9)
    lo, hi = BB.kinematic_reach(0.3, 0.0, 0.2, 2.0, 15.0)
    assert hi - 0.3 == pytest.approx(15.0 * 0.2 ** 2 / 4.0, abs=1e-5)
    cell = BB.BoundCell("backward", 0.5, False)
    for e in (0, 5, 10, 40):
        inner = cell.r1_loop(e)
        assert np.all(inner[0] >= cell.r1[e, 0] - 1e-9) and np.all(inner[1] <= cell.r1[e, 1] + 1e-9)
        q = reachable_interval(0.0, 0.0, 0.0, 0.7 + e / 100.0, B.loop_limits().swing_limits)
        assert cell.rl[e, 0] <= q[0] and q[1] <= cell.rl[e, 1]
    # the loop's redesigns reach the back edge only after an extension (0.425 m at e_0 = 0, 0.30 at 0.1 s)
    sw, t_c, t1 = cell.swing_state
    assert BB.loop_lands(sw, t_c, t1, 0.02, np.array([0.3, -0.105]))[0] > 0.42
    assert BB.loop_lands(sw, t_c, t1 + 0.1, 0.02, np.array([0.3, -0.105]))[0] == pytest.approx(0.3, abs=1e-9)


def test_point_relaxation_is_the_exact_lp():
    """On a point box (one timing, fixed footholds) McCormick's envelopes are exact: the relaxation
    equals the exact LP of bound._solve_checked up to what the latter adds (end speed, the 10 ms
    blocks and xi(t_s) in P instead of P + stand_tol: < 2e-3 bw) and is not below it."""
    cell = BB.BoundCell("backward", 0.5, False)
    F = push_plan().footsteps[:, :2]
    for e, feet in (((0, 0, 0), F[4:7]), ((15, 0, 0), np.array([[0.3053, -0.105], [0.1053, 0.345], [-0.0947, 0.135]])),
                    ((8, 20, 0), np.array([[0.40, -0.2], [0.3, 0.2], [0.25, -0.1]]))):
        rel = BB.point_value(cell, e, feet, 1.5)
        ex = BB.exact_value(cell, e, feet, 1.5)
        assert ex <= rel + 1e-7
        assert rel - ex < 2e-3


def test_relaxation_contains_random_allowed_plans_and_children_refine():
    """Random allowed edits (timings on the 10 ms grid, footholds inside the landing areas and the
    outer reach): each one's exact value is <= the relaxation of the whole box and of the box of a
    split that contains it; a split never raises the relaxation (its boxes are subsets)."""
    rng = np.random.default_rng(3)
    cell = BB.BoundCell("inward", 0.5, False)
    root = BB.initial_node(cell)
    ub_root, sol = BB.relax(cell, root, 1.5)
    root.ub, root.info = ub_root, sol
    kids, _ = BB.strong_split(cell, root, 1.5)
    assert len(kids) == 2
    kid_ub = [k.ub for k in kids]
    assert max(kid_ub) <= ub_root + 1e-7
    for _ in range(12):
        e = tuple(int(rng.integers(0, m + 1)) for m in cell.max_e)
        d = rng.uniform(cell.land_lo, cell.land_hi)
        d = BB.project_feet(cell, e, d)
        feet = cell.F[cell.step] + np.cumsum(d, axis=0)
        v = BB.point_value(cell, e, feet, 1.5)
        assert v <= ub_root + 1e-7
        inside = [k for k, u in zip(kids, kid_ub)
                  if all(lo <= x <= hi for lo, x, hi in zip(k.e_lo, e, k.e_hi))
                  and np.all(d >= k.d_lo - 1e-12) and np.all(d <= k.d_hi + 1e-12)]
        assert inside and v <= max(kid_ub[kids.index(k)] for k in inside) + 1e-7


def test_backward_05_attains_the_exact_solutions_value():
    """backward @0.5 (issue 24): the certified attained value >= 1.35 bw (the independent exact
    solution survives 1.355), replayed on the plant, and the upper bound is above it within 1 %."""
    b = B.cell_bound("backward", 0.5, "bound")
    assert b.replay_status == "ok"
    assert b.max_push_bw >= 1.35
    assert b.max_push_bw <= b.upper_bound + 1e-7
    assert (b.upper_bound - b.max_push_bw) / b.upper_bound <= 0.01
    # the next foot at the landing area's back edge (0.2 m behind the stance) within the kinematic reach
    assert b.footholds[0, 0] == pytest.approx(0.304, abs=2e-3)


def test_small_case_upper_and_attained_meet():
    """forward @0.5, one step: the branch and bound closes at the root and the two values meet
    (relative difference < 1e-4: the dropped end-speed test does not bind)."""
    b = B.cell_bound("forward", 0.5, "bound-1step")
    assert b.info["bb_closed"] and b.info["nodes"] <= 3
    assert b.upper_bound - b.max_push_bw == pytest.approx(0.0, abs=1e-4 * b.upper_bound)
    assert b.max_push_bw <= b.upper_bound + 1e-7


def test_halfplanes_bound_the_support_polygon():
    """The LP's half-planes of a support polygon (``ConvexPolygon.halfplanes``, what the polygon tests containment
    with): unit outward normals with every vertex on or inside each (n . v <= d to rounding), the centroid strictly
    inside by its distance to the nearest edge; a triangle gives three, a segment none."""
    from zmpmpc.control.support import double_support_polygon

    rng = np.random.default_rng(7)
    for _ in range(50):
        a = (*rng.uniform(-0.3, 0.3, 2), rng.uniform(-0.5, 0.5))
        b = (*rng.uniform(-0.3, 0.3, 2), rng.uniform(-0.5, 0.5))
        poly = double_support_polygon(a, b, 0.22, 0.14)
        H = np.array(poly.halfplanes)
        assert np.allclose(np.hypot(H[:, 0], H[:, 1]), 1.0, atol=1e-15)
        assert (poly.vertices @ H[:, :2].T - H[:, 2]).max() <= 1e-15
        c = poly.vertices.mean(axis=0)
        assert (H[:, :2] @ c - H[:, 2]).max() == pytest.approx(-poly.margin(*c), abs=1e-12)
    tri = ConvexPolygon(np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.1]]))
    assert len(tri.halfplanes) == 3
    assert ConvexPolygon(np.array([[0.0, 0.0], [0.1, 0.0]])).halfplanes == ()
