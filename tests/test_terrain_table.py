"""The terrain table (zmpmpc terrain-table): the Wilson interval against a hand computation, the seeded
layouts (reproducible, different across seeds, drawn where the documented distribution says), the
adjustment-window ZMP count on a LIPM walk, bad options, and a tiny real robot table (one family, one
height, one layout, two configurations, short plans) that is interrupted, resumed and written as CSV."""

import csv
import dataclasses
import json
import math

import numpy as np
import pytest

from zmpmpc.studies import terrain_table as tt

L, W = 0.2172, 0.138  # the model's sole (hrp2_limits().sole)


def test_wilson_interval_matches_the_hand_computation():
    """Wilson (1927): p = k/n, z = 1.959964, z^2 = 3.841459.
    k = 4, n = 5: den = 1 + z^2/5 = 1.768292, centre = (0.8 + z^2/10)/den = 0.669654,
    half = z/den sqrt(0.16/5 + z^2/100) = 1.108394 * 0.265357 = 0.294120 -> (0.375534, 0.963774).
    k = 0, n = 5: centre = half = (z^2/10)/den = 0.217241 -> (0, 0.434482); k = n mirrors it."""
    assert tt.wilson(4, 5) == pytest.approx((0.375534, 0.963774), abs=2e-6)
    assert tt.wilson(0, 5) == pytest.approx((0.0, 0.434482), abs=2e-6)
    assert tt.wilson(5, 5) == pytest.approx((0.565518, 1.0), abs=2e-6)
    assert tt.wilson(0, 0) == (0.0, 1.0)
    lo, hi = tt.wilson(18, 20)  # contains p, narrower than for n = 5 at about the same p
    assert lo < 0.9 < hi and hi - lo < tt.wilson(4, 5)[1] - tt.wilson(4, 5)[0]
    for bad in ((6, 5), (-1, 5), (1, -1), (0.5, 2)):
        with pytest.raises(ValueError, match="wilson"):
            tt.wilson(*bad)


def test_wilson_interval_contains_the_rate_to_the_last_bit():
    """The Wilson interval always contains p = k/n; at k = 0 and k = n its rounded ends missed it by 1e-16
    (10 of 10 gave 0.9999999999999999), which made the table's plot (error bars p - lo, hi - p) refuse a
    negative length: a finished table ended with a traceback and no plot (its CSV, Markdown and JSON written)."""
    for n in range(1, 201):
        for k in range(n + 1):
            lo, hi = tt.wilson(k, n)
            assert 0.0 <= lo <= k / n <= hi <= 1.0, (k, n, lo, hi)
    assert tt.wilson(10, 10)[1] == 1.0 and tt.wilson(0, 7)[0] == 0.0


@pytest.mark.parametrize("family", tt.FAMILIES)
def test_layouts_are_reproducible_and_differ_across_seeds(family):
    a = [tt.draw_layout(family, s) for s in range(12)]
    b = [tt.draw_layout(family, s) for s in range(12)]
    assert a == b
    assert len({x.footprints for x in a}) == 12
    assert tt.draw_layout(family, 3).terrain(0.014) == tt.draw_layout(family, 3).terrain(0.014)
    # the geometry does not depend on the height; heights above 14 mm are stacked layers of <= 14 mm
    t35 = a[0].terrain(0.035)
    assert len(t35.tiles) == 3 * len(a[0].footprints)
    assert max(t.top for t in t35.tiles) == pytest.approx(0.035 * (2 if family == "sideways" else 1))


def test_sideways_edges_lie_under_left_landings_clear_of_the_start():
    """Each edge y within a left landing's width (y_k +- W/2), above the starting left sole's top
    (0.095 + W/2 + 2 mm), the two at least 2 cm apart; over 300 seeds the three landing pairs come up
    about equally (binomial: 100 +- 3 sigma = 100 +- 24.5)."""
    left = (0.195, 0.295, 0.395)
    pairs = {}
    for s in range(300):
        p = tt.draw_layout("sideways", s).params
        e1, e2 = p["edges_y"]
        assert e2 - e1 >= 0.02 - 1e-12 and e1 >= 0.095 + W / 2 + 0.002 - 1e-12
        for y, e in zip(p["left_landings_y"], p["edges_y"]):
            assert y in left and abs(e - y) <= W / 2 + 1e-12
        k = tuple(p["left_landings_y"])
        pairs[k] = pairs.get(k, 0) + 1
    assert set(pairs) <= {(0.195, 0.295), (0.195, 0.395), (0.295, 0.395)}
    assert all(abs(n - 100) < 24.5 + 5 for n in pairs.values())  # + the rejections' small bias


