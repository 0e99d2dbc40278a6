"""Closed loops: plant + controller (with internal states) + actuator + sensor, as one System.

The composed system is an ordinary :class:`~rigdyn.core.system.System`, so both integrators run it.
Its arrays put the plant first and the controller after it::

    x = [plant states | controller states]
    z = [plant discrete | controller discrete | held command | actuator noise]
    p = [plant params | controller params | floor, ceiling, actuator noise, resolution, sensor noise,
         actuator delay]

so the plant's own kernels (which index from 0) run unchanged on the composed arrays. A controller's
kernels see only their own slices, with the signatures

==============================================  ===============================================
``command(t, y, yd, xc, zc, pc, out)``           the commanded plant inputs from the plant state
                                                 ``y`` (as measured), its delayed copies ``yd``
                                                 and the controller's states
``derivative(t, y, xc, pc, dxc)``                the controller's continuous states
``condition(t, y, xc, zc, pc)``, ``reset(...)``  the controller's guards (switch-on, latches)
``lags(t, y, xc, zc, pc, out)``                  lags [s] of the controller's varying delays
``draw(k, t, key, zc, pc)``                      at sample ``k``, before the command: refresh
                                                 random discrete states (disturbances) with
                                                 ``core.random.uniform(key, stream, k)``
==============================================  ===============================================

The actuator delays the command by ``delay`` seconds (the command is evaluated on the delayed
state, at the delayed time, so a controller switched on at t0 acts from t0 + delay), clips it to
[floor, ceiling] and adds noise; the sensor quantises the measured state and adds noise. Whether the
actuator can delay is structure (a loop built with an ``Actuator`` of ``delay > 0``); how long it
delays is a parameter like the others (``"actuator.delay"``, read from ``p`` at run time), so every
delay, 0 included (the integrators then read the present state), runs on the same compiled loop and
the members of an ensemble may differ in it. A loop built with ``delay = 0`` has no delay at all and
is the cheaper one to run. A
controller with ``sample_period > 0`` is a zero-order hold: the command is computed every sample
and held in between (noise is drawn at samples only, from the member's random key).

Either way the plant inputs read the loop state only through its delayed copies or the held
command, and the System says so (``inputs_read_state``, ``inputs_read_delays``): the fixed-step
engine then computes the command once per time point rather than at every RK4 stage, looks the
actuator's delays (one shared lag) up once for all states, and a held command's delays only at the
samples.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numba
import numpy as np

from rigdyn.core.codegen import compile_module
from rigdyn.core.random import uniform
from rigdyn.core.system import Delay, Guard, Kernel, Mode, Params, System, Variable, constant_history
from rigdyn.errors import ConfigError


@dataclass(frozen=True)
class Actuator(Params):
    """What stands between the command and the plant input (same for every input)."""

    delay: float = 0.0  # transport delay of the command [s]
    floor: float = -math.inf  # lowest input the actuator can apply [input unit]
    ceiling: float = math.inf  # highest input the actuator can apply [input unit]
    noise: float = 0.0  # half-width of uniform noise added to the command at each sample [input unit]


@dataclass(frozen=True)
class Sensor(Params):
    """How the controller sees the plant state (same for every state)."""

    resolution: float = 0.0  # quantisation step of the measured state (0: exact) [state unit]
    noise: float = 0.0  # half-width of uniform noise on each measured state at each sample [state unit]


@dataclass(frozen=True)
class Controller:
    """A control law with optional internal states, guards and delayed measurements.

    Parameters
    ----------
    name : str
        Short name ("sliding_mode", "tdf").
    params : Params
        The controller's parameters (SI).
    command : Kernel
        ``command(t, y, yd, xc, zc, pc, out)``: writes one value per plant input.
    states, derivative : tuple of Variable, Kernel or None
        Internal continuous states (integrals) and ``derivative(t, y, xc, pc, dxc)``.
    discrete : tuple of Variable
        Internal discrete states (latched values, flags), changed by the guards' resets.
    guards : tuple of Guard
        Guards whose kernels take ``(t, y, xc, zc, pc)``; resets change ``xc`` and ``zc``.
    delays, lags, max_lag : tuple of Delay, Kernel or None, float
        Delayed plant states the command reads through ``yd`` (index into the plant state); a
        named lag names a field of ``params``.
    sample_period : float
        > 0: the command is a zero-order hold updated every ``sample_period`` seconds.
    draw : Kernel or None
        Random refresh of discrete states at each sample (sampled controllers only).
    initial : tuple of float
        Initial values of ``states`` (default zeros).
    """

    name: str
    params: Params
    command: Kernel
    states: tuple[Variable, ...] = ()
    derivative: Kernel | None = None
    discrete: tuple[Variable, ...] = ()
    guards: tuple[Guard, ...] = ()
    delays: tuple[Delay, ...] = ()
    lags: Kernel | None = None
    max_lag: float = 0.0
    sample_period: float = 0.0
    draw: Kernel | None = None
    initial: tuple[float, ...] = ()


# The actuator's and the sensor's entries after the plant's and the controller's parameters.
_LOOP_FIELDS = ("actuator.floor", "actuator.ceiling", "actuator.noise", "sensor.resolution", "sensor.noise",
                "actuator.delay")


@dataclass(frozen=True)
class ClosedLoopParams(Params):
    """The parameters of a closed loop: the plant's, the controller's, the actuator's, the sensor's.

    Their names are dotted: ``plant.<field>``, ``controller.<field>``, ``actuator.delay``, ...
    """

    plant: Params
    controller: Params
    actuator: Actuator
    sensor: Sensor

    def to_array(self) -> np.ndarray:
        # all of them values, the actuator's delay included: an ensemble can vary them, and a sweep
        # over them, without compiling again
        a, s = self.actuator, self.sensor
        limits = [a.floor, a.ceiling, a.noise, s.resolution, s.noise, a.delay]
        return np.concatenate([self.plant.to_array(), self.controller.to_array(), limits])

    def index(self, name: str) -> int:  # type: ignore[override]  # the layout depends on the parts
        """Position of the dotted name (``"actuator.delay"``, ``"controller.gain"``) in :meth:`to_array`."""
        part, _, field = name.partition(".")
        n_plant = len(self.plant.to_array())
        if part == "plant":
            return self.plant.index(field)
        if part == "controller":
            return n_plant + self.controller.index(field)
        if name in _LOOP_FIELDS:
            return n_plant + len(self.controller.to_array()) + _LOOP_FIELDS.index(name)
        raise ConfigError("parameter", name, f"plant.<field>, controller.<field> or one of {', '.join(_LOOP_FIELDS)}")

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name).as_dict() for f in dataclasses.fields(self)}


@numba.njit(cache=True, inline="always")
def no_derivative(t, y, xc, pc, dxc):
    pass


@numba.njit(cache=True, inline="always")
def no_lags(t, y, xc, zc, pc, out):
    pass


@numba.njit(cache=True, inline="always")
def no_draw(k, t, key, zc, pc):
    pass


# The composed kernels, generated once per loop structure (see rigdyn.core.codegen) with the
# sizes and actuator/sensor settings as constants. Plant kernels index from 0 and run on the composed
# arrays as they are; controller kernels get their slices.
LOOP_SOURCE = """
# What the integrators call at every stage is compiled without reference counting (_nrt=False), as
# in rigdyn.integrate.assemble: a call then passes its arrays without atomic count updates, which
# otherwise cost more than the loop's arithmetic; such code allocates nothing. The thin wrappers
# around the controller's kernels (glue) are inlined by LLVM into the integrators (forceinline),
# which then call the plant's and the controller's kernels directly; lean sets forceinline=False, which
# it would otherwise take from a glue caller (see rigdyn.integrate.assemble). Neither is called from
# Python, so neither gets the wrappers that would let it be (as in rigdyn.integrate.assemble).
lean = numba.njit(cache="__file__" in globals(), nogil=True, error_model="numpy", _nrt=False,
                  forceinline=False, no_cpython_wrapper=True, no_cfunc_wrapper=True)
