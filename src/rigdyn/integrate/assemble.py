"""Turn a :class:`~rigdyn.core.system.System` into the compiled module an integrator runs.

The modes and guards of a system are data; the integrators need one vector field, one guard vector
and one jump function that dispatch on the mode and the guard index. These are generated as source
with one branch per mode or guard, followed by the integrator's template
(``integrate/templates/<kind>.py``), and compiled by :mod:`rigdyn.core.codegen` with the
system's kernels bound by name, so the compiler can inline the model code into the integrator's
loops (kernels that declare forceinline, and the integrators' glue) and numba caches the machine code
on disk.

Dispatch signatures (one member, 1-D arrays):

* ``rhs(t, x, xd, u, p, mode, dx)``: the mode's vector field for given inputs ``u`` (and delayed
  states ``xd``, passed to the modes that read them).
* ``guard_conditions(t, x, u, z, p, mode, g)``: every guard for given inputs; NaN where inactive.
* ``field(t, x, xd, z, p, mode, u, dx)``: inputs into ``u``, then ``rhs``.
* ``guard_values(t, x, xd, z, p, mode, u, g)``: inputs into ``u``, then ``guard_conditions``.
* ``jump(k, t, x, u, z, p, mode) -> int``: guard ``k``'s reset, returning the new mode.
* ``lags(t, x, z, p, out)``: the system's ``lags`` kernel for the varying lags, then every
  constant lag read from ``p`` at its position (``System.lag_positions``).

Lags are values: the integrators run with :meth:`System.run_params` rows (the parameters, then the
lags given as numbers) and take the history length and the breaking points from the lag values of
each run (:func:`lag_values`, :func:`history_span`).

Constants besides the sizes: ``shared_lag_index`` (the position in ``p`` of the one constant lag
that every delay reads, or -1 when the lags differ or vary: the fixed-step engine then locates each
delay on its own), ``rhs_reads_delays`` (some mode reads ``xd``), ``inputs_read_state`` and
``inputs_read_delays`` (see :class:`~rigdyn.core.system.System`).
"""

from __future__ import annotations

import types
from functools import cache
from importlib import resources

import numpy as np

from rigdyn.core.codegen import compile_module
from rigdyn.core.system import System, constant_history, no_inputs, no_lags, no_sample
from rigdyn.errors import ConfigError
from rigdyn.integrate.reducers import no_reducer


# Decorators of the generated integrator modules (see the cost model in templates/fixed_step.py):
# lean: compiled without reference counting (_nrt=False), so a call passes its arrays without the
# atomic count updates that otherwise cost more than a stage's work; such code allocates nothing.
# It is a call: forceinline=False is set, because numba gives a function that leaves it unset the
# setting of the function it is first compiled from, so a lean function first reached from a glue
# one was inlined at every call site (the adaptive engine's whole vector field at seven sites).
# glue: the same, inlined by LLVM into its callers (forceinline): a call would copy every buffer's
# descriptor. numba's own inline="always" inlined them too, but copied and typed each body again at
# every call site, which made a module's compile about a quarter longer. A generated module is
# cached when it is a file. Both are called from compiled code only, so they are compiled without the
# wrappers that let Python (or C) call them (no_cpython_wrapper, no_cfunc_wrapper): each wrapper is typed,
# optimised and turned into machine code of its own, which made the fixed-step template's compile about
# a tenth longer.
LEAN = """\
lean = numba.njit(cache="__file__" in globals(), nogil=True, error_model="numpy", _nrt=False,
                  forceinline=False, no_cpython_wrapper=True, no_cfunc_wrapper=True)
glue = numba.njit(nogil=True, error_model="numpy", _nrt=False, forceinline=True, no_cpython_wrapper=True,
                  no_cfunc_wrapper=True)


@glue
def copy(src, dst):
    # a loop: an array assignment (x[:] = y) may allocate a temporary, which code without reference
    # counting cannot, and compiles numba's shape check and its message (about 0.4 s at each site)
    for i in range(dst.shape[0]):
        dst[i] = src[i]
"""


