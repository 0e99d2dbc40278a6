"""Step-size control of the adaptive integrator, and event times of the fixed-step engine, against
closed forms.

Dormand-Prince 5(4) with local extrapolation (Hairer, Norsett & Wanner 1993, II.4): the controller
keeps the embedded estimate, the 4th-order local error C5 h^5, at the tolerance, so h ~ tol^(1/5) and
the accepted steps over a fixed span grow as tol^(-1/5); the solution carried on is the 5th-order one,
whose local error C6 h^6 is smaller by O(h), and the N ~ 1/h steps add up to a global error ~ h^5 ~
tol: proportional to the tolerance.

The fixed-step engine locates a crossing on the cubic Hermite interpolant of the RK4 step: both the
RK4 state and the interpolant are 4th-order accurate, so the located time is too (the error in the
guard divided by its rate, nonzero at a transversal impact).
"""

import math
from dataclasses import dataclass

import numba
import numpy as np

from rigdyn.core.system import Guard, Mode, Params, System, Variable
from rigdyn.integrate.ensemble import simulate_ensemble
from rigdyn.integrate.numerics import A, B, E, ROOT_RTOL
from rigdyn.integrate.solve import solve
from systems import oscillator

EPS = np.finfo(float).eps


def linear_error_constants() -> tuple[float, float]:
    """DP5 on y' = lambda y, z = h lambda: the 5th-order solution's local error C6 z^6 and the
    embedded estimate C5 z^5, from the tableau (b^T A^(j-1) 1 against 1/j!)."""
    a = np.zeros((7, 7))
    a[:6, :5], a[6, :6] = A, B  # FSAL: the 7th stage is the 5th-order solution
    b, one = np.append(B, 0.0), np.ones(7)
    c6 = b @ np.linalg.matrix_power(a, 5) @ one - 1 / math.factorial(6)
    c5 = E @ np.linalg.matrix_power(a, 4) @ one
    return abs(c6), abs(c5)


def test_global_error_proportional_to_the_tolerance_and_steps_as_its_fifth_root():
    """x'' = -omega^2 x over T = 10 s, rtol = atol = tol from 1e-6 to 1e-11.

    Bands, from the theory of the module docstring:
    - error ~ tol: the next term is O(h omega) relative, h omega = 0.26 at 1e-6 down to 0.03 at 1e-11
      (from C5 (h omega)^5 = tol), which moves the fitted slope by about 0.02 per unit coefficient:
      |slope - 1| < 0.05.
    - size: on y' = lambda y the carried local error is (C6 / C5) h omega = 0.34 h omega times the
      estimate; the estimate is at most the tolerance times the error scale (1 + |y|) <= 3 (|v| <= 2),
      and these errors (in the amplitude) add up over T / h steps: error ~ (C6 / C5) T omega tol = 6.9
      tol. Allowed: a factor 3 above (the scale), 10 below (the controller's safety factor and step
      limits keep the estimate below the tolerance by a bounded factor).
    - steps ~ tol^(-1/5) plus a few steps independent of tol (the initial step estimate grows by at
      most 10 per step; the last step is cut to end on T): with N from about 80 to 800, those bias the
      exponent by less than 0.005; |exponent + 1/5| < 0.02 (the exponents of a 4th- or 6th-order
      estimate, -1/4 and -1/6, are outside).
    """
    omega, T = oscillator().params.omega, 10.0
    tols = 10.0 ** -np.arange(6, 12)
    errors, steps = [], []
    for tol in tols:
        sol = solve(oscillator(), [1.0, 0.0], (0.0, T), save_at=[T], rtol=tol, atol=tol)
        # distance in the phase plane (amplitude and phase), never near zero by chance as x alone
        errors.append(np.hypot(sol.x[-1, 0] - np.cos(omega * T), sol.x[-1, 1] / omega + np.sin(omega * T)))
        steps.append(sol.n_steps)
    errors, steps = np.array(errors), np.array(steps)
    slope = np.polyfit(np.log(tols), np.log(errors), 1)[0]
    assert abs(slope - 1.0) < 0.05, slope
    c6, c5 = linear_error_constants()
    expected = c6 / c5 * T * omega * tols
    assert np.all(errors < 3 * expected) and np.all(errors > expected / 10), errors / tols
    exponent = np.polyfit(np.log(tols), np.log(steps), 1)[0]
    assert abs(exponent + 0.2) < 0.02, exponent


# ---- the fixed-step engine's located events -------------------------------------------------------

N_LOG = 8  # impacts whose times the reset records


@dataclass(frozen=True)
class SpringBallParams(Params):
    gravity: float = 9.81  # g [m/s^2]
    stiffness: float = 0.0  # k: the acceleration is -g - k x [1/s^2]
    restitution: float = 0.8  # e [1]


