"""
Your own model: a bouncing ball and a delay equation
====================================================

A model is a frozen parameter dataclass in SI units plus pure compiled functions; modes switch at
declared guards, never inside a right-hand side. The bouncing ball: one mode (flight), one guard
(the impact, height crossing zero downwards) whose reset reverses the velocity with a coefficient of
restitution. Its impact times are known in closed form: from rest at height h the first impact is at
sqrt(2 h / g), and each flight after it lasts e times the one before.
"""

from dataclasses import dataclass

import matplotlib.pyplot as plt
import numba
import numpy as np

from rigdyn import Delay, Guard, Mode, Params, System, Variable, simulate_ensemble, solve


@dataclass(frozen=True)
class BallParams(Params):
    gravity: float = 9.81  # [m/s^2]
    restitution: float = 0.9  # [1]


@numba.njit
def flight(t, x, u, p, dx):
    dx[0] = x[1]
    dx[1] = -p[0]


@numba.njit
def height(t, x, u, z, p):
    return x[0]


@numba.njit
def bounce(t, x, u, z, p):
    x[1] = -p[1] * x[1]


ball = System("ball", (Variable("height", "m"), Variable("velocity", "m/s")), BallParams(),
              modes=(Mode("flight", flight),), guards=(Guard("impact", height, direction=-1, reset=bounce),))

t = np.linspace(0.0, 5.0, 1001)
sol = solve(ball, [1.0, 0.0], (0.0, 5.0), save_at=t)  # event-accurate DP5(4), impacts located
first = np.sqrt(2 * 1.0 / 9.81)
exact = np.concatenate([[first], first + 2 * first * np.cumsum(0.9 ** np.arange(1, 3))])
print("impacts [s]:", sol.event_t[:3].round(6), "closed form:", exact.round(6), "|", sol.status.message)

# %%
# An ensemble of balls
# --------------------
# 1000 balls from random heights and velocities on the fixed-step RK4 engine, compiled once, in
# parallel over chunks of members (the crossings are located inside a step).

rng = np.random.default_rng(0)
ens = simulate_ensemble(ball, rng.uniform(0.5, 2.0, (1000, 2)), (0.0, 5.0), dt=1e-3, seed=1, save_every=10)
fig, ax = plt.subplots(figsize=(6, 3))
ax.plot(sol.t, sol.x[:, 0], "k", lw=2, label="solve, h = 1 m")
ax.plot(ens.t, ens.x[:, :20, 0], lw=0.6, alpha=0.6)
ax.set(xlabel="t [s]", ylabel="height [m]", title="20 of 1000 ensemble members")
ax.legend()

# %%
# A delay differential equation
# -----------------------------
# x'(t) = -x(t - 1), written as printed: a vector field with the extra argument ``xd`` reads the
# delayed state, and the lag names a parameter, read at run time, so a sweep over the lag compiles
# once. With x = 1 before t = 0 the method of steps gives x = 1 - t on [0, 1] and
# x = 1 - t + (t - 1)^2 / 2 on [1, 2].


@dataclass(frozen=True)
class DelayParams(Params):
    rate: float = 1.0  # [1/s]
    tau: float = 1.0  # lag [s]


@numba.njit
def delayed_decay(t, x, xd, u, p, dx):  # x'(t) = -rate x(t - tau)
    dx[0] = -p[0] * xd[0]


dde = System("dde", (Variable("x", "1"),), DelayParams(), modes=(Mode("run", delayed_decay),),
             delays=(Delay(0, lag="tau"),))  # x = x0 before t0
t = np.linspace(0.0, 20.0, 801)
sol = solve(dde, [1.0], (0.0, 20.0), save_at=t)
steps = np.where(t <= 1, 1 - t, 1 - t + (t - 1) ** 2 / 2)
print("largest error against the method of steps on [0, 2]:", np.max(np.abs(sol.x[t <= 2, 0] - steps[t <= 2])))

fig, ax = plt.subplots(figsize=(6, 3))
for tau in (0.5, 1.0, 1.5, 1.7):  # one compilation for every lag; oscillations grow past pi / 2
    run = solve(dde.with_params(DelayParams(tau=tau)), [1.0], (0.0, 20.0), save_at=t)
    ax.plot(run.t, run.x[:, 0], lw=1, label=f"tau = {tau} s")
ax.set(xlabel="t [s]", ylabel="x [1]", title="x' = -x(t - tau)")
ax.legend(fontsize="small")
plt.show()
