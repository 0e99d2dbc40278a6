"""The Monte-Carlo study of the wave-excited pendulum (thesis Figs 6.23-6.24, Table 6.1).

For each Table 6.1 case, N realisations (1000 in the thesis), each run uncontrolled and with the
wait-and-act controller on the same wave and the same initial state. Each case is one
:class:`rigdyn.execute.Job` whose member m is realisation m: its wave phases (stream 6013) and initial
state (streams 6101, 6102) come from the key of (seed, m) alone, so the job is chunked, written as it
finishes, resumed after an interruption (a rerun computes only the missing chunks) and run in-process
or on Dask with the same bits. Only per-member summaries (R, effort, counts) are kept; a few example
members are run again with their time series recorded.

:func:`run_study` assembles the cases into one Dataset with the summary statistics and their
confidence intervals (mean and median of R, fraction with R > 0.5, mean effort, paired gains), the
PDFs of R (histogram with per-bin intervals and Gaussian KDE with a bootstrap band) and of the effort.
"""

from __future__ import annotations

import functools
import math
from typing import Literal

import numpy as np
import pydantic
import xarray as xr
from numpy.typing import NDArray

from rigdyn.analysis.statistics import (
    histogram_density, kernel_density, mean_interval, proportion_interval, quantile_interval,
)
from rigdyn.config import Config, distinct, distinct_names
from rigdyn.core.system import Variable
from rigdyn.errors import ConfigError
from rigdyn.execute import Execution, Job, task_threads
from rigdyn.pendulum.model import RIG_LENGTH, PendulumParams
from rigdyn.pendulum.predictive import PredictiveControl, WaveRuns, run_wave_pendulums
from rigdyn.pendulum.waves import (
    INITIAL_ANGLE_STREAM, INITIAL_RATE_STREAM, PEAK_FREQUENCY, WAVE_GAMMA, initial_states, member_phases,
    running_rotation_number,
)
from rigdyn.waves import PHASE_STREAM, ScaledWave, elevation, table_6_1, table_6_1_wave
from rigdyn.waves.scaling import AmplitudeRuleField, FrequencyTargetField, HeightRuleField

__all__ = ["CASES", "ControlConfig", "CustomWaveCase", "WaveCaseConfig", "WaveStudyConfig", "case_job", "case_summary",
           "example_runs", "paired_gain", "run_study", "wave_case_chunk"]

CASES = ("a", "b", "c", "d", "e", "f")
CaseName = Literal["a", "b", "c", "d", "e", "f"]
VARIANTS = ("uncontrolled", "controlled")
STATISTIC = ("estimate", "low", "high")
ROTATING = 0.5  # R above which a run counts as rotating (spec: "fraction with R > 0.5")


class ControlConfig(Config):
    """The wait-and-act controller's readings (spec defaults; gain k from Table 6.1 unless set)."""

    gain: pydantic.NonNegativeFloat | None = None  # k [1/s^2]; None: the case's k (10)
    gain_reading: Literal["k_over_wn2", "k_over_wn", "k"] = "k_over_wn2"  # k_nd = k / w_n^2 (spec), k / w_n, or k
    e_min: float = pydantic.Field(-math.pi / 2, ge=-math.pi, le=0.0)  # [rad]
    push: Literal["along_motion", "literal"] = "along_motion"  # push along the motion, or Eq. 6.18 as printed (brakes)
    smoothing: pydantic.PositiveFloat = 3.0  # keep nu_k <= smoothing x nu_peak
    hysteresis: pydantic.NonNegativeFloat = 0.1  # crossing thresholds, in sigma of the smoothed wave
    motor_limit: pydantic.PositiveFloat | None = None  # |u| limit [1]; None: unlimited


