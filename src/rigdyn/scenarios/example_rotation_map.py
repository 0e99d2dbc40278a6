"""Registers the example parameter map (probability of rotation of the driven pendulum)."""

from rigdyn.examples.pendulum_rotation_map import PendulumRotationMap
from rigdyn.scenarios.registry import register

register(PendulumRotationMap)