glue = numba.njit(nogil=True, error_model="numpy", _nrt=False, forceinline=True, no_cpython_wrapper=True,
                  no_cfunc_wrapper=True)
# sample() and history() allocate: they keep the reference counting even when called from lean code
# (numba otherwise compiles a callee with its caller's setting)
counted = numba.njit(cache="__file__" in globals(), nogil=True, error_model="numpy", _nrt=True)


@lean
def measure(t, y, p, key, k, out):
    resolution, s_noise = p[pa0 + 3], p[pa0 + 4]
    for i in range(y.shape[0]):
        v = y[i]
        if s_noise > 0.0:
            v += s_noise * (2.0 * uniform(key, 1000 + i, k) - 1.0)
        if resolution > 0.0:
            v = resolution * math.floor(v / resolution + 0.5)
        out[i] = v


@glue
def clip(v, p):
    return min(max(v, p[pa0]), p[pa0 + 1])


@glue
def inputs(t, x, xd, z, p, u):
    if sampled:
        for i in range(n_u):
            u[i] = clip(z[zh + i] + z[zh + n_u + i], p)
        return
    if delayed_command:  # the command as it was one delay ago: evaluated on the delayed state
        xs = xd[n_cd:]
        command(t - p[pa0 + 5], xs[:n_p], xd[:n_cd], xs[n_p:], z[zc0:zc1], p[pc0:], u)
    else:
        command(t, x[:n_p], xd[:n_cd], x[n_p:], z[zc0:zc1], p[pc0:], u)
    for i in range(n_u):
        u[i] = clip(u[i], p)


