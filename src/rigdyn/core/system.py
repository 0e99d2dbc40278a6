"""The model protocol: parameters, states, modes, guards, inputs, delays.

A model is data plus pure compiled functions. Every function works on ONE member and takes the
state on the last (only) axis, so the event-accurate integrator and the ensemble engine call the very
same code. The signatures, with ``x`` the continuous state, ``u`` the plant inputs, ``z`` the discrete
state (held inputs, latched values, controller flags), ``p`` the parameter array and ``xd`` the
delayed states (all 1-D float64 arrays):

==========================  =====================================================================
``rhs(t, x, u, p, dx)``     a mode's vector field: writes dx/dt into ``dx``
``rhs(t, x, xd, u, p, dx)`` the same, reading the delayed states ``xd`` (a delay differential
                            equation written as printed; chosen by the kernel's six arguments)
``condition(t, x, u, z, p)`` a guard's value; the guard fires where it crosses zero
``reset(t, x, u, z, p)``    a guard's jump: modifies ``x`` and ``z`` in place
``inputs(t, x, xd, z, p, u)`` computes the plant inputs ``u`` (controller, actuator, forcing)
``sample(k, t, x, xd, z, p, key)`` discrete update at ``t = t0 + k * sample_period`` (zero-order
                            hold, noise); ``key`` is the member's random key (see ``core.random``)
``lags(t, x, z, p, out)``   the current lag [s] of each delay whose lag varies (``Delay.lag`` None)
``history(t, t0, x0, p, out)`` the state before ``t0`` (default: ``x0``)
==========================  =====================================================================

Lags are data: a constant lag names a field of the system's parameters (``Delay(0, lag="tau")``)
and is read from ``p`` at run time, so a new lag value (a sweep over the delay, members with
different delays in one ensemble) runs on the same compiled code. A lag of 0 reads the present
state, so a delay switched off is a value too. The integrators take the history length and the
breaking points t0 + k lag from the values at each run.

A mode switch is a declared :class:`Guard` with a crossing direction and a reset, never an ``if``
hidden inside a right-hand side.

Kernels write into the arrays they are given and allocate none: the integrators call them from code
compiled without numba's reference counting (its atomic count updates cost more than a stage's
arithmetic), and numba compiles a callee with its caller's setting. A kernel that must allocate
declares ``numba.njit(_nrt=True)``.

A kernel that runs at every stage (a vector field, an input law, a guard) is fastest declared
``numba.njit(_nrt=False, forceinline=True)`` (``stage_kernel`` here, with ``cache=True``): LLVM
then inlines it into the integrator's loop, where a call passes the descriptor of every array
argument (seven numbers each). On the drill string's delayed sliding-mode loop this makes the
ensemble engine 1.8 times as fast, at no extra compile time; numba's own ``inline="always"``
inlines as well but at three times the compile time.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Callable

import numba
import numpy as np

from rigdyn.errors import ConfigError

Kernel = Callable[..., Any]  # a numba-compiled function (CPUDispatcher)

# The decorator of a kernel that runs at every stage, with the options the docstring recommends
# (cached on disk, no reference counting, inlined by LLVM): the rigs' vector fields, guards and input
# laws are declared with it.
stage_kernel = numba.njit(cache=True, _nrt=False, forceinline=True)


# Defaults of the optional kernels of a System.
@numba.njit(cache=True, inline="always")
def no_inputs(t, x, xd, z, p, u):
    pass


@numba.njit(cache=True, inline="always")
def no_sample(k, t, x, xd, z, p, key):
    pass


@numba.njit(cache=True, inline="always")
def no_lags(t, x, z, p, out):
    pass


@numba.njit(cache=True, inline="always")
def constant_history(t, t0, x0, p, out):
    for i in range(out.shape[0]):  # a loop: the slice copy would allocate, and callers may not
        out[i] = x0[i]


@dataclass(frozen=True)
class Params:
    """Base of every parameter set: a frozen dataclass of floats in SI units.

    Subclasses declare their fields with a comment giving unit and source, e.g.
    ``k: float = 19.0  # torsional stiffness [N m/rad], thesis Eq. 4.1``.
    """

    def to_array(self) -> np.ndarray:
        """The fields in declaration order as a float64 array, for compiled kernels."""
        return np.array([float(getattr(self, f.name)) for f in dataclasses.fields(self)])

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """Field names in the order of :meth:`to_array`."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def index(cls, name: str) -> int:
        """Position of field ``name`` in :meth:`to_array` (for kernels that read ``p[i]``)."""
        names = cls.names()
        if name not in names:
            raise ConfigError("parameter", name, f"one of {', '.join(names)}")
        return names.index(name)

    def replace(self, **changes: float) -> "Params":
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Variable:
    """A named state, input or discrete variable with its unit and a long name."""

    name: str
    unit: str
    long_name: str = ""


