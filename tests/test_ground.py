"""The layered ground's surface flexibility: the layer fields derived with sympy from
Navier's equations, Boussinesq's static limit, the Rayleigh pole, a layer of the half-space's
own material, and a thick layer tending to its own half-space."""

from __future__ import annotations

import re

import numpy as np
import pytest
import sympy as sp

from fourtrack.runtime.checks import InputValueError
from fourtrack.runtime.ground.layers import (
    SoilLayer,
    _fields,
    half_space_stiffness,
    surface_flexibility,
)

SOIL = SoilLayer(np.inf, 40e6, 0.35, 2000.0, 0.0)


def test_layer_fields_solve_navier_and_give_hookes_tractions():
    """sympy: ``phi = exp(i k x - nu_p z)`` and ``psi = exp(i k x -+ nu_s z)`` in ``u = grad
    phi + curl(psi e_y)`` satisfy Navier's equations ``(lambda + 2 mu) grad div u - mu curl
    curl u + rho omega^2 u = 0`` exactly when ``nu^2 = k^2 - omega^2 / c^2``; the tractions
    from Hooke's law equal the runtime's columns at a sample point."""
    x, z = sp.symbols("x z", real=True)
    k, w, lam, mu, rho = sp.symbols("k omega lambda mu rho", positive=True)
    nup = sp.sqrt(k ** 2 - rho * w ** 2 / (lam + 2 * mu))
    nus = sp.sqrt(k ** 2 - rho * w ** 2 / mu)
    layer = SoilLayer(np.inf, 40e6, 0.35, 2000.0, 0.0)
    values = {k: 0.7, w: 31.0, lam: layer.lame_lambda, mu: layer.shear_modulus, rho: 2000.0}
    U, T = _fields(layer, np.array(0.7 + 0j), np.array(31.0), 0.4, decaying_only=True)
    for col, (phi, psi) in enumerate([(sp.exp(sp.I * k * x - nup * z), 0),
                                      (0, sp.exp(sp.I * k * x - nus * z))]):
        ux = sp.diff(phi, x) - sp.diff(psi, z)
        uz = sp.diff(phi, z) + sp.diff(psi, x)
        div = sp.diff(ux, x) + sp.diff(uz, z)
        # curl curl u = grad div u - laplacian u: Navier's equations in the x-z plane
        lap_x = sp.diff(ux, x, 2) + sp.diff(ux, z, 2)
        lap_z = sp.diff(uz, x, 2) + sp.diff(uz, z, 2)
        navier_x = (lam + mu) * sp.diff(div, x) + mu * lap_x + rho * w ** 2 * ux
        navier_z = (lam + mu) * sp.diff(div, z) + mu * lap_z + rho * w ** 2 * uz
        assert sp.simplify(navier_x / sp.exp(sp.I * k * x)) == 0
        assert sp.simplify(navier_z / sp.exp(sp.I * k * x)) == 0
        tau = mu * (sp.diff(ux, z) + sp.diff(uz, x))
        sig = lam * div + 2 * mu * sp.diff(uz, z)
        point = {**values, x: 0.0, z: 0.4}
        for expr, got in ((ux, U[0, col]), (uz, U[1, col]), (tau, T[0, col]),
                          (sig, T[1, col])):
            ref = complex(sp.N(expr.subs(point), 30))
            assert got == pytest.approx(ref, rel=1e-12, abs=1e-12 * abs(ref) + 1e-300)


def test_static_limit_is_boussinesq():
    """``H_zz -> (1 - nu) / (mu kappa)`` (the transform of Boussinesq's ``(1 - nu) / (2 pi mu
    r)``) as ``omega / (kappa c_s) -> 0``, the difference falling like its square."""
    k = np.array([0.1, 1.0, 10.0])
    boussinesq = (1 - SOIL.poisson_ratio) / (SOIL.shear_modulus * k)
    errors = []
    for ratio in (1e-2, 1e-3):
        H = surface_flexibility([SOIL], k, ratio * k * SOIL.shear_wave_speed)
        errors.append(np.max(np.abs(H / boussinesq - 1)))
    assert errors[1] < 1e-5 and errors[0] / errors[1] == pytest.approx(100, rel=0.05)


