"""Plots of the pendulum rig as in thesis Figs. 6.3-6.10.

Each helper draws on a given matplotlib Axes from plain arrays read out of a Dataset: angles in rad,
velocities in rad/s (basins also in the thesis' nondimensional theta' = omega / w_n), u = motor torque /
(m g l), time in s.
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.patches import Patch

# labels -1..3: other, clockwise, anticlockwise, period-2 oscillation, hanging rest
BASIN_COLOURS = ("#bdbdbd", "#d62728", "#1f77b4", "#ffd700", "#2ca02c")


def basins(ax, labels, theta, velocity, names, *, title: str | None = None, attractors=None) -> None:
    """Basin labels (n_velocity, n_theta), -1 unclassified, over theta [rad] and a velocity axis.

    ``attractors``: optional (theta, velocity, marker) tuples drawn on top (o rotations, ^ others)."""
    cmap = ListedColormap(BASIN_COLOURS)
    norm = BoundaryNorm(np.arange(-1.5, len(BASIN_COLOURS) - 1), cmap.N)
    theta, velocity = np.asarray(theta), np.asarray(velocity)
    extent = (theta[0] - 0.5 * (theta[1] - theta[0]), theta[-1] + 0.5 * (theta[1] - theta[0]),
              velocity[0] - 0.5 * (velocity[1] - velocity[0]), velocity[-1] + 0.5 * (velocity[1] - velocity[0]))
    ax.imshow(np.asarray(labels), origin="lower", extent=extent, aspect="auto", cmap=cmap, norm=norm,
              interpolation="nearest")
    for th, v, marker in attractors or ():
        ax.plot(th, v, marker, mfc="none", mec="k", ms=7, mew=1.5)
    ax.set_xlabel(r"$\theta$ [rad]")
    ax.set_ylabel(r"$\theta'$ [1] ($\dot\theta / \omega_n$)")
    if title:
        ax.set_title(title, fontsize=9)


def basin_legend(fig, names) -> None:
    """One legend for the basin colours: label k -> names[k], -1 other."""
    handles = [Patch(color=BASIN_COLOURS[0], label="other / unsettled")]
    handles += [Patch(color=BASIN_COLOURS[k + 1], label=name) for k, name in enumerate(names)]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=7, frameon=False)


def time_history(ax_theta, ax_u, t, theta, t_u, u, *, title: str | None = None, wrap: bool = True) -> None:
    """theta [rad] (wrapped to [-pi, pi) as in the thesis' plots) over t [s], and u [1] below it."""
    theta = np.asarray(theta, dtype=float)
    shown = theta
    if wrap:  # wrapped to [-pi, pi), the line broken where it wraps round
        shown = (theta + np.pi) % (2 * np.pi) - np.pi
        shown = np.where(np.abs(np.diff(shown, prepend=shown[:1])) > np.pi, np.nan, shown)
    ax_theta.plot(t, shown, color="tab:red", lw=0.6)
    ax_theta.set_ylabel(r"$\theta$ [rad]")
    ax_theta.set_xlabel("t [s]")
    ax_u.plot(t_u, u, color="tab:blue", lw=0.6)
    ax_u.set_ylabel("u [1]")
    ax_u.set_xlabel("t [s]")
    if title:
        ax_theta.set_title(title, fontsize=8)


def success_table(ax, rate, low, high, rows, columns, *, title: str | None = None) -> None:
    """Success rates (rows x columns) as a coloured table with the 95 % interval in each cell."""
    rate = np.asarray(rate, dtype=float)
    ax.imshow(rate, vmin=0, vmax=1, cmap="RdYlGn", aspect="auto")
    for i in range(rate.shape[0]):
        for j in range(rate.shape[1]):
            text = "n/a" if np.isnan(rate[i, j]) else f"{rate[i, j]:.2f}\n[{low[i, j]:.2f}, {high[i, j]:.2f}]"
            ax.text(j, i, text, ha="center", va="center", fontsize=6)
    ax.set_xticks(range(len(columns)), columns, fontsize=7)
    ax.set_yticks(range(len(rows)), rows, fontsize=7)
    if title:
        ax.set_title(title, fontsize=9)
