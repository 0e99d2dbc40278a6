"""Phasor recurrences against direct evaluation over 1e5 steps."""

import numpy as np
import pytest

from rigdyn.waves import (
    elevation,
    phasor_advance,
    phasor_advance_block,
    phasor_renormalise_block,
    phasor_rotation,
    phasor_start,
    phasor_start_block,
    random_phases,
    table_6_1,
    wave_at,
    wave_at_block,
    wave_by_recurrence,
)

STEPS = 100_000
LONG_DOUBLE = np.finfo(np.longdouble).eps < 1e-18  # an 80-bit reference is available (x86)


def table_case(case):
    """A Table 6.1 wave on the tau axis at the rig's 1 ms step, with its phases."""
    rig = table_6_1()[case].wave()
    return rig.components, random_phases(0, 1, rig.components.components)[0], rig.natural_frequency * 1e-3


def rounding_bound(wave, step, d):
    """eps x the amplitude-weighted total phase angle: the double-precision floor of any evaluation
    of y^(d) = sum a nu^d cos(nu tau + phi) at tau = STEPS step, relative to sum a nu^d."""
    weight = wave.amplitude * wave.frequency**d
    return np.finfo(float).eps * np.sum(weight * wave.frequency * STEPS * step) / np.sum(weight)


@pytest.fixture(scope="module")
def case_a():
    """Case a (r = 30, nu up to 83: 5e4 rad of phase for the fastest component over 1e5 steps)."""
    return table_case("a")


@pytest.mark.parametrize("case", ["a", "c"])
def test_recurrence_matches_direct_evaluation_over_1e5_steps(case):
    wave, phases, step = table_case(case)
    got = wave_by_recurrence(wave.amplitude, wave.frequency, phases, t0=0.0, step=step, steps=STEPS)
    tau = np.arange(STEPS + 1) * step
    for d in range(3):
        direct = elevation(wave, phases, tau, derivative=d)
        scale = np.sum(wave.amplitude * wave.frequency**d)  # largest possible |y^(d)|
        error = np.max(np.abs(got[:, d] - direct)) / scale
        # both carry up to rounding_bound (4e-13 for y, 2.5e-12 for y'' of case a)
        assert error < max(2 * rounding_bound(wave, step, d), 1e-12)


@pytest.mark.skipif(not LONG_DOUBLE, reason="needs an extended-precision long double")
@pytest.mark.parametrize("case", ["a", "c"])
def test_recurrence_error_against_an_extended_precision_reference(case):
    wave, phases, step = table_case(case)
    n = np.arange(STEPS + 1, dtype=np.longdouble)
    renormalised = wave_by_recurrence(wave.amplitude, wave.frequency, phases, t0=0.0, step=step, steps=STEPS)
    drifting = wave_by_recurrence(wave.amplitude, wave.frequency, phases, t0=0.0, step=step, steps=STEPS,
                                  renormalise_every=0)
    for d in (0, 2):
        exact = np.zeros(STEPS + 1, dtype=np.longdouble)
        for a, w, p in zip(wave.amplitude, wave.frequency, phases):
            angle = np.longdouble(w) * n * np.longdouble(step) + np.longdouble(p) + d * np.pi / 2
            exact += np.longdouble(a * w**d) * np.cos(angle)
        scale = np.sum(wave.amplitude * wave.frequency**d)
        error = float(np.max(np.abs(renormalised[:, d] - exact))) / scale
        assert error < rounding_bound(wave, step, d)
        if d == 0:  # |z| drifts by ~1 ulp per step without renormalisation: ~1e-12 after 1e5 steps
            assert float(np.max(np.abs(drifting[:, 0] - exact))) / scale > 3 * error


def test_block_kernels_equal_the_single_member_kernels(case_a):
    wave, _, step = case_a
    members = 16
    phases = random_phases(2, members, wave.components).T.copy()  # (r, M): members innermost
    c, s = np.empty_like(phases), np.empty_like(phases)
    rc, rs = np.empty(wave.components), np.empty(wave.components)
    phasor_start_block(wave.frequency, phases, 0.3, c, s)
    phasor_rotation(wave.frequency, step / 2, rc, rs)
    y, dy, d2y = (np.empty(members) for _ in range(3))
    for _ in range(1000):
        phasor_advance_block(c, s, rc, rs)
    phasor_renormalise_block(c, s)
    wave_at_block(wave.amplitude, wave.frequency, c, s, y, dy, d2y)
    for m in range(members):
        c1, s1 = np.empty(wave.components), np.empty(wave.components)
        phasor_start(wave.frequency, phases[:, m], 0.3, c1, s1)
        for _ in range(1000):
            phasor_advance(c1, s1, rc, rs)
        got = wave_at(wave.amplitude, wave.frequency, c1, s1)
        np.testing.assert_allclose((y[m], dy[m], d2y[m]), got, rtol=1e-12, atol=1e-12)
        t = 0.3 + 1000 * step / 2
        direct = [elevation(wave, phases[:, m], [t], derivative=d)[0] for d in range(3)]
        np.testing.assert_allclose(got, direct, rtol=1e-11, atol=1e-12)
