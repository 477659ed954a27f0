"""The 0.1 module paths still import (for one release), give the same objects, and warn."""

from __future__ import annotations

import importlib
import re
import sys
from pathlib import Path

import pytest

import zmpmpc
from zmpmpc._moved import MOVED


@pytest.mark.parametrize("old", sorted(MOVED))
def test_an_old_module_name_is_the_new_module_and_warns(old):
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=re.escape(MOVED[old])):
        mod = importlib.import_module(old)
    assert mod is importlib.import_module(MOVED[old])
    assert mod.__spec__.name == MOVED[old]  # the alias did not rename the real module


def test_old_class_names_are_the_same_classes():
    sys.modules.pop("zmpmpc.online.loop", None)
    with pytest.warns(DeprecationWarning):
        from zmpmpc.online.loop import LoopConfig as Old
    from zmpmpc.plants.lipm.adapter import LoopConfig

    assert Old is LoopConfig


def test_hrp2_limits_from_the_old_config_module_warns_and_equals_the_new():
    from zmpmpc.control import config
    from zmpmpc.plants.hrp2.limits import hrp2_limits

    with pytest.warns(DeprecationWarning, match="plants.hrp2.limits"):
        old = config.hrp2_limits
    assert old is hrp2_limits
    with pytest.raises(AttributeError):
        config.no_such_name  # noqa: B018


def test_run_result_saturated_warns_and_reads_the_signal():
    from zmpmpc.plants.lipm.adapter import run

    res = run(zmpmpc.walk_forward(n_walking_steps=2, step_length=0.1), "shift")
    with pytest.warns(DeprecationWarning, match="signals"):
        sat = res.saturated
    assert sat is res.signals["saturated"]


def test_the_version_is_one_number():
    """pyproject.toml takes the version from zmpmpc.__version__ (one place), and the installed metadata agrees."""
    from importlib.metadata import version

    text = (Path(__file__).resolve().parents[1] / "pyproject.toml").read_text(encoding="utf-8")
    assert re.search(r'^version\s*=\s*"', text, re.M) is None  # no second, literal version
    assert re.search(r'^dynamic = \["version"\]', text, re.M)
    assert re.search(r'^version = \{ attr = "zmpmpc.__version__" \}', text, re.M)
    assert version("zmpmpc") == zmpmpc.__version__