def test_rayleigh_pole_of_the_half_space():
    """The half-space's surface stiffness is singular exactly at ``kappa = omega / c_R``, the
    root of Rayleigh's equation (solved independently): its determinant falls by more than
    ten orders there, the flexibility grows by more than ten."""
    cR = SOIL.rayleigh_wave_speed()
    assert 0.87 * SOIL.shear_wave_speed < cR < 0.96 * SOIL.shear_wave_speed
    w = 2 * np.pi * 10.0
    det = [abs(np.linalg.det(half_space_stiffness(SOIL, k, w)))
           for k in (0.999 * w / cR, w / cR, 1.001 * w / cR)]
    assert det[1] < 1e-10 * min(det[0], det[2])
    H = [abs(surface_flexibility([SOIL], k, w)) for k in (0.999 * w / cR, w / cR)]
    assert H[1] > 1e10 * H[0]


def test_layers_of_the_half_space_material_change_nothing():
    k = np.geomspace(0.05, 20, 7)
    w = 2 * np.pi * np.array([5.0, 20.0, 60.0])[:, None]
    damped = SoilLayer(np.inf, 40e6, 0.35, 2000.0, 0.03)
    layer = SoilLayer(2.5, 40e6, 0.35, 2000.0, 0.03)
    H1 = surface_flexibility([damped], k, w)
    H2 = surface_flexibility([layer, layer, damped], k, w)
    np.testing.assert_allclose(H2, H1, rtol=1e-12)


def test_a_thick_layer_tends_to_its_own_half_space():
    """Soft soil 60 m thick on stiff rock: at wavelengths well within the layer (and with
    damping, so that waves reflected from the rock die on the way) the surface sees only the
    soft soil."""
    soft = dict(youngs_modulus=30e6, poisson_ratio=0.35, density=1900.0, damping_ratio=0.05)
    rock = SoilLayer(np.inf, 2e9, 0.25, 2500.0, 0.02)
    k = np.array([2.0, 5.0])
    w = 2 * np.pi * 40.0
    layered = surface_flexibility([SoilLayer(60.0, **soft), rock], k, w)
    alone = surface_flexibility([SoilLayer(np.inf, **soft)], k, w)
    np.testing.assert_allclose(layered, alone, rtol=1e-6)
    # negative control: nearly static (0.5 Hz, 10 m waves), a thin soft layer on the rock
    # is much stiffer than the soft soil alone
    w0, k0 = 2 * np.pi * 0.5, np.array([0.6])
    thin = surface_flexibility([SoilLayer(1.0, **soft), rock], k0, w0)
    assert abs(thin[0]) < 0.3 * abs(surface_flexibility([SoilLayer(np.inf, **soft)], k0,
                                                        w0)[0])


def test_bad_soil_is_refused():
    with pytest.raises(InputValueError, match="poisson_ratio"):
        SoilLayer(np.inf, 40e6, 0.5, 2000.0)
    with pytest.raises(InputValueError, match="youngs_modulus"):
        SoilLayer(2.0, -1.0, 0.3, 2000.0)
    with pytest.raises(InputValueError, match="half-space"):
        surface_flexibility([SoilLayer(2.0, 40e6, 0.3, 2000.0)], 1.0, 10.0)


