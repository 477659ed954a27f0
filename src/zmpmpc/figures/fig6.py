"""Fig. 6: beta(m, nu), the effect of extending the current step by nu T on p_gen(k_s+1), for
several m (Eq. 25), with finite differences through the preview law as dots."""

from __future__ import annotations

import pathlib

import numpy as np

from zmpmpc._style import pyplot, save
from zmpmpc.finite_differences import beta_fd
from zmpmpc.preview import preview_gains
from zmpmpc.sensitivity import beta

M_TIMES = (0.1, 0.2, 0.3, 0.4, 0.5)


def make(out_dir: pathlib.Path) -> dict:
    g = preview_gains()
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 3.4))
    numbers: dict = {}
    worst = 0.0
    for mT in M_TIMES:
        m = int(round(mT / g.T))
        nus = np.arange(0, g.N - m + 1)
        b = beta(g, m, nus)
        ax.plot(nus * g.T, b, label=f"mT = {mT:.1f} s")
        probe = nus[::10]
        fd = np.array([beta_fd(g, m, int(nu)) for nu in probe])
        ax.plot(probe * g.T, fd, "k.", ms=3)
        worst = max(worst, float(np.max(np.abs(fd - b[probe]))))
        numbers[f"beta_max_mT_{mT:.1f}"] = float(b.max())
        numbers[f"beta_nu_0.1s_mT_{mT:.1f}"] = float(b[10])
    numbers["max_abs_beta25_minus_fd"] = worst
    ax.plot([], [], "k.", label="finite differences")
    ax.set_xlabel(r"extension of the current step $\nu T$ [s]")
    ax.set_ylabel(r"$\beta(m,\nu) = \delta p_{gen}(k_s+1)/\Delta x_f^{n+1}$")
    ax.set_title("Fig. 6: effect of the current step duration change")
    ax.legend(fontsize=7)
    save(fig, out_dir / "fig6.png")
    return numbers
