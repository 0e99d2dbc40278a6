"""The rotor model written again on scipy's ``solve_ivp`` with its terminal events: the independent
cross-check of the compiled hybrid integrator (and the baseline of benchmarks/rotor_sweep.py).

The same physics (Eqs 5.1-5.5, the spec's default separation rule: after a separation the rotor is
free until the gap has opened and closes again), but scipy's stepping, event location and restarts.
"""

import math

import numpy as np
from scipy.integrate import solve_ivp

from rigdyn.rotor.contact import contact_kinematics

OPENED = 1e-12  # the gap has opened once D < -OPENED gamma^2


def _forcing(p, t):
    f = p.unbalance * p.omega ** 2
    ph = p.omega * t + p.phi0
    return f * math.cos(ph), f * math.sin(ph)


def _free(p):
    def rhs(t, y):
        fx, fy = _forcing(p, t)
        return [y[2], y[3], (fx - p.c_rx * y[2] - p.k_r * (y[0] - p.eps_x)) / p.M,
                (fy - p.c_ry * y[3] - p.k_r * (y[1] - p.eps_y)) / p.M]
    return rhs


def _contact(p):
    def rhs(t, y):
        fx, fy = _forcing(p, t)
        xs, ys, vxs, vys, fn, nx, ny, st = contact_kinematics(y[0], y[1], y[2], y[3], p.k_sx, p.k_sy,
                                                              p.c_sx, p.c_sy, p.gamma)
        return [y[2], y[3], (fx - p.c_rx * y[2] - p.k_r * (y[0] - p.eps_x) - fn * nx) / p.M,
                (fy - p.c_ry * y[3] - p.k_r * (y[1] - p.eps_y) - fn * ny) / p.M]
    return rhs


def _ring(p, ring0, t_sep, t):
    dt = t - t_sep
    return ring0[0] * math.exp(-dt * p.k_sx / p.c_sx), ring0[1] * math.exp(-dt * p.k_sy / p.c_sy)


def run(p, rotor0, t_end, *, contact=False, ring0=(0.0, 0.0), t_sep=-1.0, rtol=1e-11, atol=1e-14, method="DOP853"):
    """Integrate from rotor state ``rotor0`` [m, m/s] at t = 0 to ``t_end`` [s].

    Returns (event times [s], event kinds ('impact' / 'separation'), final rotor state, final mode).
    """
    t, y = 0.0, np.array(rotor0, dtype=float)
    ring0 = tuple(ring0)
    times, kinds = [], []
    watching = True  # free flight: watching for an impact (False: waiting for the gap to open)
    while t < t_end:
        if contact:
            def event(tt, yy):
                return contact_kinematics(yy[0], yy[1], yy[2], yy[3], p.k_sx, p.k_sy, p.c_sx, p.c_sy, p.gamma)[4]
            event.direction = -1
            rhs = _contact(p)
        else:
            sep, r0, w = t_sep, ring0, watching

            def event(tt, yy, sep=sep, r0=r0, w=w):
                xs, ys = _ring(p, r0, sep, tt)
                d = (yy[0] - xs) ** 2 + (yy[1] - ys) ** 2 - p.gamma ** 2
                return d if w else d + OPENED * p.gamma ** 2
            event.direction = 1 if watching else -1
            rhs = _free(p)
        event.terminal = True
        sol = solve_ivp(rhs, (t, t_end), y, method=method, events=event, rtol=rtol, atol=atol)
        y = sol.y[:, -1]
        if sol.status != 1:
            t = t_end
            break
        t = float(sol.t_events[0][0])
        y = sol.y_events[0][0]
        if contact:
            xs, ys = contact_kinematics(y[0], y[1], y[2], y[3], p.k_sx, p.k_sy, p.c_sx, p.c_sy, p.gamma)[:2]
            ring0, t_sep, contact, watching = (xs, ys), t, False, False
            times.append(t)
            kinds.append("separation")
        elif not watching:
            watching = True
        else:
            contact = True
            times.append(t)
            kinds.append("impact")
    return np.array(times), kinds, y, ("contact" if contact else "free")
