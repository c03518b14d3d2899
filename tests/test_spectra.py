"""Rail profile spectra, realisations, stationary response, wheel irregularities, Hertz."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy import integrate, signal

from fourtrack.runtime.excitation import spectra as S
from fourtrack.runtime.excitation.irregularity import CosineDip
from fourtrack.runtime.excitation.wheel import (
    PolygonalWheel,
    WheelFlat,
    WheelIrregularityError,
)
from fourtrack.runtime.passage.periodic import periodic_response
from fourtrack.runtime.passage.simulation import ContactLossWarning, simulate
from fourtrack.runtime.passage.stationary import stationary_response
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.contact import hertz_stiffness
from fourtrack.runtime.vehicle.train import Train, Vehicle

BUILTINS = [f"fra_class_{c}" for c in range(1, 7)] + ["german_low", "german_high"]


@pytest.mark.parametrize("name", BUILTINS)
def test_band_variance_is_the_closed_form_integral(name):
    sp = S.builtin(name)
    lo, hi = sp.valid
    for k1, k2 in ((lo, hi), (0.1, 1.0), (1.0, 0.999 * hi)):
        ref = integrate.quad(sp.psd, k1, k2, epsrel=1e-12, epsabs=0, limit=500)[0]
        assert sp.variance(k1, k2) == pytest.approx(ref, rel=1e-9)


def test_builtin_forms_written_out():
    # FRA class 6 and German high at 1 rad/m, from the formulas of the module docstring
    fra = 0.25 * 0.0339e-4 * 0.8245**2 / (1.0 * (1.0 + 0.8245**2))
    assert S.builtin("fra_class_6").psd(1.0) == pytest.approx(fra, rel=1e-14)
    ger = 1.080e-6 * 0.8246**2 / ((1 + 0.0206**2) * (1 + 0.8246**2))
    assert S.builtin("german_high").psd(1.0) == pytest.approx(ger, rel=1e-14)
    # worse classes are rougher
    var = [S.builtin(f"fra_class_{c}").variance(0.1, 1.0) for c in range(1, 7)]
    assert all(a > b for a, b in zip(var, var[1:], strict=False))


def test_table_spectrum_integral_is_exact_for_its_power_laws():
    t = S.TableSpectrum.from_wavelengths([50.0, 10.0, 3.0, 1.0], [1e-5, 1e-7, 3e-9, 1e-10])
    k1, k2 = 0.2, 5.0
    ref = integrate.quad(t.psd, k1, k2, points=t.kappa, epsrel=1e-12, limit=200)[0]
    assert t.variance(k1, k2) == pytest.approx(ref, rel=1e-10)
    # the same table given with increasing wavelengths
    u = S.TableSpectrum.from_wavelengths([1.0, 3.0, 10.0, 50.0], [1e-10, 3e-9, 1e-7, 1e-5])
    np.testing.assert_array_equal(u.kappa, t.kappa)


def test_conversions_round_trip():
    G = np.array([1e-8, 3e-7, 2e-6])
    np.testing.assert_allclose(S.one_sided_from_two_sided(S.two_sided_from_one_sided(G)), G)
    np.testing.assert_allclose(S.per_rad_from_per_cycle(S.per_cycle_from_per_rad(G)), G)
    lam = np.array([0.05, 0.1, 0.2])
    L = np.array([-10.0, 0.0, 6.5])
    np.testing.assert_allclose(S.roughness_levels_from_psd(lam, S.psd_from_roughness_levels(lam, L)),
                               L, atol=1e-12)
    # 0 dB re 1 um in a third-octave band: r_rms = 1 um; the band-constant PSD integrates to it
    lam_c = 0.1
    G0 = S.psd_from_roughness_levels(lam_c, 0.0)
    k_c = 2 * np.pi / lam_c
    width = k_c * (10 ** (1 / 20) - 10 ** (-1 / 20))
    assert G0 * width == pytest.approx(1e-12, rel=1e-12)
    np.testing.assert_allclose(S.wavenumber_from_wavelength(2 * np.pi), 1.0)


@pytest.mark.parametrize("make, message", [
    (lambda: S.TableSpectrum.from_wavelengths([10.0, 1.0, 3.0], [1e-6, 1e-8, 1e-7]),
     "must be sorted"),
    (lambda: S.TableSpectrum.from_wavelengths([10.0, 3.0, 3.0], [1e-6, 1e-7, 1e-7]),
     "duplicate wavelength"),
    (lambda: S.TableSpectrum.from_wavelengths([10.0, 3.0, 1.0], [1e-6, -1e-7, 1e-8]),
     "PSD values must be >= 0, got -1e-07"),
    (lambda: S.TableSpectrum.from_wavelengths([10.0, -3.0], [1e-6, 1e-7]), "must be > 0"),
    (lambda: S.builtin("german_low").variance(0.001, 1.0), "outside its data"),
    (lambda: S.builtin("fra_class_7"), "FRA track_class = 7; allowed: 1 .. 6"),
    (lambda: S.builtin("iso_a"), "unknown spectrum 'iso_a'"),
    (lambda: S.FRA(track_class=0), "FRA track_class = 0; allowed: 1 .. 6"),
    (lambda: S.realisation(S.builtin("german_low"), 100.0, 1.0, 0), "needs dx <="),
])
def test_bad_spectra(make, message):
    with pytest.raises(S.SpectrumError, match=message):
        make()


def test_spectrum_csv_forms(tmp_path):
    p = tmp_path / "levels.csv"
    p.write_text("wavelength_m,level_db\n0.2,5.0\n0.1,0.0\n0.05,-5.0\n")
    t = S.TableSpectrum.from_csv(p)
    assert t.psd(2 * np.pi / 0.1) == pytest.approx(S.psd_from_roughness_levels(0.1, 0.0))
    p.write_text("wavelength,psd\n1,2\n2,3\n")
    with pytest.raises(S.SpectrumError, match="header"):
        S.TableSpectrum.from_csv(p)


def test_realisation_has_the_spectrum_welch():
    sp = S.builtin("german_high")
    band = (2 * np.pi / 20, 2 * np.pi / 1.0)
    r = S.realisation(sp, 4000.0, 0.05, seed=7, band=band)
    again = S.realisation(sp, 4000.0, 0.05, seed=7, band=band)
    np.testing.assert_array_equal(r.values, again.values)       # reproducible
    f, P = signal.welch(r.values, fs=1 / 0.05, nperseg=2048)     # one-sided, per cycle/m
    k, G = 2 * np.pi * f, S.per_rad_from_per_cycle(P)
    inside = (k > 1.2 * band[0]) & (k < 0.8 * band[1])
    ratio = G[inside] / sp.psd(k[inside])
    # Welch with ~ 2 x 4000 / 102 segments: each estimate has a relative standard error of
    # about 1 / sqrt(78) ~ 11 %; the median over the band is far tighter
    assert np.median(ratio) == pytest.approx(1.0, abs=0.05)
    assert np.all((ratio > 0.5) & (ratio < 1.6))
    assert np.var(r.values) == pytest.approx(sp.variance(*band), rel=0.05)


def test_stationary_rms_equals_ensemble_of_time_domain_runs():
    """The spectral route against an ensemble of 64 passages over realisations (time domain,
    exponential window, sampled profiles): the mean square of the contact force within 3 %
    (1.5 % seen, standard error 1.4 %).  The samples are 2 cm apart: their linear
    interpolation smooths a 1 m wavelength's power by sinc^4 = 0.997 (at 10 cm it is 0.94,
    the -5 % an earlier, coarser version of this test saw)."""
    track = Track.from_catalog("rail_euler", "rail_euler_paper")
    train = Train((Vehicle.from_catalog("quarter_car_3dof", "quarter_car_3dof_paper"),))
    sp, v = S.builtin("german_high"), 50.0
    band = (2 * np.pi / 4.0, 2 * np.pi / 1.0)
    spectral = stationary_response(track, train, v, sp, band=band)
    assert spectral.rms_error["contact_force"][0] < 1e-3 * spectral.rms["contact_force"][0]
    ms = []
    length = 300.0
    for seed in range(64):
        prof = S.realisation(sp, length, 0.02, seed=seed, band=band)
        with warnings.catch_warnings():
            # the realisations start and end with a step: the wheel would lift there
            warnings.simplefilter("ignore", ContactLossWarning)
            sim = simulate(track, train, v, prof, tol=1e-3, t_start=-0.05,
                           duration=length / v + 0.1)
        steady = (sim.time > 0.3 * length / v) & (sim.time < 0.9 * length / v)
        ms.append(np.mean(sim.contact_force[steady, 0] ** 2))
    ms = np.array(ms)
    ref = spectral.rms["contact_force"][0] ** 2
    # sampling error of the ensemble mean, from its own scatter: 4 standard errors
    assert abs(ms.mean() - ref) < 4 * ms.std(ddof=1) / np.sqrt(ms.size)
    assert abs(ms.mean() - ref) < 0.03 * ref


def test_band_levels_add_up_to_the_rms():
    track = Track.from_catalog("rail_euler", "rail_euler_paper")
    train = Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),))
    r = stationary_response(track, train, 60.0, S.builtin("fra_class_5"))
    fc, L = r.band_levels("contact_force", 1.0)
    total = np.sum(10 ** (L / 10), axis=0)                 # N^2 in the whole bands
    # the bands tile [lowest lower edge, highest upper edge]: the PSD integrated over it
    lo, hi = fc[0] * 10 ** (-1 / 20), fc[-1] * 10 ** (1 / 20)
    f = np.geomspace(lo, hi, 200_001)
    psd = np.stack([np.interp(np.log(f), np.log(r.frequency), r.psd_contact_force[:, j])
                  for j in range(2)], axis=1)
    np.testing.assert_allclose(total, np.trapezoid(psd, f, axis=0), rtol=1e-4)
    assert np.all(total <= r.rms["contact_force"] ** 2)
    assert L.shape == (fc.size, 2) and np.all(np.diff(np.log10(fc)) == pytest.approx(0.1))


def test_polygonal_wheel_is_a_steady_harmonic():
    """Smoke test of the wheel-irregularity route on a bogie: the restriction and the single
    frequency n v / C (the values are checked against the rail route in the tests below)."""
    track = Track.from_catalog("slab_track", "slab_track_paper")
    train = Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),))
    poly = PolygonalWheel(order=3, amplitude=2e-5, radius=0.46, phase=0.3)
    v = 30.0
    t = np.linspace(0.0, 0.2, 801)
    r = periodic_response(track, train, v, {1: poly}, t)
    # only the rear wheel carries it; the restriction with dr on wheel 2 holds
    dr = poly.profile(v * t)
    np.testing.assert_allclose(r.irregularity[:, 1], dr, atol=1e-20)
    gap = r.wheel_displacement - r.rail_displacement - r.irregularity
    assert np.abs(gap).max() < 1e-12 * 2e-5
    # the excitation moves with the wheel: one frequency, n v / C, in every output
    f0 = 3 * v / (2 * np.pi * 0.46)
    spec = np.abs(np.fft.rfft(r.contact_force[:-1, 0] * np.hanning(800)))
    f = np.fft.rfftfreq(800, t[1] - t[0])
    assert abs(f[np.argmax(spec)] - f0) < 2 * (f[1] - f[0])


def test_polygon_on_a_quarter_car_equals_the_rail_harmonic():
    """A single wheel cannot tell a polygon of order n from a rail profile of wavelength
    C / n with the same amplitude and phase: the two routes (wheel excitation without delays,
    ``periodic_response``; rail irregularity, ``steady_state``) give the same forces."""
    from fourtrack.runtime.excitation.irregularity import Harmonic
    from fourtrack.runtime.passage.simulation import steady_state

    track = Track.from_catalog("slab_track", "slab_track_paper")
    train = Train((Vehicle.from_catalog("quarter_car_3dof", "quarter_car_3dof_paper"),))
    poly = PolygonalWheel(order=5, amplitude=2e-5, radius=0.46, phase=0.7)
    v = 40.0
    t = np.linspace(0.0, 0.05, 401)
    wheel = periodic_response(track, train, v, {0: poly}, t)
    rail = steady_state(track, train, v, Harmonic(poly.circumference / 5, 2e-5, 0.7), time=t)
    peak = np.abs(rail.contact_force).max()
    np.testing.assert_allclose(wheel.contact_force, rail.contact_force, rtol=0, atol=1e-9 * peak)
    np.testing.assert_allclose(wheel.rail_displacement, rail.rail_displacement, rtol=0,
                               atol=1e-9 * np.abs(rail.rail_displacement).max())


def test_flat_on_a_quarter_car_equals_its_periodic_rail_profile():
    """The flat's periodic steady state equals the sum, harmonic by harmonic, of the steady
    states of the rail profile with the flat's Fourier series (wavelengths C / m)."""
    from fourtrack.runtime.excitation.irregularity import Harmonic
    from fourtrack.runtime.passage.simulation import steady_state

    track = Track.from_catalog("slab_track", "slab_track_paper")
    train = Train((Vehicle.from_catalog("quarter_car_3dof", "quarter_car_3dof_paper"),))
    flat = WheelFlat(length=0.03, radius=0.46)
    v = 20.0
    t = np.linspace(0.0, 0.02, 201)
    wheel = periodic_response(track, train, v, {0: flat}, t, tol=1e-3)
    m, c = flat.harmonics(1e-3)
    total = sum(steady_state(track, train, v, Harmonic(flat.circumference / mm, abs(cc),
                                                        float(np.angle(cc))),
                             time=t).contact_force for mm, cc in zip(m, c, strict=True))
    peak = np.abs(total).max()
    np.testing.assert_allclose(wheel.contact_force, total, rtol=0, atol=1e-9 * peak)