def dispatch_source(system: System) -> tuple[str, dict, dict]:
    """Source of the dispatch functions of the module docstring, with the kernels and constants it
    needs."""
    modes = system.mode_names
    positions = system.lag_positions()
    kernels: dict = {"inputs": system.input_law or no_inputs, "sample": system.sample or no_sample,
                     "history": system.history or constant_history, "system_lags": system.lags or no_lags}
    constants: dict = {
        "n_states": system.n_states,
        "directions": np.array([g.direction for g in system.guards], dtype=np.int64),
        "terminal": np.array([g.terminal for g in system.guards], dtype=np.bool_),
        "n_guards": len(system.guards),
        "n_delays": len(system.delays),
        "n_inputs": max(len(system.inputs), 1),
        "delay_states": np.array([d.state for d in system.delays], dtype=np.int64),
        "has_sample": system.sample is not None,
        "shared_lag_index": shared_lag_index(system),
        "rhs_reads_delays": any(m.reads_delays for m in system.modes),
        "inputs_read_state": system.inputs_read_state,
        "inputs_read_delays": system.inputs_read_delays,
    }
    lines = LEAN.splitlines() + ["", "", "@glue", "def rhs(t, x, xd, u, p, mode, dx):"]
    for i, m in enumerate(system.modes):
        kernels[f"rhs{i}"] = m.rhs
        call = f"rhs{i}(t, x, xd, u, p, dx)" if m.reads_delays else f"rhs{i}(t, x, u, p, dx)"
        lines += [f"    {'if' if i == 0 else 'elif'} mode == {i}:", f"        {call}"]
    lines += ["", "", "@glue", "def guard_conditions(t, x, u, z, p, mode, g):"]
    jump = ["", "", "@inline", "def jump(k, t, x, u, z, p, mode):"]
    for k, g in enumerate(system.guards):
        kernels[f"cond{k}"] = g.condition
        test = "True" if g.active_in is None else " or ".join(f"mode == {modes.index(m)}" for m in g.active_in)
        lines.append(f"    g[{k}] = cond{k}(t, x, u, z, p) if {test} else np.nan")
        jump.append(f"    if k == {k}:")
        if g.reset is not None:
            kernels[f"reset{k}"] = g.reset
        if isinstance(g.target, tuple):
            constants[f"targets{k}"] = np.array([modes.index(m) for m in g.target], dtype=np.int64)
            jump.append(f"        return targets{k}[reset{k}(t, x, u, z, p)]")
            continue
        if g.reset is not None:
            jump.append(f"        reset{k}(t, x, u, z, p)")
        jump.append(f"        return {modes.index(g.target) if g.target else 'mode'}")
    lines.append("    return")
    lines += ["", "", "@glue", "def field(t, x, xd, z, p, mode, u, dx):", "    inputs(t, x, xd, z, p, u)",
              "    rhs(t, x, xd, u, p, mode, dx)"]
    lines += ["", "", "@glue", "def guard_values(t, x, xd, z, p, mode, u, g):", "    inputs(t, x, xd, z, p, u)",
              "    guard_conditions(t, x, u, z, p, mode, g)"]
    jump.append("    return mode")
    # the constant lags are values read from p: a new value runs on the same code
    lags = ["", "", "@glue", "def lags(t, x, z, p, out):", "    system_lags(t, x, z, p, out)"]
    lags += [f"    out[{i}] = p[{j}]" for i, j in enumerate(positions) if j >= 0]
    return "\n".join(lines + jump + lags) + "\n", kernels, constants


@cache
def _template(kind: str) -> str:
    return resources.files("rigdyn.integrate.templates").joinpath(f"{kind}.py").read_text()


_MODULES: dict[tuple, types.ModuleType] = {}


def compiled(system: System, kind: str, custom_reducer=no_reducer) -> types.ModuleType:
    """The compiled module of integrator ``kind`` ("fixed_step" or "adaptive") for this system's
    structure (see ``System.structure``) and the fixed-step engine's ``Custom`` reducer kernel, built
    once per process and cached on disk."""
    key = (system.structure(), kind, custom_reducer)
    if key not in _MODULES:
        source, kernels, constants = dispatch_source(system)
        if kind == "fixed_step":
            kernels["custom_reducer"] = custom_reducer
        _MODULES[key] = compile_module(kind, source + "\n\n" + _template(kind), kernels, constants)
    return _MODULES[key]


def shared_lag_index(system: System) -> int:
    """The position in ``p`` of the one constant lag every delay reads (an actuator delay: the same
    parameter), else -1. Decided by structure; the lag's value is read at run time."""
    positions = set(system.lag_positions())
    if system.lags is not None or len(positions) != 1 or -1 in positions:
        return -1
    return positions.pop()


def lag_values(system: System, rows: np.ndarray) -> np.ndarray:
    """The constant lags [s] of each run, shape (runs, constant delays), from ``run_params`` rows.

    Raises
    ------
    ConfigError
        For a lag that is not a finite number >= 0 (0: the present state).
    """
    delays = [(d, j) for d, j in zip(system.delays, system.lag_positions()) if j >= 0]
    values = rows[:, [j for _, j in delays]]
    for k, (d, _) in enumerate(delays):
        bad = ~(np.isfinite(values[:, k]) & (values[:, k] >= 0))
        if np.any(bad):
            field = d.lag if isinstance(d.lag, str) else f"delay {d.name or d.state}.lag"
            raise ConfigError(field, float(values[bad, k][0]), "a lag >= 0 [s] (0: the present state)")
    return values


def history_span(system: System, lags: np.ndarray) -> float:
    """How far back [s] the integrators keep the history: the declared bound of the varying lags or
    the longest constant lag of the runs, whichever is larger."""
    return max(float(system.max_lag), float(lags.max()) if lags.size else 0.0)
