"""
Pendulum: bang-bang initiation of rotation (Fig. 6.4)
=====================================================

The parametric pendulum of chapter 6, its pivot shaken vertically at p = 0.2, started from near rest
with the bang-bang controller of Eq. 6.5 (the motor at its limit in the sense of the angular
velocity, switched off after the first full revolution). The thesis shows one trial each: rotation
starts at 2 Hz and does not at 1.6 Hz. Here eight trials per frequency of 20 s (the scenario runs 40
of 30 s) give rates, and trial 0 of each is drawn.
"""

import matplotlib.pyplot as plt
import numpy as np

from rigdyn.pendulum import initiation_study, rig

ds = initiation_study(rig(), ["bang_bang"], [2.0, 1.6], [0.2], trials=8, duration=20.0, window=5.0,
                      seed=1, save_interval=0.02, examples=True)
for f in ds["frequency"].values:
    rate = float(ds["success_rate"].sel(controller="bang_bang", frequency=f, p=0.2))
    print(f"{f:.1f} Hz: rotation started in {rate:.0%} of the trials")

fig, axes = plt.subplots(2, 1, figsize=(6, 4.5), sharex=True)
for f in ds["frequency"].values:
    case = dict(controller="bang_bang", frequency=f, p=0.2)
    axes[0].plot(ds["time"], ds["example_theta"].sel(case) / (2 * np.pi), label=f"{f:.1f} Hz")
    axes[1].plot(ds["time_u"], ds["example_u"].sel(case), lw=1)
axes[0].set(ylabel="theta / 2 pi [1]", title="Fig. 6.4: trial 0 at each frequency, p = 0.2")
axes[1].set(xlabel="t [s]", ylabel="u = T / (m g l) [1]")
axes[0].legend()
plt.show()