def test_wheel_flat_profile_and_harmonics():
    flat = WheelFlat(length=0.05, radius=0.46)
    assert flat.amplitude == pytest.approx(0.05**2 / (16 * 0.46))
    s = np.linspace(0, flat.circumference, 2001)
    m, c = flat.harmonics(1e-5)
    series = flat.mean + np.real(np.exp(2j * np.pi * np.outer(s, m) / flat.circumference) @ c)
    # the truncation bound of the harmonics: tol x depth
    assert np.abs(series - flat.profile(s)).max() < 1e-5 * flat.amplitude
    fine = np.linspace(0, flat.circumference, 2_000_001)[:-1]
    assert flat.mean == pytest.approx(np.mean(flat.profile(fine)), rel=1e-5)
    with pytest.raises(WheelIrregularityError, match="length = 1 m is not small"):
        WheelFlat(length=1.0, radius=0.46)
    with pytest.raises(WheelIrregularityError, match="order = 0"):
        PolygonalWheel(order=0, amplitude=1e-5, radius=0.46)


def test_wheel_flat_adds_to_a_rail_dip():
    """Composition (``simulate`` adds the flat's periodic part itself, so the sum is partly by
    construction: a smoke test of the bookkeeping); the fixed point and snapshot of the flat
    are checked against the track matrix at the contact below, and the flat's values against
    the rail route in ``test_flat_on_a_quarter_car_equals_its_periodic_rail_profile``."""
    track = Track.from_catalog("slab_track", "slab_track_paper")
    train = Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),))
    dip = CosineDip(-1.0, 2.0, 1e-3)
    flat = {0: WheelFlat(length=0.04, radius=0.46, start=1.0)}
    x = np.linspace(-5.0, 5.0, 41)
    kw = dict(tol=1e-4, points=[0.5], snapshot_times=[0.01], snapshot_x=x)
    base = simulate(track, train, 80.0, dip, **kw)
    from fourtrack.runtime.passage.simulation import ContactLossWarning

    # a 40 mm flat at 80 m/s would lift the wheel: the warning says so
    with pytest.warns(ContactLossWarning, match="wheel 1: down to"):
        both = simulate(track, train, 80.0, dip, wheel_irregularities=flat, **kw)
    per = periodic_response(track, train, 80.0, flat, base.time, 1e-4)
    np.testing.assert_allclose(both.contact_force, base.contact_force + per.contact_force,
                               atol=1e-9 * np.abs(both.contact_force).max())
    assert both.contact_residual < 1e-4 * 1e-3
    # the wheel DOFs of the vehicle history are the wheels, flat included
    np.testing.assert_allclose(both.vehicle_dofs[0][:, -2:], both.wheel_displacement,
                               atol=1e-12 * np.abs(both.wheel_displacement).max())
    # the flat's field by the line sums (fixed point, snapshot) against the track matrix at
    # the contact (A N): two routes to the rail under wheel 1, on a grid time
    m = int(np.argmin(np.abs(per.time - 0.01)))
    tm, xc = per.time[m], 80.0 * per.time[m]
    scale = np.abs(per.rail_displacement).max()
    snap = per.along_track(np.array([xc, xc + 0.1, xc + 0.2]), tm)[0]
    assert abs(snap - per.rail_displacement[m, 0]) < 1e-9 * scale
    point = per.fixed_points(np.array([xc]), margin=5.0)[m, 0]
    assert abs(point - per.rail_displacement[m, 0]) < 1e-9 * scale
    assert np.isfinite(both.point_displacement).sum() > 100


