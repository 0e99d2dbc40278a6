"""Closed-form unbalance response of the rotor without contact, and the grazing frequency it predicts.

Without contact (Eq. 5.1) each axis is a linear oscillator driven at omega, so the steady state is the
ellipse

    x_r = eps_x + Re[F e^{i(omega t + phi0)} / (k_r - M omega^2 + i c_rx omega)],
    y_r = eps_y + Re[-i F e^{i(omega t + phi0)} / (k_r - M omega^2 + i c_ry omega)],

F = m rho omega^2 [N], with amplitudes F / sqrt((k_r - M omega^2)^2 + (c omega)^2) per axis [m]. The
ring rests at the origin; the rotor first touches it where the ellipse first reaches radius gamma.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from rigdyn.errors import ConfigError
from rigdyn.rotor.model import RELAXED_CLOCK, RotorParams


def _phasors(params: RotorParams) -> tuple[complex, complex]:
    w = params.omega
    force = params.unbalance * w * w
    zx = complex(params.k_r - params.M * w * w, params.c_rx * w)
    zy = complex(params.k_r - params.M * w * w, params.c_ry * w)
    return force / zx, -1j * force / zy


def linear_amplitudes(params: RotorParams) -> tuple[float, float]:
    """Steady amplitudes (A_x, A_y) [m] of the unbalance response per axis."""
    px, py = _phasors(params)
    return abs(px), abs(py)


def linear_response(params: RotorParams, t) -> np.ndarray:
    """Steady no-contact state at times ``t`` [s]: columns x_r, y_r [m], x_r', y_r' [m/s]."""
    t = np.asarray(t, dtype=np.float64)
    px, py = _phasors(params)
    e = np.exp(1j * (params.omega * t + params.phi0))
    iw = 1j * params.omega
    return np.stack([params.eps_x + np.real(px * e), params.eps_y + np.real(py * e),
                     np.real(iw * px * e), np.real(iw * py * e)], axis=-1)


def linear_steady_state(params: RotorParams) -> np.ndarray:
    """The rotor model's state at t = 0 on the steady no-contact orbit, ring relaxed at the origin."""
    rotor = linear_response(params, 0.0)
    return np.array([*rotor, 0.0, 0.0, RELAXED_CLOCK])


def max_radius(params: RotorParams) -> float:
    """Largest distance [m] of the steady no-contact orbit from the ring's rest centre."""
    period = 2 * math.pi / params.omega
    t = np.linspace(0.0, period, 2049)
    r = np.hypot(*linear_response(params, t)[:, :2].T)
    i = int(np.argmax(r))
    lo, hi = t[max(i - 1, 0)], t[min(i + 1, t.size - 1)]
    best = minimize_scalar(lambda s: -math.hypot(*linear_response(params, s)[:2]), bounds=(lo, hi),
                           method="bounded", options={"xatol": 1e-14 * period})
    return max(float(-best.fun), float(r[i]))


def grazing_frequency(params: RotorParams, bracket: tuple[float, float] = (50.0, 94.0)) -> float:
    """The spin speed [rad/s] at which the no-contact orbit first touches the clearance circle.

    Parameters
    ----------
    params : RotorParams
        Rig parameters (``omega`` is ignored).
    bracket : (float, float)
        Speeds [rad/s] between which the orbit's largest radius passes gamma.

    Returns
    -------
    float
        The root of max_radius(omega) = gamma, to 1e-12 rad/s.
    """
    lo, hi = map(float, bracket)
    gap = lambda w: max_radius(params.replace(omega=w)) - params.gamma  # noqa: E731
    if not (0 < lo < hi and gap(lo) < 0 < gap(hi)):
        raise ConfigError("bracket", bracket, "speeds lo < hi [rad/s] with no contact at lo and contact at hi")
    return float(brentq(gap, lo, hi, xtol=1e-12, rtol=1e-15))
