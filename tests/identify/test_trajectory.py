"""fit_trajectory on synthetic stick-slip records of the 2-DOF model of Fig. 4.8 (truth J = 1.13 kg m^2).

The records come from the scenario's own simulator (``simulate_loop``, the run of ``rigdyn run``), run
from rest; the fit simulates with its own runs (from a stick onset of the settled limit cycle, on a
fitted clock), so agreement is not by construction. The first record is the packaged CSV file, read
here with a small parser; the second is made here with four times its noise.
"""

from __future__ import annotations

import math
import re
from importlib import resources

import numpy as np
import pytest
import xarray as xr

from rigdyn.drillstring import measures
from rigdyn.drillstring.control import SlidingModeParams
from rigdyn.errors import ConfigError
from rigdyn.identify.trajectory import fit_trajectory, stick_slip_crossings
from rigdyn.scenarios.drill_common import simulate_loop, simulate_one_dof
from rigdyn.scenarios.drill_open_loop import FREQUENCY_TOLERANCE_HZ, OneDofConfig, TwoDofConfig

TRUE_J = 1.13  # [kg m^2], the record's truth (its header says so)
J = "plant.bha_inertia_kgm2"


def read_record(text: str) -> tuple[xr.Dataset, list[str]]:
    """A ``time [s],name [unit],...`` CSV with leading ``#`` lines as a Dataset, and those lines."""
    lines = text.splitlines()
    header = [line[1:].strip() for line in lines if line.startswith("#")]
    body = [line for line in lines if line and not line.startswith("#")]
    columns = [re.fullmatch(r"\s*(\S+) \[(.+)\]\s*", c).groups() for c in body[0].split(",")]
    data = np.array([[float(v) for v in line.split(",")] for line in body[1:]])
    (time_name, time_unit), rest = columns[0], columns[1:]
    assert (time_name, time_unit) == ("time", "s")
    ds = xr.Dataset({name: ("time", data[:, i + 1], {"units": unit}) for i, (name, unit) in enumerate(rest)},
                    coords={"time": ("time", data[:, 0], {"units": "s"})})
    return ds, header


def packaged_record() -> tuple[xr.Dataset, list[str]]:
    return read_record(resources.files("rigdyn.data").joinpath("records/stick_slip_2dof.csv").read_text())


def model_run(duration: float, *, inertia: float = TRUE_J, settle: float = 100.0) -> xr.Dataset:
    """The noise-free bit and top speeds [rad/s] of the scenario's simulator over [settle, settle +
    duration] [s] of a run from rest, on a clock starting at 0."""
    config = TwoDofConfig.from_dict({"plant": {"bha_inertia_kgm2": inertia}})
    run = simulate_loop(config.plant.params(), SlidingModeParams(open_loop_torque=config.motor_torque_nm),
                        settle + duration)
    run = run[["bit_speed", "top_speed"]].sel(time=slice(settle - 1e-9, None))
    return run.assign_coords(time=("time", np.round(run["time"].values - settle, 9), {"units": "s"}))


def with_noise(run: xr.Dataset, seed: int, bit_sigma: float, top_sigma: float) -> xr.Dataset:
    """``run`` with Gaussian noise of standard deviations ``bit_sigma``, ``top_sigma`` [rad/s]."""
    rng = np.random.default_rng(seed)
    out = run.copy()
    for name, sigma in (("bit_speed", bit_sigma), ("top_speed", top_sigma)):
        out[name] = run[name] + rng.normal(0.0, sigma, run.sizes["time"])
        out[name].attrs = {"units": "rad/s"}
    return out


@pytest.fixture(scope="module")
def record() -> xr.Dataset:
    return packaged_record()[0]


@pytest.fixture(scope="module")
def fits(record) -> dict[str, object]:
    """Fits at two noise levels: the packaged record (0.05 / 0.01 rad/s on bit / top speed) and a record
    of the same run with four times that noise (seed 11), both from a start J = 0.8 kg m^2."""
    noisy = with_noise(model_run(60.0), 11, 0.2, 0.04)
    start = {"plant": {"bha_inertia_kgm2": 0.8}}
    return {"low": fit_trajectory(record, config=start), "high": fit_trajectory(noisy, config=start)}


def test_packaged_record_states_its_truth_seed_and_units(record):
    ds, header = packaged_record()
    text = " ".join(header)
    assert f"bha_inertia_kgm2 = {TRUE_J} kg m^2" in text and re.search(r"seed = \d+", text)
    assert ds["bit_speed"].attrs["units"] == "rad/s" and ds["top_speed"].attrs["units"] == "rad/s"
    t = ds["time"].values
    assert t[0] == 0.0 and math.isclose(t[-1], 60.0) and np.allclose(np.diff(t), 0.01)


