"""alpha and beta measured physically: regenerate the pattern with a perturbed plan and difference
the next generated ZMP (the ground truth that Eqs. 18-25 approximate).

Setting: forward walking along x with steps long enough that the preview window (N samples) sees
the transition of interest; the generation starts m samples before the end of step n. The problem
is linear, so the state does not matter; the CoM starts at rest.
"""

from __future__ import annotations

import numpy as np

from zmpmpc._validate import finite, integer_in, positive
from zmpmpc.footsteps import FootstepPlan, GaitTiming, walk_forward
from zmpmpc.generator import CoMState, PreviewGenerator
from zmpmpc.preview import PreviewGains

#: index of the step whose end is m samples ahead in the probe plans
PROBE_STEP = 2


def probe_plan(
    gains: PreviewGains, T_dl: float = 0.0, step_length: float = 0.25, step_duration: float | None = None
) -> FootstepPlan:
    """Forward walking plan used to probe the sensitivities. By default every step lasts longer
    than the preview (N T + T_dl), so that only the transition into step n + 1 is seen; pass
    ``step_duration`` (e.g. 0.8 s) to see the later transitions too."""
    step_length = finite("step_length", step_length)
    duration = gains.N * gains.T + 2 * T_dl + 0.1 if step_duration is None else positive("step_duration", step_duration)
    return walk_forward(n_walking_steps=8, step_length=step_length,
                        timing=GaitTiming(step_duration=duration, T_dl=T_dl, t_start=duration))


def next_generated_zmp(gains: PreviewGains, plan: FootstepPlan, t_s: float) -> np.ndarray:
    """p_gen(k_s + 1) for a generation starting at t_s from rest."""
    p_ref = plan.sample(t_s, gains.N + 1, gains.T)
    return PreviewGenerator(gains).next_zmp(CoMState.at_rest(np.zeros(2)), p_ref)


def alpha_fd(
    gains: PreviewGains, m: int, T_dl: float = 0.0, delta: float = 1e-3, shift_following: bool = True,
    step_duration: float | None = None,
) -> float:
    """d p_gen,x(k_s+1) / d x_f^{n+1} by a central difference of the next footstep's x.

    ``shift_following=True`` moves every later footstep too (the assumption of Eq. 15);
    False moves x_f^{n+1} alone, so the transition into step n + 2 changes as well.
    """
    m = integer_in("m", m, 1, gains.N)
    delta = positive("delta", delta)
    base = probe_plan(gains, T_dl, step_duration=step_duration)
    n = PROBE_STEP
    t_s = base.step_start_times()[n + 1] - m * gains.T
    out = []
    for sign in (+1.0, -1.0):
        plan = base.copy()
        plan.move_step(n + 1, np.array([sign * delta, 0.0]), shift_following=shift_following)
        out.append(next_generated_zmp(gains, plan, t_s)[0])
    return (out[0] - out[1]) / (2.0 * delta)


def beta_fd(
    gains: PreviewGains, m: int, nu: int, T_dl: float = 0.0, shift_following: bool = False,
    step_duration: float | None = None, step_length: float = 0.25,
) -> float:
    """(p_gen,x(k_s+1) with step n extended by nu T  -  without) / Delta x_f^{n+1}.

    ``shift_following=False`` keeps t_{n+2} (the assumption of Eq. 21); True delays every later
    step, which is what extending a step on a robot does.
    """
    m = integer_in("m", m, 1, gains.N)
    nu = integer_in("nu", nu, 0, gains.N - m)
    base = probe_plan(gains, T_dl, step_length=step_length, step_duration=step_duration)
    n = PROBE_STEP
    t_s = base.step_start_times()[n + 1] - m * gains.T
    p0 = next_generated_zmp(gains, base, t_s)[0]
    plan = base.copy()
    plan.extend_step(n, nu * gains.T, shift_following=shift_following)
    p1 = next_generated_zmp(gains, plan, t_s)[0]
    dx = base.footsteps[n + 1, 0] - base.footsteps[n, 0]
    return (p1 - p0) / dx
