"""Fig. 6.3: basins of attraction of the parametric pendulum at w = 2, gamma = 0.01.

Initial states (theta, theta') on a grid at forcing phase 0 are labelled clockwise rotation,
anticlockwise rotation, period-2 oscillation, hanging rest or other from stroboscopic samples at the
end of the run (:mod:`rigdyn.analysis.rotation`, on the vector-lane engine via
:mod:`rigdyn.pendulum.basins`). The printed p = 0.005 and 0.02 give no rotation in the scaling of
Eq. 6.3 (spec): the period-1 rotation exists only above the fold of its branch, found here by
pseudo-arclength continuation of the Newton-shooting orbit from p = 0.2 downwards
(:func:`rigdyn.pendulum.orbits.rotation_fold`, the rotation threshold). The figure's structure is
reproduced at p = 0.08 and 0.2. Velocities are SI [rad/s] in the Dataset, with the nondimensional
theta' = omega / w_n beside them.
"""

from __future__ import annotations

import math

import numpy as np
import pydantic
import xarray as xr
from matplotlib.figure import Figure

from rigdyn.analysis.basins import mirror_agreement
from rigdyn.analysis.rotation import MOTION_NAMES, Motion
from rigdyn.config import Config, distinct
from rigdyn.errors import ConfigError
from rigdyn.pendulum import presets
from rigdyn.pendulum.basins import cell_centres, pendulum_basins
from rigdyn.core.system import Params
from rigdyn.pendulum.model import RIG_LENGTH, PendulumParams, harmonic_forcing
from rigdyn.pendulum.model import OMEGA, THETA
from rigdyn.pendulum.orbits import FOLD_STEP, RotationFold, find_rotating_orbit, rotation_fold
from rigdyn.plots import pendulum as plots
from rigdyn.scenarios.base import Quantity, provenance, setup_of
from rigdyn.scenarios.registry import register

SPEC_THRESHOLD = 0.042  # "a stable period-1 rotation exists only for p above about 0.042" (spec)


class BasinsConfig(Config):
    """Fig. 6.3 setup (nondimensional p, w, gamma as in Eq. 6.3; velocities in units of w_n)."""

    gamma: pydantic.NonNegativeFloat = 0.01  # nondimensional damping gamma = c / (m w_n) [1]
    w: pydantic.PositiveFloat = 2.0  # forcing frequency w = Omega / w_n [1]
    length_m: pydantic.PositiveFloat = RIG_LENGTH  # pendulum length l [m]; the nondimensional basins do not move
    p_values: tuple[pydantic.PositiveFloat, ...] = pydantic.Field(
        (0.005, 0.02, 0.08, 0.2), min_length=1)  # forcing amplitudes p of the basins [1]
    printed_p: tuple[pydantic.PositiveFloat, ...] = (0.005, 0.02)  # the values printed with Fig. 6.3
    n_theta: int = pydantic.Field(80, ge=2, le=5000)  # grid cells in theta
    n_velocity: int = pydantic.Field(80, ge=2, le=5000)  # grid cells in theta'
    velocity_max: pydantic.PositiveFloat = 3.0  # grid spans theta' in [-max, max] [1]
    periods: int = pydantic.Field(150, ge=8)  # forcing periods per run
    steps_per_period: int = pydantic.Field(100, ge=10)  # RK4 steps per forcing period
    record: int = pydantic.Field(16, ge=4)  # last periods handed to the classifier
    extend: int = pydantic.Field(2, ge=0, le=20)  # extra runs of the same length for unsettled points
    rest_amplitude: pydantic.PositiveFloat = 0.1  # [rad]
    continuation_from_p: pydantic.PositiveFloat = 0.2  # p at which the rotating orbit is found, then continued [1]
    continuation_step: pydantic.PositiveFloat = FOLD_STEP  # initial arclength step (scaled theta, omega, p)

    @pydantic.field_validator("p_values")
    @classmethod
    def _distinct(cls, values: tuple[float, ...]) -> tuple[float, ...]:
        return distinct(values, "a forcing amplitude p > 0")  # each p is one coordinate of the Dataset

    @pydantic.model_validator(mode="after")
    def _record_fits(self):
        self.require_order("record", "periods", strict=True, unit="forcing periods")
        return self

    def pendulum(self) -> PendulumParams:
        return presets.rig(self.gamma, self.length_m)

    def model_parameters(self) -> dict[str, Params]:
        """The parameter sets of the runs: the pendulum and the forcing at the first p."""
        pendulum = self.pendulum()
        return {"pendulum": pendulum, "forcing": harmonic_forcing(self.p_values[0], w=self.w, pendulum=pendulum)}


