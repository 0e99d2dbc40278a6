"""The torque-law identification says when a fit is not a result: the WOB-2100 case whose lambda_k went to
its bound silently, fig. 3.18's raw-table fits, and the law's speed reading named explicitly."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from rigdyn.drillstring.torque import TorqueLaw, fit_torque_law, identify_torque_law, slip_torque
from rigdyn.errors import ConfigError

RPM = math.pi / 30


def table(speed_rad_s, tob, wob) -> xr.Dataset:
    return xr.Dataset({"bit_speed": ("row", speed_rad_s, {"units": "rad/s"}), "tob": ("row", tob, {"units": "N m"}),
                       "wob": ("row", wob, {"units": "N"})}, coords={"row": np.arange(1, len(tob) + 1)},
                      attrs={"file": "wob2100.csv"})


def wob_2100(seed: int = 1):
    """Table 3.3-like friction read in rad/s, measured over 0.2-60 rpm: the decay barely ends in the range."""
    truth = TorqueLaw(2100.0, 0.0062, 0.0048, 0.3, 1.5e-5, "rad/s")
    rng = np.random.default_rng(seed)
    speed = np.linspace(0.2, 60, 25) * RPM
    wob = 2100 + rng.normal(0, 15, speed.size)
    tob = np.array([float(slip_torque(w, truth.with_wob(W))) for w, W in zip(speed, wob)])
    return speed, tob + rng.normal(0, 0.05, speed.size), wob


def test_a_lambda_on_its_bound_is_a_warning_not_an_estimate():
    speed, tob, wob = wob_2100()
    ident = identify_torque_law(table(speed, tob, wob), law_speed_unit="rad/s")
    assert ident.params["lambda_k[2.10 kN]"] < 1e-20  # the data let lambda_str stand in for lambda_k
    assert not ident.ok
    assert any("lambda_k[2.10 kN]" in w and "sits on a bound" in w for w in ident.warnings)
    assert ident.overlay["level_ok"].values.tolist() == [0]  # drawn as not identified


def test_the_law_speed_reading_changes_the_numbers_not_the_curve():
    speed, tob, wob = wob_2100(seed=0)
    rad = fit_torque_law(speed, tob, wob, law_speed_unit="rad/s")
    rpm = fit_torque_law(speed, tob, wob, law_speed_unit="rpm")
    assert rpm.law.lambda_d == pytest.approx(rad.law.lambda_d * math.pi / 30, rel=1e-5)
    w = np.linspace(0, 6, 50)
    assert np.allclose(slip_torque(w, rpm.law), slip_torque(w, rad.law), atol=1e-6)


def test_the_reading_must_be_named_and_the_old_keyword_warns():
    speed, tob, wob = wob_2100(seed=0)
    with pytest.raises(ConfigError, match="law_speed_unit: got None; allowed: 'rad/s' or 'rpm'"):
        fit_torque_law(speed, tob, wob)
    with pytest.warns(DeprecationWarning, match="law_speed_unit"):
        old = fit_torque_law(speed, tob, wob, speed_unit="rpm")
    assert old.law.speed_unit == "rpm"


def test_fig_3_18_draws_the_fits_that_are_not_identified_dashed_and_every_fit_in_the_legend():
    from rigdyn.scenarios.drill_torque_law import TorqueLawConfig, TorqueLawCurves

    scenario = TorqueLawCurves()
    ds = scenario.run(TorqueLawConfig(n_speeds=31, quadrature_speeds=2), workers=1)
    identified = dict(zip(ds["fit"].values, ds["fit_identified"].values))
    # Table 3.1 3.79 kN: lambda_s, lambda_d +- > 100 %; Table 3.2 2.82 kN: undetermined (lambda_s = 1.28,
    # the curve of 2400 N m at rest); 4.12 kN: lambda_str +- > 100 %; 5.33 kN: lambda_str on its bound
    assert identified == {"table3.1 3.79 kN": 0, "table3.1 4.89 kN": 1, "table3.2 2.82 kN": 0,
                          "table3.2 4.12 kN": 0, "table3.2 5.33 kN": 0}
    assert "rank-deficient" in str(ds["fit_warning"].sel(fit="table3.2 2.82 kN").values)
    figure = scenario.plot(ds)
    panel = figure.axes[2]
    lines = {line.get_label(): line.get_linestyle() for line in panel.get_lines()}
    for label, ok in identified.items():
        name = f"fit {label}" + ("" if ok else " (not identified)")
        assert lines[name] == ("-" if ok else "--")
    legend = [t.get_text() for t in panel.get_legend().get_texts()]
    assert all(f"fit {label}" in " ".join(legend) for label in identified)
    assert panel.get_ylim()[1] < 40  # the measured range, not the 2400 N m of the undetermined fit