class CustomWaveCase(Config):
    """A wave case of one's own beside the Table 6.1 rows: a name and the four values of a row.

    Attributes
    ----------
    name : str
        The case's label in the Dataset and in the quantities (not a Table 6.1 letter a-f).
    p : float
        Forcing amplitude p [1] (wave height over pendulum length).
    cutoff_rad_s : float
        Cut-off frequency w_r of the scaled wave [rad/s] (rig time).
    components : int
        Number of wave components r (>= 2).
    gain_per_s2 : float
        Wait-and-act gain k [1/s^2] (Table 6.1's k; ``control.gain`` overrides it as for the rows).
    """

    name: str = pydantic.Field(pattern=r"^[A-Za-z0-9_]+$", min_length=1, max_length=40)  # the case's label
    p: pydantic.PositiveFloat  # forcing amplitude p, wave height over pendulum length [1]
    cutoff_rad_s: pydantic.PositiveFloat  # cut-off frequency w_r of the scaled wave (rig time)
    components: int = pydantic.Field(ge=2, le=1000)  # number of wave components r
    gain_per_s2: pydantic.NonNegativeFloat = 10.0  # wait-and-act gain k [1/s^2] (control.gain overrides it)

    @pydantic.field_validator("name")
    @classmethod
    def _not_a_row(cls, name: str) -> str:
        if name in CASES:
            raise ValueError("a name other than the Table 6.1 cases a-f (letters, digits, _)")
        return name


class WaveCaseConfig(Config):
    """One case: its wave, the pendulum, the run and the controller (SI; p, gamma, R non-dimensional)."""

    case: str = "d"  # the case's label
    p: pydantic.PositiveFloat = 0.1774  # forcing amplitude p, wave height over pendulum length [1]
    cutoff_rad_s: pydantic.PositiveFloat = 60.0  # w_r of Table 6.1, a rig cut-off
    components: int = pydantic.Field(10, ge=2, le=1000)  # number of wave components r
    gain: pydantic.NonNegativeFloat = 10.0  # k of Table 6.1 [1/s^2]
    control: ControlConfig = ControlConfig()
    gamma: pydantic.NonNegativeFloat = WAVE_GAMMA  # nondimensional damping gamma = c / (m w_n) [1]
    length_m: pydantic.PositiveFloat = RIG_LENGTH  # pendulum length l [m]: w_n = sqrt(g / l) scales the wave
    duration_s: pydantic.PositiveFloat = 100.0  # rig time of each run
    step_s: pydantic.PositiveFloat = 1e-3  # fixed integration step (rig time)
    initial: Literal["random", "rotating", "rest"] = "random"  # initial state: random, rotating (0, 2) or at rest
    amplitude_rule: AmplitudeRuleField = "upper_edge"
    frequency_target: FrequencyTargetField = "dominant"
    height: HeightRuleField = "realised"

    @pydantic.model_validator(mode="after")
    def _step_fits(self) -> "WaveCaseConfig":
        self.require_order("step_s", "duration_s", unit="s")  # at least one step
        return self

    def wave(self) -> ScaledWave:
        """The scaled wave of this case (b_k, nu_k on tau)."""
        return table_6_1_wave(self.p, self.cutoff_rad_s, self.components, frequency_target=self.frequency_target,
                              height=self.height, amplitude_rule=self.amplitude_rule, length=self.length_m)

    def row(self) -> tuple[float, float, int]:
        """(p, w_r [rad/s], r): what decides whether the wave can be scaled."""
        return (self.p, self.cutoff_rad_s, self.components)

    def pendulum(self) -> PendulumParams:
        """The pendulum of this case (SI): length l, damping gamma w_n."""
        return PendulumParams(length=self.length_m).with_gamma(self.gamma)

    def model_parameters(self) -> dict:
        """The parameter sets of this case's runs: pendulum, wave and controller."""
        return {"pendulum": self.pendulum(), f"wave_{self.case}": self.wave(), f"control_{self.case}": self.controller()}

    def controller(self) -> PredictiveControl:
        c = self.control
        return PredictiveControl(gain=self.gain if c.gain is None else c.gain, gain_reading=c.gain_reading,
                                 e_min=c.e_min, push=c.push, smoothing=c.smoothing, hysteresis=c.hysteresis,
                                 motor_limit=c.motor_limit)


