"""Identification of model parameters from data: least squares with covariance, free decays."""

from rigdyn.identify.fit import FitResult, fit_least_squares
from rigdyn.identify.free_decay import FreeDecayResult, identify_free_decay

__all__ = ["FitResult", "FreeDecayResult", "fit_least_squares", "identify_free_decay"]
