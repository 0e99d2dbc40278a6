"""The wait-and-act predictive controller of the wave-excited pendulum (thesis Sec. 6.10, Eqs 6.17-6.18).

Read as the spec (``pendulum.md``) reads it, on the non-dimensional Eq. 6.15
theta'' + gamma theta' + (1 + y''(tau)) sin theta = u (tau = w_n t, u = motor torque / m g l):

1. Smooth the wave: keep the components with nu_k <= 3 nu_peak (nu_peak = 2). Major peaks and
   valleys are the maximum and the minimum of the smoothed wave between successive zero crossings,
   a crossing counting once the wave passes +-0.1 sigma (sigma: the smoothed wave's standard
   deviation, sqrt(sum b_k^2 / 2) over the kept components), so peaks and valleys alternate.
2. At each major peak tau_p, predict theta_v = theta(tau_v) at the next major valley by integrating
   the uncontrolled model from the current state with the known future wave, with the same
   integrator (RK4 at the run's step, the same phasor forcing).
3. s = sgn(theta'(tau_p)); e = ((s theta_v) mod 2 pi) - pi in [-pi, pi).
4. If e_min < e <= 0: u = s k_nd |e| / (tau_v - tau_p), constant on [tau_p, tau_v) (along the motion);
   otherwise u = 0 until the next peak. ``push="literal"`` is Eq. 6.18 as printed, u = k sgn(theta') e /
   (t_v - t_p), which with e <= 0 brakes.
5. k_nd = k / w_n^2 (k = 10 of Table 6.1 read as a gain on an angular acceleration [1/s^2]), e_min = -pi/2;
   ``gain_reading`` selects k / w_n or k itself.
6. Control effort: the time average of |u| over the run.

The compiled loop. Members run in lanes of :data:`LANES`, structure of arrays, members innermost, so
the compiler vectorises the RK4 step (branch-free polynomial sine, phasor forcing) across lanes. Each
lane carries its own time index, so a lane can go back in time: at a peak it saves its state and
phasors and simply runs on uncontrolled (the prediction); at the valley it either keeps that run
(e outside the window: the prediction *is* the controlled trajectory, the same arithmetic) or restores
the peak state and runs the interval again with the push. A lane that reaches the end takes the next
member from the queue. Every member's numbers depend on its own inputs alone (renormalisation of the
phasors is tied to the member's own step index), so results are the same for any chunking or thread
count. Only a few selected members record time series; the rest keep on-the-fly summaries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from rigdyn.core.threads import run_blocks, thread_count
from rigdyn.errors import ConfigError, Status
from rigdyn.pendulum.lanes import FAST, LANES, RENORMALISE_EVERY, renormalise_lane, step_lanes
from rigdyn.pendulum.waves import PEAK_FREQUENCY, WAVE_GAMMA, nondimensional_step
from rigdyn.waves import ScaledWave

__all__ = ["GainReading", "PredictiveControl", "WaveRuns", "major_extrema", "phase_error",
           "push_torque", "run_wave_pendulums", "smoothing_mask", "wave_schedule"]

_NEVER = np.int64(2**62)
FREE, PREDICT, PUSH, IDLE = 0, 1, 2, -1
_SUCCESS, _NON_FINITE = int(Status.SUCCESS), int(Status.NON_FINITE)
DECISION_FIELDS = ("peak_step", "valley_step", "theta_peak", "velocity_peak", "theta_valley_predicted",
                   "error", "u")

GainReading = Literal["k_over_wn2", "k_over_wn", "k"]
PushDirection = Literal["along_motion", "literal"]


@dataclass(frozen=True)
class PredictiveControl:
    """Settings of the wait-and-act controller (defaults: the spec's readings).

    Parameters
    ----------
    gain : float
        k of Table 6.1 [1/s^2 under the default reading] (10).
    gain_reading : {'k_over_wn2', 'k_over_wn', 'k'}
        k_nd = k / w_n^2 (0.2762 for the rig), k / w_n, or k taken as non-dimensional.
    e_min : float
        Lower end of the acting window e_min < e <= 0 [rad], in [-pi, 0] (-pi/2).
    push : {'along_motion', 'literal'}
        u = +s k_nd |e| / dtau (spec) or Eq. 6.18 as printed, u = s k_nd e / dtau (brakes).
    smoothing : float
        Keep components with nu_k <= smoothing x nu_peak [1] (3).
    hysteresis : float
        Crossing thresholds +-hysteresis x sigma of the smoothed wave [1] (0.1).
    motor_limit : float or None
        Saturate |u| at this value [1]; None: no limit (the spec's pulses reach about 0.36).
    """

    gain: float = 10.0
    gain_reading: GainReading = "k_over_wn2"
    e_min: float = -math.pi / 2
    push: PushDirection = "along_motion"
    smoothing: float = 3.0
    hysteresis: float = 0.1
    motor_limit: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.gain) and self.gain >= 0):
            raise ConfigError("control.gain", self.gain, "a finite number >= 0")
        if self.gain_reading not in ("k_over_wn2", "k_over_wn", "k"):
            raise ConfigError("control.gain_reading", self.gain_reading, "'k_over_wn2', 'k_over_wn' or 'k'")
        if not -math.pi <= self.e_min <= 0:
            raise ConfigError("control.e_min", self.e_min, "an angle in [-pi, 0] [rad]")
        if self.push not in ("along_motion", "literal"):
            raise ConfigError("control.push", self.push, "'along_motion' or 'literal'")
        if not (math.isfinite(self.smoothing) and self.smoothing > 0):
            raise ConfigError("control.smoothing", self.smoothing, "a number > 0")
        if not (math.isfinite(self.hysteresis) and self.hysteresis >= 0):
            raise ConfigError("control.hysteresis", self.hysteresis, "a number >= 0")
        if self.motor_limit is not None and not self.motor_limit > 0:
            raise ConfigError("control.motor_limit", self.motor_limit, "a number > 0 or None")

    def nondimensional_gain(self, natural_frequency: float) -> float:
        """k_nd [1] for a pendulum of natural frequency w_n [rad/s]."""
        power = {"k_over_wn2": 2, "k_over_wn": 1, "k": 0}[self.gain_reading]
        return self.gain / natural_frequency**power

    def kernel_array(self, natural_frequency: float) -> NDArray[np.float64]:
        """[k_nd, e_min, push sign, |u| limit] for the compiled loop."""
        limit = math.inf if self.motor_limit is None else self.motor_limit
        sign = 1.0 if self.push == "along_motion" else -1.0
        return np.array([self.nondimensional_gain(natural_frequency), self.e_min, sign, limit])


# --- the controller's arithmetic (compiled; the Python names below call the same code) ---------------

@numba.njit(cache=True)
def _sign(v):
    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)


@numba.njit(cache=True)
def _phase_error(theta_valley, sense):
    return (sense * theta_valley) % (2.0 * math.pi) - math.pi


@numba.njit(cache=True)
def _push(error, sense, duration, ctl):
    """u on [tau_p, tau_v) from e, s and tau_v - tau_p; 0 outside the window e_min < e <= 0."""
    if sense == 0.0 or not (ctl[1] < error <= 0.0) or duration <= 0.0:
        return 0.0
    u = ctl[2] * sense * ctl[0] * abs(error) / duration
    return max(-ctl[3], min(ctl[3], u))


def phase_error(theta_valley: float, velocity_peak: float) -> float:
    """e = ((s theta_v) mod 2 pi) - pi [rad], s = sgn(theta'(tau_p)) (Eq. 6.17 as the spec reads it)."""
    return float(_phase_error(float(theta_valley), float(_sign(float(velocity_peak)))))


def push_torque(error: float, velocity_peak: float, duration_tau: float, control: PredictiveControl,
                natural_frequency: float) -> float:
    """The constant u [1] on [tau_p, tau_v) for error e [rad] and tau_v - tau_p [1] (Eq. 6.18, read)."""
    return float(_push(float(error), float(_sign(float(velocity_peak))), float(duration_tau),
                       control.kernel_array(natural_frequency)))


# --- major peaks and valleys of the smoothed wave ------------------------------------------------------

def smoothing_mask(wave: ScaledWave, control: PredictiveControl,
                   peak_frequency: float = PEAK_FREQUENCY) -> NDArray[np.bool_]:
    """Components kept by the smoothing: nu_k <= smoothing x nu_peak."""
    return wave.components.frequency <= control.smoothing * peak_frequency * (1 + 1e-12)


@numba.njit(cache=True)
def _emit(j, sign, index, first, pending, peaks, valleys, pairs, status):
    """A finished excursion of lane j: a peak (sign > 0) waits for the valley that follows it."""
    if first[j]:
        first[j] = False
        return
    if sign > 0:
        pending[j] = index
    elif pending[j] >= 0:
        q = pairs[j]
        if q < peaks.shape[1]:
            peaks[j, q] = pending[j]
            valleys[j, q] = index
            pairs[j] = q + 1
        else:
            status[j] = 1
        pending[j] = -1


@numba.njit(cache=True)
def _trigger(j, y, n, threshold, sign, extreme, where, first, pending, peaks, valleys, pairs, status):
    if sign[j] == 0.0:
        if abs(y) > threshold:  # the first excursion begins (it may have begun before tau = 0)
            sign[j] = 1.0 if y > 0 else -1.0
            extreme[j] = y
            where[j] = n
        return
    _emit(j, sign[j], where[j], first, pending, peaks, valleys, pairs, status)
    sign[j] = -sign[j]
    extreme[j] = y
    where[j] = n


@numba.njit(cache=True, nogil=True, fastmath=FAST)
def _schedule_block(b, amp, freq, phases, h, n_steps, threshold, peaks, valleys, pairs, status, lanes):
    """Peak/valley step pairs of block b, the members b lanes .. (b + 1) lanes - 1 (lanes = LANES), in
    lockstep, smoothed components only."""
    lo = b * lanes
    hi = min(phases.shape[0], lo + lanes)
    r = amp.shape[0]
    c = np.zeros((r, lanes))
    s = np.zeros((r, lanes))
    rc = np.cos(freq * h)
    rs = np.sin(freq * h)
    for k in range(r):
        for j in range(hi - lo):
            c[k, j] = math.cos(phases[lo + j, k])
            s[k, j] = math.sin(phases[lo + j, k])
    y = np.zeros(lanes)
    sign = np.zeros(lanes)
    extreme = np.zeros(lanes)
    where = np.zeros(lanes, np.int64)
    first = np.ones(lanes, np.bool_)
    pending = np.full(lanes, -1, np.int64)
    lane_peaks = np.zeros((lanes, peaks.shape[1]), np.int64)
    lane_valleys = np.zeros((lanes, peaks.shape[1]), np.int64)
    lane_pairs = np.zeros(lanes, np.int64)
    lane_status = np.zeros(lanes, np.int64)
    flip = np.zeros(lanes, np.bool_)
    for n in range(n_steps + 1):
        for j in range(lanes):
            y[j] = 0.0
        for k in range(r):
            a, cr, sr = amp[k], rc[k], rs[k]
            for j in range(lanes):
                cc, ss = c[k, j], s[k, j]
                y[j] += a * cc
                c[k, j] = cc * cr - ss * sr
                s[k, j] = ss * cr + cc * sr
        found = False
        for j in range(lanes):
            sg = sign[j]
            v = y[j]
            better = sg * v > sg * extreme[j]
            extreme[j] = v if better else extreme[j]
            where[j] = n if better else where[j]
            f = (sg * v < -threshold) | ((sg == 0.0) & (abs(v) > threshold))
            flip[j] = f
            found |= f
        if found:
            for j in range(hi - lo):
                if flip[j]:
                    _trigger(j, y[j], n, threshold, sign, extreme, where, first, pending, lane_peaks,
                             lane_valleys, lane_pairs, lane_status)
        if (n + 1) % RENORMALISE_EVERY == 0:
            for k in range(r):
                for j in range(lanes):
                    g = 1.5 - 0.5 * (c[k, j] * c[k, j] + s[k, j] * s[k, j])
                    c[k, j] *= g
                    s[k, j] *= g
    for j in range(hi - lo):
        pairs[lo + j] = lane_pairs[j]
        status[lo + j] = lane_status[j]
        for q in range(lane_pairs[j]):
            peaks[lo + j, q] = lane_peaks[j, q]
            valleys[lo + j, q] = lane_valleys[j, q]


def wave_schedule(wave: ScaledWave, phases: ArrayLike, control: PredictiveControl, *, step_tau: float,
                  n_steps: int, peak_frequency: float = PEAK_FREQUENCY,
                  workers: int | None = None) -> tuple[NDArray, NDArray, NDArray]:
    """Major peak and valley step indices of each member's smoothed wave on the grid n h, n = 0..n_steps.

    The first excursion (which may have begun before tau = 0) and the last unfinished one are left
    out; a peak counts only with the valley after it, so pair q is (peak q, the valley that follows).

    Parameters
    ----------
    wave : ScaledWave
        b_k, nu_k [1].
    phases : array_like, shape (members, r)
        phi_k [rad].
    control : PredictiveControl
        Smoothing and hysteresis.
    step_tau : float
        h [1].
    n_steps : int
        Steps of the run.
    peak_frequency : float
        nu_peak [1] of the smoothing's cut-off.
    workers : int, optional
        Threads (default: numba's thread count for the calling thread); the numbers do not depend on it.

    Returns
    -------
    peaks, valleys : ndarray of int, shape (members, capacity)
        Step indices, the first ``pairs[m]`` entries valid.
    pairs : ndarray of int, shape (members,)
    """
    phi = np.ascontiguousarray(np.atleast_2d(phases), dtype=float)
    keep = smoothing_mask(wave, control, peak_frequency)
    if not keep.any():
        raise ConfigError("control.smoothing", control.smoothing, "a value that keeps at least one component")
    amp = np.ascontiguousarray(wave.components.amplitude[keep])
    freq = np.ascontiguousarray(wave.components.frequency[keep])
    threshold = control.hysteresis * math.sqrt(float(np.sum(amp**2)) / 2)
    capacity = int(freq.max() * n_steps * step_tau / math.pi) + 4
    m = phi.shape[0]
    peaks = np.zeros((m, capacity), np.int64)
    valleys = np.zeros((m, capacity), np.int64)
    pairs = np.zeros(m, np.int64)
    status = np.zeros(m, np.int64)
    run_blocks(_schedule_block, -(-m // LANES), (amp, freq, np.ascontiguousarray(phi[:, keep]), float(step_tau),
                                                 int(n_steps), threshold, peaks, valleys, pairs, status, LANES),
               workers)
    if status.any():  # cannot happen: the capacity bounds the zeros of the fastest kept component
        raise RuntimeError("wave_schedule: more excursions than the capacity")
    return peaks, valleys, pairs


def major_extrema(y: ArrayLike, threshold: float) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Reference (plain Python) of the schedule on a sampled signal: (peak indices, valley indices).

    Same rule as the compiled loop: Schmitt-trigger crossings at +-threshold, the extreme of each
    excursion between crossings, the first excursion and the unfinished last one left out; the
    returned peaks are those followed by a valley, paired element by element."""
    values = np.asarray(y, dtype=float)
    sign, extreme, where, first, pending = 0.0, 0.0, 0, True, -1
    peaks, valleys = [], []
    for n, v in enumerate(values):
        if sign * v > sign * extreme:
            extreme, where = v, n
        if sign == 0.0:
            if abs(v) > threshold:
                sign, extreme, where = math.copysign(1.0, v), v, n
            continue
        if sign * v < -threshold:
            if first:
                first = False
            elif sign > 0:
                pending = where
            elif pending >= 0:
                peaks.append(pending)
                valleys.append(where)
                pending = -1
            sign, extreme, where = -sign, v, n
    return np.array(peaks, np.int64), np.array(valleys, np.int64)


# --- the lane loop ---------------------------------------------------------------------------------------

@numba.njit(cache=True)
def _record(slot, n, every, j, th, om, u, c, amp2, rec):
    """Write lane j's (theta, theta', u, y'') at step n into its record slot (a re-run overwrites)."""
    if slot >= 0 and n % every == 0:
        y2 = 0.0
        for k in range(amp2.shape[0]):
            y2 -= amp2[k] * c[k, j]
        rec[slot, n // every, 0] = th[j]
        rec[slot, n // every, 1] = om[j]
        rec[slot, n // every, 2] = u[j]
        rec[slot, n // every, 3] = y2


@numba.njit(cache=True)
def _next_event(n, n_steps, every, slot, mode, pair, pairs, peaks, valleys):
    """The next step at which the lane needs attention: end, renormalisation, record, peak or valley."""
    nxt = min(n_steps, (n // RENORMALISE_EVERY + 1) * RENORMALISE_EVERY)
    if slot >= 0:
        nxt = min(nxt, (n // every + 1) * every)
    if mode == FREE and pair < pairs:
        nxt = min(nxt, peaks[pair])
    elif mode == PREDICT or mode == PUSH:
        nxt = min(nxt, valleys[pair])
    return nxt


@numba.njit(cache=True, nogil=True, fastmath=FAST)  # FAST: the inlined lane step keeps its contraction
def _run_group(g, groups, task_member, task_control, task_record, phases, x0, peaks, valleys, pairs, amp2, rc,
               rs, gamma, h, n_steps, ctl, every, theta_end, velocity_end, effort, pushes, decisions, steps,
               status, rec, log, log_count, lanes):
    """Group g of ``groups``: its share of the tasks through ``lanes`` (= LANES) lanes, each lane a state
    machine (module docstring):

    FREE (u = 0) -> at a major peak: save state and phasors -> PREDICT (u = 0, the prediction) -> at the
    valley: e, u from the predicted theta; u = 0: back to FREE (the prediction was the run), else restore
    the peak and -> PUSH (u held) -> at the valley: FREE. At the last step the lane writes its task's
    summaries and loads the next task."""
    lo = g * task_member.shape[0] // groups
    hi = (g + 1) * task_member.shape[0] // groups
    r = amp2.shape[0]
    th, om, u = np.zeros(lanes), np.zeros(lanes), np.zeros(lanes)
    c, s = np.zeros((r, lanes)), np.zeros((r, lanes))
    c_at_peak, s_at_peak = np.zeros((r, lanes)), np.zeros((r, lanes))
    th_at_peak, om_at_peak = np.zeros(lanes), np.zeros(lanes)
    f0, fh, f1 = np.zeros(lanes), np.zeros(lanes), np.zeros(lanes)
    n = np.zeros(lanes, np.int64)
    nxt = np.full(lanes, _NEVER, np.int64)
    task = np.full(lanes, -1, np.int64)
    mode = np.full(lanes, IDLE, np.int64)
    pair = np.zeros(lanes, np.int64)
    used = np.zeros(lanes)
    count = np.zeros((lanes, 3), np.int64)  # pushes, decisions, lane steps
    queue = lo
    active = 0
    for j in range(lanes):
        if queue < hi:
            queue = _load(j, queue, task_member, task_control, task_record, phases, x0, pairs, peaks, valleys,
                          n_steps, every, th, om, u, c, s, n, nxt, task, mode, pair, used, count, amp2, rec)
            active += 1
    while active > 0:
        step_lanes(th, om, u, c, s, amp2, rc, rs, gamma, h, f0, fh, f1)
        for j in range(lanes):
            n[j] += 1
            if n[j] != nxt[j]:
                continue
            t = task[j]
            m = task_member[t]
            slot = task_record[t]
            nn = n[j]
            if nn % RENORMALISE_EVERY == 0:
                renormalise_lane(c, s, j)
            _record(slot, nn, every, j, th, om, u, c, amp2, rec)
            if nn == n_steps:
                count[j, 2] += nn
                theta_end[t], velocity_end[t] = th[j], om[j]
                effort[t] = used[j] / (n_steps * h)
                pushes[t], decisions[t], steps[t] = count[j, 0], count[j, 1], count[j, 2]
                status[t] = _SUCCESS if math.isfinite(th[j]) and math.isfinite(om[j]) else _NON_FINITE
                if queue < hi:
                    queue = _load(j, queue, task_member, task_control, task_record, phases, x0, pairs, peaks,
                                  valleys, n_steps, every, th, om, u, c, s, n, nxt, task, mode, pair, used,
                                  count, amp2, rec)
                else:
                    task[j], mode[j], nxt[j] = -1, IDLE, _NEVER
                    th[j], om[j], u[j] = 0.0, 0.0, 0.0
                    for k in range(r):
                        c[k, j], s[k, j] = 0.0, 0.0
                    active -= 1
                continue
            q = pair[j]
            if mode[j] == FREE and q < pairs[m] and nn == peaks[m, q]:
                th_at_peak[j], om_at_peak[j] = th[j], om[j]  # save, then run on uncontrolled: the prediction
                for k in range(r):
                    c_at_peak[k, j], s_at_peak[k, j] = c[k, j], s[k, j]
                mode[j] = PREDICT
            elif mode[j] == PREDICT and nn == valleys[m, q]:
                sense = _sign(om_at_peak[j])
                error = _phase_error(th[j], sense)
                duration = (valleys[m, q] - peaks[m, q]) * h
                push = _push(error, sense, duration, ctl)
                count[j, 1] += 1
                if slot >= 0 and log_count[slot] < log.shape[1]:
                    e = log_count[slot]
                    log[slot, e, 0], log[slot, e, 1] = peaks[m, q], valleys[m, q]
                    log[slot, e, 2], log[slot, e, 3], log[slot, e, 4] = th_at_peak[j], om_at_peak[j], th[j]
                    log[slot, e, 5], log[slot, e, 6] = error, push
                    log_count[slot] = e + 1
                if push != 0.0:  # back to the peak, run the interval again with the push
                    count[j, 2] += nn - peaks[m, q]
                    th[j], om[j], n[j] = th_at_peak[j], om_at_peak[j], peaks[m, q]
                    for k in range(r):
                        c[k, j], s[k, j] = c_at_peak[k, j], s_at_peak[k, j]
                    u[j] = push
                    used[j] += abs(push) * duration
                    count[j, 0] += 1
                    mode[j] = PUSH
                    _record(slot, n[j], every, j, th, om, u, c, amp2, rec)
                else:
                    mode[j] = FREE
                    pair[j] = q + 1
            elif mode[j] == PUSH and nn == valleys[m, q]:
                u[j] = 0.0
                mode[j] = FREE
                pair[j] = q + 1
                _record(slot, nn, every, j, th, om, u, c, amp2, rec)
            nxt[j] = _next_event(n[j], n_steps, every, slot, mode[j], pair[j], pairs[m], peaks[m], valleys[m])


@numba.njit(cache=True)
def _load(j, queue, task_member, task_control, task_record, phases, x0, pairs, peaks, valleys, n_steps, every,
          th, om, u, c, s, n, nxt, task, mode, pair, used, count, amp2, rec):
    """Put task ``queue`` into lane j at tau = 0; return the next queue position."""
    m = task_member[queue]
    task[j] = queue
    th[j], om[j], u[j] = x0[m, 0], x0[m, 1], 0.0
    for k in range(c.shape[0]):
        c[k, j] = math.cos(phases[m, k])
        s[k, j] = math.sin(phases[m, k])
    n[j] = 0
    mode[j] = FREE
    pair[j] = 0 if task_control[queue] else pairs[m]  # an uncontrolled lane has no peaks left to act on
    used[j] = 0.0
    count[j, 0], count[j, 1], count[j, 2] = 0, 0, 0
    slot = task_record[queue]
    # n[j] and mode[j] (0 and FREE) rather than literals, which would compile both callees once more
    _record(slot, n[j], every, j, th, om, u, c, amp2, rec)
    nxt[j] = _next_event(n[j], n_steps, every, slot, mode[j], pair[j], pairs[m], peaks[m], valleys[m])
    return queue + 1


@dataclass(frozen=True)
class WaveRuns:
    """Members of a wave-excited pendulum ensemble, uncontrolled (variant 0) and controlled (variant 1).

    Attributes
    ----------
    theta0, velocity0 : ndarray, shape (members,)
        Initial theta [rad] and theta' [1].
    theta_end, velocity_end : ndarray, shape (members, 2)
        Final (unwrapped) theta [rad] and theta' [1] per variant; NaN for a variant not run.
    rotation : ndarray, shape (members, 2)
        R [1] (Eq. 6.16).
    effort : ndarray, shape (members,)
        Time average of |u| [1] of the controlled run.
    pushes, decisions, major_peaks : ndarray of int, shape (members,)
        Pushes applied, predictions evaluated (valleys reached), peak/valley pairs in the schedule
        (0 when no controlled variant ran: the schedule is then not computed).
    steps : ndarray of int, shape (members, 2)
        RK4 steps integrated per variant, predictions and re-runs included.
    status : ndarray of int, shape (members, 2)
        :class:`~rigdyn.errors.Status` per variant (-1: not run).
    tau : ndarray, shape (n_save,)
        Record times [1] (tau = w_n t).
    records : ndarray, shape (n_recorded, 2, n_save, 4)
        For ``record`` members: theta [rad], theta' [1], u [1], y'' [1] per variant.
    decision_log : ndarray, shape (n_recorded, capacity, 7)
        Controlled runs of the recorded members: :data:`DECISION_FIELDS` per prediction (NaN-padded).
    recorded : ndarray of int
        Row of each recorded member in the inputs.
    duration_tau, step_tau : float
        tau2 and h [1].
    """

    theta0: NDArray[np.float64]
    velocity0: NDArray[np.float64]
    theta_end: NDArray[np.float64]
    velocity_end: NDArray[np.float64]
    rotation: NDArray[np.float64]
    effort: NDArray[np.float64]
    pushes: NDArray[np.int64]
    decisions: NDArray[np.int64]
    major_peaks: NDArray[np.int64]
    steps: NDArray[np.int64]
    status: NDArray[np.int64]
    tau: NDArray[np.float64]
    records: NDArray[np.float64]
    decision_log: NDArray[np.float64]
    recorded: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    duration_tau: float = 0.0
    step_tau: float = 0.0


def run_wave_pendulums(
    wave: ScaledWave,
    phases: ArrayLike,
    initial: ArrayLike,
    control: PredictiveControl | None = None,
    *,
    gamma: float = WAVE_GAMMA,
    step_s: float = 1e-3,
    duration_s: float = 100.0,
    variants: tuple[int, ...] = (0, 1),
    record: ArrayLike = (),
    record_every: int = 100,
    workers: int | None = None,
    peak_frequency: float = PEAK_FREQUENCY,
) -> WaveRuns:
    """Integrate members of the wave-excited pendulum, uncontrolled and with the wait-and-act controller.

    Parameters
    ----------
    wave : ScaledWave
        The scaled components (b_k, nu_k [1]) and w_n [rad/s].
    phases : array_like, shape (members, r)
        phi_k [rad] per member (:func:`rigdyn.pendulum.waves.member_phases`).
    initial : array_like, shape (members, 2)
        theta0 [rad], theta'0 [1] (:func:`rigdyn.pendulum.waves.initial_states`).
    control : PredictiveControl, optional
        Default: the spec's readings.
    gamma : float
        Non-dimensional damping [1].
    step_s, duration_s : float
        RK4 step (= the controller's 1 ms hold) and run length [s]; tau = w_n t.
    variants : tuple of {0, 1}
        0 uncontrolled, 1 controlled, on the same wave and initial state.
    record : array_like of int
        Rows whose time series are kept (both variants), every ``record_every`` steps.
    workers : int, optional
        Threads (default: numba's thread count for the calling thread); the numbers do not depend on it.

    Returns
    -------
    WaveRuns
    """
    control = control or PredictiveControl()
    if not (math.isfinite(gamma) and gamma >= 0):
        raise ConfigError("gamma", gamma, "a finite number >= 0")
    if not set(variants) <= {0, 1} or not variants:
        raise ConfigError("variants", variants, "a non-empty subset of (0, 1)")
    if isinstance(record_every, bool) or int(record_every) != record_every or record_every < 1:
        raise ConfigError("record_every", record_every, "an integer >= 1")
    phi = np.ascontiguousarray(np.atleast_2d(np.asarray(phases, dtype=float)))
    x0 = np.ascontiguousarray(np.atleast_2d(np.asarray(initial, dtype=float)))
    members, r = phi.shape
    if r != wave.components.components:
        raise ConfigError("phases", f"shape {phi.shape}", f"(members, {wave.components.components})")
    if x0.shape != (members, 2):
        raise ConfigError("initial", f"shape {x0.shape}", f"({members}, 2): theta0 [rad], theta'0 [1]")
    rows = np.unique(np.asarray(record, dtype=np.int64))
    if rows.size and (rows.min() < 0 or rows.max() >= members):
        raise ConfigError("record", record, f"row indices in [0, {members})")
    wn = wave.natural_frequency
    h, n_steps = nondimensional_step(step_s, duration_s, wn)
    if 1 in variants:
        peaks, valleys, pairs = wave_schedule(wave, phi, control, step_tau=h, n_steps=n_steps,
                                              peak_frequency=peak_frequency, workers=workers)
    else:  # uncontrolled lanes never look at the schedule: skip the pass over the wave
        peaks = valleys = np.zeros((members, 0), np.int64)
        pairs = np.zeros(members, np.int64)
    nu, b = wave.components.frequency, wave.components.amplitude
    amp2 = np.ascontiguousarray(b * nu**2)
    rc, rs = np.cos(0.5 * h * nu), np.sin(0.5 * h * nu)

    # tasks: members interleaved with their variants so every thread gets an even mix
    task_member = np.repeat(np.arange(members, dtype=np.int64), len(variants))
    task_variant = np.tile(np.asarray(variants, dtype=np.int64), members)
    slot_of = np.full(members, -1, np.int64)
    slot_of[rows] = np.arange(rows.size)
    task_record = slot_of[task_member] * 2 + task_variant
    task_record[slot_of[task_member] < 0] = -1
    n_save = n_steps // record_every + 1
    rec = np.full((max(2 * rows.size, 1), n_save, 4), np.nan)
    log = np.full((max(2 * rows.size, 1), peaks.shape[1], len(DECISION_FIELDS)), np.nan)
    log_count = np.zeros(rec.shape[0], np.int64)
    n_tasks = task_member.size
    out = {name: np.full(n_tasks, np.nan) for name in ("theta_end", "velocity_end", "effort")}
    counts = {name: np.zeros(n_tasks, np.int64) for name in ("pushes", "decisions", "steps")}
    status = np.full(n_tasks, -1, np.int64)
    groups = max(1, min(thread_count(workers), -(-n_tasks // LANES)))
    run_blocks(_run_group, groups, (groups, task_member, task_variant == 1, task_record, phi, x0, peaks, valleys,
                                    pairs, amp2, rc, rs, float(gamma), h, n_steps, control.kernel_array(wn),
                                    int(record_every), out["theta_end"], out["velocity_end"], out["effort"],
                                    counts["pushes"], counts["decisions"], counts["steps"], status, rec, log,
                                    log_count, LANES), groups)

    def per_variant(values, fill):
        table = np.full((members, 2), fill, dtype=values.dtype)
        table[task_member, task_variant] = values
        return table

    theta_end = per_variant(out["theta_end"], np.nan)
    duration_tau = n_steps * h
    controlled = task_variant == 1
    effort = np.full(members, np.nan)
    effort[task_member[controlled]] = out["effort"][controlled]
    pushes = np.zeros(members, np.int64)
    pushes[task_member[controlled]] = counts["pushes"][controlled]
    decisions = np.zeros(members, np.int64)
    decisions[task_member[controlled]] = counts["decisions"][controlled]
    return WaveRuns(
        theta0=x0[:, 0].copy(), velocity0=x0[:, 1].copy(), theta_end=theta_end,
        velocity_end=per_variant(out["velocity_end"], np.nan),
        rotation=np.abs(theta_end - x0[:, :1]) / (peak_frequency * duration_tau),
        effort=effort, pushes=pushes, decisions=decisions, major_peaks=pairs.copy(),
        steps=per_variant(counts["steps"], 0), status=per_variant(status, -1),
        tau=np.arange(n_save) * record_every * h,
        records=rec[: 2 * rows.size].reshape(rows.size, 2, n_save, 4),
        decision_log=log[1: 2 * rows.size: 2], recorded=rows, duration_tau=duration_tau, step_tau=h)
