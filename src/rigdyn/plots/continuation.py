"""Branches of periodic orbits drawn over a sweep's bifurcation diagram.

A branch is drawn from its stroboscopic samples against the parameter: stable stretches solid, unstable
ones dashed, each branch in its own colour; located points (folds, period doublings, Neimark-Sacker
points, grazings) as markers. The arrays come from a Dataset (see ``rigdyn.scenarios.rotor_sweep_continuation``).
"""

from __future__ import annotations

import numpy as np

COLOURS = ("#000000", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#1f77b4", "#9467bd")


def branches(ax, branch, parameter, samples, stable, *, scale: float = 1.0) -> None:
    """Branches over a diagram: ``branch`` (n,) labels each point, ``parameter`` (n,) its value,
    ``samples`` (n, k) the orbit's stroboscopic samples (NaN-padded), ``stable`` (n,) bool; values are
    multiplied by ``scale`` (the diagram's unit)."""
    branch, parameter, stable = np.asarray(branch), np.asarray(parameter, dtype=float), np.asarray(stable)
    samples = np.asarray(samples, dtype=float) * scale
    for n, b in enumerate(np.unique(branch)):
        idx = np.flatnonzero(branch == b)
        colour = COLOURS[n % len(COLOURS)]
        # runs of equal stability, each joined to the next run's first point so the line is unbroken
        starts = np.flatnonzero(np.diff(np.concatenate([[-1], stable[idx].astype(int)])) != 0)
        for a, e in zip(starts, np.append(starts[1:], idx.size)):
            run = idx[a:min(e + 1, idx.size)]
            style = "-" if stable[idx[a]] else "--"
            for j in range(samples.shape[1]):
                ax.plot(parameter[run], samples[run, j], style, color=colour, lw=0.9)


def special_points(ax, kind, parameter, value, markers: dict[str, str], *, scale: float = 1.0) -> None:
    """Located points: ``kind`` (m,) names each (a key of ``markers``), at ``parameter`` with the
    orbit's first stroboscopic sample ``value`` (times ``scale``); one legend entry per kind."""
    kind, parameter = np.asarray(kind), np.asarray(parameter, dtype=float)
    value = np.asarray(value, dtype=float) * scale
    for k, marker in markers.items():
        sel = kind == k
        if np.any(sel):
            ax.plot(parameter[sel], value[sel], marker, ms=6, mfc="none", mec="tab:red", ls="none", label=k)
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="upper left", fontsize=6, frameon=False)
