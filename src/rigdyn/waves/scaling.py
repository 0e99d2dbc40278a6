"""Scaling a sea wave to the pendulum rig (thesis Sec. 6.8, Figs 6.14-6.15, Table 6.1).

The thesis scales the wave so that its peak lies at twice the pendulum's natural frequency
w_n = sqrt(g / l) and its height so that p = Hs_scaled / l. The result is a non-dimensional wave
y(tau) = sum_k b_k cos(nu_k tau + phi_k) on tau = w_n t, with nu_k = s w_k / w_n and b_k = c a_k; the
pendulum is forced by y''(tau). The phases are those of the full-scale realisation.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
from importlib import resources
from typing import Annotated, Literal

import numpy as np
import pydantic

from rigdyn.errors import ConfigError
from rigdyn.waves.discretise import equal_energy
from rigdyn.waves.spectra import G, PiersonMoskowitz, Spectrum
from rigdyn.waves.synthesis import AmplitudeRule, WaveComponents, wave_components

__all__ = ["RIG_LENGTH", "AmplitudeRuleField", "FrequencyTarget", "FrequencyTargetField", "HeightRule",
           "HeightRuleField", "ScaledWave", "Table61Case",
           "natural_frequency", "scale_to_rig", "table_6_1", "table_6_1_wave"]

RIG_LENGTH = 0.271
"""Pendulum length of the rig [m] (thesis Sec. 6.2)."""

FrequencyTarget = Literal["dominant", "analytic_peak"]
HeightRule = Literal["realised", "spectral", "nominal"]

# The three readings of the wave construction as config fields, with what each value means, for
# every config that builds a wave: ``amplitude_rule: AmplitudeRuleField = "upper_edge"``.
AmplitudeRuleField = Annotated[AmplitudeRule, pydantic.Field(
    description="amplitudes a_k from S at the band's upper edge (as printed), at its centre, or from the band's "
                "energy")]
FrequencyTargetField = Annotated[FrequencyTarget, pydantic.Field(
    description="frequency scaled to 2 w_n: the largest component, or the spectrum's analytic peak")]
HeightRuleField = Annotated[HeightRule, pydantic.Field(
    description="significant height set to p: realised, spectral (4 sqrt(m0)) or nominal (Hs)")]


def natural_frequency(length: float = RIG_LENGTH, g: float = G) -> float:
    """w_n = sqrt(g / l) [rad/s] of a pendulum of length l [m]."""
    if not (np.isfinite(length) and length > 0):
        raise ConfigError("length", length, "a length > 0 m")
    return math.sqrt(g / length)


@dataclasses.dataclass(frozen=True, eq=False)
class ScaledWave:
    """A wave scaled to a rig.

    Parameters
    ----------
    components : WaveComponents
        Non-dimensional: b_k [1] of y = Y / l, nu_k [1] on tau = w_n t.
    natural_frequency : float
        w_n [rad/s].
    length : float
        l [m].
    frequency_factor : float
        s [1]: rig frequency = s x full-scale frequency.
    height_factor : float
        c [1/m]: b_k = c a_k (a_k in m).
    forcing_amplitude : float
        p [1], the target of the height rule.
    """

    components: WaveComponents
    natural_frequency: float
    length: float
    frequency_factor: float
    height_factor: float
    forcing_amplitude: float

    @property
    def rig_components(self) -> WaveComponents:
        """The same wave in rig units: amplitudes l b_k [m], frequencies nu_k w_n [rad/s]."""
        c = self.components
        return WaveComponents(self.length * c.amplitude, self.natural_frequency * c.frequency, "m", "s",
                              dict(c.attrs))


def scale_to_rig(
    components: WaveComponents,
    *,
    forcing_amplitude: float,
    spectrum: Spectrum | None = None,
    length: float = RIG_LENGTH,
    g: float = G,
    peak_over_natural: float = 2.0,
    frequency_target: FrequencyTarget = "dominant",
    height: HeightRule = "realised",
) -> ScaledWave:
    """Scale full-scale components (m, rad/s) to a pendulum rig.

    Parameters
    ----------
    components : WaveComponents
        a_k [m], w_k [rad/s].
    forcing_amplitude : float
        p [1], > 0.
    spectrum : PiersonMoskowitz or Jonswap, optional
        The spectrum the components came from; needed by 'analytic_peak', 'spectral' and 'nominal'.
    length : float, optional
        l [m].
    g : float, optional
        [m/s^2].
    peak_over_natural : float, optional
        Where the reference frequency lands, in units of w_n (2 in the thesis).
    frequency_target : {'dominant', 'analytic_peak'}, optional
        Reference frequency: the largest component (w_1 with the thesis' amplitude rule, which is the
        periodogram peak the thesis calls w_peak), or the spectrum's analytic peak.
    height : {'realised', 'spectral', 'nominal'}, optional
        Choose c so that 4 sqrt(sum b_k^2 / 2) = p (the realised significant height of y), or
        4 sqrt(c^2 m0) = p (the continuous spectrum's), or c = p / Hs (the spectrum's parameter).

    Returns
    -------
    ScaledWave
        Non-dimensional components; attrs record both rules and the factors.
    """
    if not (np.isfinite(forcing_amplitude) and forcing_amplitude > 0):
        raise ConfigError("forcing_amplitude", forcing_amplitude, "a number > 0")
    if components.length_unit != "m" or components.time_unit != "s":
        raise ConfigError("components", f"units {components.length_unit}, {components.time_unit}",
                          "full-scale components in m and s")
    if (frequency_target == "analytic_peak" or height != "realised") and spectrum is None:
        raise ConfigError("spectrum", None, f"a spectrum for frequency_target={frequency_target!r}, "
                          f"height={height!r}")
    wn = natural_frequency(length, g)
    if frequency_target == "dominant":
        reference = components.dominant_frequency
    elif frequency_target == "analytic_peak":
        reference = spectrum.peak_frequency
    else:
        raise ConfigError("frequency_target", frequency_target, "'dominant' or 'analytic_peak'")
    factor = peak_over_natural * wn / reference
    if height == "realised":
        height_factor = forcing_amplitude / components.significant_height
    elif height == "spectral":
        height_factor = forcing_amplitude / spectrum.spectral_significant_height
    elif height == "nominal":
        height_factor = forcing_amplitude / spectrum.significant_height
    else:
        raise ConfigError("height", height, "'realised', 'spectral' or 'nominal'")
    attrs = dict(components.attrs)
    attrs.update(frequency_target=frequency_target, height_rule=height, length_m=length,
                 natural_frequency_rad_s=wn, frequency_factor=factor, height_factor_per_m=height_factor,
                 forcing_amplitude_p=float(forcing_amplitude), peak_over_natural=peak_over_natural)
    scaled = WaveComponents(height_factor * components.amplitude, factor * components.frequency / wn,
                            "1", "1", attrs)
    return ScaledWave(scaled, wn, length, factor, height_factor, float(forcing_amplitude))


def table_6_1_wave(
    forcing_amplitude: float,
    cutoff_rig: float,
    components: int,
    *,
    length: float = RIG_LENGTH,
    g: float = G,
    frequency_target: FrequencyTarget = "dominant",
    height: HeightRule = "realised",
    amplitude_rule: AmplitudeRule = "upper_edge",
) -> ScaledWave:
    """A Pierson-Moskowitz wave for a Table 6.1 case: r components, cut-off w_r in rig rad/s.

    Parameters
    ----------
    forcing_amplitude : float
        p [1].
    cutoff_rig : float
        w_r of Table 6.1 [rad/s], read as the cut-off of the scaled wave: nu_r = w_r / w_n.
    components : int
        r.
    length, g, frequency_target, height, amplitude_rule
        As in :func:`scale_to_rig` and :func:`~rigdyn.waves.synthesis.wave_components`.

    Returns
    -------
    ScaledWave
        With nu_r = cutoff_rig / w_n and the reference frequency at 2 (tau units).

    Notes
    -----
    Only r and w_r / w_reference matter, so the full-scale wave is built with Hs = 1 m and the
    full-scale cut-off that lands on ``cutoff_rig`` after scaling. For 'dominant' (w_1 -> 2 w_n) Eq.
    6.12 gives w_r / w_1 = ((ln r + x) / x)^(1/4) with x = B / w_r^4, so x = ln r / (rho^4 - 1),
    rho = w_r / (2 w_n); for 'analytic_peak' the full-scale cut-off is rho w_peak.
    """
    spectrum = PiersonMoskowitz(1.0, g)
    wn = natural_frequency(length, g)
    rho = cutoff_rig / (2.0 * wn)
    if frequency_target == "dominant":
        if not (isinstance(components, (int, np.integer)) and components >= 2):
            raise ConfigError("components", components, "an integer >= 2 (r = 1 has w_1 = w_r)")
        if not rho > 1:
            raise ConfigError("cutoff_rig", cutoff_rig, f"a cut-off > 2 w_n = {2 * wn:.4g} rad/s")
        x = math.log(components) / (rho**4 - 1)
        cutoff_full = (spectrum.shape_b / x) ** 0.25
    elif frequency_target == "analytic_peak":
        cutoff_full = rho * spectrum.peak_frequency
    else:
        raise ConfigError("frequency_target", frequency_target, "'dominant' or 'analytic_peak'")
    full = wave_components(spectrum, equal_energy(spectrum, components, cutoff_full),
                           amplitude_rule=amplitude_rule)
    scaled = scale_to_rig(full, forcing_amplitude=forcing_amplitude, spectrum=spectrum, length=length,
                          g=g, frequency_target=frequency_target, height=height)
    landed = scaled.components.frequency[-1] * wn
    if not math.isclose(landed, cutoff_rig, rel_tol=1e-9):
        # The dominant component is not w_1 under this amplitude rule: the closed form does not apply.
        raise ConfigError("frequency_target", frequency_target,
                          f"'analytic_peak' with amplitude_rule={amplitude_rule!r} (w_1 is not dominant)")
    return scaled


@dataclasses.dataclass(frozen=True)
class Table61Case:
    """One row of thesis Table 6.1.

    Parameters
    ----------
    case : str
        Label a-f.
    p : float
        Non-dimensional forcing amplitude [1].
    cutoff_rad_s : float
        w_r [rad/s] (a rig cut-off, see :func:`table_6_1_wave`).
    components : int
        r.
    gain : float
        Control gain k of the thesis [1/s^2, dimensional reading].
    """

    case: str
    p: float
    cutoff_rad_s: float
    components: int
    gain: float

    def wave(self, **options) -> ScaledWave:
        """The scaled wave of this case (options as in :func:`table_6_1_wave`)."""
        return table_6_1_wave(self.p, self.cutoff_rad_s, self.components, **options)


def table_6_1() -> dict[str, Table61Case]:
    """Thesis Table 6.1, read from ``rigdyn/data/table_6_1_wave_pendulum_cases.csv``."""
    text = resources.files("rigdyn").joinpath("data", "table_6_1_wave_pendulum_cases.csv").read_text("utf-8")
    lines = [line for line in text.splitlines() if line.strip() and not line.startswith("#")]
    rows = csv.DictReader(io.StringIO("\n".join(lines)))
    return {row["case"]: Table61Case(row["case"], float(row["p"]), float(row["omega_r_rad_s"]),
                                     int(row["r"]), float(row["k"])) for row in rows}
