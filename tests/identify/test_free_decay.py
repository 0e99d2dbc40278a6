"""Free-decay identification (thesis section 5.5, Fig. 5.13) on synthetic decays with known k and c."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rigdyn.errors import ConfigError
from rigdyn.identify import identify_free_decay

MASS = 10.17  # the cylindrical mass of the snubber-ring test [kg], section 5.5
K, C = 3.89e6, 392.26  # Table 5.2 vertical ring support [N/m], [N s/m]


def decay(t, k=K, c=C, m=MASS, x0=0.61, v0=0.0):
    """J x'' + c x' + k x = 0 integrated by scipy (independent of the fitted closed form)."""
    sol = solve_ivp(lambda t, y: [y[1], -(c * y[1] + k * y[0]) / m], (t[0], t[-1]), [x0, v0], t_eval=t,
                    method="DOP853", rtol=1e-12, atol=1e-14)
    return sol.y[0]


def test_noiseless_decay_gives_k_and_c_exactly():
    t = np.arange(0, 0.3, 1e-4)
    result = identify_free_decay(t, decay(t), MASS)
    assert math.isclose(result.stiffness, K, rel_tol=1e-8)
    assert math.isclose(result.damping, C, rel_tol=1e-6)
    assert result.units == ("kg", "N/m", "N s/m")
    assert math.isclose(result.natural_frequency, math.sqrt(K / MASS), rel_tol=1e-8)


def test_noisy_decay_is_recovered_within_its_reported_uncertainty():
    """A sensor record in volts with an offset and noise: the truth lies within 3 standard errors, and
    over 40 records the errors scaled by their standard errors have a spread near 1 (honest errors)."""
    t = np.arange(0, 0.3, 1e-4)
    clean = decay(t) + 0.02
    rng = np.random.default_rng(np.random.SeedSequence(513))
    z = []
    for _ in range(40):
        r = identify_free_decay(t, clean + rng.normal(0, 0.01, t.size), MASS, signal_unit="V")
        assert abs(r.stiffness - K) <= 3 * r.stiffness_stderr and abs(r.damping - C) <= 3 * r.damping_stderr
        z.append([(r.stiffness - K) / r.stiffness_stderr, (r.damping - C) / r.damping_stderr])
    spread = np.std(z, axis=0)
    assert np.all((spread > 0.6) & (spread < 1.5))
    assert r.damping_stderr / C < 0.01  # informative: the record pins c to better than 1 %


def test_torsional_decay_and_inertia_uncertainty():
    t = np.arange(0, 2.0, 1e-3)
    x = decay(t, k=19.0, c=0.3, m=0.05, x0=0.2)
    exact = identify_free_decay(t, x, 0.05, kind="torsional")
    uncertain = identify_free_decay(t, x, 0.05, kind="torsional", inertia_stderr=0.001)
    assert exact.units == ("kg m^2", "N m/rad", "N m s/rad")
    assert math.isclose(exact.stiffness, 19.0, rel_tol=1e-7)
    # a 2 % inertia error is a 2 % stiffness and damping error
    assert math.isclose(uncertain.stiffness_stderr, 0.02 * 19.0, rel_tol=1e-3)
    assert math.isclose(uncertain.damping_stderr, 0.02 * 0.3, rel_tol=1e-3)


@pytest.mark.parametrize("kwargs, field", [
    (dict(inertia=-1.0), "inertia"), (dict(inertia=1.0, kind="rotational"), "kind"),
    (dict(inertia=1.0, inertia_stderr=-0.1), "inertia_stderr"),
])
def test_bad_input_raises_config_error(kwargs, field):
    t = np.arange(0, 0.3, 1e-4)
    with pytest.raises(ConfigError, match=field):
        identify_free_decay(t, decay(t), **kwargs)
