"""Irregularity profiles and their exact transforms."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate

from fourtrack.runtime.excitation.irregularity import (
    CosineDip,
    Harmonic,
    IrregularityError,
    SampledProfile,
)


def test_cosine_dip_transform_by_quadrature():
    dip = CosineDip(start=-1.3, length=2.0, depth=1e-3)
    for k in (0.0, 1.0, np.pi, 2 * np.pi / 2.0, 7.5, -4.0):   # includes k = 2 pi / L
        re = integrate.quad(lambda x, k=k: dip.profile(x) * np.cos(k * x), -1.3, 0.7,
                            epsabs=1e-19, epsrel=1e-11)[0]
        im = integrate.quad(lambda x, k=k: -dip.profile(x) * np.sin(k * x), -1.3, 0.7,
                            epsabs=1e-19, epsrel=1e-11)[0]
        assert dip.spectrum(np.array([k]))[0] == pytest.approx(re + 1j * im, rel=1e-10, abs=1e-18)
    assert dip.spectrum(np.array([0.0]))[0] == pytest.approx(1e-3 * 2.0 / 2)  # area


def test_sampled_profile_matches_the_dip_it_samples(tmp_path):
    dip = CosineDip(start=0.0, length=2.0, depth=1e-3)
    x = np.linspace(0.0, 2.0, 2001)
    csv = tmp_path / "profile.csv"
    np.savetxt(csv, np.column_stack([x, dip.profile(x)]), delimiter=",", header="x_m,dw_m")
    prof = SampledProfile.from_csv(csv)
    assert prof.dx == pytest.approx(1e-3) and prof.extent == pytest.approx((0.0, 2.0))
    k = np.linspace(-20, 20, 41)
    # linear interpolation of a smooth profile: error O(dx^2 k^2)
    np.testing.assert_allclose(prof.spectrum(k), dip.spectrum(k), rtol=0, atol=1e-9)
    xx = np.linspace(-0.5, 2.5, 301)
    np.testing.assert_allclose(prof.profile(xx), dip.profile(xx), atol=1e-9)


def test_harmonic_and_bad_input(tmp_path):
    h = Harmonic(wavelength=2.0, amplitude=1e-4, phase=0.5)
    x = np.linspace(0, 3, 7)
    np.testing.assert_allclose(h.profile(x), np.real(h.complex_amplitude * np.exp(1j * np.pi * x)))
    with pytest.raises(IrregularityError, match="length = -2.0 must be a positive length"):
        CosineDip(0.0, -2.0, 1e-3)
    bad = tmp_path / "bad.csv"
    bad.write_text("0,0\n0.1,1e-4\n0.3,0\n")
    with pytest.raises(IrregularityError, match="uniform grid"):
        SampledProfile.from_csv(bad)


@pytest.mark.parametrize("shift", [0.0, 0.3])
def test_sampled_spectrum_on_a_grid_equals_the_direct_sum(shift):
    """The chirp-z route (a uniform, possibly complex-shifted grid of k) against the sum of
    the samples' triangles written out, at 20,000 samples and 3,000 wavenumbers."""
    rng = np.random.default_rng(5)
    prof = SampledProfile(-3.2, 0.013, rng.standard_normal(20000) * 1e-4)
    k = np.linspace(-20.0, 200.0, 3000) - 1j * shift
    x = prof.x0 + prof.dx * np.arange(prof.values.size)
    direct = ((np.exp(-1j * k[:, None] * x[None, :]) @ prof.values)
              * prof.dx * np.sinc(k * prof.dx / (2 * np.pi)) ** 2)
    got = prof.spectrum(k)
    assert np.abs(got - direct).max() <= 1e-8 * np.abs(direct).max()
