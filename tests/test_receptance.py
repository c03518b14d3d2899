"""Wavenumber integrals: residues against mpmath, quadrature and closed forms."""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest

from fourtrack.runtime.track import stack
from fourtrack.runtime.track.quadrature import greens_function_quad
from fourtrack.runtime.track.receptance import TrackIntegralError
from fourtrack.runtime.track.track import Track

PRESET = {"rail_euler": "rail_euler_paper", "rail_timoshenko": "rail_timoshenko_paper",
          "slab_track": "slab_track_paper"}


def ballasted():
    # a typical ballasted track, half track per metre (rail UIC60; pad 350 MN/m and sleeper
    # 2 x 140 kg every 0.6 m; ballast and subgrade after Knothe & Wu 1998): test values only
    return Track.from_catalog("ballasted_track", {
        "EI_rail": 6.42e6, "GA_rail": 2.5e8, "rhoA_rail": 60.0, "rhoI_rail": 0.24,
        "k_pad": 5.8e8, "c_pad": 4.0e4, "rhoA_sleeper": 233.0,
        "k_ballast_bed": 2.0e8, "c_ballast_bed": 8.0e4, "rhoA_ballast": 500.0,
        "k_subgrade": 1.3e8, "c_subgrade": 6.0e4,
    })


def catalog_track(name):
    return ballasted() if name == "ballasted_track" else Track.from_catalog(name, PRESET[name])


def mp_green(track, xi, Omega, v, layer=0, dps=30):
    """30-digit tanh-sinh quadrature of (1/2pi) ∫ exp(i k xi) w_j/p dk, independent of the
    residue code: the integrand is the generated rational kernel, the breakpoints are the
    real parts of its poles found by mpmath.polyroots."""
    with mp.workdps(dps):
        num, den = stack.polynomial_coefficients(track.module, np.array([Omega]),
                                                 np.array([float(v)]), track.params)
        nc = [mp.mpc(complex(c)) for c in num[layer, 0]]
        dc = [mp.mpc(complex(c)) for c in np.trim_zeros(den[0], "f")]
        poles = mp.polyroots(dc, maxsteps=200, extraprec=200)
        pts = sorted({float(mp.re(p)) for p in poles} | {0.0})

        def f(k):
            return mp.polyval(nc, k) / mp.polyval(dc, k) * mp.exp(1j * k * xi)

        return complex(mp.quad(f, [-mp.inf, *pts, mp.inf], maxdegree=10)) / (2 * np.pi)


@pytest.mark.parametrize("v", [0.0, 80.0, 160.0])
def test_residues_match_mpmath_slab_track(v):
    track = catalog_track("slab_track")
    f = np.array([0.0, 3.0, 25.0, 120.0, 400.0, 1000.0, 2000.0])
    Om = 2 * np.pi * f
    # the receptance (xi = 0); offsets xi != 0 are checked against scipy's quadrature below
    got = track.receptance(Om, v)
    for i in range(f.size):
        ref = mp_green(track, 0.0, Om[i], v)
        assert abs(got[i] - ref) <= 1e-10 * abs(ref), f[i]


@pytest.mark.parametrize("name", sorted([*PRESET, "ballasted_track"]))
def test_residues_match_mpmath_every_track(name):
    track = catalog_track(name)
    Om = 2 * np.pi * np.array([0.0, 40.0, 700.0])
    for v in (0.0, 100.0):
        got = track.receptance(Om, v)
        for layer in range(len(track.layers)):
            got = track.poles(Om, v).greens(np.zeros(1), layer)[:, 0]
            for i in range(Om.size):
                ref = mp_green(track, 0.0, Om[i], v, layer=layer)
                assert abs(got[i] - ref) <= 1e-10 * abs(ref), (v, Om[i], layer)


@pytest.mark.parametrize("name", sorted([*PRESET, "ballasted_track"]))
def test_residues_match_quadrature(name):
    track = catalog_track(name)
    Om = 2 * np.pi * np.array([0.0, 10.0, 150.0, 1200.0])
    for v, xi in ((0.0, 0.0), (120.0, 0.0), (120.0, 1.3), (40.0, -2.5)):
        res = track.poles(Om, v).greens(np.array([xi]))[:, 0]
        quad = greens_function_quad(track.module, track.params, xi, Om, v)
        np.testing.assert_allclose(res, quad, rtol=1e-8)
        for layer in range(1, len(track.layers)):
            res_j = track.poles(Om, v).greens(np.array([xi]), layer)[:, 0]
            np.testing.assert_allclose(res_j, mp_layer := greens_function_quad(
                track.module, track.params, xi, Om, v, layer=layer), rtol=1e-8)
            assert np.all(np.isfinite(mp_layer))


def hetenyi(x, P, EI, k):
    """Static deflection of an infinite Euler-Bernoulli beam on a Winkler foundation."""
    beta = (k / (4 * EI)) ** 0.25
    ax = np.abs(x)
    return P * beta / (2 * k) * np.exp(-beta * ax) * (np.cos(beta * ax) + np.sin(beta * ax))