@counted
def sample(k, t, x, xd, z, p, key):
    y = np.empty(n_p)
    measure(t, x[:n_p], p, key, k, y)
    draw(k, t, key, z[zc0:zc1], p[pc0:])
    command(t, y, xd[:n_cd], x[n_p:], z[zc0:zc1], p[pc0:], z[zh:zh + n_u])
    for i in range(n_u):
        a_noise = p[pa0 + 2]
        z[zh + n_u + i] = a_noise * (2.0 * uniform(key, 2000 + i, k) - 1.0) if a_noise > 0.0 else 0.0


@glue
def lags(t, x, z, p, out):
    # the controller's varying lags; the integrators fill in the constant ones (the actuator's) from p
    controller_lags(t, x[:n_p], x[n_p:], z[zc0:zc1], p[pc0:], out)


@counted
def history(t, t0, x0, p, out):
    plant_history(t, t0, x0, p, out)
    for i in range(n_p, out.shape[0]):  # a loop: an array assignment compiles a shape check and its message
        out[i] = x0[i]
"""

MODE_SOURCE = """

@glue
def rhs{i}(t, x, u, p, dx):
    plant_rhs{i}(t, x, u, p, dx)
    derivative(t, x[:n_p], x[n_p:], p[pc0:], dx[n_p:])
"""

GUARD_SOURCE = """

@glue
def condition{k}(t, x, u, z, p):
    return controller_condition{k}(t, x[:n_p], x[n_p:], z[zc0:zc1], p[pc0:])
"""

RESET_SOURCE = """

@inline
def reset{k}(t, x, u, z, p):
    controller_reset{k}(t, x[:n_p], x[n_p:], z[zc0:zc1], p[pc0:])
