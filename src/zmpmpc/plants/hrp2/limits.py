"""Step limits and constants of the MuJoCo HRP-2-class model for the controller
(:class:`zmpmpc.control.config.StepLimits` filled from :mod:`zmpmpc.plants.hrp2.model.hrp2_params`)."""

from __future__ import annotations

from zmpmpc.control.config import StepLimits
from zmpmpc.swing import SwingLimits
from zmpmpc.footsteps import Sole
from zmpmpc.landing import LandingArea


def hrp2_stance_width() -> float:
    """Lateral distance of the soles of the half-sitting HRP-2-class model [m]:
    2 (hip_y_from_waist + hip_y_offset) = 2 (0.060 + 0.035) = 0.19 (PARAMETERS.md)."""
    from zmpmpc.plants.hrp2.model.hrp2_params import default_params

    leg = default_params().leg
    return 2.0 * (leg.hip_y_from_waist + leg.hip_y_offset)


def hrp2_mass() -> float:
    """Total mass of the HRP-2-class model [kg] (58, PARAMETERS.md)."""
    from zmpmpc.plants.hrp2.model.hrp2_params import default_params

    return float(default_params().mass.total())


#: the adjustment window of the MuJoCo HRP-2 (fractions of single support), see :func:`hrp2_limits`
HRP2_ADJUST_WINDOW = (0.2, 0.8)


def hrp2_limits(swing_height: float = 0.04) -> StepLimits:
    """Step limits of the MuJoCo HRP-2-class model: its sole, a landing area whose neutral
    lateral distance is the model's stance width (:func:`hrp2_stance_width`), and the adjustment
    window :data:`HRP2_ADJUST_WINDOW` = 20-80 % of single support instead of the paper's 0-80 %:
    regenerated from the measured state, p_gen(k_s + 1) right after lift-off still carries the
    transient of the dual-support ZMP transfer (about 4 cm behind and 4 cm towards the swing foot,
    decaying within 0.1-0.15 s, the same on every undisturbed step, docs/wholebody.md); with the
    paper's window that transient alone triggered footstep changes (alpha(m) is small at lift-off,
    so Eq. 26 amplified it up to the landing-area bound)."""
    from zmpmpc.plants.hrp2.model.hrp2_params import default_params

    leg = default_params().leg
    return StepLimits(sole=Sole(leg.sole_length, leg.sole_width),
                      landing_area=LandingArea(lateral_min=round(hrp2_stance_width(), 12)),
                      swing_limits=SwingLimits(height=swing_height), adjust_window=HRP2_ADJUST_WINDOW)
