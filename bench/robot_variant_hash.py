"""Hash the robot logs of 14 WalkConfig variants that bench/robot_hash.py's default walks do not run
(``python bench/robot_variant_hash.py OUT.json``): the swing-feedback errors and axes, the 'plan' landing
height, the 'commanded' and 'truth' estimators, no stabiliser / no sole corrections / no CoM admittance,
tracking_reference 'all', sag compensation, the compliant foot bush, the world estimate frame; 2-step
forward_0.2 walks with `all` (sideways for 'motion' and both axes). The digest is robot_hash.digest.
Run it with PYTHONPATH at each tree and compare the two files (the bit-identity check of a refactor
of the 1 ms layer)."""

import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from robot_hash import digest  # noqa: E402

from zmpmpc.plants.hrp2.adapter import WalkConfig, walk  # noqa: E402
from zmpmpc.studies.gaits import gait  # noqa: E402

VARIANTS = {"motion": dict(swing_feedback_error="motion"), "feedforward": dict(swing_feedback_error="feedforward"),
            "commanded_leg": dict(swing_feedback_error="commanded_leg"), "both_axes": dict(swing_feedback_axes="both"),
            "plan_land": dict(swing_landing_height="plan"),
            "commanded": dict(estimator="commanded", estimator_gain=0.5), "truth": dict(estimator="truth"),
            "no_stab": dict(stabilizer=None), "no_feet": dict(stabilizer_feet=False),
            "track_all": dict(tracking_reference="all"), "sag": dict(sag_compensation=True),
            "compliant": dict(foot="compliant"), "no_adm": dict(zmp_feedback=0.0),
            "world": dict(estimate_frame="world")}


def main() -> None:
    out = {}
    for name, kw in VARIANTS.items():
        g = gait("sideways" if name in ("both_axes", "motion") else "forward_0.2", 2)
        try:
            out[name] = digest(walk(g, "all", config=WalkConfig.of(**kw)))
        except Exception as exc:  # noqa: BLE001 - a crash is a result to compare too
            out[name] = f"{type(exc).__name__}: {exc}"
        print(name, out[name], flush=True)
    with open(sys.argv[1], "w", encoding="utf-8") as f:
        json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