def test_soil_files_presets_and_their_alternative_keys(tmp_path):
    from fourtrack.runtime.ground.soil import SoilError, list_soils, load_soil, soil_from_dict

    assert {"mezher_profile_3", "soft_half_space"} <= set(list_soils())
    p3 = load_soil("mezher_profile_3")
    assert [layer.thickness for layer in p3.layers] == [2.0, 4.0, np.inf]
    assert [layer.youngs_modulus for layer in p3.layers] == [30e6, 40e6, 75e6]
    # the same soil given by wave speeds and a loss factor
    ref = SoilLayer(np.inf, 40e6, 0.35, 2000.0, 0.02)
    alt = soil_from_dict({"half_space": {
        "shear_wave_speed": ref.shear_wave_speed, "pressure_wave_speed":
        ref.pressure_wave_speed, "density": 2000.0, "loss_factor": 0.04}}).layers[0]
    assert alt.youngs_modulus == pytest.approx(40e6, rel=1e-12)
    assert alt.poisson_ratio == pytest.approx(0.35, rel=1e-12)
    assert alt.damping_ratio == pytest.approx(0.02, rel=1e-12)
    for bad, message in (({"layers": []}, "half_space"),
                         ({"half_space": {"density": 2000.0, "poisson_ratio": 0.3}},
                          "youngs_modulus and shear_wave_speed"),
                         ({"half_space": {"youngs_modulus": 4e7, "poisson_ratio": 0.3,
                                          "density": 2000.0, "colour": 1}}, "colour"),
                         ({"layers": [{"youngs_modulus": 4e7, "poisson_ratio": 0.3,
                                       "density": 2000.0}],
                           "half_space": {"youngs_modulus": 4e7, "poisson_ratio": 0.3,
                                          "density": 2000.0}}, "thickness")):
        with pytest.raises(SoilError, match=message):
            soil_from_dict(bad)
    with pytest.raises(SoilError, match="unknown soil"):
        load_soil(tmp_path / "nothing.toml")


def _strip_integral(prof, k, w, b, n_nodes):
    """``int_0^far H(sqrt(k^2 + ky^2), w) sinc^2(ky b) dky`` by brute force: Gauss-Legendre
    with ``n_nodes`` per panel on fixed panels (2e-3 rad/m below 1 rad/m, where the slow
    waves of low frequencies sit; 0.25 to 40 rad/m; 1 rad/m beyond, half a period of the
    strip's sinc^2), out to ``far = 2000 / b``; every point evaluated afresh."""
    far = 2000 / b
    edges = np.concatenate([np.arange(0, 1, 2e-3), np.arange(1, 40, 0.25),
                            np.arange(40, far, 1.0), [far]])
    x, wq = np.polynomial.legendre.leggauss(n_nodes)
    lo, hi = edges[:-1, None], edges[1:, None]
    ky = ((hi - lo) * (x + 1) / 2 + lo).ravel()
    weights = ((hi - lo) / 2 * wq).ravel()
    H = surface_flexibility(prof, np.sqrt(k[:, None] ** 2 + ky ** 2), w[:, None])
    return (H * np.sinc(ky * b / np.pi) ** 2) @ weights


def test_equivalent_stiffness_against_brute_force_quadrature():
    """K_g of the layered profile 3 (5 % damping) under a 3 m wide track at a low, a middle
    and a high (k, omega): brute-force Gauss-Legendre on fixed fine panels out to 2000 / b
    with the static tail beyond, converged to 1e-9 (12 against 20 nodes per panel).  The
    tabulated routine within its stated 1e-5 (seen 1.2e-7 .. 2.5e-6), the adaptive one within
    its 1e-6."""
    from fourtrack.runtime.ground.soil import load_soil
    from fourtrack.runtime.ground.stiffness import equivalent_stiffness, equivalent_stiffness_quad

    prof = load_soil("mezher_profile_3").layers
    k = np.array([0.05, 2.0, 12.0])
    w = 2 * np.pi * np.array([2.0, 30.0, 150.0])
    fast = equivalent_stiffness(prof, k, w, 3.0)
    adaptive = equivalent_stiffness_quad(prof, k[:2], w[:2], 3.0)
    b, top = 1.5, prof[0]
    far = 2000 / b
    coarse, inner = (_strip_integral(prof, k, w, b, n) for n in (12, 20))
    assert np.all(np.abs(coarse - inner) <= 1e-9 * np.abs(inner))
    tail = ((1 - top.poisson_ratio) / (top.shear_modulus * (1 + 2j * top.damping_ratio))
            / (4 * b ** 2 * far ** 2))
    ref = np.pi / (inner + tail)
    for i in range(k.size):
        assert abs(fast[i] - ref[i]) <= 1e-5 * abs(ref[i]), (i, abs(fast[i] / ref[i] - 1))
        if i < 2:
            assert abs(adaptive[i] - ref[i]) <= 1e-6 * abs(ref[i]), i
    # negative control: a strip twice as wide is stiffer
    assert abs(equivalent_stiffness(prof, k[:1], w[:1], 6.0)[0]) > 1.2 * abs(fast[0])


