"""Two copies of the rotor in one System: the stroboscopic Lyapunov exponent in one compiled call.

:func:`rigdyn.analysis.bifurcation.stroboscopic_lyapunov` integrates a reference and a perturbed copy
one forcing period at a time, two ``solve`` calls per iterate at tight tolerances (rtol 1e-11, atol
1e-14), because each copy chooses its own steps and its own step errors (atol-sized) must stay far below
the separation d0 of the copies. Here both copies are the states of one 14-state System (copy a in
x[0:7], copy b in x[7:14]), so they share every step. The Runge-Kutta map is then the same smooth map
for both, and the separation it computes is accurate to the *relative* level of the step error (the
errors of the copies are correlated), not to atol: the sweep's own tolerances suffice. The Benettin
renormalisation (pull copy b back to distance d0 of copy a and add log(d / d0)) is the System's discrete
update ``sample``, called by the integrator at every forcing period, so the 100 iterates of a sweep step
are one compiled call instead of 200 (:func:`twin_lyapunov`). :func:`twin_window` goes one step further
for a sweep: copy a *is* the step's sampling window (what the sweep records and continues from), so the
window and its exponent come from the same run (:data:`ROTOR_TWIN`, for ``SweepOptions``).

Checked against the two-solve estimate (tests/rotor/test_twin.py and, on sweep steps, agreement to four
digits wherever the reference orbit is not chaotic; on chaotic steps the two estimates follow different
reference trajectories and differ as finite-time exponents do).

Each copy keeps its own mode; the System's modes are the four pairs (free|free, free|contact, ...), and
the discrete state z holds the mode of each copy (resets need it to name the pair they switch to), the
sum of the logarithms and the number of iterates. Every guard of the rotor appears once per copy, so
each copy's impacts and separations are located on its own, as in the two-solve estimate.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rigdyn.core.system import Guard, Mode, System, Variable, stage_kernel
from rigdyn.errors import ConfigError
from rigdyn.integrate.solution import Solution
from rigdyn.integrate.solve import solve
from rigdyn.rotor.model import (STATES, RotorParams, contact_rhs, free_rhs, gap_function, impact,
                                separation, separation_condition)

N = len(STATES)  # states of one copy
MODES = ("free|free", "free|contact", "contact|free", "contact|contact")  # index 2 * mode_a + mode_b
FREE, CONTACT = 0, 1  # mode indices of one copy (rigdyn.rotor.model.jeffcott_rotor)
LOG_SUM, ITERATES, MODE_A, MODE_B = range(4)  # discrete states z


@dataclass(frozen=True)
class TwinParams(RotorParams):
    """The rotor's parameters plus the size and metric of the separation of the two copies.

    The separation is d = |W (x_b - x_a)| with W = diag(w), w_i = 1 / (scale of state i) for the states
    that are measured and 0 for the others, so d is dimensionless.
    """

    d0: float = 1e-7  # separation kept between the copies [1]
    w_x_r: float = 0.0  # weights of the states in the separation [1/unit of the state]
    w_y_r: float = 0.0
    w_vx_r: float = 0.0
    w_vy_r: float = 0.0
    w_x_s: float = 0.0
    w_y_s: float = 0.0
    w_t_free: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (math.isfinite(self.d0) and self.d0 > 0):
            raise ConfigError("TwinParams.d0", self.d0, "a finite number > 0")
        weights = self.weights()
        if not (np.all(np.isfinite(weights)) and np.all(weights >= 0) and np.any(weights > 0)):
            raise ConfigError("TwinParams.w_*", tuple(weights), "finite weights >= 0, at least one > 0")

    def weights(self) -> np.ndarray:
        return np.array([getattr(self, "w_" + s.name) for s in STATES])


D0 = len(dataclasses.fields(RotorParams))  # index of d0 in TwinParams().to_array(); the weights follow


@stage_kernel
def _rhs_free_free(t, x, u, p, dx):
    free_rhs(t, x[:N], u, p, dx[:N])
    free_rhs(t, x[N:], u, p, dx[N:])


@stage_kernel
def _rhs_free_contact(t, x, u, p, dx):
    free_rhs(t, x[:N], u, p, dx[:N])
    contact_rhs(t, x[N:], u, p, dx[N:])


@stage_kernel
def _rhs_contact_free(t, x, u, p, dx):
    contact_rhs(t, x[:N], u, p, dx[:N])
    free_rhs(t, x[N:], u, p, dx[N:])


@stage_kernel
def _rhs_contact_contact(t, x, u, p, dx):
    contact_rhs(t, x[:N], u, p, dx[:N])
    contact_rhs(t, x[N:], u, p, dx[N:])


@stage_kernel
def _gap_a(t, x, u, z, p):
    return gap_function(t, x[:N], u, z, p)


@stage_kernel
def _gap_b(t, x, u, z, p):
    return gap_function(t, x[N:], u, z, p)


@stage_kernel
def _separation_condition_a(t, x, u, z, p):
    return separation_condition(t, x[:N], u, z, p)


@stage_kernel
def _separation_condition_b(t, x, u, z, p):
    return separation_condition(t, x[N:], u, z, p)


# The resets return the index into MODES of the pair after the jump (2 * mode_a + mode_b).
@stage_kernel
def _impact_a(t, x, u, z, p):
    z[MODE_A] = impact(t, x[:N], u, z, p)  # the rotor's reset says free (0) or contact (1)
    return 2 * int(z[MODE_A]) + int(z[MODE_B])


@stage_kernel
def _impact_b(t, x, u, z, p):
    z[MODE_B] = impact(t, x[N:], u, z, p)
    return 2 * int(z[MODE_A]) + int(z[MODE_B])


@stage_kernel
def _separation_a(t, x, u, z, p):
    separation(t, x[:N], u, z, p)
    z[MODE_A] = FREE
    return 2 * int(z[MODE_A]) + int(z[MODE_B])


@stage_kernel
def _separation_b(t, x, u, z, p):
    separation(t, x[N:], u, z, p)
    z[MODE_B] = FREE
    return 2 * int(z[MODE_A]) + int(z[MODE_B])


@stage_kernel
def _renormalise(k, t, x, xd, z, p, key):
    """Benettin step at the end of forcing period k: log of the growth, copy b back to distance d0."""
    if k == 0:  # the integrator's call at the start time: nothing has been integrated yet
        return
    d0 = p[D0]
    d2 = 0.0
    for i in range(N):
        d2 += ((x[N + i] - x[i]) * p[D0 + 1 + i]) ** 2
    d = math.sqrt(d2)
    if not d > 0.0:  # coincident copies: restart along the first direction (as stroboscopic_lyapunov)
        z[LOG_SUM] += math.log(1e-300 / d0)
        z[ITERATES] += 1.0
        _displace(x, p, d0)
        return
    z[LOG_SUM] += math.log(d / d0)
    z[ITERATES] += 1.0
    for i in range(N):
        if p[D0 + 1 + i] > 0.0:
            x[N + i] = x[i] + (d0 / d) * (x[N + i] - x[i])


@stage_kernel
def _displace(x, p, d0):
    """Copy b = copy a moved by d0 along the diagonal of the measured (weighted) states."""
    measured = 0
    for i in range(N):
        if p[D0 + 1 + i] > 0.0:
            measured += 1
    for i in range(N):
        w = p[D0 + 1 + i]
        x[N + i] = x[i] + (d0 / math.sqrt(measured) / w if w > 0.0 else 0.0)


def _copy_names(suffix: str) -> tuple[Variable, ...]:
    return tuple(Variable(s.name + suffix, s.unit, f"{s.long_name} ({suffix[1:]} copy)") for s in STATES)


def jeffcott_rotor_twin(params: TwinParams, period: float) -> System:
    """Reference (copy a) and perturbed (copy b) rotor in one System, renormalised every ``period`` [s].

    Parameters
    ----------
    params : TwinParams
        Rotor parameters, d0 and the separation's weights.
    period : float
        Forcing period T = 2 pi / omega [s]: the interval of the renormalisation.
    """
    if not isinstance(params, TwinParams):
        raise ConfigError("params", type(params).__name__, "a TwinParams")
    if not (math.isfinite(period) and period > 0):
        raise ConfigError("period", period, "a forcing period > 0 [s]")
    a_free, a_contact, b_free, b_contact = MODES[:2], MODES[2:], MODES[0::2], MODES[1::2]
    return System(
        name="jeffcott_rotor_snubber_ring_twin",
        states=_copy_names("_a") + _copy_names("_b"),
        params=params,
        modes=(Mode(MODES[0], _rhs_free_free), Mode(MODES[1], _rhs_free_contact),
               Mode(MODES[2], _rhs_contact_free), Mode(MODES[3], _rhs_contact_contact)),
        guards=(
            Guard("impact_a", _gap_a, +1, _impact_a, active_in=a_free, target=MODES),
            Guard("separation_a", _separation_condition_a, -1, _separation_a, active_in=a_contact, target=MODES),
            Guard("impact_b", _gap_b, +1, _impact_b, active_in=b_free, target=MODES),
            Guard("separation_b", _separation_condition_b, -1, _separation_b, active_in=b_contact, target=MODES),
        ),
        discrete=(Variable("log_sum", "1", "sum of log(d / d0) over the iterates"),
                  Variable("iterates", "1", "renormalisations done"),
                  Variable("mode_a", "1", "mode of copy a (0 free, 1 contact)"),
                  Variable("mode_b", "1", "mode of copy b (0 free, 1 contact)")),
        sample=_renormalise,
        sample_period=period,
    )


def _twin_run(system: System, x0, period: float, periods: int, save_at, mode0, states, scales, d0: float, rtol: float,
              atol: float, max_step: float, event_tol: float) -> Solution:
    """The twin of ``system`` from ``x0`` (copy b displaced by d0) over ``periods`` forcing periods."""
    if not isinstance(system.params, RotorParams) or system.n_states != N:
        raise ConfigError("system", system.name, "the rotor of rigdyn.rotor.jeffcott_rotor")
    names = list(states or system.state_names)
    sc = np.ones(len(names)) if scales is None else np.asarray(scales, dtype=float)
    weights = {f"w_{s.name}": 0.0 for s in STATES}
    for name, scale in zip(names, sc):
        weights[f"w_{name}"] = 1.0 / float(scale)
    params = TwinParams(**system.params.as_dict(), d0=float(d0), **weights)
    twin = jeffcott_rotor_twin(params, float(period))
    x = np.concatenate([x0, x0]).astype(float)
    _displace(x, params.to_array(), float(d0))
    mode = FREE if mode0 in (None, "free") else CONTACT
    z = np.array([0.0, 0.0, mode, mode])
    return solve(twin, x, (0.0, int(periods) * float(period)), save_at=save_at, mode0=MODES[3 * mode], z0=z,
                 rtol=rtol, atol=atol, max_step=max_step, event_tol=event_tol)


def _exponent(sol: Solution) -> float:
    if not sol.ok or sol.z[ITERATES] < 1:
        return math.nan
    return float(sol.z[LOG_SUM] / sol.z[ITERATES])


def _reference(system: System, sol: Solution) -> Solution:
    """Copy a of a twin run, as a Solution of the rotor itself (its states, modes and guards)."""
    # the twin's guards 0 and 1 are copy a's impact and separation: the rotor's guards 0 and 1
    assert [g.name for g in system.guards] == ["impact", "separation"]
    of_a = sol.event_guard < len(system.guards)
    mode_a = np.where(sol.mode >= 0, sol.mode // 2, -1)  # pair index 2 * mode_a + mode_b
    return Solution(system=system, t=sol.t, x=sol.x[:, :N].copy(), mode=mode_a, event_t=sol.event_t[of_a],
                    event_guard=sol.event_guard[of_a], event_x_before=sol.event_x_before[of_a, :N],
                    event_x_after=sol.event_x_after[of_a, :N], event_mode_after=sol.event_mode_after[of_a] // 2,
                    z=np.zeros(0), status=sol.status, n_steps=sol.n_steps, n_rejected=sol.n_rejected,
                    n_rhs=sol.n_rhs, seed=sol.seed)


def twin_lyapunov(system: System, x0, period: float, n_iterates: int, *, mode0: str | None = None, z0=None,
                  states: Sequence[str] | None = None, scales=None, d0: float = 1e-7, rtol: float = 1e-8,
                  atol: float = 1e-10, max_step: float = math.inf, event_tol: float = 1e-13) -> float:
    """Largest Lyapunov exponent of the rotor's stroboscopic map, per iterate, from one twin run.

    The drop-in replacement of :func:`rigdyn.analysis.bifurcation.stroboscopic_lyapunov` for the rotor
    (same arguments and meaning); see the module docstring for why the sweep's tolerances suffice here.

    Parameters
    ----------
    system : System
        The rotor (:func:`rigdyn.rotor.jeffcott_rotor`) with the parameters of interest.
    x0 : array (7,)
        A state on the attractor (SI).
    period : float
        Forcing period T [s].
    n_iterates : int
        Periods averaged over.
    mode0 : str, optional
        Mode of ``x0`` (``free`` or ``contact``; default free). ``z0`` is unused (the rotor has none).
    states, scales : optional
        States in the separation and their scales (their units); default all states, scale 1.
    d0 : float
        Scaled separation of the copies.
    rtol, atol, max_step, event_tol : float
        Integrator settings of the twin run (``max_step`` [s], ``event_tol`` [s]).

    Returns
    -------
    float
        lambda [1/iterate]; NaN if the integration failed. Divide by T for 1/s.
    """
    return _exponent(_twin_run(system, x0, period, n_iterates, [], mode0, states, scales, d0, rtol, atol,
                               max_step, event_tol))


def twin_window(system: System, x0, period: float, periods: int, *, save_at, mode0: str | None = None, z0=None,
                states: Sequence[str] | None = None, scales=None, d0: float = 1e-7, rtol: float = 1e-8,
                atol: float = 1e-10, max_step: float = math.inf, event_tol: float = 1e-12) -> tuple[Solution, float]:
    """A sampling window of the rotor integrated as the twin: the window and its Lyapunov exponent at once.

    Arguments as :func:`twin_lyapunov`, with ``periods`` the window's length (and the iterates) and
    ``save_at`` its output times [s] from 0. Returns copy a as a Solution of ``system`` (the trajectory
    the sweep records and continues from) and lambda [1/iterate].
    """
    sol = _twin_run(system, x0, period, periods, save_at, mode0, states, scales, d0, rtol, atol, max_step,
                    event_tol)
    return _reference(system, sol), _exponent(sol)


@dataclass(frozen=True)
class TwinLyapunov:
    """The rotor's Lyapunov estimator for :class:`rigdyn.analysis.bifurcation.SweepOptions`: called as
    :func:`twin_lyapunov`; its ``window`` (:func:`twin_window`) lets the sweep take a step's sampling
    window and its exponent from one run."""

    def __call__(self, system: System, x0, period: float, n_iterates: int, **kw) -> float:
        return twin_lyapunov(system, x0, period, n_iterates, **kw)

    def window(self, system: System, x0, period: float, periods: int, **kw) -> tuple[Solution, float]:
        return twin_window(system, x0, period, periods, **kw)


ROTOR_TWIN = TwinLyapunov()