def test_hertz_stiffness():
    P, R1, R2, E, nu = 65.7e3, 0.46, 0.30, 2.1e11, 0.3
    k = hertz_stiffness(P, R1, R2, E, nu)
    # dP/d delta of Hertz's law P = 4/3 E* sqrt(R_e) delta^1.5, by a central difference
    E_star = E / (2 * (1 - nu**2))
    C = 4 / 3 * E_star * (R1 * R2) ** 0.25
    delta = (P / C) ** (2 / 3)
    h = 1e-6 * delta
    fd = (C * (delta + h) ** 1.5 - C * (delta - h) ** 1.5) / (2 * h)
    assert k == pytest.approx(fd, rel=1e-8)
    assert 1e9 < k < 2e9          # the usual order for a loaded wheel on a rail
    with pytest.raises(ValueError, match="static_load"):
        hertz_stiffness(-1.0, R1, R2)


def test_rms_error_estimate_bounds_the_error_of_coarser_grids():
    """``rms_error`` (the difference between the trapezoidal rule on the grid and on every
    second point) bounds the actual error of the RMS against a 16x finer grid."""
    track = Track.from_catalog("slab_track", "slab_track_paper")
    train = Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),))
    sp, v = S.builtin("german_low"), 60.0
    ref = stationary_response(track, train, v, sp, n=64001)
    for n in (101, 401, 4001):
        r = stationary_response(track, train, v, sp, n=n)
        for name in ("contact_force", "wheel", "rail"):
            err = np.abs(r.rms[name] - ref.rms[name])
            assert np.all(err <= r.rms_error[name] + 1e-6 * ref.rms_error[name]), (n, name)
            if n == 101:
                assert np.all(err > 1e-9 * ref.rms[name])   # the coarse grid does err


