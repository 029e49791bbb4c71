"""Plots of a low-thrust solution (matplotlib imported lazily)."""

from __future__ import annotations

__all__ = ["plot_transfer"]


def plot_transfer(traj, path, title: str = "") -> None:
    """Elements vs time, throttle and switching function, the transfer in the (x, y) plane."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    t_d = traj.t / 86400.0
    ax = axes[0]
    for i, nm in enumerate(traj.names):
        ax.plot(t_d, traj.s[:, i], label=nm)
    ax.set_xlabel("time [d]")
    ax.set_title("elements (scaled)")
    ax.legend(fontsize=8)
    ax = axes[1]
    ax.plot(t_d, traj.throttle, label="throttle f")
    ax.plot(t_d, traj.S, label="switching function S")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("time [d]")
    ax.legend(fontsize=8)
    ax = axes[2]
    r = traj.r / 1e9
    ax.plot(r[:, 0], r[:, 1], "k-", lw=0.8)
    burn = traj.throttle > 0.5
    ax.plot(r[burn, 0], r[burn, 1], "r.", ms=2, label="thrust")
    ax.plot([0], [0], "yo")
    ax.set_aspect("equal")
    ax.set_xlabel("x [Gm]")
    ax.set_ylabel("y [Gm]")
    ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
