"""Free waves and decay rates: the closed-form wavenumbers of an Euler-Bernoulli rail on a
Kelvin-Voigt foundation, the decay of its propagating wave, and what EN 15461's sum of
transfer receptances tends to when the positions are dense and far."""

from __future__ import annotations

import numpy as np
import pytest

from fourtrack.runtime.track.decay import POSITIONS_BAYS, decay_rate, interval_lengths
from fourtrack.runtime.track.dispersion import DB_PER_NEPER, dispersion
from fourtrack.runtime.track.track import Track

F = np.array([20.0, 150.0, 400.0, 1000.0, 3000.0])


def euler_roots(p, w, damped=True):
    """``EI k^4 = rhoA w^2 - k_s - i w c_s``: the four roots, as ``|Re| + i |Im|`` pairs."""
    c = p["c_support"] if damped else 0.0
    k4 = (p["rhoA_rail"] * w ** 2 - p["k_support"] - 1j * w * c) / p["EI_rail"]
    r = np.array([np.roots([1, 0, 0, 0, -x]) for x in k4])
    pairs = np.abs(r.real) + 1j * np.abs(r.imag)
    return np.array([np.unique(np.round(q, 12)) for q in pairs])


def test_wavenumbers_of_the_euler_rail_in_closed_form():
    track = Track.from_catalog("rail_euler", "rail_euler_paper")
    w = 2 * np.pi * F
    got = dispersion(track, w).wavenumbers
    ref = euler_roots(track.params, w)
    order = np.argsort(ref.real, axis=1)
    np.testing.assert_allclose(got, np.take_along_axis(ref, order, axis=1), rtol=1e-10)
    # undamped, above the rail-on-support resonance: one real (propagating), one imaginary
    # (evanescent) wavenumber, |k|^4 = (rhoA w^2 - k_s) / EI
    p = track.params
    f0 = np.sqrt(p["k_support"] / p["rhoA_rail"]) / (2 * np.pi)
    above = F > f0
    und = dispersion(track, w[above], undamped=True).wavenumbers
    assert np.all(und[:, 0].real == 0) and np.all(und[:, 1].imag == 0)
    k4 = (p["rhoA_rail"] * w[above] ** 2 - p["k_support"]) / p["EI_rail"]
    np.testing.assert_allclose(np.abs(und) ** 4, np.column_stack([k4, k4]), rtol=1e-10)


def test_exact_decay_is_that_of_the_least_decaying_wave():
    track = Track.from_catalog("rail_euler", "rail_euler_paper")
    w = 2 * np.pi * F
    ref = DB_PER_NEPER * np.abs(euler_roots(track.params, w).imag).min(axis=1)
    np.testing.assert_allclose(dispersion(track, w).least_decay_db_per_m(), ref, rtol=1e-10)
    assert DB_PER_NEPER == pytest.approx(8.6859, abs=1e-4)


def test_en15461_sum_with_dense_far_positions():
    """With positions dense and far the sum tends to ``4.343 |G(0)|^2 / integral_0^inf
    |G(x)|^2 dx``, computed here in closed form for the Euler-Bernoulli rail: ``G(x) = i sum
    exp(i r x) / (4 EI r^3)`` over the two roots ``r`` of ``k^4 = lambda^4`` above the real
    axis, so ``integral |G|^2 = sum_ab c_a conj(c_b) i / (r_a - conj(r_b))``.  That is not the
    propagating wave's decay: at the excitation the near field is as large as the
    propagating wave (``|G(0)|^2 = 2 |a|^2`` far above the cut-on), and the sum tends to
    about twice the wave's decay (1.90, 1.98, 1.995 times at 250 Hz, 1 kHz, 4 kHz) -- a bias of
    the method, which the exact decay beside it shows."""
    track = Track.from_catalog("rail_euler", "rail_euler_paper")
    p = track.params
    bands = np.array([250.0, 1000.0, 4000.0])
    dense = decay_rate(track, positions_bays=np.arange(0, 4000.0, 0.25), bands_hz=bands,
                       per_band=1)
    centre = 1000.0 * 2.0 ** (np.round(3 * np.log2(bands / 1000)) / 3)
    w = 2 * np.pi * centre
    k4 = (p["rhoA_rail"] * w ** 2 - p["k_support"] - 1j * w * p["c_support"]) / p["EI_rail"]
    expected = []
    for x4 in k4:
        r = np.roots([1, 0, 0, 0, -x4])
        r = r[r.imag > 0]
        c = 1j / (4 * p["EI_rail"] * r ** 3)
        energy = np.sum(c[:, None] * np.conj(c)[None, :] * 1j / (r[:, None] - np.conj(r)[None, :]))
        expected.append(10 * np.log10(np.e) * abs(c.sum()) ** 2 / energy.real)
    np.testing.assert_allclose(dense.decay_rate_db_per_m, expected, rtol=2e-3)
    ratio = dense.decay_rate_db_per_m / dense.exact_decay_db_per_m
    assert np.all((ratio > 1.85) & (ratio < 2.0))


def test_en15461_positions_and_validity():
    track = Track.from_catalog("slab_track", "slab_track_paper")
    d = decay_rate(track, bay=0.6)
    assert d.positions_m[-1] == pytest.approx(66 * 0.6) and len(POSITIONS_BAYS) == 24
    assert d.minimum_db_per_m == pytest.approx(4.343 / 39.6, rel=1e-3)
    valid = np.isfinite(d.decay_rate_db_per_m)
    # a band is valid exactly where the farthest response is 10 dB below the direct one
    assert np.array_equal(valid, d.far_level_db <= -10.0)
    assert valid.any() and (~valid).any()
    np.testing.assert_allclose(interval_lengths(np.array([0.0, 1.0, 3.0, 4.0])),
                               [0.5, 1.5, 1.5, 0.5])
