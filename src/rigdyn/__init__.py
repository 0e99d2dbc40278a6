"""rigdyn: dynamics and control of nonlinear engineering rigs.

One simulation core (systems with modes and guards, event-accurate and ensemble integrators, delays,
closed loops, analysis, identification and output) and thin rig modules on top of it.
All quantities are SI inside; conversions to rpm, %, kN happen only at the edges.

The public API::

    from rigdyn import System, Mode, Guard, Delay, Params, Variable     # models
    from rigdyn import Controller, Actuator, Sensor, closed_loop        # closed loops
    from rigdyn import solve, simulate_ensemble                         # integrators
    from rigdyn import Status, ConfigError                              # outcomes and errors
"""

__version__ = "0.1.0"

from rigdyn.lazy import lazy_attributes

# Where each public name lives; imported on first use, so that `rigdyn --version` or `rigdyn list`
# does not pay for numba and xarray.
_PUBLIC = {
    "Actuator": "rigdyn.core.closed_loop", "Controller": "rigdyn.core.closed_loop",
    "Sensor": "rigdyn.core.closed_loop", "closed_loop": "rigdyn.core.closed_loop",
    "Delay": "rigdyn.core.system", "Guard": "rigdyn.core.system", "Mode": "rigdyn.core.system",
    "Params": "rigdyn.core.system", "System": "rigdyn.core.system", "Variable": "rigdyn.core.system",
    "ConfigError": "rigdyn.errors", "Status": "rigdyn.errors",
    "simulate_ensemble": "rigdyn.integrate.ensemble", "solve": "rigdyn.integrate.solve",
}


__getattr__, __dir__ = lazy_attributes(__name__, _PUBLIC)


__all__ = [
    "Actuator", "ConfigError", "Controller", "Delay", "Guard", "Mode", "Params", "Sensor", "Status",
    "System", "Variable", "closed_loop", "simulate_ensemble", "solve",
]
