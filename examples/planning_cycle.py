"""One 20 ms generation cycle and an online footstep edit, the README's library example.

The CoM state at t_s comes from walking the pattern from rest up to t_s (on a robot it is the
estimated actual state), so the generated ZMP starts where the stance foot is. alpha, beta and
Eq. (26) use the plan's T_dl (Eqs. 18/24), so the predicted change of p_gen(k_s+1) is what
regenerating the edited plan gives. Run: ``python examples/planning_cycle.py``.
"""

import numpy as np
import zmpmpc

gains = zmpmpc.preview_gains(T=0.01, h=0.8, R1=1e6, R2=1.0, N=160)   # cached
plan = zmpmpc.walk_forward(n_walking_steps=6, step_length=0.25,
                           timing=zmpmpc.GaitTiming(step_duration=0.8, T_dl=0.1))
gen = zmpmpc.PreviewGenerator(gains)

# walk the pattern from rest between the feet up to t_s (on the robot: the estimated state)
t_s = 2.0
k_s = round(t_s / gains.T)
p_ref = plan.sample(0.0, k_s + gains.N, gains.T)
state = gen.generate(zmpmpc.CoMState.at_rest(p_ref[0]), p_ref, k_s).state(k_s)

# every 20 ms: start from that state, generate two 10 ms samples
p_ref = plan.sample(t_s, 2 + gains.N, gains.T)      # designed reference ZMP, (N + 2, 2)
traj = gen.generate(state, p_ref, 2)                # CoM states and generated ZMP
p_gen_next = traj.p_gen[1]                          # p_gen(k_s + 1), Eq. (9)
n = plan.step_index(t_s)                            # the current step ...
stance = plan.stance_pose(n)                        # ... whose sole holds p_gen_next

# how much would p_gen(k_s+1) move if the step ending in m T changed? (with the plan's T_dl)
# Say p_gen(k_s+1) should come 1 cm back (a forward push took it past the toe): step further.
m = round((plan.step_start_times()[n + 1] - t_s) / gains.T)
a = zmpmpc.alpha(gains, m, T_dl=plan.T_dl)          # d p_gen(k_s+1) / d x_f^{n+1}, Eq. (18)  (< 0)
b = zmpmpc.beta(gains, m, nu=10, T_dl=plan.T_dl)    # d p_gen(k_s+1) / Delta x_f^{n+1}, +0.1 s (> 0)
dx = zmpmpc.footstep_change(gains, m, np.array([-0.01, 0.0]), T_dl=plan.T_dl)  # Eq. (26)
plan.move_step(n + 1, dx)                           # online edit, nothing rebuilt
moved = gen.generate(state, plan.sample(t_s, 2 + gains.N, gains.T), 2).p_gen[1] - p_gen_next
print(f"t_s = {t_s:.2f} s, step {n}, stance foot at ({stance[0]:.3f}, {stance[1]:.3f}) m, "
      f"p_gen(k_s+1) = ({p_gen_next[0]:.4f}, {p_gen_next[1]:.4f}) m")
print(f"m = {m}: alpha = {a:.4f}, beta(nu=10) = {b:.4f}; next footstep moved by {dx[0]:+.4f} m, "
      f"p_gen(k_s+1) moved by ({moved[0]:+.6f}, {moved[1]:+.6f}) m (asked -0.01)")