def test_static_deflection_is_hetenyi():
    track = Track.from_catalog("rail_euler", "rail_euler_paper")
    x = np.linspace(-8, 8, 41)
    got = track.poles(np.zeros(1), 0.0).greens(x)[0]
    want = hetenyi(x, 1.0, track.params["EI_rail"], track.params["k_support"])
    np.testing.assert_allclose(got.real, want, rtol=1e-11, atol=1e-13 * want.max())
    assert np.abs(got.imag).max() < 1e-12 * want.max()


def test_moving_constant_load_below_critical_speed():
    """Undamped Euler-Bernoulli beam on a Winkler foundation, steady moving unit load.

    By hand: EI k^4 - m v^2 k^2 + k_s has the roots +-a + i b, -+a - i b with
    a^2 + b^2 = sqrt(k_s / EI), a^2 - b^2 = m v^2 / (2 EI); the two upper residues give
    w(xi) = exp(-b|xi|) (a cos(a xi) + b sin(a|xi|)) / (4 EI a b (a^2 + b^2))
    (Hetenyi's formula at v = 0, where a = b).
    """
    track = Track.from_catalog("rail_euler", "rail_euler_paper", {"c_support": 0.0})
    EI, m, ks = (track.params[n] for n in ("EI_rail", "rhoA_rail", "k_support"))
    v_cr = (4 * ks * EI / m**2) ** 0.25
    xi = np.linspace(-10, 10, 81)
    for v in (0.3 * v_cr, 0.8 * v_cr):
        s, d = np.sqrt(ks / EI), m * v**2 / (2 * EI)
        a, b = np.sqrt((s + d) / 2), np.sqrt((s - d) / 2)
        want = np.exp(-b * np.abs(xi)) * (a * np.cos(a * xi) + b * np.sin(a * np.abs(xi))) / (
            4 * EI * a * b * (a**2 + b**2))
        got = track.poles(np.zeros(1), v).greens(xi)[0]
        np.testing.assert_allclose(got.real, want, rtol=1e-9, atol=1e-11 * want.max())
    assert track.critical_speeds()[0] == pytest.approx(v_cr, rel=1e-8)


def test_undamped_track_is_refused_with_the_frequency():
    track = Track.from_catalog("rail_euler", "rail_euler_paper", {"c_support": 0.0})
    with pytest.raises(TrackIntegralError, match=r"real wavenumber axis at f = 200 Hz, v = 0"):
        track.receptance(2 * np.pi * np.array([200.0]), 0.0)


def test_reciprocity_at_rest_and_doppler_asymmetry():
    track = catalog_track("slab_track")
    Om = 2 * np.pi * np.array([5.0, 60.0, 300.0])
    l = np.array([0.0, 2.5, 19.0])
    A0 = track.poles(Om, 0.0).greens(l[None, :] - l[:, None])
    np.testing.assert_allclose(A0, np.swapaxes(A0, 1, 2), rtol=1e-12)
    # Moving load: waves left behind are stretched, those ahead compressed (Doppler), so on
    # a damped track they decay over a longer distance behind the load: the trailing wheel
    # feels the leading one more than the reverse, |A_21| > |A_12|, the more so the faster.
    Om = 2 * np.pi * np.array([0.0, 5.0, 30.0, 120.0, 300.0, 1000.0])
    ratio = {}
    for v in (40.0, 160.0):
        g = track.poles(Om, v).greens(np.array([2.5, -2.5]))
        ratio[v] = np.abs(g[:, 1]) / np.abs(g[:, 0])
    assert np.all(ratio[40.0] > 1) and np.all(ratio[160.0] > ratio[40.0])
    # Omega = 0 (dead load): the damped bowl lags behind the load
    g = track.poles(np.zeros(1), 100.0).greens(np.array([-1.0, 1.0]))[0].real
    assert g[0] > g[1]


def test_receptance_has_slab_then_rail_peak():
    """Fig. 5a: |alpha| peaks first at the slab resonance on the subgrade, then at the rail
    resonance on the pads; estimates from the masses: f = sqrt(k / m) / 2 pi."""
    track = catalog_track("slab_track")
    p = track.params
    f = np.linspace(1, 600, 6000)
    a = np.abs(track.receptance(2 * np.pi * f, 0.0))
    peaks = f[1:-1][(a[1:-1] > a[:-2]) & (a[1:-1] > a[2:])]
    f_slab = np.sqrt(p["k_subgrade"] / (p["rhoA_slab"] + p["rhoA_rail"])) / (2 * np.pi)
    f_rail = np.sqrt(p["k_pad"] / p["rhoA_rail"]) / (2 * np.pi)
    assert len(peaks) == 2
    assert peaks[0] == pytest.approx(f_slab, rel=0.1)
    assert peaks[1] == pytest.approx(f_rail, rel=0.25)


def test_extreme_frequencies_and_speeds():
    """Very low and very high frequencies, rest and fast motion: residues == mpmath."""
    track = catalog_track("slab_track")
    for v in (0.0, 1e-3, 300.0):
        Om = 2 * np.pi * np.array([1e-4, 2e4])
        got = track.receptance(Om, v)
        for i in range(Om.size):
            ref = mp_green(track, 0.0, Om[i], v)
            assert abs(got[i] - ref) <= 1e-10 * abs(ref), (v, Om[i])
