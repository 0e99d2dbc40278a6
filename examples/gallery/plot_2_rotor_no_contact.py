"""
Rotor: the no-contact response against its closed form
======================================================

Below the grazing speed the Jeffcott rotor of chapter 5 never touches the snubber ring, and its
steady unbalance response is linear: per axis an amplitude ``m rho w^2 / |k_r - M w^2 + i c w|``
around the static offset. The event-accurate solver, started on that orbit at 40 rad/s with the
Table 5.2 parameters, stays on it; a short sweep of the closed form's largest radius against the
radial clearance gamma gives the speed at which contact begins (the lower edge of the windows of
Table 5.3).
"""

import matplotlib.pyplot as plt
import numpy as np

from rigdyn import solve
from rigdyn.rotor import (grazing_frequency, jeffcott_rotor, linear_response, linear_steady_state, max_radius,
                          table_5_2)

params = table_5_2(omega=40.0)  # [rad/s]
rotor = jeffcott_rotor(params)
period = 2 * np.pi / params.omega
t = np.linspace(0.0, 10 * period, 2001)  # [s]
sol = solve(rotor, linear_steady_state(params), (0.0, t[-1]), save_at=t, rtol=1e-10, atol=1e-14)
exact = linear_response(params, t)
error = np.max(np.abs(sol.x[:, :2] - exact[:, :2]))
print(sol.status.message, f"| {sol.event_t.size} contacts | largest deviation from the closed form {error:.1e} m")

fig, ax = plt.subplots(figsize=(4.5, 4.5))
circle = np.linspace(0, 2 * np.pi, 200)
ax.plot(params.gamma * np.cos(circle) * 1e3, params.gamma * np.sin(circle) * 1e3, "k--", lw=1, label="clearance")
ax.plot(exact[:, 0] * 1e3, exact[:, 1] * 1e3, lw=3, alpha=0.4, label="closed form")
ax.plot(sol.x[:, 0] * 1e3, sol.x[:, 1] * 1e3, lw=1, label="solve")
ax.set(xlabel="x_r [mm]", ylabel="y_r [mm]", aspect="equal", title="orbit at 40 rad/s")
ax.legend(fontsize="small", loc="lower right")

# %%
# Where contact begins
# --------------------
# The no-contact orbit's largest distance from the ring centre over the spin speed, and the speed at
# which it reaches the clearance.

speeds = np.linspace(30.0, 90.0, 61)  # [rad/s]
radius = [max_radius(params.replace(omega=w)) for w in speeds]
grazing = grazing_frequency(params)
print(f"grazing at {grazing:.2f} rad/s")

fig, ax = plt.subplots(figsize=(6, 3))
ax.plot(speeds, np.array(radius) * 1e3, label="largest radius of the no-contact orbit")
ax.axhline(params.gamma * 1e3, color="k", ls="--", lw=1, label="clearance gamma")
ax.axvline(grazing, color="C3", lw=1, label=f"grazing, {grazing:.1f} rad/s")
ax.set(xlabel="spin speed [rad/s]", ylabel="radius [mm]")
ax.legend(fontsize="small")
plt.show()