def test_flexibility_table_memory_plan_bounds_its_measured_peak():
    """The table's memory plan (what ``resources.check`` refuses on) against the peak that
    ``tracemalloc`` measures while it is built (numpy reports its buffers to it): above it,
    and not wastefully (measured 1.44-1.65x from 300 to 10,229 frequencies; the 10,229 of a
    ground point 50 m from the track were 2.8 GB against a plan of 0.9 GB before the
    frequencies were grouped)."""
    import tracemalloc

    from fourtrack.runtime import resources
    from fourtrack.runtime.ground.flexibility import FlexibilityTable, table_bytes
    from fourtrack.runtime.ground.soil import load_soil

    prof = load_soil("mezher_profile_3").layers
    w = 2 * np.pi * np.linspace(0.5, 100.0, 2000)
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        table = FlexibilityTable.build(prof, 3.0, w, 20.0)
        peak = tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()
    planned = table_bytes(w.size, table.kappa.shape[1], 2 * len(prof)) - resources.BASELINE
    assert peak <= planned <= 3 * peak, (peak / 2**20, planned / 2**20)


def _lamb(layer, kappa, w):
    """The homogeneous half-space's vertical surface flexibility in closed form (Lamb 1904;
    e.g. Sheng, Jones & Thompson 1999): ``-k_s^2 nu_p / (mu ((2 kappa^2 - k_s^2)^2 - 4
    kappa^2 nu_p nu_s))``, moduli ``mu (1 + 2 i xi sign omega)``."""
    mu = layer.shear_modulus * (1 + 2j * layer.damping_ratio * np.sign(w))
    lam = layer.lame_lambda * (1 + 2j * layer.damping_ratio * np.sign(w))
    ks2, kp2 = layer.density * w ** 2 / mu, layer.density * w ** 2 / (lam + 2 * mu)
    nup, nus = np.sqrt(kappa ** 2 - kp2 + 0j), np.sqrt(kappa ** 2 - ks2 + 0j)
    nup, nus = np.where(nup.real < 0, -nup, nup), np.where(nus.real < 0, -nus, nus)
    return -ks2 * nup / (mu * ((2 * kappa ** 2 - ks2) ** 2 - 4 * kappa ** 2 * nup * nus))


def test_half_space_equals_lambs_closed_form():
    """The stiffness-matrix assembly against Lamb's closed form, undamped (real and
    imaginary branches) and damped, on both sides of the Rayleigh pole."""
    kappa = np.geomspace(0.05, 20, 41)
    for xi in (0.0, 0.04):
        layer = SoilLayer(np.inf, 40e6, 0.35, 2000.0, xi)
        for w in (2 * np.pi * 3.0, -2 * np.pi * 40.0):
            np.testing.assert_allclose(surface_flexibility([layer], kappa, w),
                                       _lamb(layer, kappa, w), rtol=1e-9)