# the realisation starts and ends abruptly (a step of about a millimetre in the rail): the
# wheel would lift there, and says so; the comparison is made far from both ends
@pytest.mark.filterwarnings("ignore::fourtrack.runtime.passage.simulation.ContactLossWarning")
def test_one_realisation_through_the_transfer_functions_equals_its_passage():
    """Deterministic check of the stationary route: a realisation is a finite Fourier series
    ``dw = Re sum_j c_j exp(i kappa_j x)``; its steady state through the transfer functions,
    ``N(t) = Re sum_j c_j H(kappa_j v) exp(i kappa_j v t)``, equals the time-domain passage over
    the sampled realisation once the start transient has died out (the car body's, 7 s),
    to 1e-3 of the peak (7.3e-4 seen; the samples' linear interpolation differs from the series by
    about (kappa dx)^2 / 12 = 3e-4 at the shortest wavelength)."""
    from fourtrack.runtime.passage.stationary import transfer_functions

    track = Track.from_catalog("rail_euler", "rail_euler_paper")
    train = Train((Vehicle.from_catalog("quarter_car_3dof", "quarter_car_3dof_paper"),))
    sp, v, length, dx = S.builtin("german_high"), 50.0, 500.0, 0.01
    band = (2 * np.pi / 4.0, 2 * np.pi / 1.0)
    prof = S.realisation(sp, length, dx, seed=3, band=band)
    # the same series, written out: the realisation's own recipe (random phases, seed 3)
    n = int(round(length / dx))
    dk = 2 * np.pi / (n * dx)
    kappa = dk * np.arange(n // 2 + 1)
    inside = (kappa >= band[0]) & (kappa <= band[1])
    phase = np.random.default_rng(3).uniform(0, 2 * np.pi, kappa.size)
    c = np.sqrt(2 * sp.psd(kappa[inside]) * dk) * np.exp(1j * phase[inside])
    x = np.arange(n) * dx
    assert np.abs(np.real(np.exp(1j * np.outer(x[:2000], kappa[inside])) @ c)
                  - prof.values[:2000]).max() < 1e-12
    sim = simulate(track, train, v, prof, tol=1e-3, t_start=-0.05, duration=length / v + 0.1)
    late = (sim.time > 0.75 * length / v) & (sim.time < 0.9 * length / v)
    t = sim.time[late][::7]
    H = transfer_functions(track, train, v, kappa[inside] * v / (2 * np.pi)).force[:, 0]
    steady = np.real(np.exp(1j * np.outer(t, kappa[inside] * v)) @ (c * H))
    passage = sim.contact_force[late][::7, 0]
    assert np.abs(passage - steady).max() < 1e-3 * np.abs(steady).max()


def test_the_wheels_fourier_series_by_chirp_z_equals_the_direct_sum():
    """A wheel's harmonics on a passage's uniform times by one chirp-z transform, against
    the direct sum of complex exponentials at every 97th time (91157 harmonics: a flat at
    tolerance 1e-7), relative to the sum of the amplitudes."""
    from fourtrack.runtime.passage.periodic import fourier_series

    rng = np.random.default_rng(7)
    for M in (3, 2000, 91157):
        m = np.arange(5, M + 5)
        c = (rng.normal(size=(M, 2)) + 1j * rng.normal(size=(M, 2))) / m[:, None] ** 2
        t = -0.16 + 4.7e-5 * np.arange(9512)
        got = fourier_series(c, m, 65.2, t)
        idx = np.arange(0, t.size, 97)
        ref = np.real(np.exp(1j * 65.2 * np.outer(t[idx], m)) @ c)
        assert np.abs(got[idx] - ref).max() < 1e-10 * np.abs(c).sum(axis=0).max()
    # times that are not uniform take the direct sum
    t = np.sort(rng.uniform(0, 0.3, 50))
    m = np.arange(1, 40)
    c = rng.normal(size=(39, 1)) + 0j
    np.testing.assert_allclose(fourier_series(c, m, 10.0, t),
                               np.real(np.exp(1j * 10.0 * np.outer(t, m)) @ c), rtol=1e-12)


def test_a_tolerance_that_needs_harmonics_beyond_a_megahertz_is_refused():
    from fourtrack.runtime.excitation.wheel import WheelIrregularityError
    from fourtrack.runtime.passage.periodic import MAX_HARMONIC_HZ, plan_harmonics

    flat = WheelFlat(length=0.04, radius=0.46)
    m, _ = flat.harmonics(1e-7)
    assert m[-1] * 30.0 / flat.circumference < MAX_HARMONIC_HZ      # computed, 15 s
    assert plan_harmonics({0: flat}, 30.0, 1e-7) == m.size
    with pytest.raises(WheelIrregularityError, match="up to .* MHz; above 1 MHz"):
        plan_harmonics({0: flat}, 30.0, 5e-9)
