"""The rotor rig: an asymmetric Jeffcott rotor inside a snubber ring (thesis chapter 5, Appendix B).

SI units throughout (m, m/s, N, rad/s).
"""

from rigdyn.rotor.contact import RingPosition, RingStatus, solve_ring_position
from rigdyn.rotor.linear import (grazing_frequency, linear_amplitudes, linear_response,
                                 linear_steady_state, max_radius)
from rigdyn.rotor.model import RotorParams, contact_observables, jeffcott_rotor, ring_and_force
from rigdyn.rotor.presets import table_5_2, table_5_3_windows

__all__ = [
    "RingPosition",
    "RingStatus",
    "RotorParams",
    "contact_observables",
    "grazing_frequency",
    "jeffcott_rotor",
    "linear_amplitudes",
    "linear_response",
    "linear_steady_state",
    "max_radius",
    "ring_and_force",
    "solve_ring_position",
    "table_5_2",
    "table_5_3_windows",
]
