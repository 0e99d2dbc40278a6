"""Identification of model parameters from data: least squares with covariance, free decays, dead times,
and the records and result files of ``rigdyn fit`` (``docs/fit.md``).

Every procedure ``rigdyn fit`` offers returns a :class:`rigdyn.identify.result.Identification`; the
records come from :func:`rigdyn.identify.records.read_record` (SI, units checked) and the files are
written by :func:`rigdyn.identify.output.write_identification`.
"""

from rigdyn.identify.fit import FitError, FitResult, check_fit, fit_least_squares
from rigdyn.identify.free_decay import FreeDecayResult, identify_free_decay, identify_free_decay_record

__all__ = ["FitError", "FitResult", "FreeDecayResult", "check_fit", "fit_least_squares", "identify_free_decay",
           "identify_free_decay_record"]