@numba.njit
def fall(t, x, u, p, dx):
    dx[0] = x[1]
    dx[1] = -p[0] - p[1] * x[0]


@numba.njit
def height(t, x, u, z, p):
    return x[0]


@numba.njit
def bounce_and_log(t, x, u, z, p):
    """Reverse and scale the velocity; record the impact time in z[1 + count] (z[0] counts)."""
    x[1] = -p[2] * x[1]
    i = int(z[0])
    if i < N_LOG:
        z[1 + i] = t
    z[0] = i + 1


def logged_ball(params: SpringBallParams) -> System:
    """A ball bouncing on the floor x = 0 under gravity (k = 0) or in the linear field of a spring
    anchored g / k below the floor (k > 0), its impact times in the discrete states."""
    return System("logged_ball", (Variable("height", "m"), Variable("velocity", "m/s")), params,
                  (Mode("flight", fall),), guards=(Guard("impact", height, -1, bounce_and_log),),
                  discrete=(Variable("impacts", "1"),) + tuple(Variable(f"impact_{i}", "s") for i in range(N_LOG)))


def ball_impact_times(h0: float, g: float, e: float, n: int) -> np.ndarray:
    """t_k = t0 + 2 t0 (e + ... + e^(k-1)), t0 = sqrt(2 h0 / g)."""
    t0 = math.sqrt(2 * h0 / g)
    return np.array([t0 + 2 * t0 * sum(e**j for j in range(1, k)) for k in range(1, n + 1)])


def spring_ball_impact_times(h0: float, g: float, k: float, e: float, n: int) -> np.ndarray:
    """x(s) = -a + (x(0) + a) cos(w s) + x'(0) / w sin(w s), w = sqrt(k), a = g / k: from rest at h0
    the floor is reached at cos(w s) = a / (a + h0) with speed u = w sqrt(h0^2 + 2 a h0); from the
    floor at speed u the flight lasts (2 / w) atan(u / (a w)), and the ball lands at speed u."""
    w, a = math.sqrt(k), g / k
    t = [math.acos(a / (a + h0)) / w]
    u = w * math.sqrt(h0 * h0 + 2 * a * h0)
    for _ in range(n - 1):
        u *= e
        t.append(t[-1] + 2 / w * math.atan(u / (a * w)))
    return np.array(t)


def located_impacts(params: SpringBallParams, t_end: float, dt: float) -> np.ndarray:
    r = simulate_ensemble(logged_ball(params), [[1.0, 0.0]], (0.0, t_end), dt)
    z = r.z_final[0]
    assert int(z[0]) >= N_LOG
    return z[1:]


def test_ball_impact_times_match_the_closed_form_at_any_step():
    """Between impacts the height is a parabola, which RK4 and the cubic Hermite interpolant
    reproduce exactly: the located times are exact up to the root tolerance, whatever the step.

    Bound: impact k is placed at most ROOT_RTOL max(1, t) after the crossing, a depth from which the
    ball needs up to that time / e to climb back through the floor, so the times drift by
    (1 + 1/e) ROOT_RTOL max(1, t) per impact; plus rounding of the grid and state (n eps t)."""
    params = SpringBallParams()
    exact = ball_impact_times(1.0, params.gravity, params.restitution, N_LOG)
    drift = np.arange(1, N_LOG + 1) * (1 + 1 / params.restitution) * ROOT_RTOL * np.maximum(1.0, exact)
    for dt in (0.05, 1e-2, 1e-3):
        rounding = (exact / dt) * EPS * np.maximum(1.0, exact)
        assert np.all(np.abs(located_impacts(params, 4.0, dt) - exact) <= drift + rounding), dt


def test_located_event_time_converges_at_fourth_order():
    """The ball in a spring's field (w = 3.13 rad/s, anchored 1 m below the floor): the flights are
    arcs of cosines, so the located times carry the method's error. Fitted order of the largest error
    of the first four impacts over dt = 16 ms to 2 ms: 3.96 when written.

    Band: the error is C dt^4 (1 + c w dt + ...); over these steps (w dt <= 0.05, 0.02 on average)
    the O(dt^5) term moves the fitted slope by about 0.02 c: |order - 4| < 0.25 allows c up to about
    10, and excludes orders 3 and 5."""
    params = SpringBallParams(stiffness=9.81)  # anchor g / k = 1 m below the floor
    exact = spring_ball_impact_times(1.0, params.gravity, params.stiffness, params.restitution, 4)
    steps = np.array([0.016, 0.008, 0.004, 0.002])
    errors = [np.max(np.abs(located_impacts(params, 3.3, dt)[:4] - exact)) for dt in steps]
    order = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert abs(order - 4.0) < 0.25, order
    # at 2 ms the error is still far above the root tolerance, so the fit measures the method
    assert errors[-1] > 100 * ROOT_RTOL * exact[-1]
