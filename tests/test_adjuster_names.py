"""One name per configuration, aliases documented once, a typed Strategy per cycle."""

import json

import numpy as np
import pytest

from zmpmpc.adjusters import ADJUSTER_NAMES, ALIASES, Adjustment, NoAdjustment, Strategy, canonical_name, get_adjuster


def test_aliases_resolve_to_canonical_names_and_are_not_listed_twice():
    assert set(ALIASES) == {"none", "analytic"}
    assert not set(ALIASES) & set(ADJUSTER_NAMES)
    for alias, name in ALIASES.items():
        assert canonical_name(alias) == name and name in ADJUSTER_NAMES
        assert get_adjuster(alias).name == name  # the adjuster carries the canonical name
    assert canonical_name("qp") == "qp"


def test_every_analytic_name_is_the_adjusters_own_name():
    for name in ("all", "shift+duration", "shift+position"):
        assert get_adjuster(name).name == name
    assert isinstance(get_adjuster("shift"), NoAdjustment) and NoAdjustment.name == "shift"


def test_unknown_name_lists_names_and_aliases():
    with pytest.raises(ValueError, match=r"unknown adjuster 'magic'.*shift.*none"):
        get_adjuster("magic")


def test_strategy_is_a_string_enum_that_logs_as_its_value():
    a = Adjustment(strategy="position")
    assert a.strategy is Strategy.POSITION and a.strategy == "position"
    assert str(a.strategy) == "position" and f"{a.strategy:>9}" == " position"
    assert json.dumps({a.strategy: 1}) == '{"position": 1}'
    assert Adjustment().strategy is Strategy.SHIFT  # no decision = keep the plan, strategy (a)


def test_a_bad_strategy_is_refused_with_the_allowed_values():
    with pytest.raises(ValueError, match=r"Adjustment.strategy must be one of 'shift', .*'fault', got 'qp-fallback"):
        Adjustment(strategy="qp-fallback:shift")


def test_no_adjustment_answers_strategy_a():
    from zmpmpc.adjusters.base import AdjustmentContext

    ctx = AdjustmentContext(t=0.0, state=None, plan=None, gains=None, generator=None, step=0, m=1,
                            single_support_phase=0.5, p_gen_next=np.array([0.1, 0.0]), sole=None)
    adj = NoAdjustment().adjust(ctx)
    assert adj.strategy is Strategy.SHIFT and not adj.is_change


def test_the_controller_logs_a_strategy_and_refuses_an_unknown_one():
    from zmpmpc.control.controller import check_adjustment

    a = Adjustment()
    a.strategy = "duration"  # assigned after construction: the check converts it
    assert check_adjustment(a, 160) is None and a.strategy is Strategy.DURATION
    a.strategy = "qp-fallback:shift"
    assert "is not a Strategy" in check_adjustment(a, 160)
