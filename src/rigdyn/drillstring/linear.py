"""Steady drilling of the 2-DOF drill-string and its linearisation under a delayed PI speed loop.

At steady drilling the top and the bit turn at the set speed w_d [rad/s], the string carries the
bit's torque T_dr(w_d), and the motor supplies that plus its own damping:

    w_t = w_b = w_d,    k (theta_t - theta_b) = T_dr(w_d),    T_t = c_t w_d + T_dr(w_d).

Small deviations from it (the bit keeps slipping) follow, with the PI law of
:class:`~rigdyn.drillstring.control.PISpeedParams` applied through an actuator dead time tau [s],

    J_t w_t' = -k_p w_t(t - tau) + k_i I(t - tau) - (c_t + c) w_t - k x + c w_b
          x' = w_t - w_b
      J w_b' = c w_t + k x - (c + T_dr'(w_d)) w_b
          I' = -w_t

(x the twist deviation, I the controller's integral of w_d - w_t). T_dr'(w_d) < 0 is the velocity
weakening of the bit-rock law (thesis Eqs 4.19-4.21): it enters as a negative damping of the bit,
which only the top drive can outweigh, through the string. The characteristic roots of this delay
equation (:mod:`rigdyn.analysis.delay_roots`) give the loop's stability chart over (tau, k_p).
"""

from __future__ import annotations

import numpy as np

from rigdyn.analysis.delay_roots import LinearDelayEquation
from rigdyn.drillstring.control import PISpeedParams
from rigdyn.drillstring.models import TwoDofParams
from rigdyn.drillstring.torque import slip_torque, slip_torque_slope
from rigdyn.errors import ConfigError

__all__ = ["pi_loop_linearisation", "steady_drilling"]


def steady_drilling(plant: TwoDofParams, speed: float) -> tuple[np.ndarray, float]:
    """The steady-drilling state (w_t [rad/s], twist [rad], w_b [rad/s]) at bit speed ``speed``
    [rad/s] and the motor torque [N m] that holds it."""
    if not speed > 0:
        raise ConfigError("speed", speed, "a bit speed > 0 [rad/s] (steady drilling slips)")
    bit_torque = float(slip_torque(speed, plant.law))
    state = np.array([speed, bit_torque / plant.string_stiffness, speed])
    return state, plant.motor_damping * speed + bit_torque


def pi_loop_linearisation(plant: TwoDofParams, controller: PISpeedParams, delay: float) -> LinearDelayEquation:
    """The delay equation of small deviations (w_t, twist, w_b, I) from steady drilling at the
    controller's target speed, with the command delayed by ``delay`` [s]."""
    if not isinstance(controller, PISpeedParams):
        raise ConfigError("controller", type(controller).__name__, "PISpeedParams (the linearised law)")
    w = controller.target_speed
    steady_drilling(plant, w)  # checks the speed
    jt, ct, j = plant.motor_inertia, plant.motor_damping, plant.bha_inertia
    c, k = plant.string_damping, plant.string_stiffness
    weakening = float(slip_torque_slope(w, plant.law))
    a0 = np.array([[-(ct + c) / jt, -k / jt, c / jt, 0.0],
                   [1.0, 0.0, -1.0, 0.0],
                   [c / j, k / j, -(c + weakening) / j, 0.0],
                   [-1.0, 0.0, 0.0, 0.0]])
    command = np.zeros((4, 4))
    command[0, 0] = -controller.proportional_gain / jt
    command[0, 3] = controller.integral_gain / jt
    return LinearDelayEquation(a0, [(float(delay), command)])