def test_in_place_edge_is_uniform_under_the_sole_stepping_in_place():
    """u = edge - 0.4 uniform on [-L/2, L/2]: the mean of 400 draws within 4 standard errors of 0
    (sd L/sqrt(12) = 0.0627 m, se 0.0031 m), every draw in range; heel or toe raised each about half
    (400 * 0.5 +- 4 * 10)."""
    u, heel = [], 0
    for s in range(400):
        p = tt.draw_layout("in_place", s).params
        u.append(p["offset_from_sole_centre"])
        heel += p["raised"] == "heel"
        assert 0.0 <= p["sole_fraction_raised"] <= 1.0
    u = np.array(u)
    assert np.all(np.abs(u) <= L / 2) and abs(u.mean()) < 4 * (L / math.sqrt(12)) / math.sqrt(400)
    assert abs(heel - 200) < 40


def test_forward_tiles_meet_their_soles_and_leave_the_start_clear():
    from zmpmpc.plants.hrp2.sim.terrain import Terrain, Tile

    for s in range(100):
        lay = tt.draw_layout("forward", s)
        assert len(lay.footprints) == 3
        seen = set()
        for fp, t in zip(lay.footprints, lay.params["tiles"]):
            x0, x1, y0, y1, _ = fp
            assert x0 >= 0.1086 + 0.002 - 1e-12  # the starting soles (x = 0) stand on the floor
            assert 0.4 - 1e-9 <= t["sole_x"] <= 1.6 + 1e-9 and t["footstep"] not in seen
            seen.add(t["footstep"])
            lim = W / 2 if t["edge"] == "along" else L / 2
            assert abs(t["offset_from_sole_centre"]) <= lim
            # the edge is under the sole: just across it the surface of this tile alone differs by one tile
            one = Terrain("one", (Tile(x0, x1, y0, y1),))
            e, d = t["edge_at"], 1e-4
            if t["edge"] == "along":
                h = [one.height_under(t["sole_x"], e + s_) for s_ in (-d, d)]
            else:
                h = [one.height_under(e + s_, t["sole_y"]) for s_ in (-d, d)]
            assert sorted(h) == [0.0, pytest.approx(0.014)]


def test_window_count_of_a_lipm_walk():
    """The designed ZMP of a LIPM walk (Eqs. 12-14) lies at the sole centre in single support: inside
    the permissible region, so no window sample is outside; shifted by 0.2 m every one is. The window
    holds 60 % of each walking step's single support (duration - T_dl) at 1 ms (+-2 per step)."""
    from zmpmpc.plants.lipm.adapter import run
    from zmpmpc.studies.scenarios import sideways_walk

    res = run(sideways_walk(n_cycles=2), "none")
    plan = res.plan_final
    walking = [n for n in range(plan.n_steps) if not plan.standing[n]]
    expected = sum(0.6 * (plan.durations[n] - plan.T_dl) for n in walking) / 1e-3
    res_in = dataclasses.replace(res, zmp_generated=np.array(res.zmp_designed, float))
    n, out = tt.window_outside(res_in)
    assert n == pytest.approx(expected, abs=2 * len(walking)) and out == 0
    res_out = dataclasses.replace(res, zmp_generated=np.array(res.zmp_designed, float) + (0.0, 0.2))
    assert tt.window_outside(res_out) == (n, n)


def test_bad_values_are_clear_errors():
    with pytest.raises(ValueError, match="family must be one of sideways, in_place, forward, got 'uphill'"):
        tt.TerrainTableSpec(families=["uphill"])
    with pytest.raises(ValueError, match=r"height must be in \(0, 100\] mm, got 0"):
        tt.TerrainTableSpec(heights_mm=[0])
    with pytest.raises(ValueError, match="adjuster must be 'offline'.*got 'nope'"):
        tt.TerrainTableSpec(adjusters=["nope"])
    with pytest.raises(ValueError, match="layouts must be an integer >= 1, got 0"):
        tt.TerrainTableSpec(layouts=0)
    with pytest.raises(ValueError, match="heights must not repeat"):
        tt.TerrainTableSpec(heights_mm=[14, 14.0])
    with pytest.raises(ValueError, match="families must be a sequence, got the string 'forward'"):
        tt.TerrainTableSpec(families="forward")
    with pytest.raises(ValueError, match="regenerate"):
        tt.TerrainTableSpec(config={"controller": {"pattern": {"regenerate": False}}})
    with pytest.raises(ValueError, match="seed must be an integer >= 0"):
        tt.draw_layout("forward", -1)
    with pytest.raises(ValueError, match="foot must be one of rigid, stiff, compliant, got 'soft'"):
        tt.model_overrides("soft")
    assert tt.model_overrides("rigid", "rigid") == {}
    assert tt.model_overrides("compliant") == {"foot": "compliant"}
    assert tt.model_overrides("rigid", "carpet") == {"contact": "carpet"}
    with pytest.raises(ValueError, match="contact must be one of rigid, rubber, carpet, got 'sand'"):
        tt.model_overrides("rigid", "sand")
    from zmpmpc.plants.hrp2.model.hrp2_params import FOOT_PRESETS

    assert tuple(FOOT_PRESETS) == tt.FOOT_PRESETS  # the table's names are the model's


