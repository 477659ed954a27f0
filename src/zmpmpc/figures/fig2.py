"""Fig. 2: the preview gain G_p(j) for h = 0.8 m, T = 0.01 s, R1/R2 = 1e6, N = 160 (Eq. 8)."""

from __future__ import annotations

import pathlib

import numpy as np

from zmpmpc._style import pyplot, save
from zmpmpc.preview import preview_gains


def make(out_dir: pathlib.Path) -> dict:
    g = preview_gains(T=0.01, h=0.8, R1=1e6, R2=1.0, N=160)
    long = preview_gains(T=0.01, h=0.8, R1=1e6, R2=1.0, N=320)
    j = np.arange(1, g.N + 1)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 3.2))
    ax.plot(j * g.T, -g.Gp, label="$-G_p(j)$, N = 160")
    ax.plot(np.arange(1, 321) * g.T, -long.Gp, "--", lw=0.8, label="$-G_p(j)$, N = 320")
    ax.set_xlabel("preview time jT [s]")
    ax.set_ylabel("$-G_p(j)$")
    ax.set_title("Fig. 2: preview gain (h = 0.8 m, $R_1/R_2 = 10^6$)")
    ax.legend()
    save(fig, out_dir / "fig2.png")
    peak = int(np.argmin(g.Gp))
    return {
        "T": g.T, "h": g.h, "R1": g.R1, "R2": g.R2, "N": g.N,
        "Gx": g.Gx.tolist(),
        "Gp_1": float(g.Gp[0]),
        "Gp_peak": float(g.Gp[peak]),
        "Gp_peak_j": peak + 1,
        "Gp_N": float(g.Gp[-1]),
        "Gp_N_over_peak": float(g.Gp[-1] / g.Gp[peak]),
        "Gp_sign_convention": "Eq. (8) as written: du = -Gx q* - sum Gp dp_ref; Gp < 0, the paper plots -Gp",
        # G_p(j) does not depend on N (infinite-horizon DARE); N only truncates the preview sum:
        "preview_weight_beyond_N_fraction": float(np.abs(long.Gp[g.N :]).sum() / np.abs(long.Gp).sum()),
        "closed_loop_spectral_radius": float(np.max(np.abs(np.linalg.eigvals(g.Ac)))),
    }
