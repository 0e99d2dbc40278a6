"""Calibration: the value of a model input at which a model output equals a printed number.

A calibrated input carries the printed number's provenance, not evidence: the match of that number is
then by construction. :func:`calibrate` makes the inference visible. It inverts a sampled response
curve (input values and the model output at each, computed by the caller), and reports the
sensitivity d(output)/d(input) at the solution and the interval of inputs that the printed digits
allow, so that a reader sees how tightly the number pins the input down.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from rigdyn.errors import ConfigError

__all__ = ["Calibration", "calibrate"]


@dataclass(frozen=True)
class Calibration:
    """An input inferred from a printed output.

    Attributes
    ----------
    value : float
        The input at which the sampled output crosses ``target`` (linear interpolation between the two
        samples that bracket it); NaN when no sample pair brackets it. In the input's unit.
    slope : float
        d(output)/d(input) between those two samples, in output unit per input unit.
    low, high : float
        The smallest and largest sampled-and-interpolated inputs whose output lies within
        ``target +- half_width``; an edge equal to the sampled range's edge means the interval may
        extend beyond the samples (``open_low`` / ``open_high``).
    open_low, open_high : bool
        Whether the allowed interval reaches the first or last sample.
    """

    value: float
    slope: float
    low: float
    high: float
    open_low: bool
    open_high: bool

    def describe(self, input_name: str, input_unit: str, output_unit: str) -> str:
        """One sentence: the value, the slope and the allowed interval, for a summary entry."""
        low = f"<= {self.low:.4g}" if self.open_low else f"{self.low:.4g}"
        high = f">= {self.high:.4g}" if self.open_high else f"{self.high:.4g}"
        return (f"{input_name} = {self.value:.4g} {input_unit} puts the model on the printed number; "
                f"d/d{input_name} = {self.slope:.3g} {output_unit} per {input_unit}; the printed digits allow "
                f"{input_name} in [{low}, {high}] {input_unit}")


def calibrate(inputs: ArrayLike, outputs: ArrayLike, target: float, half_width: float) -> Calibration:
    """Invert a sampled model response at a printed number.

    Parameters
    ----------
    inputs : array_like (n,)
        Increasing input values at which the model was run.
    outputs : array_like (n,)
        The model output at each input (NaN where the model gave none).
    target : float
        The printed number.
    half_width : float
        Half of the printed number's last digit (or its stated uncertainty): outputs within
        ``target +- half_width`` cannot be told apart from it.

    Returns
    -------
    Calibration

    Raises
    ------
    ConfigError
        If the inputs are not increasing, the arrays differ in length, or ``half_width`` < 0.
    """
    x = np.asarray(inputs, dtype=float)
    y = np.asarray(outputs, dtype=float)
    if x.ndim != 1 or y.shape != x.shape or x.size < 2:
        raise ConfigError("outputs", f"shape {y.shape}", f"one output per input, at least 2 ({x.shape})")
    if not np.all(np.diff(x) > 0):
        raise ConfigError("inputs", x.tolist(), "strictly increasing values")
    if not half_width >= 0:
        raise ConfigError("half_width", half_width, "a number >= 0")
    value = slope = math.nan
    for i in range(x.size - 1):
        a, b = y[i] - target, y[i + 1] - target
        if np.isfinite(a) and np.isfinite(b) and (a == 0 or a * b < 0):
            slope = (y[i + 1] - y[i]) / (x[i + 1] - x[i])
            value = float(x[i] - a / slope) if slope != 0 else float(x[i])
            break
    inside = _inside_points(x, y, target, half_width)
    if not inside:
        return Calibration(value, float(slope), math.nan, math.nan, False, False)
    return Calibration(value, float(slope), min(inside), max(inside),
                       bool(np.isclose(min(inside), x[0])), bool(np.isclose(max(inside), x[-1])))


def _inside_points(x: np.ndarray, y: np.ndarray, target: float, half_width: float) -> list[float]:
    """Samples within the band and the interpolated points where the curve enters or leaves it."""
    points = [float(xi) for xi, yi in zip(x, y) if abs(yi - target) <= half_width]
    for edge in (target - half_width, target + half_width):
        for i in range(x.size - 1):
            a, b = y[i] - edge, y[i + 1] - edge
            if np.isfinite(a) and np.isfinite(b) and a * b < 0:
                points.append(float(x[i] - a * (x[i + 1] - x[i]) / (y[i + 1] - y[i])))
    return points
