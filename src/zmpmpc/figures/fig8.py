"""Fig. 8: the torso (CoM) position suddenly shifted forward by 0.05 m in the middle of a step while
walking forward at 0.25 m/step; designed vs generated reference ZMP (Sec. V-C).

The online loop of :mod:`zmpmpc.plants.lipm.adapter` runs on the LIPM plant with no adjuster (strategy a
only, the preview control from the actual state). Reported: the largest divergence of the generated
from the designed reference ZMP (paper: 0.075 m), the step timing used, the divergence for other
step durations and for the other acceleration estimate, and the open-loop prediction of the preview
law (the generated ZMP's response to a 0.05 m initial-state error, from the generator alone).

The paper shifts the *torso*, not the CoM. With the feet on the ground only part of the mass moves
with the torso: whole-body IK of the HRP-2-class model (PlaCo) gives the CoM shift of a 0.05 m torso
shift, and the run is repeated with it (``torso_shift`` in the numbers).
"""

from __future__ import annotations

import pathlib

import numpy as np

from zmpmpc._style import pyplot, save

SHIFT = 0.05
PAPER_DIVERGENCE = 0.075


def shift_time(plan, step: int = 3) -> float:
    """The middle of step ``step`` (t_n + T_n / 2, also the middle of its single support)."""
    ts = plan.step_start_times()
    return float(ts[step] + 0.5 * plan.durations[step])


def divergence_run(step_duration: float = 0.8, acceleration_estimate: str = "zmp", shift: float = SHIFT):
    """(RunResult, shift time, max |p_gen_x - p_des_x| after the shift)."""
    from zmpmpc.plants.lipm.adapter import LoopConfig, run
    from zmpmpc.plants.lipm.plant import CoMShift
    from zmpmpc.studies.scenarios import forward_walk

    plan = forward_walk(n_walking_steps=6, step_duration=step_duration)
    t_s = shift_time(plan)
    res = run(plan, "none", disturbances=[CoMShift(t_s, (shift, 0.0))],
              loop=LoopConfig.of(acceleration_estimate=acceleration_estimate))
    after = res.t >= t_s - 1e-9
    div = np.abs(res.zmp_generated[after, 0] - res.zmp_designed[after, 0])
    return res, t_s, float(div.max()), float(res.t[after][np.argmax(div)] - t_s)


def open_loop_prediction(shift: float = SHIFT, acceleration_estimate: str = "zmp") -> float:
    """max |delta p_gen| of the preview law (Eq. 8) started from a state offset by ``shift`` (CoM
    position; with the 'zmp' estimate the acceleration offset shift g/h that keeps C q = measured ZMP),
    constant designed reference: the divergence the loop should show, independent of the gait."""
    from zmpmpc.generator import CoMState, PreviewGenerator
    from zmpmpc.preview import preview_gains

    g = preview_gains()
    gen = PreviewGenerator(g)
    q = np.zeros((3, 2))
    q[0, 0] = shift
    if acceleration_estimate == "zmp":
        q[2, 0] = shift * g.g / g.h
    tr = gen.generate(CoMState(q=q, u_prev=np.zeros(2)), np.zeros((150 + g.N, 2)), 150)
    return float(np.abs(tr.p_gen[:, 0]).max())


def torso_to_com_shift(shift: float = SHIFT) -> float | None:
    """The CoM shift [m] of the HRP-2-class model when its torso moves ``shift`` forward with the feet
    fixed (whole-body IK in PlaCo, :mod:`zmpmpc.plants.hrp2.torso_shift`); None without PlaCo installed."""
    try:
        from zmpmpc.plants.hrp2.torso_shift import com_shift_for_torso_shift

        return float(com_shift_for_torso_shift(np.array([shift, 0.0, 0.0]))[0])
    except ImportError:
        return None


def make(out_dir: pathlib.Path) -> dict:
    res, t_s, div, t_div = divergence_run()
    com_shift = torso_to_com_shift()
    torso = None
    if com_shift is not None:
        torso = {
            "com_shift_m": com_shift,
            "max_divergence_m": divergence_run(shift=com_shift)[2],
            "max_divergence_generated_acceleration_m": divergence_run(
                acceleration_estimate="generated", shift=com_shift)[2],
        }
        res_torso = divergence_run(shift=com_shift)[0]
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(6.4, 5.0), sharex=True)
    ax = axes[0]
    ax.plot(res.t, res.zmp_designed[:, 0], color="tab:green", label="designed reference ZMP")
    ax.plot(res.t, res.zmp_generated[:, 0], color="tab:red", label="generated reference ZMP")
    ax.plot(res.t, res.com[:, 0], color="tab:purple", lw=0.8, label="CoM (plant)")
    ax.axvline(t_s, color="tab:purple", ls=":", lw=1)
    ax.set_ylabel("x [m]")
    ax.set_title(f"Fig. 8: CoM shifted by {SHIFT} m at t = {t_s:.2f} s (0.25 m/step, 0.8 s steps)")
    ax.legend(fontsize=7, loc="upper left")
    ax = axes[1]
    ax.plot(res.t, res.zmp_generated[:, 0] - res.zmp_designed[:, 0], color="tab:red", label="CoM shifted 0.05 m")
    if torso is not None:
        ax.plot(res_torso.t, res_torso.zmp_generated[:, 0] - res_torso.zmp_designed[:, 0], color="tab:orange",
                label=f"torso shifted 0.05 m (CoM {torso['com_shift_m']:.3f} m, PlaCo IK)")
    ax.axhline(PAPER_DIVERGENCE, color="k", ls="--", lw=0.8, label=f"paper: {PAPER_DIVERGENCE} m")
    ax.axvline(t_s, color="tab:purple", ls=":", lw=1)
    ax.set_ylabel("generated - designed [m]")
    ax.set_xlabel("t [s]")
    ax.set_xlim(t_s - 1.0, t_s + 2.0)
    axes[0].set_xlim(t_s - 1.6, t_s + 2.4)
    ax.legend(fontsize=7)
    png = save(fig, pathlib.Path(out_dir) / "fig8.png")
    sweep = {f"{T:.1f}": divergence_run(step_duration=T)[2] for T in (0.6, 0.7, 1.0)}
    sweep["0.8"] = div
    alt = divergence_run(acceleration_estimate="generated")[2]
    return {
        "png": png,
        "max_divergence_m": div,
        "max_divergence_time_after_shift_s": t_div,
        "paper_max_divergence_m": PAPER_DIVERGENCE,
        "shift_m": SHIFT,
        "shift_time_s": t_s,
        "step_duration_s": 0.8,
        "T_dl_s": 0.1,
        "step_length_m": 0.25,
        "status": res.status,
        "max_divergence_by_step_duration_m": sweep,
        "max_divergence_generated_acceleration_m": alt,
        "open_loop_prediction_m": open_loop_prediction(),
        "open_loop_prediction_generated_acceleration_m": open_loop_prediction(acceleration_estimate="generated"),
        "torso_shift": torso if torso is not None else "PlaCo not installed: torso-to-CoM mapping skipped",
        "step_timing_reason": (
            "0.8 s steps with 0.1 s dual support: the core's default, a usual HRP-2 rhythm; the "
            "divergence is a linear response of the preview law to the state error and barely "
            "depends on the timing (see max_divergence_by_step_duration_m)"
        ),
    }