def _attrs(units, long_name):
    return {"units": units, "long_name": long_name}


def _branch(fold: RotationFold) -> dict[str, np.ndarray]:
    """The branch of ``fold`` as arrays: p [1], theta0 [rad] in [-pi, pi), omega0 [rad/s], multipliers."""
    orbits = fold.branch.orbits
    theta = np.array([o.x0[THETA] for o in orbits])
    return {"p": fold.branch.parameter, "theta0": (theta + math.pi) % (2 * math.pi) - math.pi,
            "omega0": np.array([o.x0[OMEGA] for o in orbits]), "multipliers": np.array([o.multipliers for o in orbits]),
            "stable": np.array([o.stable for o in orbits])}


def _stable_orbit(pendulum, forcing, p, fold: RotationFold, branch) -> tuple[float, float, float]:
    """(theta0, omega0, largest |multiplier|) of the stable rotation at p, NaN below the fold.

    Newton starts from the stable part of the branch nearest in p."""
    stable = np.flatnonzero(branch["stable"])
    if not fold.located or p <= fold.p or stable.size == 0:
        return (np.nan, np.nan, np.nan)
    k = stable[np.argmin(np.abs(branch["p"][stable] - p))]
    try:
        orbit = find_rotating_orbit(pendulum, forcing, guess=(branch["theta0"][k], branch["omega0"][k]))
    except ConfigError:
        return (np.nan, np.nan, np.nan)
    return (orbit.theta0, orbit.omega0, float(np.max(np.abs(orbit.floquet_multipliers))))