def test_layer_matrices_are_reciprocal_and_the_ground_passive():
    """Betti's reciprocity: mirroring x (``D = diag(-1, 1, -1, 1)``) turns the layer's
    stiffness at ``kappa`` into its transpose, ``D K D = K^T`` (and likewise the half-space's);
    the ground takes power, never gives it: ``Im H_zz <= 0`` for ``omega > 0`` (a stiffness
    ``k + i omega c`` has ``Im > 0``), zero for an undamped soil where every wave is evanescent
    (``kappa`` above the slowest shear wave's)."""
    from fourtrack.runtime.ground.layers import layer_stiffness
    from fourtrack.runtime.ground.soil import load_soil

    D = np.diag([-1.0, 1.0, -1.0, 1.0])
    layer = SoilLayer(2.0, 40e6, 0.3, 2000.0, 0.03)
    for kappa, w in ((0.7, 60.0), (5.0, 300.0), (0.05, 2.0)):
        K = layer_stiffness(layer, kappa, w)
        scale = np.abs(K).max()
        np.testing.assert_allclose(D @ K @ D, K.T, atol=1e-12 * scale)
        assert np.abs(K - K.T).max() > 1e-3 * scale         # not trivially symmetric
        Kh = half_space_stiffness(layer, kappa, w)
        np.testing.assert_allclose(D[:2, :2] @ Kh @ D[:2, :2], Kh.T,
                                   atol=1e-12 * np.abs(Kh).max())
    prof = load_soil("mezher_profile_3").layers
    kappa = np.geomspace(0.01, 30, 300)[None, :]
    w = 2 * np.pi * np.array([1.0, 10.0, 60.0])[:, None]
    H = surface_flexibility(prof, kappa, w)
    assert np.all(H.imag <= 0) and np.all(H.imag[:, :] < 0)
    from fourtrack.runtime.ground.layers import _undamped

    Hu = surface_flexibility(_undamped(prof), kappa, w)
    evanescent = kappa > w / min(layer.shear_wave_speed for layer in prof)
    assert np.all(np.abs(Hu.imag[evanescent]) <= 1e-12 * np.abs(Hu[evanescent]))
    assert np.all(Hu.imag[~evanescent & (kappa < w / prof[-1].pressure_wave_speed)] < 0)


def test_static_strip_stiffness_is_boussinesqs():
    """At ``omega = 0`` the strip integral of Boussinesq's ``(1 - nu) / (mu kappa)``
    (QUADPACK) on a homogeneous half-space; and the limit of ``K_g`` as ``k -> 0``: it falls
    like ``1 / log(1 / k)`` (a line load on a half-space has no finite deflection)."""
    from scipy import integrate

    from fourtrack.runtime.ground.stiffness import equivalent_stiffness

    layer = SoilLayer(np.inf, 40e6, 0.35, 2000.0, 0.05)
    b = 1.5
    k = np.array([0.01, 0.3, 1.0, 4.0])
    got = equivalent_stiffness([layer], k, 0.0, 2 * b)
    for i in range(k.size):
        def f(ky, i=i):
            return ((1 - layer.poisson_ratio) / (layer.shear_modulus * np.hypot(k[i], ky))
                    * np.sinc(ky * b / np.pi) ** 2)
        edges = [0.0, 1 / b] + list(np.arange(10, 2001, 10) / b)
        inner = sum(integrate.quad(f, lo, hi, limit=500, epsabs=0, epsrel=1e-11)[0]
                    for lo, hi in zip(edges[:-1], edges[1:], strict=True))
        # beyond 2000 / b the mean of sin^2, 1/2, and k_y >> k: to ~1e-10 of the whole
        tail = (1 - layer.poisson_ratio) / layer.shear_modulus / (4 * b ** 2 * edges[-1] ** 2)
        ref = np.pi / (inner + tail)
        assert got[i].imag == 0
        assert abs(got[i] - ref) <= 2e-6 * ref, (i, got[i] / ref - 1)
    small = equivalent_stiffness([layer], np.array([1e-3, 1e-5]), 0.0, 2 * b).real
    assert small[1] < small[0] and small[0] * np.log(1e3) == pytest.approx(
        small[1] * np.log(1e5), rel=0.1)


def test_fundamental_mode():
    """A homogeneous half-space: the Rayleigh wave speed at every frequency (to 1e-9);
    profile 3: from the half-space's Rayleigh speed at low frequency to the top layer's at
    high, and at 63.0056 rad/s the 78.2246 m/s of TrainCritSpeed's soil curve (the fast delta
    matrix method of Buchen & Ben-Hador, an independent method) within 0.1 %."""
    from fourtrack.runtime.ground.layers import fundamental_mode
    from fourtrack.runtime.ground.soil import load_soil

    c = fundamental_mode([SOIL], np.array([1.0, 30.0, 500.0]))
    np.testing.assert_allclose(c, SOIL.rayleigh_wave_speed(), rtol=1e-9)
    p3 = load_soil("mezher_profile_3")
    c_top, c_half = p3.rayleigh_wave_speeds()
    low, high, mid = fundamental_mode(p3.layers, np.array([0.05, 3000.0, 63.0056]))
    assert low == pytest.approx(c_half, rel=2e-3) and high == pytest.approx(c_top, rel=2e-3)
    assert mid == pytest.approx(78.2246, rel=1e-3)


