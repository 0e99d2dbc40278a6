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

from rigdyn.core.closed_loop import Actuator, Controller, Sensor, closed_loop  # noqa: E402
from rigdyn.core.system import Delay, Guard, Mode, Params, System, Variable  # noqa: E402
from rigdyn.errors import ConfigError, Status  # noqa: E402
from rigdyn.integrate.ensemble import simulate_ensemble  # noqa: E402
from rigdyn.integrate.solve import solve  # noqa: E402

__all__ = [
    "Actuator", "ConfigError", "Controller", "Delay", "Guard", "Mode", "Params", "Sensor", "Status",
    "System", "Variable", "closed_loop", "simulate_ensemble", "solve",
]
