"""The two forms of the landing area (Fig. 10, right) describe the same set."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from zmpmpc.landing import LandingArea


@settings(max_examples=60, deadline=None)
@given(theta=st.floats(-np.pi, np.pi), side=st.sampled_from(["left", "right"]), seed=st.integers(0, 1000))
def test_offset_box_is_the_landing_area_seen_from_the_planned_step(theta, side, seed):
    rng = np.random.default_rng(seed)
    area = LandingArea()
    stance = np.array([*rng.uniform(-1, 1, 2), theta])
    planned = area.clip(stance, stance[:2] + rng.uniform(-0.5, 0.5, 2), side)  # a feasible plan
    G, h = area.offset_box(stance, planned, side).rows(theta, side)
    for d in rng.uniform(-0.4, 0.4, size=(50, 2)):
        in_box = bool(np.all(G @ d <= h + 1e-9))
        assert in_box == area.contains(stance, planned + d, side, tol=1e-9) or np.min(np.abs(G @ d - h)) < 1e-8


def test_clip_lands_inside_and_is_idempotent():
    area = LandingArea()
    stance = np.array([0.3, -0.1, 0.4])
    p = area.clip(stance, np.array([2.0, 2.0]), "left")
    assert area.contains(stance, p, "left")
    np.testing.assert_allclose(area.clip(stance, p, "left"), p, atol=1e-12)