@dataclass(frozen=True)
class Mode:
    """A mode of a hybrid system: a name and its vector field.

    The vector field is ``rhs(t, x, u, p, dx)``, or ``rhs(t, x, xd, u, p, dx)`` to read the delayed
    states ``xd`` (one per ``System.delays``, in their order): the kernel's number of arguments says
    which. x'(t) = a x(t) + b x(t - tau) is then ``dx[0] = p[0] * x[0] + p[1] * xd[0]``.
    """

    name: str
    rhs: Kernel

    def __post_init__(self) -> None:
        if _arguments(self.rhs) not in (5, 6):
            raise ConfigError(f"mode {self.name!r}.rhs", f"a kernel of {_arguments(self.rhs)} arguments",
                              "rhs(t, x, u, p, dx) or rhs(t, x, xd, u, p, dx)")

    @property
    def reads_delays(self) -> bool:
        """Whether the vector field reads the delayed states (``rhs(t, x, xd, u, p, dx)``)."""
        return _arguments(self.rhs) == 6


def _arguments(fn: Kernel) -> int | None:
    code = getattr(getattr(fn, "py_func", fn), "__code__", None)
    return None if code is None else code.co_argcount


@dataclass(frozen=True)
class Guard:
    """A switching surface ``condition(t, x, u, z, p) = 0``.

    Parameters
    ----------
    name : str
        What the crossing means ("impact", "stick", "break-away").
    condition : Kernel
        ``condition(t, x, u, z, p) -> float``.
    direction : int
        +1 fires on crossings from negative to positive, -1 from positive to negative, 0 both.
    reset : Kernel or None
        ``reset(t, x, u, z, p)``, applied in place at the crossing; None leaves the state as is.
    active_in : tuple of str or None
        Modes in which the guard is watched; None means every mode.
    target : str, tuple of str, or None
        Mode after the crossing; None keeps the current mode. With a tuple the reset chooses:
        it returns the index of the mode in the tuple (a ball that no longer bounces comes to rest).
    terminal : bool
        Stop the run at the crossing (status TERMINATED).
    """

    name: str
    condition: Kernel
    direction: int = 0
    reset: Kernel | None = None
    active_in: tuple[str, ...] | None = None
    target: str | tuple[str, ...] | None = None
    terminal: bool = False

    def __post_init__(self) -> None:
        if self.direction not in (-1, 0, 1):
            raise ConfigError(f"guard {self.name!r}.direction", self.direction, "-1, 0 or +1")
        if isinstance(self.target, tuple) and self.reset is None:
            raise ConfigError(f"guard {self.name!r}.reset", None, "a reset that returns the index of the target mode")

    @property
    def targets(self) -> tuple[str, ...]:
        """The modes this guard can switch to."""
        if self.target is None:
            return ()
        return self.target if isinstance(self.target, tuple) else (self.target,)


@dataclass(frozen=True)
class Delay:
    """A delayed copy of state ``state`` (index into x).

    ``lag`` is where the constant lag [s] comes from: the name of a field of the system's
    parameters (``"tau"``; ``Params.index`` resolves it), read from ``p`` at run time; or a number,
    which the integrators append to ``p`` and read in the same way. Neither is compiled in: systems
    that differ only in their lag values share their compiled integrators. None means the lag varies
    and comes from ``System.lags``. Constant lags also give the integrators their breaking points
    (t0 + k lag), where the solution's derivatives jump. A constant lag of 0 reads the present state.
    """

    state: int
    lag: str | float | None = None
    name: str = ""