class WaveStudyConfig(Config):
    """Figs 6.23-6.24: the Table 6.1 cases, N realisations each, uncontrolled and controlled."""

    cases: tuple[CaseName, ...] = CASES  # Table 6.1 rows
    custom_cases: tuple[CustomWaveCase, ...] = ()  # cases of one's own, after the rows
    realisations: int = pydantic.Field(1000, ge=2, le=10_000_000)  # wave realisations per case
    control: ControlConfig = ControlConfig()
    gamma: pydantic.NonNegativeFloat = WAVE_GAMMA  # nondimensional damping gamma = c / (m w_n) [1]
    length_m: pydantic.PositiveFloat = RIG_LENGTH  # pendulum length l [m]
    duration_s: pydantic.PositiveFloat = 100.0  # 100 s of rig time (tau2 = 601.7)
    step_s: pydantic.PositiveFloat = 1e-3  # fixed integration step (rig time)
    initial: Literal["random", "rotating", "rest"] = "random"  # initial state: random, rotating (0, 2) or at rest
    amplitude_rule: AmplitudeRuleField = "upper_edge"
    frequency_target: FrequencyTargetField = "dominant"
    height: HeightRuleField = "realised"
    examples: int = pydantic.Field(1, ge=0, le=20)  # members 0..examples-1 of each case, recorded
    record_every: int = pydantic.Field(100, ge=1)  # steps between recorded samples of the examples
    confidence: float = pydantic.Field(0.95, gt=0.0, lt=1.0)  # confidence level of the intervals [1]
    r_bins: int = pydantic.Field(60, ge=2)  # histogram bins of R over [0, r_max]
    r_max: pydantic.PositiveFloat = 1.8  # the widest R axis of Fig. 6.23
    effort_bins: int = pydantic.Field(40, ge=2)  # histogram bins of the effort over [0, effort_max]
    effort_max: pydantic.PositiveFloat = 0.04  # the effort axis of Fig. 6.24
    kde_points: int = pydantic.Field(181, ge=2)  # points of each density estimate over its axis
    bootstrap: int = pydantic.Field(200, ge=10)  # bootstrap resamples of the density estimates' bands
    seed: int = pydantic.Field(6023, ge=0)  # seed of the waves' phases and the initial states

    @pydantic.field_validator("cases")
    @classmethod
    def _distinct(cls, cases: tuple[str, ...]) -> tuple[str, ...]:
        return distinct(cases, "a Table 6.1 case 'a'-'f'")  # one job and one coordinate per case

    @pydantic.field_validator("custom_cases")
    @classmethod
    def _distinct_names(cls, cases: tuple[CustomWaveCase, ...]) -> tuple[CustomWaveCase, ...]:
        return distinct_names(cases, "case")

    @pydantic.model_validator(mode="after")
    def _cases_run(self) -> "WaveStudyConfig":
        # what each case's job checks when it starts, checked now: the step, and a wave whose scaling
        # holds (with amplitude_rule = 'midpoint' w_1 is not the dominant component of the wave)
        self.require_order("step_s", "duration_s", unit="s")
        self.require(bool(self.cases or self.custom_cases), {
            "cases": "at least one Table 6.1 case 'a'-'f' (or a custom_cases entry)",
            "custom_cases": "at least one case (or a Table 6.1 case in cases)"})
        for case in self.case_names():
            problem = _wave_problem(self.case_config(case).row(), self.amplitude_rule, self.frequency_target,
                                    self.height, self.length_m)
            if problem is not None:
                rules = f"amplitude_rule = {self.amplitude_rule!r}, frequency_target = {self.frequency_target!r}"
                self.require(False, {
                    "amplitude_rule": f"a rule under which the wave of case {case} scales with "
                                      f"frequency_target = {self.frequency_target!r} (frequency_target allows only "
                                      f"{problem})",
                    "frequency_target": f"{problem} (case {case})",
                    "height": f"a height for which the wave of case {case} scales with {rules}"})
        return self

    def case_names(self) -> list[str]:
        """The cases run, in order: the Table 6.1 rows, then the custom cases."""
        return [*self.cases, *(c.name for c in self.custom_cases)]

    def case_config(self, case: str) -> WaveCaseConfig:
        """The job config of one case (its Table 6.1 row or custom values, plus the common settings)."""
        custom = {c.name: c for c in self.custom_cases}
        if case in custom:
            c = custom[case]
            values = {"p": c.p, "cutoff_rad_s": c.cutoff_rad_s, "components": c.components, "gain": c.gain_per_s2}
        else:
            row = table_6_1()[case]
            values = {"p": row.p, "cutoff_rad_s": row.cutoff_rad_s, "components": row.components, "gain": row.gain}
        return WaveCaseConfig(case=case, **values, control=self.control, gamma=self.gamma, length_m=self.length_m,
                              duration_s=self.duration_s, step_s=self.step_s, initial=self.initial,
                              amplitude_rule=self.amplitude_rule, frequency_target=self.frequency_target,
                              height=self.height)

    def model_parameters(self) -> dict:
        """The parameter sets of the runs: the pendulum, and each case's wave and controller."""
        out: dict = {}
        for case in self.case_names():
            out |= self.case_config(case).model_parameters()
        return out


