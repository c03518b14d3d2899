"""The rail on discrete sleepers: each number against an independent source.

- the support's impedance against the hand-written chain formula (symbolic, and numerically
  in the generated module);
- the receptance at rest (four residues) against a long finite-element Timoshenko rail, the
  numerical Floquet integral over the Brillouin zone, reciprocity and passivity;
- the continuum limit (supports halved in spacing and in size) against ``rail_timoshenko``;
- the moving load at ``v -> 0`` against the residues at rest (deflection under the load, its
  time average and the harmonics as the bay's Fourier coefficients) and the static limit;
- the command-line contract.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from fe_rail import FiniteRail

from fourtrack.derive.declarations import DeclarationError
from fourtrack.derive.sleepers import sleeper_track_from_dict, support_impedance
from fourtrack.derive.symbols import omega, parameter_symbol
from fourtrack.runtime.sleepers.green import rail_waves
from fourtrack.runtime.sleepers.track import SleeperTrack
from fourtrack.runtime.track.track import Track

ROOT = Path(__file__).resolve().parents[1]
TRACK = SleeperTrack.from_catalog("rail_on_sleepers", "rail_on_sleepers_uic60")
D = TRACK.spacing


def declaration(elements, bodies=("sleeper",)):
    return {"name": "t", "rail": {"name": "rail", "kind": "timoshenko"},
            "discrete_support": {"name": "sleeper", "bodies": list(bodies),
                                 "elements": [{"name": n, "between": list(b)}
                                              for n, b in elements]}}


CHAIN = (("pad", ("rail", "sleeper")), ("ballast", ("sleeper", "base")))


def test_support_impedance_is_the_hand_written_chain():
    kp, cp, kb, cb, m = (parameter_symbol(n) for n in
                         ("k_pad", "c_pad", "k_ballast", "c_ballast", "m_sleeper"))
    pad, ballast = kp + sp.I * omega * cp, kb + sp.I * omega * cb
    hand = pad * (ballast - m * omega**2) / (pad + ballast - m * omega**2)
    derived = support_impedance(sleeper_track_from_dict(declaration(CHAIN)))
    assert sp.simplify(derived - hand) == 0
    # and the generated module evaluates the same numbers
    p = TRACK.params
    w = 2 * np.pi * np.array([1.0, 90.0, 700.0, 4000.0])
    pad_n, bal_n = p["k_pad"] + 1j * w * p["c_pad"], p["k_ballast"] + 1j * w * p["c_ballast"]
    expect = pad_n * (bal_n - p["m_sleeper"] * w**2) / (pad_n + bal_n - p["m_sleeper"] * w**2)
    np.testing.assert_allclose(TRACK.support_impedance(w), expect, rtol=1e-13)


@pytest.mark.parametrize("elements, bodies, words", [
    ((("pad", ("rail", "sleeper")),), ("sleeper",), "no chain of elements joins the rail"),
    ((("pad", ("rail", "base")), ("usp", ("sleeper", "sleeper2"))), ("sleeper", "sleeper2"),
     "floating body"),
    ((("pad", ("rail", "slab")),), (), "unknown node 'slab'"),
    ((("pad", ("rail", "rail")),), (), "to itself"),
    ((), (), "no element"),
])
def test_support_graphs_that_cannot_carry_the_rail_are_refused(elements, bodies, words):
    with pytest.raises(DeclarationError, match=words):
        sleeper_track_from_dict(declaration(elements, bodies))


PAIRS = [(0.0, 0.0), (0.3, 0.3), (0.1, 0.4)]
FAR = [(0.0, 3.0), (0.3, 7.5), (0.3, -4.2), (0.45, 0.1), (0.15, -0.15)]  # other bays, left
FREQ = np.array([20.0, 63.0, 150.0, 400.0, 800.0, 1000.0, 1100.0, 2000.0, 3500.0, 5000.0])


@pytest.fixture(scope="module")
def finite_element():
    """FE receptances on two meshes (48 and 96 elements a bay) and their Richardson
    extrapolation (the interdependent-interpolation element converges like h^2 in these
    receptances: measured, 24 -> 48 elements a bay cut the error by 4.0), and a shorter
    rail to show that the ends do not matter."""
    p = TRACK.params
    meshes = [FiniteRail(p, n_bays=120, per_bay=n) for n in (48, 96)]
    r = [np.array([fe.receptance(2 * np.pi * f, PAIRS + FAR) for f in FREQ]) for fe in meshes]
    long = np.array([FiniteRail(p, n_bays=150, per_bay=48).receptance(2 * np.pi * f, PAIRS)
                     for f in FREQ])
    r = [x[:, :len(PAIRS)] for x in r] + [x[:, len(PAIRS):] for x in r]
    far = (4 * r[3] - r[2]) / 3
    return {"far": far, "extrapolated": (4 * r[1] - r[0]) / 3, "fine": r[1], "coarse": r[0],
            "long": long}


def test_receptance_at_rest_against_a_long_finite_element_rail(finite_element):
    got = np.array([TRACK.receptance(2 * np.pi * FREQ, x0, x) for x0, x in PAIRS]).T
    ref = finite_element["extrapolated"]
    assert np.max(np.abs(ref / got - 1)) < 1e-4
    # the mesh error falls like h^2, towards the package's value
    e_coarse = np.abs(finite_element["coarse"] / got - 1)
    e_fine = np.abs(finite_element["fine"] / got - 1)
    assert np.all(e_fine[FREQ >= 150] < e_coarse[FREQ >= 150] / 3)


def test_transfer_receptances_to_other_bays_against_the_finite_element_rail(finite_element):
    got = np.array([TRACK.transfer(2 * np.pi * FREQ, x0, [x])[:, 0] for x0, x in FAR]).T
    err = np.abs(finite_element["far"] / got - 1)
    # to 2 kHz; above, the finite elements' phase error over 7.5 m (90 rad of the
    # rail's wave at 5 kHz) grows to 4e-4 (3.5 kHz) and 3e-3 (5 kHz) after Richardson
    assert np.max(err[FREQ <= 2000]) < 1e-4
    assert np.max(err) < 5e-3


def test_decay_rate_of_the_rail_on_sleepers():
    from fourtrack.runtime.sleepers.decay import decay_rate

    d = decay_rate(TRACK, position=0.0)
    # where one wave carries the response (2-5 kHz) the sum tends to that wave's decay
    high = d.band_centre_hz >= 2000
    np.testing.assert_allclose(d.decay_rate_db_per_m[high], d.exact_decay_db_per_m[high],
                               rtol=0.2)
    # the exact decay is the least-decaying Floquet wave's (8.686 Re gamma)
    g = TRACK.propagation_constants(np.array([2 * np.pi * 1000.0]))
    assert d.exact_decay_db_per_m[d.band_centre_hz == 1000][0] == pytest.approx(
        8.685889638 * np.min(np.abs(g.real)), rel=1e-3)
    # excited at mid-span the pinned-pinned band's wave hardly decays: the band is not valid
    mid = decay_rate(TRACK, position=D / 2)
    assert np.isnan(mid.decay_rate_db_per_m[mid.band_centre_hz == 1000][0])


def test_the_finite_rail_is_long_enough(finite_element):
    # 150 bays a side instead of 120 changes the receptance by < 3e-5: the waves reflected at
    # the ends of the 120-bay rail (144 m there and back, the slowest decay 0.67 dB/m near
    # 1 kHz: 96 dB) are below the 1e-4 of the comparison
    long, coarse = finite_element["long"], finite_element["coarse"]
    assert np.max(np.abs(long / coarse - 1)) < 3e-5


def test_residues_against_the_floquet_integral_over_the_brillouin_zone():
    # with a little damping everywhere (complex frequency) the Brillouin-zone integrand is
    # smooth and the periodic trapezoidal rule converges exponentially
    w = rail_waves(TRACK.module, TRACK.params, 2 * np.pi * np.array([30.0, 500.0, 2500.0])
                   * (1 - 0.02j))
    kappa = (np.arange(40000) + 0.5) / 40000 * 2 * np.pi / D - np.pi / D
    z = np.exp(1j * kappa * D)[None, :]
    from fourtrack.runtime.sleepers.rest import receptance_at_rest

    for x0, x in PAIRS:
        a, beta, Ks = w.a[..., None], w.beta[..., None], w.K_s[:, None]
        q = np.exp(-beta * D)
        S1 = np.sum(a * (np.exp(-beta * x0) / (1 - q * z) + np.exp(-beta * (D - x0)) / (z - q)), 0)
        S2 = np.sum(a * (np.exp(-beta * x) / (1 - q / z) + np.exp(-beta * (D - x)) / (1 / z - q)),
                    0)
        Gh = np.sum(a * (1 - q**2) / ((1 - q * z) * (1 - q / z)), 0)
        direct = np.sum(w.a * np.exp(-w.beta * abs(x - x0)), 0)
        numeric = direct - w.K_s * np.mean(S1 * S2 / (1 + Ks * Gh), axis=1)
        np.testing.assert_allclose(receptance_at_rest(w, x0, x), numeric, rtol=1e-11)


def test_reciprocity_and_passivity_at_rest():
    f = np.geomspace(5.0, 5000.0, 400)
    for x0, x in [(0.05, 0.41), (0.0, 0.3), (0.2, 0.55)]:
        np.testing.assert_allclose(TRACK.receptance(2 * np.pi * f, x0, x),
                                   TRACK.receptance(2 * np.pi * f, x, x0), rtol=1e-10)
    for x0 in np.linspace(0, D, 7)[:-1]:
        # power into the track 0.5 omega |F|^2 (-Im alpha) >= 0 for exp(i omega t)
        assert np.all(TRACK.receptance(2 * np.pi * f, x0).imag < 0)


def test_pinned_pinned_resonance_near_1_khz():
    f = np.linspace(600.0, 1600.0, 2001)
    over, mid = (np.abs(TRACK.receptance(2 * np.pi * f, x)) for x in (0.0, D / 2))
    f_pp = f[np.argmax(mid / over)]
    # Euler-Bernoulli pinned-pinned bay: (pi / d)^2 sqrt(EI / rhoA) / (2 pi) = 1421 Hz; shear
    # and rotary inertia lower it (Timoshenko), to the range quoted for 0.6 m: 900-1200 Hz
    p = TRACK.params
    f_eb = (np.pi / D) ** 2 * np.sqrt(p["EI_rail"] / p["rhoA_rail"]) / (2 * np.pi)
    assert 900 < f_pp < 1200 < f_eb
    assert np.max(mid / over) > 5  # an anti-resonance over the sleeper


def test_continuum_limit_tends_to_the_continuous_rail(tmp_path):
    from fourtrack import declared

    decl = tmp_path / "rail_on_pads.toml"
    decl.write_text('name = "rail_on_pads"\nrail = { name = "rail", kind = "timoshenko" }\n'
                    '[discrete_support]\nname = "pad"\n'
                    'elements = [{ name = "pad", between = ["rail", "base"] }]\n')
    module = declared.module_path(decl)
    p = TRACK.params
    k_len, c_len = 5e7, 5e4        # per unit length, N/m^2 and N s/m^2
    cont = Track.from_catalog("rail_timoshenko", {
        "EI_rail": p["EI_rail"], "GA_rail": p["GA_rail"], "rhoA_rail": p["rhoA_rail"],
        "rhoI_rail": p["rhoI_rail"], "k_support": k_len, "c_support": c_len})
    f = np.array([30.0, 150.0, 600.0, 1500.0])
    ref = cont.receptance(2 * np.pi * f, 0.0)
    errors = []
    for d in (0.6, 0.3, 0.15, 0.075, 0.0375):
        t = SleeperTrack.from_catalog(module, {
            "EI_rail": p["EI_rail"], "GA_rail": p["GA_rail"], "rhoA_rail": p["rhoA_rail"],
            "rhoI_rail": p["rhoI_rail"], "k_pad": k_len * d, "c_pad": c_len * d,
            "pad_spacing": d})
        # the continuous value lies between over a support and mid-span: their mean
        mean = (t.receptance(2 * np.pi * f, 0.0) + t.receptance(2 * np.pi * f, d / 2)) / 2
        errors.append(np.max(np.abs(mean / ref - 1)))
    errors = np.array(errors)      # measured: 4.8e-2, 7.9e-3, 1.9e-3, 4.7e-4, 1.2e-4
    assert errors[-1] < 2e-4
    # the error falls like d^2 once the spacing is below the waves' length
    np.testing.assert_allclose(errors[2:] / errors[1:-1], 0.25, atol=0.03)


def test_moving_load_tends_to_the_receptance_at_rest():
    f = np.array([40.0, 300.0, 1000.0, 2500.0])
    x = (np.arange(256) + 0.0) / 256 * D
    rest = np.array([TRACK.receptance(2 * np.pi * f, xi) for xi in x])   # (x, f)
    for v in (0.04, 0.02):
        side = TRACK.moving_receptance(2 * np.pi * f, v, 0.0).values       # n = -2 .. 2
        # the harmonics of the deflection under a slowly moving load are the Fourier
        # coefficients of the receptance along the bay
        for j, n in enumerate((-2, -1, 0, 1, 2)):
            coef = np.mean(rest * np.exp(-2j * np.pi * n * x / D)[:, None], axis=0)
            assert np.max(np.abs(side[:, j] - coef) / np.abs(rest).max(0)) < 3e-3 * v / 0.02


def test_moving_harmonics_meet_the_stated_tolerance():
    f = np.linspace(0.0, 5000.0, 96)
    # the residues (the default) against the second method, the quadrature, at 1e-10
    ref = TRACK.moving_receptance(2 * np.pi * f, 30.0, 0.0, epsrel=1e-10,
                                  method="quadrature").values
    out = TRACK.moving_receptance(2 * np.pi * f, 30.0, 0.0)       # default 1e-6
    assert out.converged.all()
    scale = np.abs(ref).max(axis=1)
    assert np.max(np.abs(out.values - ref).max(axis=1) / scale) < 1e-6
    # the reported estimate is of the right size (not 100x off either way)
    true = np.abs(out.values - ref).max(axis=1)
    assert np.median(out.error / np.maximum(true, 1e-30)) > 0.3


def test_deflection_under_a_moving_harmonic_load_tends_to_the_point_receptance():
    f = np.array([40.0, 1000.0])
    from fourtrack.runtime.sleepers.moving import moving_response

    for x0 in (0.0, 0.3):
        rest = TRACK.receptance(2 * np.pi * f, x0)
        errs = []
        for v in (0.04, 0.02):
            r = moving_response(TRACK.module, TRACK.params, 2 * np.pi * f, v, (x0,), (), (0.0,))
            errs.append(np.max(np.abs(r.values[:, 0] / rest - 1)))
        assert max(errs) < 2e-6


def test_moving_constant_load_tends_to_the_static_deflection_along_the_bay():
    x = np.array([0.0, 0.1, 0.3, 0.45])
    static = np.array([TRACK.receptance(2 * np.pi * 1e-3, xi)[0] for xi in x]).real
    out = TRACK.moving_load(0.05, x)
    np.testing.assert_allclose(out.values[0].real, static, rtol=3e-6)
    assert out.error[0] < 1e-4 * static[0]  # what it reports
    assert np.all(np.abs(out.values[0].imag) < 1e-9 * np.abs(static))  # a real deflection
    # mid-span yields more than over a sleeper, by about 1.5 %
    assert 1.005 < static[2] / static[0] < 1.03


def test_moving_constant_load_error_estimate_against_the_integral_to_four_times_the_zones(
        monkeypatch):
    # the second method: the same integral cut at 1600 zones instead of 400, at 1e-8; the
    # default's error estimate (Richardson's change one level down, twice) must cover the
    # difference and not be far above it (measured 23x at 30 m/s, 13x at 80; the former
    # estimate, the correction's own size, was 80-90x)
    import fourtrack.runtime.sleepers.moving as moving

    xis = (0.0, 0.1, -0.1, 1.0, -3.0)
    out = [TRACK.moving_load(30.0, (0.0, 0.15), xis=xis)]
    monkeypatch.setattr(moving, "K_TAIL_BAYS", 1600)
    ref = TRACK.moving_load(30.0, (0.0, 0.15), xis=xis, epsrel=1e-8)
    true = np.max(np.abs(out[0].values - ref.values))
    assert true + ref.error[0] < out[0].error[0] < 50 * true
    assert ref.error[0] < 0.1 * out[0].error[0]

@pytest.fixture(scope="module")
def moving_rail():
    from fe_rail import MovingFiniteRail

    return MovingFiniteRail(TRACK.params, n_bays=60, per_bay=24)


@pytest.mark.parametrize("v", [30.0, 60.0])
def test_moving_constant_load_against_a_time_domain_finite_element_rail(moving_rail, v):
    # Newmark (average acceleration) on 120 bays with the sleepers as masses, the load moving
    # 20 bays from its static state: the last bay is steady to 2e-5 (against the bay before)
    xs, ws = moving_rail.moving_constant_load(v, -6.0, 20)
    last, before = ws[-25:-1], ws[-49:-25]
    assert np.max(np.abs(last / before - 1)) < 3e-5
    ref = TRACK.moving_load(v, xs[-25:-1] % D).values[0].real
    assert np.max(np.abs(last / ref - 1)) < 1.5e-4     # measured: 4e-5 (30 m/s), 8e-5 (60)


def test_harmonics_of_a_moving_harmonic_load_against_the_time_domain_rail(moving_rail):
    # a 410 Hz load passing a sleeper at 30 m/s: the deflection under it, fitted over the
    # last 8 bays with the frequencies f + n v / d (n = -6 .. 6), against W_n
    v, f = 30.0, 410.0
    t, w = moving_rail.moving_harmonic_load(v, f, 20)
    keep = t > t[-1] - 8 * D / v
    n = np.arange(-6, 7)
    om = 2 * np.pi * (f + n * v / D)
    basis = np.hstack([np.cos(np.outer(t[keep], om)), -np.sin(np.outer(t[keep], om))])
    c = np.linalg.lstsq(basis, w[keep], rcond=None)[0]
    fe = c[:13] + 1j * c[13:]
    ref = TRACK.moving_receptance(2 * np.pi * np.array([f]), v, 0.0, tuple(n)).values[0]
    side = np.abs(fe - ref)[n != 0] / abs(ref[6])
    assert np.max(side) < 2e-4                 # measured: 4e-6 .. 6e-5 of W_0
    # W_0 itself to the time-domain model's accuracy near the pad resonance (its time step:
    # 4.2e-3 at 32 steps an element, 2.8e-3 at 64)
    assert abs(fe[6] / ref[6] - 1) < 6e-3


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "fourtrack.cli", *args], capture_output=True,
                          text=True, cwd=ROOT)


def test_receptance_command_gives_the_harmonics():
    r = run_cli("receptance", "rail_on_sleepers", "--parameters", "rail_on_sleepers_uic60",
                "--speeds", "0,30", "--frequency-range", "100", "2000", "4", "--log",
                "--position", "0.3", "--format", "json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    side = np.array(out["sideband_receptance_real"]) + 1j * np.array(
        out["sideband_receptance_imag"])
    assert side.shape == (2, 4, 5) and out["harmonics"] == [-2, -1, 0, 1, 2]
    rec = np.array(out["receptance_real"]) + 1j * np.array(out["receptance_imag"])
    np.testing.assert_array_equal(rec, side[:, :, 2])
    f = np.array(out["frequency_hz"])
    np.testing.assert_allclose(rec[0], TRACK.receptance(2 * np.pi * f, 0.3), rtol=1e-12)
    assert np.all(side[0, :, [0, 1, 3, 4]] == 0)   # at rest no harmonics
    assert np.all(np.abs(side[1, :, 1]) > 0)


def test_moving_load_command_and_refusals():
    r = run_cli("moving-load", "rail_on_sleepers", "--parameters", "rail_on_sleepers_uic60",
                "--speeds", "40", "--positions", "4", "--format", "json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    np.testing.assert_allclose(out["position_in_bay_m"], [0.0, 0.15, 0.3, 0.45], rtol=1e-15)
    assert np.shape(out["deflection_m_per_n"]) == (1, 4)
    assert np.shape(out["profile_m_per_n"]) == (1, 2, len(out["xi_m"]))
    # the profile at xi = 0 over a sleeper is the deflection under the load at position 0
    j = out["xi_m"].index(0.0)
    assert out["profile_m_per_n"][0][0][j] == pytest.approx(out["deflection_m_per_n"][0][0],
                                                            rel=1e-4)
    bad = run_cli("critical-speed", "rail_on_sleepers", "--parameters",
                  "rail_on_sleepers_uic60")
    assert bad.returncode == 2 and "discretely supported" in bad.stderr
    bad = run_cli("receptance", "slab_track", "--parameters", "slab_track_paper",
                  "--frequencies", "100", "--position", "0.3")
    assert bad.returncode == 2 and "--position" in bad.stderr


def test_moving_load_on_a_continuous_track_is_the_beam_on_elastic_foundation():
    r = run_cli("moving-load", "rail_euler", "--parameters", "rail_euler_paper",
                "--speeds", "0.5", "--format", "json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    p = Track.from_catalog("rail_euler", "rail_euler_paper").params
    lam = (p["k_support"] / (4 * p["EI_rail"])) ** 0.25
    # the static deflection under a point load: lambda / (2 k)
    assert out["deflection_m_per_n"][0][0] == pytest.approx(lam / (2 * p["k_support"]),
                                                            rel=1e-5)


def test_undamped_floquet_wave_at_the_pinned_pinned_frequency(tmp_path):
    # where the free rail's wavenumber is pi / d (a half wave per bay, nodes at the
    # sleepers), the supports do no work: an undamped Floquet wave with r = -1 exists there
    # whatever the support.  The free Timoshenko rail's dispersion relation, written out:
    # EI k^4 - rhoA w^2 (1 + EI k^2 / GA) - rhoI w^2 k^2 + rhoI rhoA w^4 / GA = 0
    p = TRACK.params
    EI, GA, rA, rI = p["EI_rail"], p["GA_rail"], p["rhoA_rail"], p["rhoI_rail"]
    k = np.pi / D
    w2 = np.roots([rI * rA / GA, -(rA * (1 + EI * k**2 / GA) + rI * k**2), EI * k**4])
    w = np.sqrt(np.min(w2))
    g = TRACK.undamped().propagation_constants(np.array([w]))[:, 0]
    j = np.argmin(np.abs(g.real))
    # a band edge: r = -1 is a double root, resolved to sqrt(machine epsilon)
    assert abs(g[j].real) < 1e-6 and abs(abs(g[j].imag) - np.pi / D) < 1e-6
    r = run_cli("dispersion", "rail_on_sleepers", "--parameters", "rail_on_sleepers_uic60",
                "--frequency-range", "100", "3000", "5", "--undamped", "--format", "json",
                "--out", str(tmp_path / "disp"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "disp" / "dispersion.png").is_file()
    out = json.loads(r.stdout)
    assert np.shape(out["floquet_decay_db_per_m"]) == (2, 5)
    # undamped: every frequency has a wave in a pass band or a pair decaying alike
    assert np.all(np.min(out["floquet_decay_db_per_m"], axis=0) >= 0)
    with pytest.raises(ValueError, match="every damper of the support is 0"):
        TRACK.undamped().receptance(2 * np.pi * 100.0)


def test_the_moving_harmonics_are_refused_over_the_memory_budget(monkeypatch):
    from fourtrack.runtime.resources import ResourceError

    monkeypatch.setenv("FOURTRACK_MEMORY_GB", "0.01")
    with pytest.raises(ResourceError, match="wavenumber quadrature needs about .* GiB"):
        TRACK.moving_receptance(2 * np.pi * np.linspace(10.0, 100.0, 5), 30.0,
                                method="quadrature")
    with pytest.raises(ResourceError, match="moving Floquet poles needs about .* GiB"):
        TRACK.moving_receptance(2 * np.pi * np.linspace(10.0, 100.0, 5), 30.0)


def test_phi_series_and_closed_form_against_mpmath():
    """The lattice sums' ``phi(u, t) = exp(-u t) / (1 - exp(-u)) - 1/u``: its Bernoulli series
    (``|u| < 1``, exact Bernoulli numbers) and its closed form against 40-digit mpmath."""
    import mpmath as mp

    from fourtrack.runtime.sleepers.green import phi

    mp.mp.dps = 40
    u = np.array([1e-9, 1e-3 + 2e-3j, 0.3 - 0.4j, 0.99j, -0.7, 1.01, 2.0 + 5.0j, 30.0 - 1.0j])
    for t in (0.0, 0.25, 0.5, 1.0):
        ref = np.array([complex(mp.exp(-mp.mpc(z) * t) / (1 - mp.exp(-mp.mpc(z))) - 1 / mp.mpc(z))
                        for z in u])
        np.testing.assert_allclose(phi(u, t), ref, rtol=2e-14, atol=1e-15)