def test_fundamental_mode_by_chunks_and_its_time_plan(monkeypatch):
    """The flexibility at many points by chunks of bounded memory equals the one call (the
    chunks here a few points each, so that most points fall in a later chunk), and the
    fundamental-mode search is planned in time before it runs: refused over the limit,
    naming the soil's layers."""
    from fourtrack.runtime import resources
    from fourtrack.runtime.ground import layers
    from fourtrack.runtime.ground.soil import load_soil

    prof = load_soil("mezher_profile_3").layers
    kappa = np.geomspace(1e-3, 3.0, 500).reshape(20, 25)
    omega = np.geomspace(1.0, 600.0, 20)[:, None]
    whole = layers.surface_flexibility(prof, kappa, omega)
    monkeypatch.setattr(layers, "CHUNK_BYTES", 16.0 * 3 * (2 * len(prof)) ** 2 * 64)
    np.testing.assert_array_equal(layers.flexibility_in_chunks(prof, kappa, omega), whole)
    monkeypatch.setenv("FOURTRACK_MAX_MINUTES", "0.001")
    with pytest.raises(resources.ResourceError, match="fundamental mode.*soil layers: 2"):
        layers.fundamental_mode(prof, np.geomspace(0.5, 2000.0, 400))


def test_static_surface_response_is_boussinesqs_line_load():
    """At ``omega = 0`` a load ``exp(i k x)`` spread over a strip ``2 b`` wide: Boussinesq's
    ``(1 - nu) / (pi mu) K_0(|k| |y|)`` of a line load, averaged over the strip (QUADPACK),
    at 0.3 .. 30 m from its centre: within 1e-6 of the response at the centre line (seen
    2e-8; without the closed-form tail beyond ``CROSS_EXTENT / b`` it was 5e-4)."""
    from scipy import integrate, special

    from fourtrack.runtime.ground.stiffness import surface_response

    layer = SoilLayer(np.inf, 40e6, 0.35, 2000.0, 0.05)
    b, k, y = 0.5, np.array([0.05, 0.5, 2.0]), np.array([0.3, 2.0, 10.0, 30.0])
    got = surface_response([layer], k, 0.0, 2 * b, np.concatenate([[0.0], y]))
    assert np.all(got.imag == 0)
    scale = (1 - layer.poisson_ratio) / (np.pi * layer.shear_modulus)
    for i, kk in enumerate(k):
        for j, yy in enumerate(y):
            lo, hi = yy - b, yy + b
            ref = scale / (2 * b) * integrate.quad(
                lambda t, kk=kk: special.k0(kk * abs(t)), lo, hi,
                points=[0.0] if lo < 0 < hi else None, limit=200, epsrel=1e-11)[0]
            assert abs(got[i, j + 1] - ref) <= 1e-6 * abs(got[i, 0]), (kk, yy)


def test_moving_strip_load_on_a_half_space_against_lambs_solution():
    """A constant load on a 1 m wide strip moving at 50 m/s (below the Rayleigh speed) and 120
    m/s (above the shear speed: a Mach cone) along a homogeneous half-space with 5 % damping:
    the surface 5 m from the centre line at five positions along it.  Reference, independent
    of the stiffness-matrix code and of its tables: Lamb's closed form, integrated over
    ``k_y`` by Gauss–Legendre on every half period of ``cos(k_y y)`` with edges clustered
    near 0 and at the waves' wavenumbers out to 80 rad/m, Boussinesq's asymptote beyond (closed form),
    then over ``k_x`` by QUADPACK.  Within 1 % of the largest response (the issue's bar;
    seen 8e-6 at 50 m/s, 1e-3 at 120 m/s)."""
    from scipy import integrate, special

    from fourtrack.runtime.ground import track_on_ground as tog
    from fourtrack.runtime.ground.stiffness import FlexibilityTable, surface_response

    layer = SoilLayer(np.inf, 40e6, 0.35, 2000.0, 0.05)
    b, y, Y = 0.5, 5.0, 80.0
    t, w = np.polynomial.legendre.leggauss(24)

    def inner(kx, v):
        # half periods, a geometric ladder up from 0 (where H ~ 1 / |k| peaks at small k)
        edges = list(np.arange(0.0, Y, np.pi / y)) + [Y] + list(np.geomspace(1e-3 * kx, 1, 40))
        for c in (layer.rayleigh_wave_speed(), layer.shear_wave_speed,
                  layer.pressure_wave_speed):
            if v > c:
                kc = kx * np.sqrt(v * v / c / c - 1)
                edges += list(kc * (1 + np.outer([-1, 1], 1e-4 * 1.25 ** np.arange(40))
                                    .ravel()))
        edges = np.unique(np.clip(edges, 0, Y))
        half, mid = 0.5 * np.diff(edges), 0.5 * (edges[1:] + edges[:-1])
        ky, wt = (mid[:, None] + half[:, None] * t).ravel(), (half[:, None] * w).ravel()
        f = _lamb(layer, np.hypot(kx, ky), -v * kx) * np.sinc(b * ky / np.pi) * np.cos(ky * y)
        # beyond Y, Boussinesq's H = C / k_y: int_Y^inf sin(a t) / (b t^2) dt / 2 for
        # a = b +- y, with int_x^inf sin(u) / u^2 du = sin(x) / x - Ci(x)
        C = (1 - layer.poisson_ratio) / (layer.shear_modulus * (1 - 2j * layer.damping_ratio))
        tail = sum(np.sign(a) * abs(a) * (np.sin(abs(a) * Y) / (abs(a) * Y)
                                          - special.sici(abs(a) * Y)[1]) for a in (b + y, b - y))
        return (np.sum(f * wt) + C * tail / (2 * b)) / np.pi

    xis = np.array([0.0, -5.0, -10.0, -20.0, 5.0])
    k, wk, _ = tog._panels(1e-4, 40.0)
    for v in (50.0, 120.0):
        table = FlexibilityTable.build([layer], 2 * b, np.unique(v * k), Y)
        U = surface_response([layer], k, -v * k, 2 * b, [y], table)[:, 0]
        got = np.real((wk * U) @ np.exp(1j * np.outer(k, xis))) / np.pi
        edges = [1e-4, 0.01, 0.1, 0.3, 0.5, 0.8, 1.0, 1.5, 2.5, 5, 10, 40]
        ref = np.array([sum(integrate.quad(
            lambda kx, xi=xi, v=v: (inner(kx, v) * np.exp(1j * kx * xi)).real, a, c,
            limit=400, epsrel=1e-9)[0] for a, c in zip(edges[:-1], edges[1:], strict=True))
            for xi in xis]) / np.pi
        assert np.max(np.abs(got - ref)) <= 0.01 * np.max(np.abs(ref)), v


