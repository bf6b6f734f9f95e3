"""Plot helpers. matplotlib is imported inside each function, never at package import."""

from __future__ import annotations

from typing import Mapping

from ._sim import Simulation


def plot_time(runs: Mapping[str, Simulation], order: int, title: str = "", path=None):
    """Time plots of several runs: positions, velocities, forces and f.

    Parameters
    ----------
    runs : mapping of label -> Simulation
        Runs of one model, drawn on shared axes.
    order : {2, 4}
        Model order (decides which states are positions and velocities).
    title : str
        Figure title.
    path : str or path-like, optional
        If given, the figure is saved there as PNG and closed.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = ["wheel x1", "body x2", "wheel v3", "body v4"] if order == 4 else ["body x1", "body v2"]
    half = order // 2
    fig, ax = plt.subplots(4, 1, figsize=(8, 10), sharex=True)
    for label, sim in runs.items():
        for i in range(half):
            ax[0].plot(sim.t, sim.x[:, i] * 1e3, label=f"{label}: {names[i]}")
            ax[1].plot(sim.t, sim.x[:, half + i], label=f"{label}: {names[half + i]}")
        ax[2].step(sim.t[:-1], sim.u_applied, where="post", label=f"{label}: applied")
        if sim.mode != "active":
            ax[2].step(sim.t[:-1], sim.u_target, where="post", linestyle=":", label=f"{label}: target")
            ax[3].step(sim.t[:-1], sim.f, where="post", label=label)
    ax[0].set_ylabel("position [mm]")
    ax[1].set_ylabel("velocity [m/s]")
    ax[2].set_ylabel("force [N]")
    ax[3].set_ylabel("f [N s/m]")
    ax[3].set_xlabel("time [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
        if a.lines:
            a.legend(fontsize=7, loc="upper right")
    fig.suptitle(title)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig
