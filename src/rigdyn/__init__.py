"""rigdyn: dynamics and control of nonlinear engineering rigs.

One simulation core (systems with modes and guards, event-accurate and ensemble integrators, delays,
closed loops, analysis, identification and output) and thin rig modules on top of it.
All quantities are SI inside; conversions to rpm, %, kN happen only at the edges.
"""

__version__ = "0.1.0"
