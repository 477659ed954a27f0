"""The 0.1 call forms of the entry points whose flat settings moved into parameter objects in 0.2 (GaitTiming,
InputSettings, EnumerationSettings, OptiSettings; FootstepPlan's zmp_local_fn): each still gives the same result,
bit for bit, and warns once (a DeprecationWarning naming the old keywords and the new form); the new forms do not
warn; a caller inside the zmpmpc package is not warned; the parameter objects refuse bad fields by name."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from zmpmpc import _deprecated
from zmpmpc.footsteps import FootstepPlan, GaitTiming, step_in_place, walk_forward, walk_sideways, walk_turning
from zmpmpc.formulations import f4_duration as f4
from zmpmpc.formulations import f5_adjustment as f5
from zmpmpc.formulations.common import InputSettings, mpc_input_from_plan, nominal_state
from zmpmpc.formulations.mpc import MPCWeights
from zmpmpc.landing import StepOffsetBox
from zmpmpc.preview import preview_gains


def _same_plan(a: FootstepPlan, b: FootstepPlan) -> None:
    for x, y in ((a.footsteps, b.footsteps), (a.durations, b.durations), (a.zmp_local, b.zmp_local),
                 (a.initial_swing, b.initial_swing), (a.standing, b.standing)):
        np.testing.assert_array_equal(x, y)
    assert (a.sides, a.T_dl, a.t0) == (b.sides, b.T_dl, b.t0)


def _no_warning(fn, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        return fn(*args, **kwargs)


TIMING = GaitTiming(step_duration=0.6, T_dl=0.2, t_start=1.5, t_final=1.2)
FLAT = dict(step_duration=0.6, T_dl=0.2, t_start=1.5, t_final=1.2)


@pytest.mark.parametrize("builder, geometry, positional", [
    (walk_forward, dict(step_length=0.3, step_width=0.2), (4, 0.3, 0.2, 0.6, 0.2, "left", 1.5, 1.2)),
    (step_in_place, dict(step_width=0.2), (4, 0.2, 0.6, 0.2, "left", 1.5, 1.2)),
    (walk_turning, dict(step_length=0.1, turn_per_step=0.2, step_width=0.2),
     (4, 0.1, 0.2, 0.2, 0.6, 0.2, "left", 1.5, 1.2)),
])
def test_gait_builders_flat_timing_warns_and_gives_the_same_plan(builder, geometry, positional):
    new = _no_warning(builder, 4, timing=TIMING, first_swing="left", **geometry)
    assert new.durations[0] == 1.5 and new.durations[-1] == 1.2 and new.T_dl == 0.2
    with pytest.warns(DeprecationWarning, match=r"step_duration=\.\.\., T_dl=\.\.\..*timing=GaitTiming"):
        by_name = builder(4, first_swing="left", **geometry, **FLAT)
    with pytest.warns(DeprecationWarning, match=builder.__name__):
        by_position = builder(*positional)
    _same_plan(new, by_name)
    _same_plan(new, by_position)


def test_walk_sideways_flat_timing_and_direction_by_position():
    new = _no_warning(walk_sideways, 2, 0.1, 0.2, timing=TIMING, direction="right")
    with pytest.warns(DeprecationWarning, match="walk_sideways"):
        old = walk_sideways(2, 0.1, 0.2, 0.6, 0.2, "right", 1.5, 1.2)
    _same_plan(new, old)
    assert new.footsteps[2, 1] < new.footsteps[0, 1]  # 'right': the lead foot opens to -y


def test_gait_builders_refuse_both_forms_and_unknown_keywords():
    with pytest.raises(ValueError, match="not both"), pytest.warns(DeprecationWarning):
        walk_forward(4, timing=TIMING, step_duration=0.6)
    with pytest.raises(TypeError, match="unexpected keyword argument 'step_time'"):
        walk_forward(4, step_time=0.6)
    with pytest.raises(TypeError, match="multiple values for argument 'T_dl'"):
        walk_forward(4, 0.25, 0.21, 0.8, 0.1, T_dl=0.1)
    with pytest.raises(TypeError, match="at most 5 deprecated positional"):
        walk_forward(4, 0.25, 0.21, 0.8, 0.1, "right", 1.0, 1.0, 2.0)


@pytest.mark.parametrize("fields, match", [
    (dict(step_duration=0.0), r"GaitTiming.step_duration must be a finite number > 0, got 0.0"),
    (dict(T_dl=-0.1), r"GaitTiming.T_dl must be a finite number >= 0, got -0.1"),
    (dict(t_start=float("nan")), r"GaitTiming.t_start must be a finite number > 0"),
    (dict(T_dl=0.9), r"GaitTiming.step_duration must be >= T_dl = 0.9.*got 0.8"),
    (dict(T_dl=0.5, step_duration=0.6, t_start=0.6, t_final=0.4), r"GaitTiming.t_final must be >= T_dl = 0.5.*0.4"),
])
def test_gait_timing_names_the_bad_field(fields, match):
    with pytest.raises(ValueError, match=match):
        GaitTiming(**fields)


def test_footstep_plan_zmp_local_fn_keyword_and_positional_forms():
    feet = np.array([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0], [0.3, 0.1, 0.0]])
    sides = ("left", "right", "left")

    def heel_to_toe(n, tau):
        return np.column_stack([-0.03 + 0.06 * np.clip(tau / 0.8, 0, 1), np.zeros_like(tau)])

    new = _no_warning(FootstepPlan, feet, sides, [1.0, 0.8, 1.0], 0.1, 0.0, heel_to_toe, initial_swing=feet[2],
                      standing=[True, False, True])
    assert new.zmp_local_fn is heel_to_toe and not new.zmp_local.any()
    with pytest.warns(DeprecationWarning, match=r"FootstepPlan\(zmp_local_fn=\.\.\.\).*zmp_local=fn"):
        by_name = FootstepPlan(feet, sides, [1.0, 0.8, 1.0], 0.1, zmp_local_fn=heel_to_toe, initial_swing=feet[2],
                               standing=[True, False, True])
    with pytest.warns(DeprecationWarning, match="FootstepPlan"):
        by_position = FootstepPlan(feet, sides, [1.0, 0.8, 1.0], 0.1, 0.0, None, heel_to_toe, feet[2],
                                   [True, False, True])
    t = np.linspace(-0.5, 3.5, 401)
    for old in (by_name, by_position):
        _same_plan(new, old)
        assert old.zmp_local_fn is heel_to_toe
        np.testing.assert_array_equal(new.reference_zmp(t), old.reference_zmp(t))
    copy = _no_warning(new.copy)  # the copy keeps the function, and makes no deprecated call
    assert copy.zmp_local_fn is heel_to_toe
    np.testing.assert_array_equal(copy.reference_zmp(t), new.reference_zmp(t))


GAINS = preview_gains(T=0.01, h=0.8, R1=1e6, R2=1.0, N=160)


def _cycle():
    plan = walk_forward(4, 0.25)
    t = float(plan.step_start_times()[3]) + 0.23
    return plan, nominal_state(plan, GAINS, t, (0.1, -0.2)), t


def _same_input(a, b) -> None:
    for k in ("q0", "u_prev", "p_ref", "s_step", "g_time", "stance", "next_pose", "delta_x_next"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    assert (a.m, a.nu_max, a.next_side) == (b.m, b.nu_max, b.next_side)
    assert [(s.i, s.theta, s.moves_with_step, *s.center, *s.half) for s in a.supports] == \
        [(s.i, s.theta, s.moves_with_step, *s.center, *s.half) for s in b.supports]


def test_mpc_input_flat_settings_warn_and_give_the_same_input():
    plan, st, t = _cycle()
    cfg = InputSettings(stride=4, margin=0.02, nu_max=12, constrain_dual_support=True, shift_following=False,
                        delay_following=True)
    new = _no_warning(mpc_input_from_plan, plan, st, t, GAINS, 80, cfg)
    assert len(new.supports) > 0 and new.nu_max == 12
    with pytest.warns(DeprecationWarning, match=r"mpc_input_from_plan\(stride=\.\.\..*settings=InputSettings"):
        old = mpc_input_from_plan(plan, st, t, GAINS, 80, stride=4, margin=0.02, nu_max=12,
                                  constrain_dual_support=True, shift_following=False, delay_following=True)
    _same_input(new, old)
    with pytest.raises(ValueError, match="not both"), pytest.warns(DeprecationWarning):
        mpc_input_from_plan(plan, st, t, GAINS, 80, cfg, stride=4)


def test_f5_input_flat_settings_warn_and_give_the_same_input():
    stance, nxt = np.array([0.0, 0.1, 0.0]), np.array([0.25, -0.1, 0.0])
    new = _no_warning(f5.f5_input, GAINS, stance[:2], stance, nxt, "right", 50,
                      settings=InputSettings(margin=0.02, nu_max=7))
    with pytest.warns(DeprecationWarning, match=r"f5_input\(margin=\.\.\., nu_max=\.\.\.\)"):
        old = f5.f5_input(GAINS, stance[:2], stance, nxt, "right", 50, margin=0.02, nu_max=7)
    for k in ("p0", "stance", "half", "betas", "delta_x_next"):
        np.testing.assert_array_equal(getattr(new, k), getattr(old, k))
    assert (new.alpha, new.m, new.nu_max) == (old.alpha, old.m, 7)
    with pytest.raises(TypeError, match="unexpected keyword argument 'stride'"):
        f5.f5_input(GAINS, stance[:2], stance, nxt, "right", 50, stride=5)  # f5 has no constrained samples


@pytest.mark.parametrize("fields, match", [
    (dict(stride=0), r"InputSettings.stride must be an integer in \[1, inf\], got 0"),
    (dict(stride=2.5), r"InputSettings.stride must be an integer"),
    (dict(nu_max=-1), r"InputSettings.nu_max must be an integer in \[0, inf\], got -1"),
    (dict(margin=float("inf")), r"InputSettings.margin must be a finite number"),
    (dict(sole="hrp2"), r"InputSettings.sole must be a Sole or None, got 'hrp2'"),
])
def test_input_settings_names_the_bad_field(fields, match):
    with pytest.raises(ValueError, match=match):
        InputSettings(**fields)


def test_solve_enumerated_flat_settings_warn_and_give_the_same_answer():
    plan, st, t = _cycle()
    inp = _no_warning(mpc_input_from_plan, plan, st, t, GAINS, 60, InputSettings(stride=5, nu_max=6))
    table = f4.timing_table(plan, t, GAINS, 60, inp.nu_max, candidates=[0, 2, 4])
    w, landing = MPCWeights(w_step=2.0), StepOffsetBox(0.1, 0.05, 0.08, 0.0)
    new = _no_warning(f4.solve_enumerated, inp, GAINS, table, "quadprog", candidates=[0, 2, 4],
                      settings=f4.EnumerationSettings(weights=w, landing=landing))
    with pytest.warns(DeprecationWarning, match=r"solve_enumerated\(weights=\.\.\., landing=\.\.\.\)"):
        by_name = f4.solve_enumerated(inp, GAINS, table, "quadprog", weights=w, landing=landing, candidates=[0, 2, 4])
    with pytest.warns(DeprecationWarning, match="solve_enumerated"):
        by_position = f4.solve_enumerated(inp, GAINS, table, "quadprog", w, None, landing, [0, 2, 4])
    for old in (by_name, by_position):
        assert old.nu == new.nu
        np.testing.assert_array_equal(old.x, new.x)
        np.testing.assert_array_equal(old.total_costs, new.total_costs)
    with pytest.raises(ValueError, match="EnumerationSettings.blocks must be positive"):
        f4.EnumerationSettings(blocks=(0, 60))
    with pytest.raises(ValueError, match="EnumerationSettings.weights must be an MPCWeights"):
        f4.EnumerationSettings(weights=1.0)  # type: ignore[arg-type]


def test_solve_opti_flat_keywords_warn_and_give_the_same_answer():
    """The top-level Opti reference: ``p_ref_override`` -> ``inp.with_reference``, ``tol`` -> ``OptiSettings``."""
    pytest.importorskip("casadi")
    import formulations.mpc as ref

    plan, st, t = _cycle()
    inp = _no_warning(mpc_input_from_plan, plan, st, t, GAINS, 30, InputSettings(stride=3, nu_max=6))
    p_ref = inp.p_ref + np.array([0.01, -0.005])
    new = _no_warning(ref.solve_opti, inp.with_reference(p_ref), GAINS, footstep=True, duration=False,
                      settings=ref.OptiSettings(tol=1e-10))
    with pytest.warns(DeprecationWarning, match=r"solve_opti\(p_ref_override=\.\.\., tol=\.\.\.\).*OptiSettings"):
        old = ref.solve_opti(inp, GAINS, footstep=True, duration=False, p_ref_override=p_ref, tol=1e-10)
    np.testing.assert_array_equal(new["x"], old["x"])
    np.testing.assert_array_equal(new["p_ref"], old["p_ref"])
    with pytest.raises(ValueError, match="OptiSettings.tol must be a finite number > 0, got 0.0"):
        ref.OptiSettings(tol=0.0)
    with pytest.raises(ValueError, match=r"p_ref must have shape \(H \+ 1, 2\) = \(31, 2\), got \(30, 2\)"):
        inp.with_reference(p_ref[:30])


def test_a_caller_inside_the_package_is_not_warned():
    """The warning goes to the first frame outside the deprecated function's module, and not to zmpmpc's own
    modules (a study that still passes the flat keywords): here a function compiled as if it were in
    zmpmpc.studies calls walk_forward's old form."""
    code = compile("def call():\n    return walk_forward(3, step_duration=0.6)\n", "<zmpmpc.studies.x>", "exec")
    inside: dict = {"__name__": "zmpmpc.studies.x", "walk_forward": walk_forward}
    outside: dict = {"__name__": "user_code", "walk_forward": walk_forward}
    exec(code, inside)
    exec(code, outside)
    _same_plan(_no_warning(inside["call"]), walk_forward(3, timing=GaitTiming(step_duration=0.6)))
    with pytest.warns(DeprecationWarning) as record:
        outside["call"]()
    assert len(record) == 1 and record[0].filename == "<zmpmpc.studies.x>"  # attributed to the caller's line


def test_legacy_arguments_maps_positions_then_names():
    with pytest.warns(DeprecationWarning, match=r"f\(a=\.\.\., c=\.\.\.\) is deprecated.*use g\(\)"):
        got = _deprecated.legacy_arguments("f", ("a", "b", "c"), (1,), {"c": 3}, "g()")
    assert got == {"a": 1, "c": 3}
    assert _no_warning(_deprecated.legacy_arguments, "f", ("a",), (), {}, "g()") == {}