"""


def closed_loop(plant: System, controller: Controller, actuator: Actuator = Actuator(),
                sensor: Sensor = Sensor()) -> System:
    """Compose plant, controller, actuator and sensor into one System (layout: module docstring)."""
    if plant.input_law is not None or plant.sample is not None or plant.delays:
        raise ConfigError("plant", plant.name, "a plant whose inputs come only from the controller")
    if actuator.delay > 0 and controller.sample_period > 0:
        raise ConfigError("actuator.delay", actuator.delay, "0 with a sampled (zero-order hold) controller")
    if controller.draw is not None and controller.sample_period <= 0:
        raise ConfigError(f"{controller.name}.draw", "a kernel", "None unless the controller is sampled")
    if actuator.delay < 0 or sensor.resolution < 0 or sensor.noise < 0 or actuator.noise < 0:
        raise ConfigError("actuator/sensor", (actuator, sensor), "delay, resolution and noise >= 0")
    if (sensor.noise > 0 or actuator.noise > 0 or sensor.resolution > 0) and controller.sample_period <= 0:
        raise ConfigError("sensor/actuator noise and resolution", (sensor, actuator),
                          "0 unless the controller is sampled (a digital sensor samples)")
    n_p, n_c, n_u = plant.n_states, len(controller.states), len(plant.inputs)
    sampled = controller.sample_period > 0
    zc0 = len(plant.discrete)
    zc1 = zc0 + len(controller.discrete)
    n_x = n_p + n_c
    constants = {
        "n_p": n_p, "n_u": n_u, "pc0": len(plant.params.to_array()), "zc0": zc0, "zc1": zc1, "zh": zc1,
        "pa0": len(plant.params.to_array()) + len(controller.params.to_array()),
        "n_cd": len(controller.delays), "sampled": sampled, "delayed_command": actuator.delay > 0,
    }
    kernels = {
        "uniform": uniform, "command": controller.command, "derivative": controller.derivative or no_derivative,
        "controller_lags": controller.lags or no_lags, "draw": controller.draw or no_draw,
        "plant_history": plant.history or constant_history,
    }
    source = LOOP_SOURCE
    for i, m in enumerate(plant.modes):
        kernels[f"plant_rhs{i}"] = m.rhs
        source += MODE_SOURCE.format(i=i)
    for k, g in enumerate(controller.guards):
        kernels[f"controller_condition{k}"] = g.condition
        source += GUARD_SOURCE.format(k=k)
        if g.reset is not None:
            kernels[f"controller_reset{k}"] = g.reset
            source += RESET_SOURCE.format(k=k)
    module = compile_module("loop", source, kernels, constants)

    modes = tuple(Mode(m.name, getattr(module, f"rhs{i}")) for i, m in enumerate(plant.modes))
    guards = plant.guards + tuple(
        dataclasses.replace(g, condition=getattr(module, f"condition{k}"), active_in=None, target=None,
                            reset=getattr(module, f"reset{k}") if g.reset is not None else None)
        for k, g in enumerate(controller.guards))
    delays = tuple(Delay(d.state, f"controller.{d.lag}" if isinstance(d.lag, str) else d.lag, d.name)
                   for d in controller.delays)
    if actuator.delay > 0:
        delays += tuple(Delay(i, "actuator.delay", f"actuator:{i}") for i in range(n_x))
    held = tuple(Variable(f"command_{v.name}", v.unit, f"held command: {v.long_name or v.name}") for v in plant.inputs)
    noise = tuple(Variable(f"actuator_noise_{v.name}", v.unit, "actuator noise") for v in plant.inputs)
    return System(
        name=f"{plant.name}+{controller.name}",
        states=plant.states + controller.states,
        params=ClosedLoopParams(plant.params, controller.params, actuator, sensor),
        modes=modes,
        guards=guards,
        inputs=plant.inputs,
        discrete=plant.discrete + controller.discrete + (held + noise if sampled else ()),
        input_law=module.inputs,
        sample=module.sample if sampled else None,
        sample_period=controller.sample_period,
        delays=delays,
        lags=module.lags if any(d.lag is None for d in controller.delays) else None,
        max_lag=controller.max_lag,  # constant lags, the actuator's included, count at run time
        history=module.history if plant.history is not None else None,
        # a delayed command reads the loop state only through its delayed copies, a held one only
        # through the discrete state: the engine computes either once per time point
        inputs_read_state=not (sampled or actuator.delay > 0),
        inputs_read_delays=not sampled,
    )


def initial_state(plant_state, controller: Controller) -> np.ndarray:
    """The composed initial state: the plant's, then the controller's initial values (default 0)."""
    xc = np.zeros(len(controller.states))
    xc[: len(controller.initial)] = controller.initial
    return np.concatenate([np.asarray(plant_state, dtype=np.float64), xc])
