"""alpha and beta (Sec. V) against finite differences through the preview law, including the
samples inside the dual-support ramp (m < T_dl / (2T)) where the reference is already moving.

Prints one line per m and, last, a JSON line with the largest differences. Run:
``python examples/sensitivities.py``.
"""

import json

import zmpmpc
from zmpmpc.finite_differences import alpha_fd, beta_fd

gains = zmpmpc.preview_gains()
T_dl = 0.1                      # n_dl = 10 samples: the ramp covers m = 1..4 (m < 5)
nu = 10                         # extension of 0.1 s for beta

worst = {"alpha": 0.0, "beta": 0.0}
print(" m   mT [s]   alpha(m, T_dl)   finite diff.   alpha Eq. (19)   beta(m, 10, T_dl)   finite diff.")
for m in (1, 2, 4, 5, 10, 30, 60, 120):
    a, a_fd = zmpmpc.alpha(gains, m, T_dl), alpha_fd(gains, m, T_dl)
    b, b_fd = zmpmpc.beta(gains, m, nu, T_dl), beta_fd(gains, m, nu, T_dl)
    worst["alpha"] = max(worst["alpha"], abs(a - a_fd))
    worst["beta"] = max(worst["beta"], abs(b - b_fd))
    print(f"{m:3d}   {m * gains.T:5.2f}   {a:14.6f}   {a_fd:12.6f}   {zmpmpc.alpha(gains, m):14.6f}   "
          f"{b:17.6f}   {b_fd:12.6f}")
print(json.dumps({"T_dl": T_dl, "nu": nu, "max_abs_alpha_minus_fd": worst["alpha"],
                  "max_abs_beta_minus_fd": worst["beta"], "alpha_m1": zmpmpc.alpha(gains, 1, T_dl)}))
