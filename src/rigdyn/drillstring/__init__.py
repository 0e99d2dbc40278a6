"""The drill-string rig (thesis chapters 3-4, Appendix A): bit-rock torque, stick-slip models, motor
identification, sliding-mode control and the measures of stick-slip. SI units throughout (rad/s,
N m, N, kg m^2); rpm, % and kN appear only in the thesis tables and at the edges.
"""

from rigdyn.drillstring.control import (MAX_WINDOWS, PISpeedParams, SlidingModeParams, SoftTorqueParams,
                                        TopDriveParams, drill_loop, loop_initial_discrete, loop_initial_state,
                                        switching_times, top_drive_controller, window_fields)
from rigdyn.drillstring.measures import (LimitCycle, StickStats, bit_speed_frequency, limit_cycle, peak_to_peak,
                                         reduction_from_amplitudes, settling_time, severity_index, signal_range,
                                         stick_stats, vibration_reduction)
from rigdyn.drillstring.models import (FixedPoint, OneDofParams, TwoDofParams, fixed_points_2dof, one_dof,
                                       steady_drilling_speeds, two_dof)
from rigdyn.drillstring.motor import (RunUpIdentification, damping_from_final_speed, damping_from_pair, fit_run_up,
                                      identify_run_up_two_point, identify_shaft_free_decay, motor_torque_at_request,
                                      motor_torque_from_estimate, motor_torque_from_pair, requested_torque_percent,
                                      two_point_bias)
from rigdyn.drillstring.torque import (TorqueFit, TorqueLaw, breakaway_torque, equivalent_friction, fit_torque_law,
                                       fit_torque_law_by_wob, slip_torque, slip_torque_quadrature, slip_torque_slope)

__all__ = [
    "MAX_WINDOWS", "FixedPoint", "LimitCycle", "OneDofParams", "PISpeedParams", "RunUpIdentification",
    "SlidingModeParams", "SoftTorqueParams", "StickStats", "TopDriveParams", "TorqueFit", "TorqueLaw", "TwoDofParams",
    "bit_speed_frequency", "breakaway_torque", "damping_from_final_speed", "damping_from_pair", "drill_loop",
    "equivalent_friction", "fit_run_up", "fit_torque_law", "fit_torque_law_by_wob", "fixed_points_2dof",
    "identify_run_up_two_point", "identify_shaft_free_decay", "limit_cycle", "loop_initial_discrete",
    "loop_initial_state", "motor_torque_at_request", "motor_torque_from_estimate", "motor_torque_from_pair",
    "one_dof", "peak_to_peak", "reduction_from_amplitudes", "requested_torque_percent", "settling_time",
    "severity_index", "signal_range", "slip_torque", "slip_torque_quadrature", "slip_torque_slope",
    "steady_drilling_speeds", "stick_stats", "switching_times", "top_drive_controller", "two_dof",
    "two_point_bias", "vibration_reduction", "window_fields",
]