def test_thin_layer_stiffness_is_the_weak_form_on_linear_shape_functions():
    """The thin layer's matrix, derived again here: Navier's weak form with fields ``exp(i
    kappa x)``, the virtual field conjugated, displacements linear through the layer."""
    from fourtrack.runtime.ground.layers import thin_layer_stiffness

    z, h, k, w, rho = sp.symbols("z h kappa omega rho", positive=True)
    lam, mu = sp.symbols("lambda mu")
    q, d = sp.symbols("q0:4"), sp.symbols("d0:4")
    N = (1 - z / h, z / h)
    ux, uz = N[0] * q[0] + N[1] * q[2], N[0] * q[1] + N[1] * q[3]
    vx, vz = N[0] * d[0] + N[1] * d[2], N[0] * d[1] + N[1] * d[3]
    exx, ezz, gxz = sp.I * k * ux, sp.diff(uz, z), sp.diff(ux, z) + sp.I * k * uz
    vxx, vzz, vgxz = -sp.I * k * vx, sp.diff(vz, z), sp.diff(vx, z) - sp.I * k * vz
    work = sp.integrate(vxx * ((lam + 2 * mu) * exx + lam * ezz)
                        + vzz * (lam * exx + (lam + 2 * mu) * ezz) + vgxz * mu * gxz
                        - w ** 2 * rho * (vx * ux + vz * uz), (z, 0, h))
    K = sp.Matrix(4, 4, lambda i, j: sp.diff(work, d[i], q[j]))
    layer = SoilLayer(0.013, 35e6, 0.31, 1900.0, 0.04)
    values = {h: layer.thickness, k: 0.7, w: 90.0, rho: layer.density,
              lam: layer.lame_lambda * (1 + 0.08j), mu: layer.shear_modulus * (1 + 0.08j)}
    ref = np.array(K.subs(values).evalf(), dtype=complex)
    got = thin_layer_stiffness(layer, np.array([0.7]), np.array([90.0]), np.array([1.0]))[0]
    np.testing.assert_allclose(got, ref, rtol=1e-13, atol=1e-13 * np.abs(ref).max())


def test_thin_layer_against_the_exact_stiffness_and_a_split_layer():
    """Where both can be computed the thin layer's stiffness is within ``0.2 (kappa h)^2``
    of the exact one (error falling like ``(kappa h)^2``); a 2 m layer split into 0.1 mm
    and the rest of the same material gives the same surface flexibility (1e-5), also at
    ``kappa = 1e-6`` rad/m and the static limit, where the exact stiffness of the 0.1 mm
    layer was singular (LinAlgError) before."""
    from fourtrack.runtime.ground.layers import _exponential_stiffness, thin_layer_stiffness

    layer = SoilLayer(0.01, 30e6, 0.35, 2000.0, 0.05)
    errors = []
    for kh in (1e-2, 1e-1):
        k = np.array([kh / layer.thickness + 0j])
        w = 0.3 * k.real * layer.shear_wave_speed
        exact = _exponential_stiffness(layer, k, w, np.sign(w))
        thin = thin_layer_stiffness(layer, k, w, np.sign(w))
        errors.append(np.abs(thin - exact).max() / np.abs(exact).max())
    assert errors[0] < 0.3 * 1e-4 and errors[1] < 0.3 * 1e-2
    assert 50 < errors[1] / errors[0] < 200                 # (kappa h)^2: 100 per decade
    soil = dict(youngs_modulus=30e6, poisson_ratio=0.35, density=2000.0, damping_ratio=0.05)
    below = [SoilLayer(4.0, 40e6, 0.35, 2000.0, 0.05), SoilLayer(np.inf, 75e6, 0.4, 2000.0, 0.05)]
    k = np.geomspace(1e-6, 1e3, 40)[:, None]
    w = 2 * np.pi * np.array([0.0, 1.0, 10.0, 100.0, 600.0])
    whole = surface_flexibility([SoilLayer(2.0, **soil), *below], k, w)
    for h in (1e-4, 1e-3):
        split = surface_flexibility([SoilLayer(h, **soil), SoilLayer(2.0 - h, **soil), *below],
                                    k, w)
        np.testing.assert_allclose(split, whole, rtol=1e-5)


@pytest.mark.parametrize("kwargs, words", [
    (dict(youngs_modulus=1e300), "youngs_modulus = 1e+300 Pa is outside 100000 to 1e+12 Pa"),
    (dict(density=1e6), "density = 1e+06 kg/m^3 is outside"),
    (dict(thickness=1e-7), "thickness = 1e-07 m is outside 0.0001 to 100000 m"),
])
def test_soil_numbers_far_outside_any_soil_are_refused_with_the_reason(kwargs, words):
    values = dict(thickness=2.0, youngs_modulus=30e6, poisson_ratio=0.35, density=2000.0,
                  damping_ratio=0.05) | kwargs
    with pytest.raises(InputValueError, match=re.escape(words)):
        SoilLayer(**values)