def test_cli_rejects_bad_options_in_one_line(tmp_path, capsys):
    from zmpmpc import cli

    for argv, text in ((["--families", "uphill"], "family must be one of"),
                       (["--heights", "14,x"], "--heights must be comma-separated numbers"),
                       (["--heights", "-7"], "height must be in (0, 100] mm"),
                       (["--adjusters", ","], "--adjusters must name at least one value"),
                       (["--layouts", "0"], "--layouts must be >= 1"),
                       (["--workers", "0"], "--workers must be >= 1"),
                       (["--foot", "soft"], "invalid choice: 'soft'")):
        rc = cli.main(["terrain-table", "--out", str(tmp_path / "t"), *argv])
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1 and text in err, (argv, err)
    assert not (tmp_path / "t" / tt.CHECKPOINT).exists()  # rejected before any run


class Interrupt(Exception):
    pass


TINY_SPEC = tt.TerrainTableSpec(families=["in_place"], heights_mm=[14], adjusters=["offline", "all"], layouts=1,
                                short=True)
TINY = dict(workers=1)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """An uninterrupted tiny table: (its folder, its outcomes)."""
    d = tmp_path_factory.mktemp("tiny") / "a"
    full, _ = tt.terrain_table(d, TINY_SPEC, **TINY)
    return d, full


