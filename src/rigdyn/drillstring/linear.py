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

(x the twist deviation, I the controller's integral of w_d - w_t; the soft-torque loop adds its
filter, see :func:`loop_linearisation`). T_dr'(w_d) < 0 is the velocity
weakening of the bit-rock law (thesis Eqs 4.19-4.21): it enters as a negative damping of the bit,
which only the top drive can outweigh, through the string. The characteristic roots of this delay
equation (:mod:`rigdyn.analysis.delay_roots`) give the loop's stability chart over (tau, k_p).
"""

from __future__ import annotations

import numpy as np

from rigdyn.analysis.delay_roots import LinearDelayEquation
from rigdyn.drillstring.control import PISpeedParams, SoftTorqueParams
from rigdyn.drillstring.models import TwoDofParams
from rigdyn.drillstring.torque import slip_torque, slip_torque_slope
from rigdyn.errors import ConfigError

__all__ = ["loop_linearisation", "steady_drilling"]


def steady_drilling(plant: TwoDofParams, speed: float) -> tuple[np.ndarray, float]:
    """The steady-drilling state (w_t [rad/s], twist [rad], w_b [rad/s]) at bit speed ``speed``
    [rad/s] and the motor torque [N m] that holds it."""
    if not speed > 0:
        raise ConfigError("speed", speed, "a bit speed > 0 [rad/s] (steady drilling slips)")
    bit_torque = float(slip_torque(speed, plant.law))
    state = np.array([speed, bit_torque / plant.string_stiffness, speed])
    return state, plant.motor_damping * speed + bit_torque


def loop_linearisation(plant: TwoDofParams, controller: PISpeedParams | SoftTorqueParams,
                       delay: float) -> LinearDelayEquation:
    """The delay equation of small deviations from steady drilling at the controller's target speed,
    with the command delayed by ``delay`` [s].

    States: (w_t, twist, w_b, I) for the PI loop, and (w_t, twist, w_b, I, F) for the soft-torque loop,
    whose error e = -w_t - g_T (T_s - F) (deviations) feeds I' = e and whose filter is
    F' = (T_s - F) / tau with T_s = k^ x + c^ (w_t - w_b). The command k_p e + k_i I is applied
    ``delay`` later; the controller's states follow the present measurements.
    """
    if not isinstance(controller, (PISpeedParams, SoftTorqueParams)):
        raise ConfigError("controller", type(controller).__name__,
                          "PISpeedParams or SoftTorqueParams (the loops with a linearisation)")
    w = controller.target_speed
    steady_drilling(plant, w)  # checks the speed
    jt, ct, j = plant.motor_inertia, plant.motor_damping, plant.bha_inertia
    c, k = plant.string_damping, plant.string_stiffness
    weakening = float(slip_torque_slope(w, plant.law))
    soft = isinstance(controller, SoftTorqueParams)
    n = 5 if soft else 4
    a0 = np.zeros((n, n))
    a0[:3, :3] = [[-(ct + c) / jt, -k / jt, c / jt],
                  [1.0, 0.0, -1.0],
                  [c / j, k / j, -(c + weakening) / j]]
    error = np.zeros(n)  # e in the deviations (w_t, twist, w_b, I[, F])
    error[0] = -1.0
    if soft:
        g, tau = controller.torque_gain, controller.filter_time
        string = np.array([controller.c_hat, controller.k_hat, -controller.c_hat, 0.0, 0.0])  # T_s
        error -= g * string
        error[4] += g
        a0[4] = (string - np.eye(n)[4]) / tau
    a0[3] = error
    command = np.zeros((n, n))
    command[0] = (controller.proportional_gain * error + controller.integral_gain * np.eye(n)[3]) / jt
    return LinearDelayEquation(a0, [(float(delay), command)])