@functools.lru_cache(maxsize=256)
def _wave_problem(row: tuple[float, float, int], amplitude_rule: str, frequency_target: str, height: str,
                  length: float = RIG_LENGTH) -> str | None:
    """Why the scaled wave of a case (p, w_r, r) cannot be built with these readings (None: it can)."""
    p, cutoff, components = row
    try:
        table_6_1_wave(p, cutoff, components, frequency_target=frequency_target, height=height,
                       amplitude_rule=amplitude_rule, length=length)
    except ConfigError as error:
        return error.allowed
    return None


MEMBER_VARIABLES = (
    Variable("theta0", "rad", "initial angle theta0"),
    Variable("velocity0", "1", "initial non-dimensional velocity theta'0 = omega0 / w_n"),
    Variable("rotation_uncontrolled", "1", "rotation number R without control (Eq. 6.16)"),
    Variable("rotation_controlled", "1", "rotation number R with the wait-and-act controller (Eq. 6.16)"),
    Variable("theta_end_uncontrolled", "rad", "final unwrapped angle without control"),
    Variable("theta_end_controlled", "rad", "final unwrapped angle with control"),
    Variable("effort", "1", "control effort: time average of |u| (u = motor torque / m g l)"),
    Variable("pushes", "1", "pushes applied (peaks with e_min < e <= 0)"),
    Variable("decisions", "1", "predictions evaluated (major peak-valley pairs reached)"),
    Variable("steps_uncontrolled", "1", "RK4 steps integrated without control"),
    Variable("steps_controlled", "1", "RK4 steps integrated with control, predictions and re-runs included"),
    Variable("status_uncontrolled", "1", "status code without control (0 = SUCCESS)"),
    Variable("status_controlled", "1", "status code with control (0 = SUCCESS)"),
)


def _members(config: WaveCaseConfig, members: NDArray[np.int64], seed: int, **options) -> tuple[WaveRuns, ScaledWave]:
    wave = config.wave()
    phases = member_phases(seed, members, wave.components.components)
    x0 = initial_states(seed, members, config.initial)
    runs = run_wave_pendulums(wave, phases, x0, config.controller(), gamma=config.gamma, step_s=config.step_s,
                              duration_s=config.duration_s, **options)
    return runs, wave


def wave_case_chunk(config: WaveCaseConfig, members: np.ndarray, seed: int) -> dict[str, np.ndarray]:
    """Members (realisations) of one case: both runs of each, summaries only (the job's ``run_chunk``)."""
    runs, _ = _members(config, np.asarray(members, dtype=np.int64), seed, workers=task_threads())
    return {
        "theta0": runs.theta0, "velocity0": runs.velocity0,
        "rotation_uncontrolled": runs.rotation[:, 0], "rotation_controlled": runs.rotation[:, 1],
        "theta_end_uncontrolled": runs.theta_end[:, 0], "theta_end_controlled": runs.theta_end[:, 1],
        "effort": runs.effort, "pushes": runs.pushes, "decisions": runs.decisions,
        "steps_uncontrolled": runs.steps[:, 0], "steps_controlled": runs.steps[:, 1],
        "status_uncontrolled": runs.status[:, 0], "status_controlled": runs.status[:, 1],
    }


def case_job(config: WaveCaseConfig, realisations: int, seed: int) -> Job:
    """The job of one case: ``realisations`` members, named ``wave_pendulum.case_<case>``."""
    return Job(f"wave_pendulum.case_{config.case}", config, realisations, seed, wave_case_chunk,
               MEMBER_VARIABLES)