def basins_dataset(config: BasinsConfig, *, workers: int) -> xr.Dataset:
    """Basin labels at every p, the rotating orbit where it exists, and the branch down to its fold."""
    pendulum = config.pendulum()
    w_n = pendulum.natural_frequency
    theta, velocity_nd = cell_centres(config.n_theta, config.n_velocity, config.velocity_max)
    fold = rotation_fold(pendulum, config.w, p_from=config.continuation_from_p, step=config.continuation_step)
    if fold.branch is None:
        raise ConfigError("continuation_from_p", config.continuation_from_p, f"an amplitude with a stable rotation "
                          f"({fold.stop_reason})")
    branch = _branch(fold)
    labels, fractions, orbit_points = [], [], []
    for p in config.p_values:
        forcing = harmonic_forcing(p, w=config.w, pendulum=pendulum)
        # grid axes: velocity first (rows of the picture), then theta
        basins = pendulum_basins(pendulum, forcing, theta, velocity_nd * w_n, periods=config.periods,
                                 steps_per_period=config.steps_per_period, record=config.record + 1,
                                 rest_amplitude=config.rest_amplitude, extend=config.extend, workers=workers)
        labels.append(basins.labels)
        fractions.append([basins.fraction(k) for k in range(-1, len(MOTION_NAMES))])
        orbit_points.append(_stable_orbit(pendulum, forcing, p, fold, branch))
    label_values = list(range(-1, len(MOTION_NAMES)))
    ds = xr.Dataset(
        {
            "label": (("p", "velocity", "theta"), np.array(labels),
                      _attrs("1", "basin: " + ", ".join(f"{k}={n}" for k, n in zip(label_values, ("other",) + MOTION_NAMES)))),
            "fraction": (("p", "label_value"), [[f.proportion for f in row] for row in fractions],
                         _attrs("1", "share of the grid with each label")),
            "fraction_low": (("p", "label_value"), [[f.low for f in row] for row in fractions],
                             _attrs("1", "95 % Wilson interval of the share, low end")),
            "fraction_high": (("p", "label_value"), [[f.high for f in row] for row in fractions],
                              _attrs("1", "95 % Wilson interval of the share, high end")),
            "orbit_theta0": (("p",), [o[0] for o in orbit_points],
                             _attrs("rad", "anticlockwise period-1 rotation at forcing phase 0 (NaN: none found)")),
            "orbit_omega0": (("p",), [o[1] for o in orbit_points], _attrs("rad/s", "its angular velocity")),
            "orbit_multiplier_modulus": (("p",), [o[2] for o in orbit_points],
                                         _attrs("1", "largest |Floquet multiplier| of that orbit")),
            "branch_theta0": (("branch",), branch["theta0"], _attrs("rad", "rotating orbit along the branch, theta")),
            "branch_omega0": (("branch",), branch["omega0"], _attrs("rad/s", "rotating orbit along the branch, omega")),
            "branch_multiplier_modulus": (("branch", "multiplier"), np.abs(branch["multipliers"]),
                                          _attrs("1", "|Floquet multipliers| along the branch")),
            "rotation_threshold_p": ((), fold.p, _attrs("1", "p at the fold of the period-1 rotation")),
            "fold_multiplier": (("multiplier",), np.real(fold.multipliers),
                                _attrs("1", "Floquet multipliers at the fold (real part)")),
            "natural_frequency": ((), w_n, _attrs("rad/s", "w_n = sqrt(g / l)")),
            "gamma": ((), config.gamma, _attrs("1", "nondimensional damping")),
            "w": ((), config.w, _attrs("1", "nondimensional forcing frequency Omega / w_n")),
        },
        coords={
            "p": ("p", list(config.p_values), _attrs("1", "nondimensional forcing amplitude")),
            "velocity": ("velocity", velocity_nd * w_n, _attrs("rad/s", "initial angular velocity")),
            "velocity_nd": ("velocity", velocity_nd, _attrs("1", "initial theta' = omega / w_n")),
            "theta": ("theta", theta, _attrs("rad", "initial angle")),
            "label_value": ("label_value", label_values, _attrs("1", "basin label (-1 other)")),
            "branch_p": ("branch", branch["p"], _attrs("1", "p along the rotating branch")),
            "multiplier": ("multiplier", [0, 1], _attrs("1", "multiplier index")),
        },
    )
    return ds.assign_attrs(provenance(config) | {"branch_status": "SUCCESS" if fold.located else "NO_FOLD",
                                                 "branch_stop_reason": fold.stop_reason})


def _share(ds, p, label):
    return float(ds["fraction"].sel(p=p, label_value=int(label)))


