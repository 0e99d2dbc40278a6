"""Turn a :class:`~rigdyn.core.system.System` into the few compiled functions the integrators call.

The modes and guards of a system are data; the integrators need one vector field, one guard vector and
one jump function that dispatch on the mode and guard index. These are generated as source text with
one branch per mode or guard, and compiled with the system's own kernels bound as globals, so numba
inlines the model code into the integrators' loops.

Assembled signatures (one member, 1-D arrays):

* ``field(t, x, xd, z, p, mode, u, dx)``: inputs then the mode's vector field.
* ``guard_values(t, x, xd, z, p, mode, u, g)``: inputs then every guard; NaN where inactive.
* ``jump(k, t, x, u, z, p, mode) -> int``: guard ``k``'s reset, returning the new mode.
* ``sample(k, t, x, xd, z, p, key)``, ``lags(t, x, z, p, out)``, ``history(t, t0, x0, p, out)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from rigdyn.core.system import System


@dataclass(frozen=True)
class Assembled:
    """Compiled dispatch functions of a system and the static data the integrators need."""

    field: Any
    guard_values: Any
    jump: Any
    sample: Any
    lags: Any
    history: Any
    directions: np.ndarray  # int64 per guard: -1, 0, +1
    terminal: np.ndarray  # bool per guard
    n_inputs: int
    n_delays: int
    delay_states: np.ndarray  # int64 index into x per delay
    has_sample: bool
    constant_lags: np.ndarray  # the lags [s] known in advance (for breaking points); may be empty


@numba.njit(inline="always")
def _no_inputs(t, x, xd, z, p, u):
    pass


@numba.njit(inline="always")
def _no_sample(k, t, x, xd, z, p, key):
    pass


@numba.njit(inline="always")
def _no_lags(t, x, z, p, out):
    pass


@numba.njit(inline="always")
def _constant_history(t, t0, x0, p, out):
    out[:] = x0


def _compile(source: str, name: str, namespace: dict) -> Any:
    exec(compile(source, f"<rigdyn {name}>", "exec"), namespace)
    return numba.njit(namespace[name])


_CACHE: dict[tuple, dict] = {}


def compiled(system: System, kind: str, build) -> Any:
    """The compiled function ``kind`` of systems with this structure, built once per process."""
    entry = _CACHE.setdefault(system.structure(), {})
    if kind not in entry:
        entry[kind] = build(assemble(system))
    return entry[kind]


def assemble(system: System) -> Assembled:
    """Compile (once per structure, see ``System.structure``) the dispatch functions of ``system``."""
    entry = _CACHE.setdefault(system.structure(), {})
    if "assembled" in entry:
        return entry["assembled"]
    modes = system.mode_names
    ns: dict = {"np": np, "inputs": system.input_law or _no_inputs}
    for i, m in enumerate(system.modes):
        ns[f"rhs{i}"] = m.rhs
    lines = ["def field(t, x, xd, z, p, mode, u, dx):", "    inputs(t, x, xd, z, p, u)"]
    for i in range(len(modes)):
        lines.append(f"    {'if' if i == 0 else 'elif'} mode == {i}:")
        lines.append(f"        rhs{i}(t, x, u, p, dx)")
    field = _compile("\n".join(lines), "field", ns)

    lines = ["def guard_values(t, x, xd, z, p, mode, u, g):", "    inputs(t, x, xd, z, p, u)"]
    jump_lines = ["def jump(k, t, x, u, z, p, mode):"]
    for k, g in enumerate(system.guards):
        ns[f"cond{k}"] = g.condition
        active = [modes.index(m) for m in g.active_in] if g.active_in else None
        test = "True" if active is None else " or ".join(f"mode == {a}" for a in active)
        lines.append(f"    g[{k}] = cond{k}(t, x, u, z, p) if {test} else np.nan")
        jump_lines.append(f"    if k == {k}:")
        if g.reset is not None:
            ns[f"reset{k}"] = g.reset
        if isinstance(g.target, tuple):
            ns[f"targets{k}"] = np.array([modes.index(m) for m in g.target], dtype=np.int64)
            jump_lines.append(f"        return targets{k}[reset{k}(t, x, u, z, p)]")
            continue
        if g.reset is not None:
            jump_lines.append(f"        reset{k}(t, x, u, z, p)")
        jump_lines.append(f"        return {modes.index(g.target) if g.target else 'mode'}")
    lines.append("    return")
    jump_lines.append("    return mode")
    guard_values = _compile("\n".join(lines), "guard_values", ns)
    jump = _compile("\n".join(jump_lines), "jump", ns)

    lags = system.lags
    if system.delays and lags is None:
        body = "".join(f"\n    out[{i}] = {float(d.lag)!r}" for i, d in enumerate(system.delays))
        lags = _compile("def lags(t, x, z, p, out):" + body, "lags", {})
    assembled = Assembled(
        field=field,
        guard_values=guard_values,
        jump=jump,
        sample=system.sample or _no_sample,
        lags=lags or _no_lags,
        history=system.history or _constant_history,
        directions=np.array([g.direction for g in system.guards], dtype=np.int64),
        terminal=np.array([g.terminal for g in system.guards], dtype=np.bool_),
        n_inputs=len(system.inputs),
        n_delays=len(system.delays),
        delay_states=np.array([d.state for d in system.delays], dtype=np.int64),
        has_sample=system.sample is not None,
        constant_lags=np.array([d.lag for d in system.delays if d.lag is not None], dtype=np.float64),
    )
    entry["assembled"] = assembled
    return assembled