def example_runs(config: WaveCaseConfig, members, seed: int, *, record_every: int = 100,
                 workers: int | None = None) -> tuple[WaveRuns, ScaledWave, NDArray[np.float64]]:
    """Members run again with time series recorded (the same numbers as in the job).

    Returns
    -------
    runs : WaveRuns
        With ``records`` for every member given.
    wave : ScaledWave
    phases : ndarray, shape (members, r)
        phi_k [rad], for evaluating the wave itself (:func:`rigdyn.waves.elevation`).
    """
    index = np.atleast_1d(np.asarray(members, dtype=np.int64))
    runs, wave = _members(config, index, seed, record=np.arange(index.size), record_every=record_every,
                          workers=workers)
    return runs, wave, member_phases(seed, index, wave.components.components)


def paired_gain(before: NDArray, after: NDArray, confidence: float = 0.95) -> tuple[float, float, float]:
    """Mean of after - before over paired members, with its t interval: (estimate, low, high)."""
    d = np.asarray(after, float) - np.asarray(before, float)
    if np.ptp(d) == 0:
        return float(d[0]), float(d[0]), float(d[0])
    est = mean_interval(d, confidence=confidence)
    return est.mean, est.low, est.high


def case_summary(r_unc: NDArray, r_ctl: NDArray, effort: NDArray, confidence: float = 0.95) -> dict:
    """Summary statistics of one case, each (estimate, low, high) at ``confidence``.

    Keys: ``mean_R`` and ``median_R`` and ``fraction_R_gt_half`` (each a pair: uncontrolled, controlled),
    ``mean_effort``, ``gain_mean_R`` and ``gain_fraction_R_gt_half`` (paired: controlled - uncontrolled).
    """
    def mean(x):
        if np.ptp(x) == 0:
            return (float(x[0]),) * 3
        e = mean_interval(x, confidence=confidence)
        return e.mean, e.low, e.high

    def fraction(x):
        e = proportion_interval(int(np.count_nonzero(x > ROTATING)), int(x.size), confidence=confidence)
        return e.proportion, e.low, e.high

    def median(x):
        e = quantile_interval(x, 0.5, confidence=confidence)
        return e.value, e.low, e.high

    return {
        "mean_R": (mean(r_unc), mean(r_ctl)),
        "median_R": (median(r_unc), median(r_ctl)),
        "fraction_R_gt_half": (fraction(r_unc), fraction(r_ctl)),
        "mean_effort": mean(effort),
        "gain_mean_R": paired_gain(r_unc, r_ctl, confidence),
        "gain_fraction_R_gt_half": paired_gain(r_unc > ROTATING, r_ctl > ROTATING, confidence),
    }


def _attrs(units: str, long_name: str) -> dict[str, str]:
    return {"units": units, "long_name": long_name}


def run_study(config: WaveStudyConfig, *, workers: int | None = None,
              execution: Execution | None = None) -> xr.Dataset:
    """Every case of the study, as one Dataset (per-member summaries, statistics, PDFs, examples).

    Parameters
    ----------
    config : WaveStudyConfig
    workers : int, optional
        Threads of the default in-process execution.
    execution : Execution, optional
        Executor, chunk size and store folder (resumable); default: in-process, in memory.

    Returns
    -------
    xarray.Dataset
        Dimensions ``case``, ``member``, ``variant`` (uncontrolled, controlled), ``statistic``
        (estimate, low, high), the PDF axes, and ``example``, ``time`` for the recorded examples.
        Attributes: the seed, the random streams and each case job's config hash.
    """
    execution = execution or Execution.local(workers)
    cases = config.case_names()
    arrays, seconds, hashes = {}, {}, {}
    for case in cases:
        job = case_job(config.case_config(case), config.realisations, config.seed)
        result = execution.run(job)
        arrays[case], seconds[case], hashes[case] = result.arrays, result.seconds, job.config_hash
    ds = _member_dataset(config, cases, arrays)
    ds = ds.merge(_summary_dataset(ds, config.confidence)).merge(_pdf_dataset(ds, config))
    ds["seconds"] = ("case", [seconds[c] for c in cases], _attrs("s", "wall time of the case's job"))
    if config.examples:
        ds = ds.merge(_examples(config, cases, workers))
    wn = config.case_config(cases[0]).wave().natural_frequency
    ds.attrs.update(seed=config.seed, study_config=config.model_dump_json(), phase_stream=PHASE_STREAM,
                    initial_angle_stream=INITIAL_ANGLE_STREAM, initial_rate_stream=INITIAL_RATE_STREAM,
                    kde_bootstrap_seed=config.seed, natural_frequency_rad_s=wn, peak_frequency_tau=PEAK_FREQUENCY,
                    duration_tau=wn * config.duration_s,
                    job_config_hashes=" ".join(f"{c}:{hashes[c]}" for c in cases))
    return ds


