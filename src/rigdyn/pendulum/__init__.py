"""The parametric pendulum rig (thesis chapter 6): model, rotation controllers, orbits, presets, trials.

::

    from rigdyn.pendulum import PendulumParams, harmonic_forcing, pendulum_system       # the model
    from rigdyn.pendulum import controller, controlled_pendulum                         # the control
    from rigdyn.pendulum import find_rotating_orbit, rotation_fold                      # the orbits
    from rigdyn.pendulum import run_trials, initiated, kept_rotation                    # trials

Everything is SI (rad, rad/s, m, s, Hz); u is the motor torque over m g l and p, w, gamma are the
nondimensional parameters of Eq. 6.3, converted explicitly by :func:`to_nondimensional` and
:func:`harmonic_forcing`.
"""

from rigdyn.pendulum.control import (Law, LagRule, RotationControlParams, SwitchOff, controlled_pendulum,
                                     loop_params, rotation_controller)
from rigdyn.pendulum.model import (EFFORT, FORCING, IMPULSE, OMEGA, THETA, Forcing, HarmonicForcing, Nondimensional,
                                   PendulumParams, PendulumRigParams, harmonic_forcing, initial_state,
                                   natural_frequency, nondimensional_rhs, pendulum_system, to_nondimensional)
from rigdyn.pendulum.orbits import RotatingOrbit, RotationFold, find_rotating_orbit, rotation_fold, stroboscopic_map
from rigdyn.pendulum.presets import CONTROLLERS, controller, rig
from rigdyn.pendulum.trials import initiated, initiation_study, kept_rotation, mean_abs_u, motor_command, run_trials

__all__ = [
    "CONTROLLERS", "EFFORT", "FORCING", "IMPULSE", "OMEGA", "THETA", "Forcing", "HarmonicForcing", "LagRule", "Law",
    "Nondimensional", "PendulumParams", "PendulumRigParams", "RotatingOrbit", "RotationControlParams", "RotationFold",
    "SwitchOff", "controlled_pendulum", "controller", "find_rotating_orbit", "harmonic_forcing", "initial_state",
    "initiated", "initiation_study", "kept_rotation", "loop_params", "mean_abs_u", "motor_command",
    "natural_frequency", "nondimensional_rhs", "pendulum_system", "rig", "rotation_controller", "rotation_fold",
    "run_trials", "stroboscopic_map", "to_nondimensional",
]