@pytest.mark.parametrize("level", ["low", "high"])
def test_recovers_the_inertia_within_one_percent_and_three_standard_errors(fits, level):
    fit = fits[level]
    value, error = fit.params[J], float(fit.stderr[0])
    assert abs(value - TRUE_J) <= 0.01 * TRUE_J
    assert abs(value - TRUE_J) <= 3 * error
    assert fit.ok and fit.warnings == ()
    # the start came from the frequency scan, not from the truth
    assert fit.settings["config_values"][J] == 0.8 and abs(fit.settings["start_values"][J] - TRUE_J) < 0.02


def test_standard_error_scales_with_the_noise(fits):
    """Four times the noise: four times the standard error (linear regime), and the noise estimates
    find the noise put in."""
    ratio = float(fits["high"].stderr[0] / fits["low"].stderr[0])
    assert 3.0 <= ratio <= 5.0
    assert fits["low"].settings["noise_sigma"] == pytest.approx({"bit_speed": 0.05, "top_speed": 0.01}, rel=0.05)
    assert fits["high"].settings["noise_sigma"] == pytest.approx({"bit_speed": 0.2, "top_speed": 0.04}, rel=0.05)
    # the cost rises by what the Jacobian predicts at +-2 standard errors (within 10 %)
    for ratios in fits["high"].settings["curvature_ratios"].values():
        assert all(0.9 <= r <= 1.1 for r in ratios)


def test_result_carries_a_runnable_config_an_overlay_and_the_settings(fits, record):
    fit = fits["low"]
    assert fit.kind == "trajectory" and fit.names == (J,) and fit.units == ("kg m^2",)
    assert fit.config["scenario"] == "fig4.8"
    config = TwoDofConfig.from_dict({k: v for k, v in fit.config.items() if k != "scenario"})
    assert config.plant.bha_inertia_kgm2 == fit.params[J]
    overlay = fit.overlay
    assert overlay["time"].attrs["units"] == "s" and overlay.sizes["time"] == record.sizes["time"]
    for name in ("bit_speed", "top_speed"):
        for suffix in ("measured", "model", "residual"):
            assert overlay[f"{name}_{suffix}"].attrs["units"] == "rad/s"
        # residuals are noise: their spread is the record's noise, not a misfit of the cycle
        expected = {"bit_speed": 0.05, "top_speed": 0.01}[name]
        assert float(overlay[f"{name}_residual"].std()) == pytest.approx(expected, rel=0.05)
    assert fit.settings["window_s"] == (0.0, 60.0) and "frequency scan" in fit.settings["method"]
    assert fit.fit.names == (J, "time_shift_s") and fit.covariance.shape == (1, 1)


def test_fitted_config_reproduces_the_stick_slip_frequency(fits, record):
    """The fitted config run from rest by the scenario's simulator gives the record's frequency: the FFT
    peak within the fig4.8 tolerance (0.005 Hz) and the mean period of the crossings within 5 of its
    standard errors."""
    fit = fits["low"]
    run = model_run(60.0, inertia=fit.params[J])
    t, wb = record["time"].values, record["bit_speed"].values
    f_record = measures.bit_speed_frequency(t, wb)
    f_model = measures.bit_speed_frequency(run["time"].values, run["bit_speed"].values)
    assert abs(f_model - f_record) <= FREQUENCY_TOLERANCE_HZ
    low, high = np.quantile(run["bit_speed"].values, [0.05, 0.95])
    crossings = stick_slip_crossings(run["time"].values, run["bit_speed"].values, (low + high) / 2,
                                     low + 0.75 * (high - low))
    period = float(np.mean(np.diff(crossings)))
    assert abs(period - fit.settings["measured_period_s"]) <= 5 * fit.settings["measured_period_stderr_s"]


def test_inertia_and_stiffness_together(record):
    """Two parameters that both set the frequency (about sqrt(k / J)): still both determined, by the shape
    of the cycle, within 3 standard errors of the truth (k = 10 N m/rad)."""
    fit = fit_trajectory(record, parameters=(J, "plant.string_stiffness_nm_per_rad"),
                         config={"plant": {"bha_inertia_kgm2": 1.0}})
    truth = np.array([TRUE_J, 10.0])
    assert np.all(np.abs(fit.values - truth) <= 3 * fit.stderr)
    assert np.all(np.abs(fit.values - truth) <= 0.01 * truth)
    assert fit.ok and abs(fit.fit.correlation[0, 1]) > 0.9  # the two trade against each other


