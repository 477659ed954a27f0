"""Property tests over the public core API: NaN/inf, wrong shapes, out-of-range values and strings
raise a ValueError naming the argument (and its value or shape); valid input gives finite output."""

import math
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import zmpmpc
from zmpmpc import CartTable, CoMState, PreviewGenerator, alpha, beta, extension_for, footstep_change
from zmpmpc.finite_differences import alpha_fd, beta_fd
from zmpmpc.landing import LandingArea, StepOffsetBox
from zmpmpc.studies.scenarios import PushSpec

GAINS = zmpmpc.preview_gains()
PLAN = zmpmpc.walk_forward(4)
GEN = PreviewGenerator(GAINS)
FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

non_finite = st.sampled_from([math.nan, math.inf, -math.inf])
finite_times = st.floats(-10.0, 20.0, allow_nan=False)
not_numbers = st.sampled_from(["160", "0.1", b"1", None, [1.0], {"a": 1}, True])


def raises_naming(name: str, call, *, value: str | None = None):
    with pytest.raises(ValueError) as e:
        call()
    msg = str(e.value)
    assert re.search(rf"(^|\W){re.escape(name)}(\W|$)", msg), msg
    assert "got" in msg or "must" in msg, msg
    if value is not None:
        assert value in msg, msg
    return msg


# -- FootstepPlan: times and indices --------------------------------------------------------------
@FAST
@given(t=non_finite)
def test_non_finite_times_are_refused(t):
    raises_naming("t_start", lambda: PLAN.sample(t, 5, 0.01))
    raises_naming("t", lambda: PLAN.step_index(t))
    raises_naming("t", lambda: PLAN.reference_zmp([0.0, t]))
    raises_naming("tau", lambda: PLAN.zmp_anchor(1, [t]))


@FAST
@given(t=finite_times)
def test_finite_times_give_finite_references(t):
    assert np.isfinite(PLAN.reference_zmp([t])).all()
    assert 0 <= PLAN.step_index(t) < PLAN.n_steps


@FAST
@given(n=st.one_of(st.integers(-100, -1), st.integers(PLAN.n_steps, 1000)))
def test_step_indices_out_of_range_are_refused(n):
    hi = str(PLAN.n_steps - 1)
    for call in (lambda: PLAN.stance_pose(n), lambda: PLAN.single_support_interval(n),
                 lambda: PLAN.zmp_anchor(n, [0.0]), lambda: PLAN.swing_foot(n),
                 lambda: PLAN.is_double_support_step(n), lambda: PLAN.move_step(n, [0.0, 0.0]),
                 lambda: PLAN.extend_step(n, 0.0)):
        msg = raises_naming("n", call, value=str(n))
        assert f"[0, {hi}]" in msg


@FAST
@given(n=st.integers(0, PLAN.n_steps - 1))
def test_step_indices_in_range_work(n):
    assert np.array_equal(PLAN.stance_pose(n), PLAN.footsteps[n])
    a, b = PLAN.single_support_interval(n)
    assert a <= b


@FAST
@given(shape=st.sampled_from([(3,), (1, 2), (2, 2)]), bad=st.booleans())
def test_plan_edits_check_shape_and_finiteness(shape, bad):
    plan = PLAN.copy()
    d = np.zeros(shape)
    if bad:
        d = np.full(2, np.nan)
    raises_naming("delta_xy", lambda: plan.move_step(2, d))
    np.testing.assert_array_equal(plan.footsteps, PLAN.footsteps)  # a failed edit leaves the plan


# -- preview gains -------------------------------------------------------------------------------
@FAST
@given(T=st.one_of(non_finite, st.floats(-1.0, 0.0), st.floats(0.1001, 100.0)))
def test_preview_gains_refuse_bad_T(T):
    raises_naming("T", lambda: zmpmpc.preview_gains(T=T))


@FAST
@given(N=st.one_of(st.integers(-10, 0), st.integers(5001, 10**7), st.floats(1.1, 10.9).filter(lambda x: x % 1),
                   non_finite, not_numbers))
def test_preview_gains_refuse_bad_N(N):
    raises_naming("N", lambda: zmpmpc.preview_gains(N=N))


@FAST
@given(field=st.sampled_from(["h", "R1", "R2", "g"]), value=st.one_of(non_finite, st.floats(-5.0, 0.0), not_numbers))
def test_preview_gains_refuse_bad_model_numbers(field, value):
    raises_naming(field, lambda: zmpmpc.preview_gains(**{field: value}))


