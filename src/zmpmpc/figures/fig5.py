"""Fig. 5: alpha(m), the effect of the next stepping position on p_gen(k_s+1), for several T_dl
(Eq. 18, with Eq. 18' of zmpmpc.sensitivity inside the dual-support ramp; T_dl = 0 is Eq. 19), with
finite differences through the preview law as dots."""

from __future__ import annotations

import pathlib

import numpy as np

from zmpmpc._style import pyplot, save
from zmpmpc.finite_differences import alpha_fd
from zmpmpc.preview import preview_gains
from zmpmpc.sensitivity import alpha

T_DLS = (0.0, 0.1, 0.2, 0.3)
#: mT range of the Sec. VI adjustment window (0 to 80 % of single support) for 0.8 s steps, T_dl = 0.1 s
WINDOW_MT = (0.19, 0.75)


def make(out_dir: pathlib.Path) -> dict:
    g = preview_gains()
    ms = np.arange(1, g.N + 1)
    a19 = np.array([alpha(g, int(m)) for m in ms])
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 3.4))
    numbers: dict = {"alpha19_peak": float(a19.min()), "alpha19_peak_mT_s": float(ms[np.argmin(a19)] * g.T)}
    for T_dl in T_DLS:
        a = np.array([alpha(g, int(m), T_dl) for m in ms])
        ax.plot(ms * g.T, a, label=f"$T_{{dl}}$ = {T_dl:.1f} s")
        n_half = int(round(T_dl / g.T / 2))
        # every m of the dual-support ramp (m <= n_dl/2, Eq. 18') and 16 more across the preview
        valid = ms[ms <= g.N - n_half]
        probe = np.union1d(ms[ms <= n_half], valid[:: max(1, len(valid) // 16)])
        fd = np.array([alpha_fd(g, int(m), T_dl) for m in probe])
        ax.plot(probe * g.T, fd, "k.", ms=3)
        key = f"T_dl_{T_dl:.1f}"
        numbers[f"max_abs_alpha18_minus_fd_{key}"] = float(np.max(np.abs(fd - a[probe - 1])))
        numbers[f"max_abs_alpha18_minus_alpha19_{key}"] = float(np.max(np.abs(a - a19)))
        numbers[f"max_rel_alpha18_minus_alpha19_{key}"] = float(np.max(np.abs(a - a19)) / np.max(np.abs(a19)))
        # inside the adjustment window of Sec. VI (0.8 s steps: mT from 0.19 s to 0.75 s)
        win = (ms * g.T >= WINDOW_MT[0]) & (ms * g.T <= WINDOW_MT[1])
        numbers[f"max_rel_alpha18_minus_alpha19_window_{key}"] = float(
            np.max(np.abs(a[win] - a19[win]) / np.abs(a19[win]))
        )
    ax.plot([], [], "k.", label="finite differences")
    ax.set_xlabel("time to the end of the current step, mT [s]")
    ax.set_ylabel(r"$\alpha(m) = \delta p_{gen}(k_s+1)/\delta x_f^{n+1}$")
    ax.set_title("Fig. 5: effect of the stepping position change")
    ax.legend(fontsize=7)
    save(fig, out_dir / "fig5.png")
    return numbers
