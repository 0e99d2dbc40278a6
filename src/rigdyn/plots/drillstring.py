"""Plots of the drill-string rig as in thesis chapters 3-4: torque curves, time histories, phase
portraits and spectra.

Each helper draws on a given matplotlib Axes from plain arrays (read from a Dataset by the scenario),
in the thesis' units: speeds in rad/s (rpm for the torque curves of Fig. 3.18), torques in N m.
"""

from __future__ import annotations

import numpy as np

from rigdyn.analysis.spectral import amplitude_spectrum

RPM = np.pi / 30.0  # rad/s per rpm
TOP, BIT, TORQUE, CONTROLLED = "k", "tab:green", "tab:blue", "tab:blue"


def torque_curves(ax, speed, wob, curves, *, ylabel: str = r"$T_b$ [N m]") -> None:
    """One curve per WOB (``curves`` (n_wob, n_speed)) against the bit speed [rad/s], drawn in rpm."""
    colours = _colours(len(wob))
    for w, curve, colour in zip(wob, curves, colours):
        ax.plot(np.asarray(speed) / RPM, curve, color=colour, lw=1.2, label=f"{w / 1000:.2f} kN")
    ax.set_xlabel(r"$\dot\theta_b$ [rpm]")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=6, ncol=3, frameon=False)


def measured_points(ax, speed, torque, *, label: str, marker: str = "o") -> None:
    """Raw table rows: torque [N m] against bit speed [rad/s], drawn in rpm."""
    ax.plot(np.asarray(speed) / RPM, torque, marker, ms=3, ls="none", label=label)


def time_history(ax, t, top_speed, bit_speed, *, windows=(), t_range=None) -> None:
    """Top (black) and bit (green) speed [rad/s] against time [s]; controller windows shaded."""
    for on, off in windows:
        ax.axvspan(on, min(off, t[-1]), color=CONTROLLED, alpha=0.08, lw=0)
    ax.plot(t, top_speed, color=TOP, lw=0.8, label=r"$\dot\theta_t$")
    ax.plot(t, bit_speed, color=BIT, lw=0.8, label=r"$\dot\theta_b$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\dot\theta_t, \dot\theta_b$ [rad/s]")
    if t_range is not None:
        ax.set_xlim(*t_range)
    ax.legend(fontsize=7, frameon=False, loc="upper right")


def torque_history(ax, t, torque, *, label: str = r"$T_t$", colour: str = TORQUE, ylabel: str = "U [N m]") -> None:
    """A torque [N m] against time [s]."""
    ax.plot(t, torque, color=colour, lw=0.8, label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)


def phase_portrait(ax, twist, bit_speed, *, controlled=None) -> None:
    """Bit speed [rad/s] against twist [rad]; samples where ``controlled`` is True drawn in blue."""
    twist, bit_speed = np.asarray(twist), np.asarray(bit_speed)
    if controlled is None:
        ax.plot(twist, bit_speed, color=BIT, lw=0.6)
    else:
        c = np.asarray(controlled, dtype=bool)
        ax.plot(np.where(c, np.nan, twist), np.where(c, np.nan, bit_speed), color=BIT, lw=0.6, label="stick-slip")
        ax.plot(np.where(c, twist, np.nan), np.where(c, bit_speed, np.nan), color=CONTROLLED, lw=0.8,
                label="controlled")
        ax.legend(fontsize=7, frameon=False)
    ax.set_xlabel(r"$\theta_t - \theta_b$ [rad]")
    ax.set_ylabel(r"$\dot\theta_b$ [rad/s]")


def spectrum(ax, t, x, *, label: str, f_max: float = 4.0, colour: str = BIT) -> None:
    """Amplitude spectrum of a uniformly sampled signal (Hann window) up to ``f_max`` [Hz]."""
    s = amplitude_spectrum(t, x)
    keep = s.frequency <= f_max
    ax.plot(s.frequency[keep], s.amplitude[keep], color=colour, lw=0.9)
    ax.set_xlabel("f [Hz]")
    ax.set_ylabel(label)


def _colours(n: int) -> list:
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(i / max(n - 1, 1)) for i in range(n)]