def test_preview_gains_refuse_a_sampling_time_that_flips_CB():
    msg = raises_naming("T", lambda: zmpmpc.preview_gains(T=0.09, h=0.01))
    assert "C B < 0" in msg


@FAST
@given(field=st.sampled_from(["T", "h", "g"]), value=st.one_of(non_finite, st.floats(-5.0, 0.0), not_numbers))
def test_cart_table_refuses_bad_numbers(field, value):
    kw = dict(T=0.01, h=0.8, g=9.81) | {field: value}
    raises_naming(field, lambda: CartTable(**kw))


@FAST
@given(q_shape=st.sampled_from([(2,), (4,), (2, 3), (3, 2, 1)]))
def test_cart_table_checks_state_shapes(q_shape):
    cart = GAINS.cart
    raises_naming("q", lambda: cart.step(np.zeros(q_shape), 0.0))


# -- sensitivities -------------------------------------------------------------------------------
@FAST
@given(m=st.one_of(st.integers(-50, 0), st.integers(GAINS.N + 1, 10**6), non_finite, not_numbers))
def test_sensitivities_refuse_bad_m(m):
    for call in (lambda: alpha(GAINS, m), lambda: beta(GAINS, m, 0), lambda: footstep_change(GAINS, m, 0.01),
                 lambda: extension_for(GAINS, m, 0.1), lambda: alpha_fd(GAINS, m)):
        raises_naming("m", call)


@FAST
@given(T_dl=st.one_of(non_finite, st.floats(-1.0, -1e-6), st.sampled_from([0.01, 0.05, 0.15, 0.123]), not_numbers))
def test_sensitivities_refuse_bad_T_dl(T_dl):
    for call in (lambda: alpha(GAINS, 30, T_dl), lambda: beta(GAINS, 30, 5, T_dl),
                 lambda: footstep_change(GAINS, 30, 0.01, T_dl), lambda: extension_for(GAINS, 30, 0.1, T_dl)):
        raises_naming("T_dl", call)


@FAST
@given(shape=st.sampled_from([(1,), (3,), (2, 1), (1, 2), (2, 2)]))
def test_footstep_change_refuses_shapes_other_than_scalar_or_xy(shape):
    msg = raises_naming("dp_desired", lambda: footstep_change(GAINS, 30, np.full(shape, 0.01)))
    assert str(shape) in msg


@FAST
@given(dp=st.one_of(st.floats(-0.1, 0.1), st.tuples(st.floats(-0.1, 0.1), st.floats(-0.1, 0.1))),
       m=st.integers(1, GAINS.N), with_dl=st.booleans())
def test_footstep_change_inverts_alpha(dp, m, with_dl):
    T_dl = PLAN.T_dl if with_dl else 0.0
    dx = footstep_change(GAINS, m, np.asarray(dp), T_dl=T_dl)
    np.testing.assert_allclose(alpha(GAINS, m, T_dl) * np.asarray(dx), dp, rtol=1e-12, atol=1e-15)


@FAST
@given(nu=st.one_of(st.integers(-10, -1), st.integers(GAINS.N - 30 + 1, 10**4), non_finite,
                    st.floats(0.1, 9.9).filter(lambda x: x % 1)))
def test_beta_refuses_bad_extensions(nu):
    raises_naming("nu", lambda: beta(GAINS, 30, nu))
    if isinstance(nu, int) and nu >= 0:
        raises_naming("nu", lambda: beta_fd(GAINS, 30, nu))


def test_sensitivities_refuse_something_else_as_gains():
    raises_naming("gains", lambda: alpha({"N": 160}, 30))


@FAST
@given(value=st.one_of(non_finite, not_numbers.filter(lambda v: not isinstance(v, (list, bool)))))
def test_inverse_targets_must_be_finite_numbers(value):
    raises_naming("beta_desired", lambda: extension_for(GAINS, 30, value))
    raises_naming("dp_desired", lambda: footstep_change(GAINS, 30, value))


# -- the generator -------------------------------------------------------------------------------
def _p_ref(n=2):
    return PLAN.sample(2.0, n + GAINS.N, GAINS.T)


def test_generate_refuses_a_bare_array_as_state():
    raises_naming("state", lambda: GEN.generate(np.zeros((3, 2)), _p_ref(), 2))


@FAST
@given(row=st.integers(0, 2), col=st.integers(0, 1), bad=non_finite, where=st.sampled_from(["q", "u_prev"]))
def test_generate_rechecks_a_state_mutated_to_non_finite(row, col, bad, where):
    state = CoMState.at_rest((0.25, -0.105))
    if where == "q":
        state.q[row, col] = bad
    else:
        state.u_prev[col] = bad
    raises_naming("state", lambda: GEN.generate(state, _p_ref(), 2))


