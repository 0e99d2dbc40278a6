"""Plots of the rotor rig as in thesis Fig. 5.14: bifurcation diagrams, orbits in the clearance, time histories.

Each helper draws on a given matplotlib Axes from plain arrays (read from a Dataset by the scenario),
in the thesis' units: displacements in 1e-4 m, speeds in rad/s, time in s.
"""

from __future__ import annotations

import numpy as np

from rigdyn.analysis.bifurcation import ResponseKind

SCALE = 1e4  # displacements are drawn in units of 1e-4 m, as in Fig. 5.14
KIND_COLOURS = {
    ResponseKind.NO_IMPACT: "#1f77b4", ResponseKind.IMPACTING: "#2ca02c",
    ResponseKind.PERSISTENT_CONTACT: "#9467bd", ResponseKind.UNCLASSIFIED: "#7f7f7f",
    ResponseKind.QUASI_PERIODIC: "#ff7f0e", ResponseKind.CHAOTIC: "#d62728", ResponseKind.FAILED: "#000000",
}


def bifurcation_diagram(ax, omega, samples, *, kind=None, label: str = "x_r", title: str | None = None) -> None:
    """Stroboscopic samples (n_omega, n_samples) [m] against the spin speed [rad/s].

    With ``kind`` (n_omega,) the points are coloured by classification (:class:`ResponseKind`).
    """
    omega = np.asarray(omega, dtype=float)
    samples = np.asarray(samples, dtype=float) * SCALE
    xs = np.repeat(omega[:, None], samples.shape[1], axis=1)
    if kind is None:
        ax.plot(xs.ravel(), samples.ravel(), ",", color="k", alpha=0.8)
    else:
        kind = np.asarray(kind)
        for k in np.unique(kind):
            sel = kind == k
            ax.plot(xs[sel].ravel(), samples[sel].ravel(), ".", ms=1.0, color=KIND_COLOURS[ResponseKind(int(k))],
                    label=ResponseKind(int(k)).name.lower().replace("_", " "))
        ax.legend(loc="upper left", fontsize=6, markerscale=6, frameon=False)
    ax.set_xlabel(r"$\omega$ [rad/s]")
    ax.set_ylabel(f"${label}$ [1e-4 m]")
    if title:
        ax.set_title(title, fontsize=9)


def mark_windows(ax, windows, *, colour: str = "0.85") -> None:
    """Shade (lower, upper) omega intervals [rad/s], e.g. the thesis' Table 5.3 windows."""
    for lower, upper in windows:
        ax.axvspan(lower, upper, color=colour, zorder=0, lw=0)


def orbit(ax, x_r, y_r, gamma: float, *, samples=None, title: str | None = None) -> None:
    """Rotor centre path (x_r, y_r) [m] with the clearance circle of radius gamma about the ring's rest
    centre; optional stroboscopic samples (m, 2) [m] as dots."""
    ax.plot(np.asarray(x_r) * SCALE, np.asarray(y_r) * SCALE, lw=0.7, color="k")
    theta = np.linspace(0, 2 * np.pi, 361)
    ax.plot(gamma * SCALE * np.cos(theta), gamma * SCALE * np.sin(theta), "--", lw=0.7, color="tab:red")
    if samples is not None:
        s = np.asarray(samples) * SCALE
        ax.plot(s[:, 0], s[:, 1], "o", ms=3, color="tab:blue")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("$x_r$ [1e-4 m]")
    ax.set_ylabel("$y_r$ [1e-4 m]")
    if title:
        ax.set_title(title, fontsize=9)


def time_history(ax, t, x_r, *, contact=None) -> None:
    """x_r(t) [m] against t [s]; ``contact`` (bool array) marks the samples in contact."""
    t = np.asarray(t)
    x = np.asarray(x_r) * SCALE
    ax.plot(t - t[0], x, lw=0.7, color="k")
    if contact is not None and np.any(contact):
        c = np.asarray(contact, dtype=bool)
        ax.plot((t - t[0])[c], x[c], ".", ms=1.5, color="tab:red")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("$x_r$ [1e-4 m]")