def _member_dataset(config: WaveStudyConfig, cases: list[str], arrays: dict) -> xr.Dataset:
    """The jobs' per-member arrays on (case, [variant,] member), with the cases' parameters."""
    def stack(name, dtype=float):
        return np.stack([np.asarray(arrays[c][name], dtype=dtype) for c in cases])

    def both(name, dtype=float):
        return np.stack([stack(f"{name}_uncontrolled", dtype), stack(f"{name}_controlled", dtype)], axis=1)

    rows = [config.case_config(c) for c in cases]
    cm, cvm = ("case", "member"), ("case", "variant", "member")
    return xr.Dataset(
        {"p": ("case", [r.p for r in rows], _attrs("1", "forcing amplitude p (Table 6.1)")),
         "cutoff": ("case", [r.cutoff_rad_s for r in rows], _attrs("rad/s", "cut-off frequency w_r (Table 6.1)")),
         "components": ("case", [r.components for r in rows], _attrs("1", "number of wave components r (Table 6.1)")),
         "gain_nondimensional": ("case", [r.controller().nondimensional_gain(r.wave().natural_frequency) for r in rows],
                                 _attrs("1", "controller gain k_nd")),
         "rotation_number": (cvm, both("rotation"), _attrs("1", "rotation number R (Eq. 6.16)")),
         "effort": (cm, stack("effort"), _attrs("1", "control effort: time average of |u|")),
         "theta0": (cm, stack("theta0"), _attrs("rad", "initial angle theta0")),
         "velocity0": (cm, stack("velocity0"), _attrs("1", "initial non-dimensional velocity theta'0")),
         "pushes": (cm, stack("pushes", np.int64), _attrs("1", "pushes applied")),
         "decisions": (cm, stack("decisions", np.int64), _attrs("1", "predictions evaluated")),
         "steps": (cvm, both("steps", np.int64),
                   _attrs("1", "RK4 steps integrated (predictions and re-runs included)")),
         "status": (cvm, both("status", np.int64), _attrs("1", "status code (0 = SUCCESS)"))},
        coords={"case": ("case", cases, _attrs("1", "Table 6.1 case")),
                "member": ("member", np.arange(config.realisations), _attrs("1", "realisation index")),
                "variant": ("variant", list(VARIANTS), _attrs("1", "without or with the wait-and-act controller"))})


def _summary_dataset(ds: xr.Dataset, confidence: float) -> xr.Dataset:
    """:func:`case_summary` of every case, each with its interval on a ``statistic`` axis."""
    rotation, effort = ds["rotation_number"].values, ds["effort"].values
    summaries = [case_summary(rotation[i, 0], rotation[i, 1], effort[i], confidence) for i in range(ds.sizes["case"])]

    def per(key):
        return np.array([s[key] for s in summaries])

    stat, cs = ("case", "variant", "statistic"), ("case", "statistic")
    return xr.Dataset(
        {"mean_R": (stat, per("mean_R"), _attrs("1", "mean of R with t interval")),
         "median_R": (stat, per("median_R"), _attrs("1", "median of R with distribution-free interval")),
         "fraction_R_gt_half": (stat, per("fraction_R_gt_half"), _attrs("1", "fraction with R > 0.5, Wilson interval")),
         "mean_effort": (cs, per("mean_effort"), _attrs("1", "mean control effort with t interval")),
         "gain_mean_R": (cs, per("gain_mean_R"), _attrs("1", "mean of R controlled - R uncontrolled (paired)")),
         "gain_fraction_R_gt_half": (cs, per("gain_fraction_R_gt_half"),
                                     _attrs("1", "fraction with R > 0.5, controlled - uncontrolled (paired)"))},
        coords={"statistic": ("statistic", list(STATISTIC), _attrs("1", f"estimate and {confidence:.0%} interval"))})