@dataclass(frozen=True)
class System:
    """A hybrid dynamical system in the form every rigdyn integrator runs.

    Parameters
    ----------
    name : str
        Short name, used in outputs.
    states : tuple of Variable
        The continuous states, in the order of ``x``.
    params : Params
        Parameter values (SI). Kernels receive ``params.to_array()``.
    modes : tuple of Mode
        At least one; the first is the default initial mode.
    guards : tuple of Guard
        Switching surfaces, watched in the modes they name.
    inputs : tuple of Variable
        Plant inputs ``u``, computed by ``input_law`` (zero when it is None).
    discrete : tuple of Variable
        Discrete states ``z``, changed only by resets and ``sample``.
    input_law, sample, lags, history : Kernel or None
        See the module docstring.
    sample_period : float
        Period [s] of ``sample`` (0: never called).
    delays : tuple of Delay
        Delayed states read by ``input_law``, ``sample`` and the modes that take ``xd``.
    max_lag : float
        Largest lag [s] a varying lag (from ``lags``) can take. The integrators keep the history of
        the larger of this and the constant lags' values in each run, and discard older history.
    inputs_read_state : bool
        False when ``input_law`` reads ``x`` at most through ``xd`` (an actuator delay, a held
        command): the inputs are then the same at every stage of one time, and the fixed-step
        engine computes them once per time point.
    inputs_read_delays : bool
        False when ``input_law`` ignores ``xd`` (a zero-order hold whose ``sample`` alone reads
        the delayed states): the fixed-step engine then looks the delays up only for ``sample``
        (and for the modes that read ``xd``).
    """

    name: str
    states: tuple[Variable, ...]
    params: Params
    modes: tuple[Mode, ...]
    guards: tuple[Guard, ...] = ()
    inputs: tuple[Variable, ...] = ()
    discrete: tuple[Variable, ...] = ()
    input_law: Kernel | None = None
    sample: Kernel | None = None
    sample_period: float = 0.0
    delays: tuple[Delay, ...] = ()
    lags: Kernel | None = None
    max_lag: float = 0.0
    history: Kernel | None = None
    inputs_read_state: bool = True
    inputs_read_delays: bool = True

    def __post_init__(self) -> None:
        if not self.modes:
            raise ConfigError(f"{self.name}.modes", (), "at least one Mode")
        names = self.mode_names
        for g in self.guards:
            for m in (g.active_in or ()) + g.targets:
                if m not in names:
                    raise ConfigError(f"guard {g.name!r} mode", m, f"one of {', '.join(names)}")
        constant = all(d.lag is not None for d in self.delays)
        if self.delays and not constant and (self.lags is None or self.max_lag <= 0):
            raise ConfigError(f"{self.name}.lags", self.lags, "a lags kernel and max_lag > 0 for variable lags")
        for d in self.delays:
            if d.lag is not None and not isinstance(d.lag, str) and not (math.isfinite(d.lag) and d.lag >= 0):
                raise ConfigError(f"delay {d.name or d.state}.lag", d.lag, "a parameter name or a number >= 0 [s]")
        self.lag_positions()  # an unknown parameter name fails here
        for m in self.modes:
            if m.reads_delays and not self.delays:
                raise ConfigError(f"mode {m.name!r}.rhs", "a kernel that reads xd", "a System with delays")
        if self.sample is not None and self.sample_period <= 0:
            raise ConfigError(f"{self.name}.sample_period", self.sample_period, "a number > 0")

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.states)

    @property
    def mode_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.modes)

    def mode_index(self, name: str) -> int:
        if name not in self.mode_names:
            raise ConfigError("mode", name, f"one of {', '.join(self.mode_names)}")
        return self.mode_names.index(name)

    def with_params(self, params: Params) -> "System":
        """The same system with other parameter values (compiled kernels are shared)."""
        return dataclasses.replace(self, params=params)

    def lag_positions(self) -> tuple[int, ...]:
        """Where each delay's constant lag lies in the parameter array the integrators run with:
        the named field's index, a slot after the parameters for a number (see :meth:`run_params`),
        or -1 for a lag from the ``lags`` kernel."""
        if not self.delays:  # the common case, asked at every solve: no parameter array built
            return ()
        slot = len(self.params.to_array())
        out = []
        for d in self.delays:
            if isinstance(d.lag, str):
                out.append(self.params.index(d.lag))
            elif d.lag is None:
                out.append(-1)
            else:
                out.append(slot)
                slot += 1
        return tuple(out)

    def run_params(self, rows: np.ndarray) -> np.ndarray:
        """Parameter rows (``params.to_array()`` layout, one per member) as the integrators read
        them: with the lags given as numbers appended, in the slots of :meth:`lag_positions`."""
        numbers = [float(d.lag) for d in self.delays if d.lag is not None and not isinstance(d.lag, str)]
        if not numbers:
            return rows
        return np.ascontiguousarray(np.hstack([rows, np.tile(numbers, (rows.shape[0], 1))]))

    def structure(self) -> tuple:
        """What compiled code depends on: the kernels, guards, delays and sizes, not the values.

        A delay enters by its state and where its lag is read (a parameter's name and index, a slot,
        or the lags kernel), never by the lag's value. Systems with the same structure share their
        compiled integrators."""
        guards = tuple((g.condition, g.direction, g.reset, g.active_in, g.target, g.terminal) for g in self.guards)
        delays = tuple((d.state, d.lag if isinstance(d.lag, str) else None, i)
                       for d, i in zip(self.delays, self.lag_positions()))
        return (tuple(m.rhs for m in self.modes), self.mode_names, guards, len(self.inputs), len(self.discrete),
                self.input_law, self.sample, delays, self.lags, self.history, self.inputs_read_state,
                self.inputs_read_delays)