@register
class PendulumBasins:
    id = "fig6.3"
    title = "Basins of attraction at w = 2, gamma = 0.01, and the p above which the pendulum can rotate"
    Config = BasinsConfig

    def quick_config(self) -> BasinsConfig:
        return BasinsConfig(n_theta=20, n_velocity=20, periods=50, record=12, extend=1)

    def run(self, config: BasinsConfig, *, workers: int) -> xr.Dataset:
        return basins_dataset(config, workers=workers)

    def metrics(self, ds: xr.Dataset) -> dict[str, Quantity]:
        out: dict[str, Quantity] = {}
        fold = float(ds["rotation_threshold_p"])
        printed = [float(p) for p in ds["p"].values if any(np.isclose(p, q) for q in (0.005, 0.02))]
        out["rotation_threshold_p"] = Quantity(
            None, fold, "1", None,
            claim=f"at w = 2, gamma = 0.01 the period-1 rotation ends in a fold at p about {SPEC_THRESHOLD} (spec; "
                  "to 0.001), above the printed p", ok=abs(fold - SPEC_THRESHOLD) <= 0.001 and all(p < fold for p in printed))
        multiplier = float(np.max(ds["fold_multiplier"].values))
        out["fold_floquet_multiplier"] = Quantity(
            None, multiplier, "1", None, claim="at the fold a Floquet multiplier of the rotation is +1 (to 1e-3)",
            ok=abs(multiplier - 1.0) <= 1e-3)
        n = ds.sizes["theta"] * ds.sizes["velocity"]
        for p in ds["p"].values:
            cw, acw = _share(ds, p, Motion.CLOCKWISE), _share(ds, p, Motion.ANTICLOCKWISE)
            tag = f"p{float(p):g}"
            if float(p) in printed:
                out[f"rotating_fraction_{tag}"] = Quantity(
                    None, cw + acw, "1", None, claim="the basins at the printed p hold no rotating point (spec)",
                    ok=cw + acw == 0)
            elif float(p) > fold:
                # the two shares come from one grid: their difference is within sampling error when below
                # 1.96 standard errors of a difference of two shares of n points
                error = 1.96 * math.sqrt(max(cw + acw, 1.0 / n) / n)
                out[f"rotating_fraction_{tag}"] = Quantity(
                    None, cw + acw, "1", None, claim="above the threshold both rotating basins are non-empty",
                    ok=cw > 0 and acw > 0)
                out[f"rotating_asymmetry_{tag}"] = Quantity(
                    None, abs(cw - acw), "1", None,
                    claim="the clockwise and anticlockwise basins are mirror images under (theta, theta') -> "
                          "(-theta, -theta'): their shares agree within sampling error", ok=abs(cw - acw) <= error)
                agreement = mirror_agreement(ds["label"].sel(p=p).values, {int(Motion.CLOCKWISE): int(Motion.ANTICLOCKWISE),
                                                    int(Motion.ANTICLOCKWISE): int(Motion.CLOCKWISE)})
                out[f"mirror_agreement_{tag}"] = Quantity(
                    None, agreement, "1", None,
                    claim="labels map onto the mirrored labels at >= 99 % of the grid (the rest: fractal "
                          "boundaries and unsettled points)", ok=agreement >= 0.99)
        return out

    def plot(self, ds: xr.Dataset) -> Figure:
        n = ds.sizes["p"]
        cols = min(n, 2)
        rows = (n + cols - 1) // cols
        fig = Figure(figsize=(4.6 * cols, 3.8 * rows + 0.6))
        axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
        w_n = float(ds["natural_frequency"])
        for ax, p in zip(axes, ds["p"].values):
            sel = ds.sel(p=p)
            marks = []
            if np.isfinite(sel["orbit_theta0"]):
                th, v = float(sel["orbit_theta0"]), float(sel["orbit_omega0"]) / w_n
                marks = [(th, v, "o"), (-th, -v, "o")]
            rot = _share(ds, p, Motion.CLOCKWISE) + _share(ds, p, Motion.ANTICLOCKWISE)
            plots.basins(ax, sel["label"].values, ds["theta"].values, ds["velocity_nd"].values, MOTION_NAMES,
                         title=f"p = {float(p):g}, w = {float(ds['w']):g}, gamma = {float(ds['gamma']):g}: "
                               f"rotating {rot:.1%}", attractors=marks)
        for ax in axes[n:]:
            ax.set_axis_off()
        plots.basin_legend(fig, MOTION_NAMES)
        fig.suptitle(setup_of(self, ds).title("Fig. 6.3", f"basins of attraction; period-1 rotation only for p > "
                                              f"{float(ds['rotation_threshold_p']):.4f} (fold)"), fontsize=10)
        fig.tight_layout(rect=(0, 0.05, 1, 1))
        return fig
