"""
Waves: the Pierson-Moskowitz spectrum and a realisation (Fig. 6.11)
===================================================================

The one-parameter Pierson-Moskowitz spectrum of thesis Eq. 6.11 for the four significant heights of
Fig. 6.11, with its peak w_p = 0.4 sqrt(g / Hs) (the thesis prints 125.2, 39.6, 12.5 and 3.96 rad/s),
then one sea state split into bands of equal energy (Eq. 6.12), its component amplitudes (Eq. 6.13)
and a few seconds of three realisations of the elevation.
"""

import matplotlib.pyplot as plt
import numpy as np

from rigdyn.waves import PiersonMoskowitz, equal_energy, record_times, synthesise, wave_components

heights_m = [1e-4, 1e-3, 1e-2, 1e-1]
omega = np.geomspace(1.0, 1000.0, 800)  # [rad/s]

fig, ax = plt.subplots(figsize=(6, 3.5))
for hs in heights_m:
    spectrum = PiersonMoskowitz(hs)
    ax.loglog(omega, spectrum.density(omega), label=f"Hs = {hs:g} m")
    print(f"Hs = {hs:g} m: peak at {spectrum.peak_frequency:.2f} rad/s, m0 = {spectrum.m0:.3g} m^2")
ax.set(xlabel="w [rad/s]", ylabel="S(w) [m$^2$ s/rad]", ylim=(1e-16, 1e-2), title="Fig. 6.11")
ax.legend()

# %%
# A realisation
# -------------
# Five bands of equal energy below a cut-off of 5 rad/s for Hs = 0.95 m (the waves module's
# example), the amplitude of each component, and the elevation of three realisations whose random
# phases come from the master seed.

spectrum = PiersonMoskowitz(0.95)
bands = equal_energy(spectrum, 5, 5.0)
wave = wave_components(spectrum, bands)
ds = synthesise(wave, record_times(60.0, 0.05), seed=1, realisations=3)
print(ds["amplitude"].values.round(4), ds["amplitude"].attrs["units"])

fig, ax = plt.subplots(figsize=(6, 3))
for r in ds["realisation"].values:
    ax.plot(ds["time"], ds["elevation"].sel(realisation=r), lw=1, label=f"realisation {r}")
ax.set(xlabel="t [s]", ylabel=f"Y [{ds['elevation'].attrs['units']}]")
ax.legend(fontsize="small")
plt.show()
