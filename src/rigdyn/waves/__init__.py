"""Sea waves for wave-excited rigs (thesis Sec. 6.7-6.8): spectra, discretisation, synthesis, scaling.

SI units throughout (m, s, rad/s); a wave scaled to a rig is non-dimensional (y = Y / l on
tau = w_n t). The pipeline::

    spectrum = PiersonMoskowitz(0.95)                        # S(w) [m^2 s/rad], Eq. 6.11
    bands = equal_energy(spectrum, 5, 5.0)                   # w_k [rad/s], Eq. 6.12
    wave = wave_components(spectrum, bands)                  # a_k [m], Eq. 6.13
    ds = synthesise(wave, record_times(100, 0.01), seed=1, realisations=5)   # Y, Y', Y''
    rig = scale_to_rig(wave, forcing_amplitude=0.2, spectrum=spectrum)       # b_k, nu_k [1]

In the conventions of the field: ``PiersonMoskowitz.from_peak_period(hs, tp)`` and
``Jonswap.from_peak_period(hs, tp, gamma=3.3)`` are the (Hs, Tp[, gamma]) forms of IEC 61400-3 and
DNV-RP-C205; :func:`sea_state` gives Hm0, Tp, Te, Tm01, Tz and the bandwidths of an analytic or a
sampled spectrum (numpy in Hz or rad/s, or a DataArray with units), :func:`sea_state_from_record`
those of an elevation record (Welch).

Compiled loops take ``rig.components.amplitude``, ``.frequency`` and phases from
:func:`random_phases` (or :func:`component_phase` on a member key) and step them with the phasor
kernels of :mod:`rigdyn.waves.phasor`.
"""

from rigdyn.waves.discretise import Discretisation, equal_energy, uniform
from rigdyn.waves.phasor import (
    phasor_advance,
    phasor_advance_block,
    phasor_renormalise,
    phasor_renormalise_block,
    phasor_rotation,
    phasor_start,
    phasor_start_block,
    wave_at,
    wave_at_block,
    wave_by_recurrence,
)
from rigdyn.waves.scaling import (
    RIG_LENGTH,
    ScaledWave,
    Table61Case,
    natural_frequency,
    scale_to_rig,
    table_6_1,
    table_6_1_wave,
)
from rigdyn.waves.seastate import (
    SeaState,
    SeaStatePeriods,
    sea_state,
    sea_state_from_record,
    sea_state_periods,
)
from rigdyn.waves.spectra import G, Jonswap, PiersonMoskowitz, Spectrum, spectral_density
from rigdyn.waves.synthesis import (
    PHASE_STREAM,
    WaveComponents,
    component_phase,
    elevation,
    periodogram_peak,
    random_phases,
    record_times,
    synthesise,
    wave_components,
)

__all__ = [
    "G", "PHASE_STREAM", "RIG_LENGTH", "Discretisation", "Jonswap", "PiersonMoskowitz",
    "ScaledWave", "SeaState", "SeaStatePeriods", "Spectrum", "Table61Case", "WaveComponents",
    "component_phase", "elevation", "equal_energy", "natural_frequency", "periodogram_peak",
    "phasor_advance", "phasor_advance_block", "phasor_renormalise", "phasor_renormalise_block",
    "phasor_rotation", "phasor_start", "phasor_start_block", "random_phases", "record_times",
    "scale_to_rig", "sea_state", "sea_state_from_record", "sea_state_periods", "spectral_density",
    "synthesise", "table_6_1", "table_6_1_wave", "uniform", "wave_at", "wave_at_block",
    "wave_by_recurrence", "wave_components",
]