def _density(samples: NDArray, edges: NDArray, grid: NDArray, config: WaveStudyConfig) -> tuple:
    """(histogram density, low, high), (KDE density, low, high), KDE bandwidth."""
    hist = histogram_density(samples, edges, confidence=config.confidence)
    if np.ptp(samples) == 0:  # all equal (e.g. every run at rest): a KDE has no bandwidth
        nan = np.full(grid.size, np.nan)
        return (hist.density, hist.low, hist.high), (nan, nan, nan), math.nan
    kde = kernel_density(samples, grid, confidence=config.confidence, n_boot=config.bootstrap, seed=config.seed)
    return (hist.density, hist.low, hist.high), (kde.density, kde.low, kde.high), kde.bandwidth


def _pdf_dataset(ds: xr.Dataset, config: WaveStudyConfig) -> xr.Dataset:
    """PDFs of R (per case and variant) and of the effort (per case): histograms and KDEs with intervals."""
    out = {}
    coords = {}
    for kind, samples, top, bins, lead in (
            ("R", ds["rotation_number"], config.r_max, config.r_bins, ("case", "variant")),
            ("effort", ds["effort"], config.effort_max, config.effort_bins, ("case",))):
        edges = np.linspace(0.0, top, bins + 1)
        grid = np.linspace(0.0, top, config.kde_points)
        flat = samples.values.reshape(-1, samples.sizes["member"])
        pdfs = [_density(row, edges, grid, config) for row in flat]
        shape = samples.shape[:-1]
        what = "R" if kind == "R" else "the effort"
        for part, axis, index in (("histogram", f"{kind}_bin", 0), ("kde", f"{kind}_grid", 1)):
            how = "histogram, Wilson interval per bin" if part == "histogram" else "Gaussian KDE, bootstrap band"
            for k, name in enumerate(("density", "density_low", "density_high")):
                values = np.array([pdf[index][k] for pdf in pdfs]).reshape(shape + (-1,))
                out[f"{kind}_{part}_{name}"] = (lead + (axis,), values,
                                                _attrs("1", f"PDF of {what} ({how}): {name.replace('_', ' ')}"))
        out[f"{kind}_kde_bandwidth"] = (lead, np.array([pdf[2] for pdf in pdfs]).reshape(shape),
                                        _attrs("1", f"KDE bandwidth of {what}"))
        out[f"{kind}_edges"] = (f"{kind}_edge", edges, _attrs("1", f"histogram bin edges of {what}"))
        coords[f"{kind}_bin"] = (f"{kind}_bin", 0.5 * (edges[1:] + edges[:-1]), _attrs("1", f"{what}, bin centre"))
        coords[f"{kind}_grid"] = (f"{kind}_grid", grid, _attrs("1", f"{what}, KDE grid"))
    return xr.Dataset(out, coords=coords)


def _examples(config: WaveStudyConfig, cases: list[str], workers: int | None) -> xr.Dataset:
    """Time series of members 0..examples-1 of each case (both variants), decimated."""
    index = np.arange(config.examples)
    theta, u, y, running = [], [], [], []
    for case in cases:
        runs, wave, phases = example_runs(config.case_config(case), index, config.seed,
                                          record_every=config.record_every, workers=workers)
        theta.append(runs.records[:, :, :, 0])
        u.append(runs.records[:, :, :, 2])
        y.append(elevation(wave.components, phases, runs.tau))
        running.append(np.moveaxis(running_rotation_number(runs.tau, np.moveaxis(runs.records[:, :, :, 0], 2, 0)),
                                   0, 2))
    tau = runs.tau
    dims = ("case", "example", "variant", "time")
    return xr.Dataset(
        {"example_theta": (dims, np.stack(theta), _attrs("rad", "angle theta (unwrapped) of the example runs")),
         "example_u": (dims, np.stack(u), _attrs("1", "control u = motor torque / m g l of the example runs")),
         "example_running_R": (dims, np.stack(running), _attrs("1", "running rotation number R(tau)")),
         "example_y": (("case", "example", "time"), np.stack(y), _attrs("1", "wave y = Y / l of the example runs"))},
        coords={"example": ("example", index, _attrs("1", "realisation index of the example")),
                "time": ("time", tau, _attrs("1", "non-dimensional time tau = w_n t"))})