def test_tiny_robot_table_resumes_and_writes_the_columns(tmp_path, tiny):
    """One layout of in_place at 14 mm, offline and all, short plans: an uninterrupted table, and one
    interrupted after its first run and resumed; the resumed table has the same outcomes (the runs are
    deterministic), ran only the missing run, and its CSV has exactly the documented columns, with the
    row's numbers those of the runs in the JSON."""
    kw = TINY
    full = tiny[1]
    seen = []

    def stop_after_one(o):
        seen.append(o)
        raise Interrupt  # like Ctrl-C after the first finished run

    with pytest.raises(Interrupt):
        tt.terrain_table(tmp_path / "b", TINY_SPEC, progress=stop_after_one, **kw)
    ck = tmp_path / "b" / tt.CHECKPOINT
    assert len(tt.load_checkpoint(ck)) == 1
    with ck.open("a") as fh:  # a line torn by a kill is skipped
        fh.write('{"task": {"family": "in_pl')
    ran = []
    resumed, paths = tt.terrain_table(tmp_path / "b", TINY_SPEC, progress=ran.append, **kw)

    def strip(o):
        return {k: v for k, v in dataclasses.asdict(o).items() if k != "wall_time_s"}

    assert [strip(o) for o in resumed] == [strip(o) for o in full]
    assert len(ran) == 2 and ran[0] == seen[0]  # the first reported from the checkpoint
    assert len(tt.load_checkpoint(ck)) == 2
    with open(paths["csv"], newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == tt.CSV_COLUMNS and len(rows) == 3
    data = json.loads(open(paths["json"]).read())
    for row in rows[1:]:
        r = dict(zip(rows[0], row))
        runs = [o for o in data["runs"] if o["task"]["adjuster"] == r["adjuster"]]
        walked = [o for o in runs if o["walked"]]
        assert (r["family"], r["height_mm"], int(r["layouts"]), int(r["walked"])) == ("in_place", "14", 1, len(walked))
        lo, hi = tt.wilson(len(walked), 1)
        assert float(r["ci_low"]) == pytest.approx(lo, rel=1e-5) and float(r["ci_high"]) == pytest.approx(hi, rel=1e-5)
        if walked:
            assert float(r["median_max_footstep_change_m"]) == pytest.approx(walked[0]["max_footstep_change_m"],
                                                                            rel=1e-5, abs=1e-9)
            share = walked[0]["window_outside"] / walked[0]["window_samples"]
            assert float(r["zmp_outside_share"]) == pytest.approx(share, rel=1e-5, abs=1e-9)
    offline = next(o for o in resumed if o.task["adjuster"] == "offline")
    assert offline.max_footstep_change_m == 0.0 and not offline.duration_change  # offline changes nothing
    assert data["runs"][0]["layout"]["params"] == tt.draw_layout("in_place", 0, short=True).params


def test_reproduce_runs_a_table_layout_by_its_seed_and_places_it_in_the_table(tiny, tmp_path):
    """``zmpmpc reproduce fig13 --layout-seed 0`` walks the table's in_place layout 0 (the same plan,
    terrain and configuration: the same run, so the same outcome and footstep change as in the table)
    and records where it sits in the table."""
    from zmpmpc import cli

    out = tmp_path / "r"
    rc = cli.main(["reproduce", "fig13", "--short", "--no-video", "--configurations", "all", "--layout-seed", "0",
                   "--layout-height", "14", "--table", str(tiny[0] / "terrain_table.json"), "--out", str(out)])
    assert rc == 0
    got = json.loads((out / "fig13.json").read_text())
    assert got["terrain_layout"]["family"] == "in_place" and got["terrain_layout"]["seed"] == 0
    assert got["terrain_layout"]["layout"]["params"] == tt.draw_layout("in_place", 0, short=True).params
    place = got["terrain_table"]["configurations"]["all"]
    mine = next(o for o in tiny[1] if o.task["adjuster"] == "all")
    assert place["this_layout_in_table"]["walked"] == mine.walked == (not got["configurations"]["all"]["fell"])
    assert got["configurations"]["all"]["max_footstep_change_m"] == pytest.approx(mine.max_footstep_change_m,
                                                                                 abs=1e-12)
    assert place["table_row"]["layouts"] == 1
    assert "--layout-seed 0" in got["command"]
    for bad, text in ((["--layout-seed", "0", "--terrain", "flat"], "exclude each other"),
                      (["--layout-height", "14"], "need --layout-seed")):
        assert cli.main(["reproduce", "fig13", "--out", str(out), *bad]) == 2
    assert cli.main(["reproduce", "fig2", "--out", str(out), "--layout-seed", "1"]) == 2


def test_a_config_file_reaches_every_run_and_keeps_default_keys(tmp_path):
    from zmpmpc.control.config_file import loads
    from zmpmpc.studies.push_table import run_config_text

    text = run_config_text("mujoco", {"settle_time": 0.7})
    t = tt.TerrainTableSpec(families=["sideways"], heights_mm=[14], adjusters=["offline", "all"], layouts=1,
                            config={"settle_time": 0.7}).tasks()
    assert [x.config for x in t] == [text, text]
    assert [tt.walk_config(x).settle_time for x in t] == [0.7, 0.7]
    assert [tt.walk_config(x).controller.pattern.regenerate for x in t] == [False, True]
    plain = tt.TerrainTableSpec(families=["sideways"], heights_mm=[14], adjusters=["all"], layouts=1).tasks()[0]
    assert "config" not in tt._key(plain) and "config" in tt._key(t[1])  # old checkpoints keep their keys
    assert tt.walk_config(plain) == tt.walk_config(tt.Task(**{**plain.__dict__}))
    assert loads(text)["c"] == {"settle_time": 0.7}


def test_deprecated_keyword_forms_warn_and_give_the_same_tasks(tmp_path):
    """0.1's ``tasks(families=..., config=TOML text)`` and ``terrain_table(out, quick=..., families=...)``
    work for one release: a DeprecationWarning naming the keywords, and the same tasks as the spec
    (the config text carried unchanged); 0.1's refusal of an empty sequence kept; an unknown keyword is
    a TypeError; a spec and keywords at once are refused."""
    from zmpmpc.studies.push_table import run_config_text

    text = run_config_text("mujoco", {"settle_time": 0.7})
    spec = tt.TerrainTableSpec(families=["sideways"], heights_mm=[14], adjusters=["offline", "all"], layouts=2,
                               seed=3, config={"settle_time": 0.7})
    with pytest.warns(DeprecationWarning, match=r"tasks\(families=\.\.\., heights_mm=\.\.\."):
        old = tt.tasks(families=["sideways"], heights_mm=[14], adjusters=["offline", "all"], layouts=2, seed=3,
                       config=text)
    assert old == spec.tasks() == tt.tasks(spec) and len(old) == 4
    with pytest.raises(ValueError, match="must not be empty"), pytest.warns(DeprecationWarning):
        tt.tasks(families=[])
    with pytest.raises(TypeError, match="unexpected keyword argument 'heights'"):
        tt.terrain_table(tmp_path, heights=[14])
    with pytest.raises(TypeError, match="not both"):
        tt.terrain_table(tmp_path, spec, quick=True)
    assert tt.TerrainTableSpec(quick=True).heights() == tt.QUICK_HEIGHTS_MM
    assert tt.TerrainTableSpec(quick=True).n_layouts() == tt.QUICK_LAYOUTS