def test_generate_rechecks_a_state_reshaped_after_construction():
    state = CoMState.at_rest((0.25, -0.105))
    state.q = np.zeros(2)
    raises_naming("state.q", lambda: GEN.generate(state, _p_ref(), 2))


@FAST
@given(rows=st.integers(0, GAINS.N + 1), cols=st.sampled_from([1, 3]))
def test_generate_checks_the_reference_shape(rows, cols):
    raises_naming("p_ref", lambda: GEN.generate(CoMState.at_rest((0, 0)), np.zeros((rows, cols)), 2))


@FAST
@given(i=st.integers(0, GAINS.N + 1), bad=non_finite)
def test_generate_refuses_non_finite_references(i, bad):
    p = _p_ref().copy()
    p[i, 0] = bad
    raises_naming("p_ref", lambda: GEN.generate(CoMState.at_rest((0.25, -0.105)), p, 2))


@FAST
@given(i=st.one_of(st.integers(-5, 0), st.integers(3, 100)))
def test_trajectory_state_index_is_checked(i):
    traj = GEN.generate(CoMState.at_rest((0.25, -0.105)), _p_ref(), 2)
    raises_naming("i", lambda: traj.state(i), value=str(i))


@FAST
@given(p=st.one_of(st.tuples(non_finite, st.floats(-1, 1)), st.just((1.0, 2.0, 3.0)), st.just("ab")))
def test_com_state_at_rest_checks_its_point(p):
    raises_naming("p_xy", lambda: CoMState.at_rest(p))


# -- landing areas, pushes ---------------------------------------------------------------------
@FAST
@given(field=st.sampled_from(["x_min", "x_max", "lateral_min", "lateral_max"]),
       value=st.one_of(non_finite, not_numbers))
def test_landing_area_fields_are_checked(field, value):
    raises_naming(f"LandingArea.{field}", lambda: LandingArea(**{field: value}))


@FAST
@given(point=st.one_of(st.tuples(non_finite, st.floats(-1, 1)), st.just((0.0, 0.0, 0.0))),
       side=st.sampled_from(["left", "right"]))
def test_landing_area_points_are_checked(point, side):
    raises_naming("point_xy", lambda: LandingArea().clip(np.zeros(3), point, side))


def test_landing_area_side_is_checked():
    raises_naming("swing_side", lambda: LandingArea().contains(np.zeros(3), np.zeros(2), "up"), value="'up'")


@FAST
@given(field=st.sampled_from(["forward", "back", "outward", "inward"]), value=non_finite)
def test_step_offset_box_fields_are_checked(field, value):
    raises_naming(f"StepOffsetBox.{field}", lambda: StepOffsetBox(**{field: value}))


@FAST
@given(step=st.integers(PLAN.n_steps, 500))
def test_push_spec_names_step(step):
    msg = raises_naming("step", lambda: PushSpec(step=step).force(PLAN), value=str(step))
    assert not re.search(r"(^|\W)n must", msg)


@FAST
@given(step=st.integers(-100, -1))
def test_push_spec_refuses_negative_steps(step):
    raises_naming("step", lambda: PushSpec(step=step), value=str(step))


@FAST
@given(phase=st.one_of(non_finite, st.floats(1.0, 10.0), st.floats(-10.0, -1e-9),
                      not_numbers.filter(lambda v: v is not True)))
def test_push_spec_phase_is_checked(phase):
    raises_naming("phase", lambda: PushSpec(phase=phase))


# -- gait builders -------------------------------------------------------------------------------
@FAST
@given(n=st.one_of(st.integers(-5, 0), non_finite, not_numbers.filter(lambda v: v is not None)))  # None: the default
def test_gait_builders_check_the_walking_step_count(n):
    for build in (zmpmpc.walk_forward, zmpmpc.step_in_place, zmpmpc.walk_turning):
        raises_naming("n_walking_steps", lambda: build(n))


@FAST
@given(n=st.integers(1, 12))
def test_walking_steps_count_is_documented(n):
    assert zmpmpc.walk_forward(n_walking_steps=n).n_steps == n + 3
    with pytest.warns(DeprecationWarning, match="n_walking_steps"):
        assert zmpmpc.walk_forward(n_steps=n).n_steps == n + 3


def test_generator_refuses_something_else_as_gains():
    raises_naming("gains", lambda: PreviewGenerator({"N": 160}))
