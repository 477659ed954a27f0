"""QPSettings: the QP adjuster's options in one object; the keywords set its fields; the optional protocol
methods (``Formulation.prepare / solve / build_and_solve``, ``PreparingAdjuster.prepare``) declared with defaults."""

import dataclasses

import numpy as np
import pytest

from zmpmpc.adjusters import PreparingAdjuster, get_adjuster
from zmpmpc.adjusters.qp import QPAdjuster, QPSettings
from zmpmpc.formulations.base import Formulation, overrides
from zmpmpc.formulations.f5_adjustment import F5Formulation, F5Weights
from zmpmpc.formulations.f6_two_steps import F6Formulation
from zmpmpc.qp import solve_problem

from test_qp_adjuster import _ctx


def test_keywords_set_the_fields_and_the_rest_are_solver_settings():
    a = QPAdjuster("f4", horizon=60.0, n_blocks=8, time_budget_s=1, window=[0, 0.5], solver="osqp", max_iter=7)
    assert a.config == QPSettings(formulation="f4", horizon=60, n_blocks=8, time_budget_s=1.0, window=(0.0, 0.5),
                                  solver="osqp", solver_settings={"max_iter": 7})
    assert type(a.config.horizon) is int and a.horizon == 60 and a.window == (0.0, 0.5)
    assert a.solver_settings == {"max_iter": 7} and a.solver == "osqp"
    # keywords override the fields of a given settings object, which is not changed
    base = QPSettings(formulation="f3", stride=3, solver_settings={"eps_abs": 1e-6})
    b = QPAdjuster(settings=base, stride=4, max_iter=9)
    assert b.config.stride == 4 and b.config.formulation == "f3" and base.stride == 3
    assert b.solver_settings == {"eps_abs": 1e-6, "max_iter": 9}
    assert QPAdjuster(settings=base).config is base


@pytest.mark.parametrize("field, value, match", [
    ("formulation", "f9", "formulation must be one of"),
    ("time_budget_s", 0.0, "time_budget_s must be > 0"),
    ("timing", "exact", "timing must be one of"),
    ("window", (0.5, 0.2), "window must be"),
])
def test_bad_settings_name_the_field(field, value, match):
    with pytest.raises(ValueError, match=match):
        QPSettings(**{field: value})
    with pytest.raises(ValueError, match=match):
        QPAdjuster(**{field: value})
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(QPSettings(), field, value)


@pytest.mark.parametrize("form", ["f5", "f3", "f4"])
def test_settings_object_and_keywords_decide_the_same(form):
    ctx = _ctx(shift=(0.0, 0.0), push=(0.35, 0.0))
    kw = dict(formulation=form, horizon=60, n_blocks=8, time_budget_s=np.inf, deadband=False, solver="quadprog")
    a = QPAdjuster(**kw).adjust(ctx)
    b = QPAdjuster(settings=QPSettings(**kw)).adjust(ctx)
    c = get_adjuster("qp", **kw).adjust(ctx)
    for other in (b, c):
        assert other.extension_samples == a.extension_samples and other.strategy == a.strategy
        np.testing.assert_array_equal(other.delta_next_step, a.delta_next_step)
    assert a.is_change  # a 0.35 m/s push at mid single support is answered by a change


def test_the_optional_methods_have_defaults():
    """f5 and f6 inherit the defaults (no preparation for f6, no fused path, solve = solve_problem); f3/f4 and
    f5 override what they have; only adjusters with ``prepare`` are PreparingAdjusters."""
    la = QPAdjuster().settings.landing_area
    f5, f6 = F5Formulation(F5Weights(w_area=100.0), la), F6Formulation(landing_area=la)
    assert isinstance(f5, Formulation) and isinstance(f6, Formulation)
    assert overrides(f5, "prepare") and not overrides(f6, "prepare") and not overrides(f5, "solve")
    assert overrides(QPAdjuster("f4").formulation_impl, "build_and_solve")
    ctx = _ctx(shift=(0.09, 0.0))
    assert f5.build_and_solve(ctx, "quadprog") is None
    posed = f5.build(ctx)
    np.testing.assert_array_equal(f5.solve(posed, "quadprog").x, solve_problem(posed.problem, "quadprog").x)
    assert f6.prepare(None, None, None, [(0.0, 0)]) == 0
    assert isinstance(QPAdjuster(), PreparingAdjuster)
    assert not isinstance(get_adjuster("all"), PreparingAdjuster) and not isinstance(get_adjuster("shift"),
                                                                                     PreparingAdjuster)
