"""Fig. 7: beta(m, nu) for mT = 0.3 s and several T_dl (Eq. 24; T_dl = 0 is Eq. 25)."""

from __future__ import annotations

import pathlib

import numpy as np

from zmpmpc._style import pyplot, save
from zmpmpc.finite_differences import beta_fd
from zmpmpc.preview import preview_gains
from zmpmpc.sensitivity import beta

T_DLS = (0.0, 0.1, 0.2, 0.3)


def make(out_dir: pathlib.Path) -> dict:
    g = preview_gains()
    m = 30
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 3.4))
    nus = np.arange(0, g.N - m + 1)
    b25 = beta(g, m, nus)
    numbers: dict = {"mT_s": m * g.T}
    for T_dl in T_DLS:
        n_half = int(round(T_dl / g.T / 2))
        ok = nus[m + nus + n_half <= g.N]
        b = beta(g, m, ok, T_dl)
        ax.plot(ok * g.T, b, label=f"$T_{{dl}}$ = {T_dl:.1f} s")
        probe = ok[::10]
        fd = np.array([beta_fd(g, m, int(nu), T_dl) for nu in probe])
        ax.plot(probe * g.T, fd, "k.", ms=3)
        key = f"T_dl_{T_dl:.1f}"
        numbers[f"max_abs_beta24_minus_fd_{key}"] = float(np.max(np.abs(fd - b[probe])))
        numbers[f"max_abs_beta24_minus_beta25_{key}"] = float(np.max(np.abs(b - b25[ok])))
        numbers[f"max_rel_beta24_minus_beta25_{key}"] = float(np.max(np.abs(b - b25[ok])) / np.max(np.abs(b25)))
    ax.plot([], [], "k.", label="finite differences")
    ax.set_xlabel(r"extension of the current step $\nu T$ [s]")
    ax.set_ylabel(r"$\beta(m,\nu)$")
    ax.set_title("Fig. 7: step duration change, mT = 0.3 s, $T_{dl}$ varied")
    ax.legend(fontsize=7)
    save(fig, out_dir / "fig7.png")
    return numbers