def test_forced_one_dof_model_on_a_shifted_clock():
    """fig4.3's 1-DOF model (top speed prescribed, J = 1.62 kg m^2, its stick-slip locked to the top-speed
    perturbation) from a record whose clock starts at 7.3 s: J within 1 % and 3 standard errors from a
    start of 1.5 kg m^2, although the locked period does not move with J (the cycle's shape does)."""
    run = simulate_one_dof(OneDofConfig().params(), 160.0)[["bit_speed", "top_speed"]].sel(time=slice(100 - 1e-9, None))
    run = run.assign_coords(time=("time", run["time"].values - 100.0 + 7.3, {"units": "s"}))
    fit = fit_trajectory(with_noise(run, 3, 0.05, 0.01), scenario="fig4.3", parameters=("bha_inertia_kgm2",),
                         config={"bha_inertia_kgm2": 1.5})
    value, error = fit.params["bha_inertia_kgm2"], float(fit.stderr[0])
    assert abs(value - 1.62) <= min(0.01 * 1.62, 3 * error) and fit.ok
    assert fit.config == {"scenario": "fig4.3", "bha_inertia_kgm2": value}


def _one_line(error: ConfigError) -> str:
    text = str(error)
    assert "\n" not in text
    return text


@pytest.mark.parametrize("kwargs, field", [
    (dict(scenario="fig4.11"), "scenario"),
    (dict(scenario="no-such"), "scenario"),
    (dict(parameters=("plant.friction_row_kn",)), "parameters"),
    (dict(parameters=("plant.bha_inertia",)), "parameters"),
    (dict(parameters=()), "parameters"),
    (dict(parameters=(J, J)), "parameters"),
    (dict(window_s=(-5.0, 10.0)), "window_s"),
    (dict(window_s=(30.0, 20.0)), "window_s"),
    (dict(window_s=(10.0, 13.0)), "window_s"),  # fewer than 3 cycles
    (dict(config={"plant": {"bha_inertia_kgm2": -1.0}}), "plant.bha_inertia_kgm2"),
    (dict(config={"scenario": "fig4.3"}), "config.scenario"),
])
def test_bad_arguments_give_one_line_config_errors(record, kwargs, field):
    with pytest.raises(ConfigError) as info:
        fit_trajectory(record, **kwargs)
    assert info.value.field == field
    _one_line(info.value)


@pytest.mark.parametrize("edit, field", [
    (lambda ds: ds.drop_vars("bit_speed"), "record"),
    (lambda ds: ds.assign(bit_speed=ds["bit_speed"].assign_attrs(units="rpm")), "record.bit_speed.units"),
    (lambda ds: ds["bit_speed"], "record"),
    (lambda ds: ds.isel(time=slice(None, None, -1)), "record.time"),
])
def test_bad_records_give_one_line_config_errors(record, edit, field):
    with pytest.raises(ConfigError) as info:
        fit_trajectory(edit(record))
    assert info.value.field == field
    _one_line(info.value)


def test_parameters_the_record_cannot_separate_are_refused_by_name(record):
    """Scaling every inertia, damping, stiffness, the motor torque and the weight on bit alike leaves the
    speeds unchanged (Eqs 4.16-4.18 divide through): a rank-deficient fit, refused before it runs."""
    every = ("plant.bha_inertia_kgm2", "plant.string_stiffness_nm_per_rad", "plant.string_damping_nms_per_rad",
             "plant.motor_inertia_kgm2", "plant.motor_damping_nms_per_rad", "plant.wob_n", "motor_torque_nm")
    with pytest.raises(ConfigError) as info:
        fit_trajectory(record, parameters=every)
    text = _one_line(info.value)
    assert info.value.field == "parameters" and "fix all but one" in text
    assert all(name in info.value.value for name in every)


def test_a_fit_that_cannot_reach_the_record_says_what_to_try(record):
    """With J wrong and only the string damping free, no value gives the record's period: the fit ends
    a period off, which is reported as non-convergence, not returned as an estimate."""
    with pytest.raises(ConfigError) as info:
        fit_trajectory(record, parameters=("plant.string_damping_nms_per_rad",),
                       config={"plant": {"bha_inertia_kgm2": 1.2}}, window_s=(0.0, 20.0))
    text = _one_line(info.value)
    assert info.value.field == "parameters" and "try" in text and "period" in text


@pytest.mark.slow
def test_nominal_95_percent_intervals_cover_the_truth_90_to_99_percent_of_the_time():
    """100 records of 20 s (10 cycles) with noise 0.2 / 0.04 rad/s (seeds 1000-1099) on one run of the
    scenario's simulator; each fit from the start J = 1.0 kg m^2 (so through the frequency scan).
    Binomial(100, 0.95) lies in [90, 99] with probability 0.98."""
    run = model_run(20.0)
    hits = []
    for seed in range(1000, 1100):
        fit = fit_trajectory(with_noise(run, seed, 0.2, 0.04), config={"plant": {"bha_inertia_kgm2": 1.0}})
        hits.append(abs(fit.params[J] - TRUE_J) <= 1.959964 * float(fit.stderr[0]))
    assert 90 <= sum(hits) <= 99
