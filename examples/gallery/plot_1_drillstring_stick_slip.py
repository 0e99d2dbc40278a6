"""
Drill-string: stick-slip of the 2-DOF model (Fig. 4.8)
======================================================

The motor and the bottom-hole assembly (BHA) of the drill-string rig joined by a torsional spring
(thesis Eqs 4.16-4.18), with the bit-rock torque law of Table 3.3 (row 1.88 kN, rad/s reading) at a
weight on bit of 1.76 kN and a constant motor torque of 39.57 N m (section 4.3.2). From rest, the bit
sticks and slips in a limit cycle; the thesis prints its frequency as 0.49 Hz. The BHA inertia is not
printed: 1.13 kg m^2 is the value inferred from that frequency (see ``docs/readings.md``), so the
frequency below checks the run, not the model.

The run is shorter than the thesis' 200 s (measured over the last 60 s instead of 100-200 s).
"""

import matplotlib.pyplot as plt
import numpy as np

from rigdyn import solve
from rigdyn.drillstring import (SlidingModeParams, TwoDofParams, bit_speed_frequency, drill_loop,
                                loop_initial_discrete, loop_initial_state, stick_stats)

plant = TwoDofParams()  # the Fig. 4.8 setup (SI)
# a controller whose windows are empty never switches on: the motor gives its open-loop torque
motor = SlidingModeParams(open_loop_torque=39.57)  # [N m], section 4.3.2
loop = drill_loop(plant, motor)

t = np.arange(0.0, 120.0 + 1e-9, 0.01)  # [s]
sol = solve(loop, loop_initial_state(loop), (0.0, t[-1]), save_at=t, rtol=1e-9, atol=1e-11,
            z0=loop_initial_discrete(motor))
print(sol.status.message)
top_speed, bit_speed = sol.x[:, 0], sol.x[:, 2]  # [rad/s]
stuck = sol.mode == loop.mode_index("stick")

frequency = bit_speed_frequency(sol.t, bit_speed, 60.0)
sticking = stick_stats(sol.t, stuck, 60.0)
print(f"stick-slip frequency {frequency:.3f} Hz (thesis: 0.49 Hz); bit stuck {sticking.fraction:.0%} of the time")

fig, ax = plt.subplots(figsize=(6, 3.5))
ax.plot(sol.t, top_speed, label="top (motor)")
ax.plot(sol.t, bit_speed, label="bit", lw=1)
ax.set(xlabel="t [s]", ylabel="angular velocity [rad/s]", xlim=(60, 120), ylim=(-0.5, 8.0),
       title=f"Fig. 4.8: stick-slip at {frequency:.3f} Hz")
ax.legend(ncols=2, loc="upper center")
plt.show()
