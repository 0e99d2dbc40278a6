"""Characteristic roots of linear delay equations against closed forms: Lambert W, the stability chart
of x' = a x + b x(t - tau), and the delayed oscillator's Hopf curve."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import lambertw

from rigdyn.analysis.delay_roots import (LinearDelayEquation, characteristic_roots, rightmost_root,
                                         stability_crossing)
from rigdyn.errors import ConfigError


@pytest.mark.parametrize(("b", "tau"), [(-1.0, 1.0), (-0.2, 3.0), (0.5, 1.0), (-4.0, 0.5)])
def test_scalar_roots_are_the_lambert_w_branches(b: float, tau: float) -> None:
    # x' = b x(t - tau): lambda = W_k(b tau) / tau on every branch k
    roots = characteristic_roots(LinearDelayEquation([[0.0]], [(tau, [[b]])]))
    exact = np.array([lambertw(b * tau, k) / tau for k in range(-4, 5)])
    exact = exact[np.argsort(-exact.real)][:6]
    for root in exact:
        assert np.min(np.abs(roots - root)) < 1e-10, root


def _hopf_b(a: float, tau: float = 1.0) -> float:
    """The closed-form boundary of x' = a x + b x(t - tau), a < 1/tau: b = -w / sin(w tau) with
    w cot(w tau) = a, w in (0, pi / tau) (Hayes 1950; Stepan, *Retarded dynamical systems*, 1989)."""
    w = brentq(lambda w: w / math.tan(w * tau) - a, 1e-12, math.pi / tau - 1e-12)
    return -w / math.sin(w * tau)


@pytest.mark.parametrize("a", [-2.0, -1.0, -0.3, 0.0, 0.5, 0.9])
def test_the_stability_chart_of_the_scalar_equation_to_1e_6(a: float) -> None:
    exact = _hopf_b(a)
    family = lambda b: LinearDelayEquation([[a]], [(1.0, [[b]])])  # noqa: E731
    found = stability_crossing(family, exact - 0.4, 0.5 * (exact - a))
    assert found == pytest.approx(exact, abs=1e-6)
    # and the crossing root is the Hopf pair +- i w
    top = rightmost_root(family(found))
    assert abs(top.real) < 1e-8 and top.imag == pytest.approx(math.sqrt(found**2 - a**2), rel=1e-6)


def test_the_fold_boundary_b_equals_minus_a() -> None:
    # the real root crosses zero at b = -a (lambda = 0), for any tau
    family = lambda b: LinearDelayEquation([[-1.0]], [(2.0, [[b]])])  # noqa: E731
    assert stability_crossing(family, 0.5, 1.5) == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize(("omega", "zeta"), [(0.6, 0.05), (1.4, 0.1), (2.0, 0.02)])
def test_the_delayed_oscillator_has_its_hopf_root_on_the_closed_form_curve(omega: float, zeta: float) -> None:
    # x'' + 2 zeta x' + x = -k x(t - tau): lambda = i omega lies on k = |omega^2 - 1 - 2 i zeta omega|,
    # tau = arg(omega^2 - 1 + 2 i zeta omega) / omega (first branch)
    k = math.hypot(omega**2 - 1.0, 2 * zeta * omega)
    tau = math.atan2(2 * zeta * omega, omega**2 - 1.0) % (2 * math.pi) / omega
    eq = LinearDelayEquation([[0.0, 1.0], [-1.0, -2 * zeta]], [(tau, [[0.0, 0.0], [-k, 0.0]])])
    roots = characteristic_roots(eq)
    assert np.min(np.abs(roots - 1j * omega)) < 1e-9


def test_an_ordinary_equation_gives_the_eigenvalues() -> None:
    a = np.array([[0.0, 1.0], [-4.0, -0.4]])
    roots = characteristic_roots(LinearDelayEquation(a, []))
    assert np.sort_complex(roots) == pytest.approx(np.sort_complex(np.linalg.eigvals(a)), abs=1e-12)


def test_bad_input_names_the_field() -> None:
    with pytest.raises(ConfigError, match=r"delayed\[0\]\.tau"):
        LinearDelayEquation([[0.0]], [(-1.0, [[1.0]])])
    with pytest.raises(ConfigError, match="a bracket"):
        stability_crossing(lambda b: LinearDelayEquation([[-1.0]], [(1.0, [[b]])]), 0.0, 0.1)
