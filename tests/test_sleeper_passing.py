"""A train rolling over the sleepers: each number against an independent source.

- the Floquet harmonics between two riding points (any offset) at ``v -> 0`` against the
  bay's Fourier coefficients of the exact transfer receptance at rest, and their Filon
  quadrature against brute-force Gauss–Legendre panels;
- the steady contact forces of a bogie on its contact springs against a time-domain
  finite-element rail with the sleepers as masses, the bogie written out by hand;
- the truncation estimate against a run with twice the harmonics; refusals; the command's
  JSON contract.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from fe_rail import BogieOnFiniteRail

from fourtrack.runtime import checks
from fourtrack.runtime.excitation.irregularity import Harmonic
from fourtrack.runtime.sleepers.moving import _transfer_integrands, harmonic_transfer
from fourtrack.runtime.sleepers.passage import sleeper_passing
from fourtrack.runtime.sleepers.track import SleeperTrack
from fourtrack.runtime.vehicle.train import Train, Vehicle

TRACK = SleeperTrack.from_catalog("rail_on_sleepers", "rail_on_sleepers_uic60")
D = TRACK.spacing
BOGIE = Vehicle.from_catalog("bogie_5dof_hertz", "bogie_5dof_hertz_paper")


def _bay_coefficients(Omega, x0, xi, orders, samples=64):
    """``W_n`` of a slowly moving load as the bay's Fourier coefficients of the receptance at
    rest from ``x0 + s`` to ``x0 + s + xi`` (``s`` across one bay)."""
    s = np.arange(samples) / samples * D
    G = np.array([TRACK.transfer(Omega, (x0 + si) % D, [(x0 + si) % D + xi])[:, 0] for si in s])
    c = np.fft.fft(G, axis=0) / samples
    return np.stack([c[n % samples] for n in orders], axis=-1)       # (n_Omega, orders)


def test_harmonics_between_riding_points_tend_to_the_bay_coefficients_at_rest():
    Omega = 2 * np.pi * np.array([300.0, 1000.0])
    x0, orders, xis = 0.13, (-3, -2, -1, 1, 2, 3), (0.0, 2.5, -1.7, 17.5)
    point = np.abs(TRACK.receptance(Omega, x0))
    errors = {}
    for v in (0.02, 0.01):
        out = harmonic_transfer(TRACK.module, TRACK.params, Omega, v, xis, orders)
        assert out.converged.all()
        for j, xi in enumerate(xis):
            ref = _bay_coefficients(Omega, x0, xi, (0, *orders))
            # W_0 = M, W_n = exp(i 2 pi n (x0 + xi) / d) S_n
            got = np.concatenate([out.values[:, j, :1], np.exp(
                2j * np.pi * np.array(orders) * (x0 + xi) / D) * out.values[:, j, 1:]], axis=1)
            errors[v, xi] = np.max(np.abs(got - ref), axis=1) / point
    for xi in xis:
        # measured at v = 0.02 m/s: up to 2.6e-4 (a first-order Doppler term: halves with v),
        # and a floor near 1e-5 from the 64 samples of the bay
        assert np.all(errors[0.02, xi] < 4e-4)
        assert np.all(errors[0.01, xi] < 0.6 * errors[0.02, xi] + 2e-5)


def test_filon_panels_against_brute_force_gauss_legendre():
    v, Omega, orders, xis = 30.0, np.array([2 * np.pi * 700.0]), (-4, -1, 2, 5), (2.5, -20.0)
    out = harmonic_transfer(TRACK.module, TRACK.params, Omega, v, (0.0, *xis), orders)
    # the same integrands on 400,000 fixed panels of 12 nodes over |k| <= K (the Filon
    # panels' own cut), no adaptivity, no oscillating weights
    K, panels = 400 * 2 * np.pi / D * 4, 400_000
    x, w = np.polynomial.legendre.leggauss(12)
    edges = np.linspace(-K, K, panels + 1)
    ref = np.zeros((len(xis), 1 + len(orders)), dtype=complex)
    for lo in range(0, panels, 20_000):
        a, b = edges[lo:lo + 20_000], edges[lo + 1:lo + 20_001]
        k = ((a + b) / 2)[:, None] + ((b - a) / 2)[:, None] * x
        f = _transfer_integrands(TRACK.module, TRACK.params, Omega, v, k.reshape(1, -1),
                                 orders)[0]
        f[:, 1:] *= -1
        wk = (((b - a) / 2)[:, None] * w).reshape(-1)
        for j, xi in enumerate(xis):
            ref[j] += (f * (wk * np.exp(1j * k.reshape(-1) * xi))[:, None]).sum(axis=0)
    scale = np.abs(out.values[0, 0]).max()
    assert np.max(np.abs(out.values[0, 1:] - ref)) / scale < 2e-6
    # with more than eight offsets the panels' error is bounded through the Legendre
    # coefficients instead of computed at every offset: the same values within the stated
    # error, and a bound that holds
    many = harmonic_transfer(TRACK.module, TRACK.params, Omega, v,
                             (0.0, *xis, *np.linspace(-60.0, 60.0, 9)), orders)
    true = np.max(np.abs(many.values[0, 1:3] - ref))
    assert true / scale < 2e-6
    assert true <= many.error[0] and many.converged.all()


def test_the_filon_error_bound_holds_at_every_offset():
    # the panels' |K15 - G7| at every offset against its bound from the Legendre
    # coefficients, on the transfer integrands of real panels (measured median ratios 1.08,
    # 1.23 and 2.0 at the three widths, at most 5.5)
    from fourtrack.runtime.sleepers import quadrature as Q

    xis = np.linspace(-150.0, 150.0, 61)
    for width in (0.05, 0.5, 5.0):
        k = np.linspace(-300.0, 300.0, 40)[:, None] + width * Q.X15[None, :]
        f = _transfer_integrands(TRACK.module, TRACK.params, np.array([2 * np.pi * 700.0]),
                                 30.0, k.reshape(1, -1), (-2, 1))[0]
        fs = np.moveaxis(f.reshape(40, 15, -1), 1, 0).reshape(15, -1)
        diff = Q.filon_weights(width * xis, Q._C7) @ Q._S7 - Q.filon_weights(width * xis, Q._C15)
        exact = np.abs(diff @ fs).max(axis=0)
        bound = np.max(np.abs(diff @ Q._P15[:, Q._HIGH]), axis=0) @ np.abs(Q._C15[Q._HIGH] @ fs)
        assert np.all(bound >= exact * (1 - 1e-9))
        assert np.median(bound / exact) < 3.0


def test_point_harmonics_with_their_tail_in_closed_form_against_the_whole_line():
    # M(0) and S_n(0) on Filon panels over |k| <= K, M's tail c / K added in closed form,
    # against the Floquet harmonics W_n of moving_response: Gauss-Kronrod over the whole real
    # line (k = k_s tan theta), a second quadrature; each within its own stated error
    v, orders = 30.0, (-2, -1, 1, 2)
    Omega = 2 * np.pi * np.array([0.0, 150.0, 700.0, 1050.0, 3000.0])
    for epsrel in (1e-4, 1e-7):
        out = harmonic_transfer(TRACK.module, TRACK.params, Omega, v, (0.0,), orders,
                                epsrel=epsrel)
        ref = TRACK.moving_receptance(Omega, v, 0.0, sidebands=(0, *orders), epsrel=1e-10)
        # W_n = exp(i 2 pi n x0 / d) S_n (x0 = 0 here)
        diff = np.abs(out.values[:, 0] - ref.values).max(axis=1)
        assert np.all(diff <= out.error + ref.error)
        assert np.all(out.error <= epsrel * np.abs(ref.values[:, 0]))
        assert out.converged.all()


def test_negative_frequencies_are_the_conjugates():
    Omega = 2 * np.pi * np.array([-700.0, 700.0])
    orders = (-2, -1, 1, 2)
    out = harmonic_transfer(TRACK.module, TRACK.params, Omega, 30.0, (0.0, 2.5, -2.5), orders)
    neg, pos = out.values
    np.testing.assert_allclose(neg[:, 0], np.conj(pos[:, 0]), rtol=0, atol=1e-15)
    np.testing.assert_allclose(neg[:, 1:], np.conj(pos[:, :0:-1]), rtol=0, atol=1e-15)


def _fit(t, N, frequencies):
    """Least squares over the last bays: a quadratic trend (the slow start transient) and a
    cosine and sine at each of ``frequencies`` (Hz): the complex amplitudes ``c`` of
    ``Re(c exp(i 2 pi f t))`` and the mean."""
    w = 2 * np.pi * np.asarray(frequencies)
    tc = (t - t.mean()) / np.ptp(t)
    X = np.column_stack([np.ones_like(t), tc, tc**2, np.cos(np.outer(t, w)),
                         np.sin(np.outer(t, w))])
    coef = np.linalg.lstsq(X, N, rcond=None)[0]
    n = w.size
    return coef[3:3 + n] - 1j * coef[3 + n:], coef[0]


def test_bogie_on_sleepers_against_a_time_domain_finite_element_rail():
    # a corrugation (0.13 m, 10 um) on the rail as well: the steady response holds the
    # sleeper-passing harmonics m v / d and the corrugation's v / 0.13 m + m v / d
    v, per_bay, sub, bays = 80.0, 24, 8, 20
    irr = Harmonic(wavelength=0.13, amplitude=1e-5, phase=0.4)
    fe = BogieOnFiniteRail(dict(TRACK.params), n_bays=60, per_bay=per_bay)
    t, N = fe.passage(dict(BOGIE.params), v, -bays / 2 * D, bays, sub=sub,
                      irregularity=irr.profile)
    last = slice(-8 * per_bay * sub, None)                     # the last eight bays
    r = sleeper_passing(TRACK, Train([BOGIE]), v, irregularity=irr)
    Q, fd = r.orders.max(), v / D
    # to 1.6 kHz; the elements' crossing frequency v / h = 3.2 kHz excites the FE model's
    # own harmonic 24, left out of both
    ms, mr = np.arange(1, 13), np.arange(-6, 7)
    c, mean = _fit(t[last], N[last], np.concatenate([ms * fd, r.irregularity_frequency + mr * fd]))
    sleeper, corrugation = c[:ms.size], c[ms.size:]
    ref = 2 * r.force[Q + 1:Q + 13]                            # Re(c e^{i w t}): c = 2 N_m
    ref_r = r.irregularity_force[Q - 6:Q + 7]
    # measured: 0.68 % and 0.78 % for the first ten sleeper harmonics (0.4 and 0.5 % with
    # 48 elements a bay: the FE model converges to the Floquet solution); the corrugation's
    # m = -3 .. 3: 1.1 % and 1.5 %
    rel = np.abs(sleeper[:10] - ref[:10]).sum(axis=0) / np.abs(ref[:10]).sum(axis=0)
    assert np.all(rel < 1.5e-2)
    rel_r = np.abs(corrugation[3:10] - ref_r[3:10]).sum(axis=0) / np.abs(ref_r[3:10]).sum(axis=0)
    assert np.all(rel_r < 3e-2)
    # the sleeper-passing harmonic is of kN, the corrugation's own frequency of several kN
    assert np.all(np.abs(ref[0]) > 2e3) and np.all(np.abs(ref_r[6]) > 2e3)
    np.testing.assert_allclose(mean, r.static_load, rtol=5e-4)


def test_truncation_estimate_is_honest():
    train = Train([BOGIE])
    coarse = sleeper_passing(TRACK, train, 80.0, f_max=1300.0)          # Q = 10
    fine = sleeper_passing(TRACK, train, 80.0, f_max=2600.0)            # Q = 20
    _, Nc, _ = coarse.history(256)
    _, Nf, _ = fine.history(256)
    true = np.max(np.abs(Nc - Nf))
    # the estimate (Q against 2Q/3) is of the size of the true error, not far below it
    assert 0.3 * true < coarse.truncation < 4 * true
    assert fine.truncation < coarse.truncation


def test_refusals_name_the_value():
    train = Train([BOGIE])
    with pytest.raises(checks.InputValueError, match="v = 0"):
        sleeper_passing(TRACK, train, 0.0)
    with pytest.raises(checks.InputValueError, match="sleeper-passing frequency"):
        sleeper_passing(TRACK, train, 80.0, f_max=100.0)
    with pytest.raises(checks.InputValueError, match="harmonics"):
        sleeper_passing(TRACK, train, 1.0)
    with pytest.raises(checks.InputValueError, match="damper"):
        sleeper_passing(TRACK.undamped(), train, 80.0)
    from fourtrack.runtime.excitation.irregularity import CosineDip

    with pytest.raises(checks.InputValueError, match="only a harmonic irregularity"):
        sleeper_passing(TRACK, train, 80.0, irregularity=CosineDip(start=0.0, length=2.0,
                                                                    depth=1e-3))


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "fourtrack.cli", *args], capture_output=True,
                          text=True, timeout=600)


def test_command_contract(tmp_path):
    base = ("sleeper-passing", "rail_on_sleepers", "--parameters", "rail_on_sleepers_uic60")
    r = run_cli(*base, "--vehicle", "bogie_5dof_hertz", "--vehicle-parameters",
                "bogie_5dof_hertz_paper", "--speeds", "60,80", "--f-max", "700",
                "--format", "json", "--out", str(tmp_path / "out"))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["speed_m_s"] == [60.0, 80.0]
    for s, v in enumerate(out["speed_m_s"]):
        Q = int(np.ceil(700 * D / v))
        np.testing.assert_allclose(out["frequency_hz"][s], np.arange(1, Q + 1) * v / D)
        assert np.shape(out["force_harmonic_real_n"][s]) == (2, Q)
        assert np.shape(out["contact_force_n"][s]) == (2, len(out["time_s"][s]))
        # the mean of the history is the static load (the harmonics' mean is zero)
        np.testing.assert_allclose(np.mean(out["contact_force_n"][s], axis=1),
                                   out["static_load_n"], rtol=1e-12)
    assert out["wheel_position_m"] == [0.0, 2.5]
    assert (tmp_path / "out" / "sleeper_passing.png").is_file()
    r = run_cli(*base, "--vehicle", "bogie_5dof_hertz", "--vehicle-parameters",
                "bogie_5dof_hertz_paper", "--speeds", "80", "--f-max", "700",
                "--wavelength", "0.13", "--amplitude", "1e-5", "--format", "json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    Q = int(np.ceil(700 * D / 80))
    assert out["irregularity_frequency_hz"] == [pytest.approx(80 / 0.13)]
    assert out["irregularity_order"] == [list(range(-Q, Q + 1))]
    assert np.shape(out["irregularity_force_real_n"]) == (1, 2, 2 * Q + 1)
    assert np.shape(out["contact_force_n"]) == (1, 2, 4 * 128)          # four bays
    bad = run_cli(*base, "--vehicle", "bogie_5dof_hertz", "--vehicle-parameters",
                  "bogie_5dof_hertz_paper", "--speeds", "80", "--wavelength", "0.13")
    assert bad.returncode == 2 and "both --wavelength and --amplitude" in bad.stderr
    bad = run_cli(*base, "--vehicle", "bogie_5dof_hertz", "--train", "ice3_8car",
                  "--speeds", "80")
    assert bad.returncode == 2 and "not both" in bad.stderr
    bad = run_cli(*base, "--vehicle", "bogie_5dof_hertz", "--vehicle-parameters",
                  "bogie_5dof_hertz_paper", "--speeds", "0")
    assert bad.returncode == 2 and "> 0 m/s" in bad.stderr
    bad = run_cli("sleeper-passing", "slab_track", "--parameters", "slab_track_paper",
                  "--vehicle", "bogie_5dof_hertz", "--vehicle-parameters",
                  "bogie_5dof_hertz_paper", "--speeds", "80")
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


@pytest.mark.parametrize("wheels, entries", [(4, 4), (32, 2)])
def test_the_figure_names_every_wheel_of_a_bogie_and_only_the_leading_one_of_a_train(
        tmp_path, monkeypatch, wheels, entries):
    # 32 legend entries squeezed the force axes to a sliver: a train shows wheel 1 and the
    # rest in grey under one entry
    from fourtrack import plots

    kept = []
    monkeypatch.setattr(plots, "save", lambda fig, path, tight=False: kept.append(fig) or path)
    t = np.linspace(0.0, 0.6 / 80.0, 16)
    f = [[133.3, 266.7]]
    result = {"sleeper_spacing_m": 0.6, "time_s": [t.tolist()], "speed_m_s": [80.0],
              "contact_force_n": [[(7e4 + 1e3 * np.sin(2e3 * t + i)).tolist()
                                   for i in range(wheels)]],
              "frequency_hz": f, "force_harmonic_real_n": [[[3e3, 1e3]]],
              "force_harmonic_imag_n": [[[0.0, 0.0]]], "track_model": "rail_on_sleepers"}
    plots.sleeper_passing_figure(result, tmp_path / "f.png")
    ax = kept[0].axes[0]
    assert len(ax.lines) == wheels
    assert len(ax.get_legend().get_texts()) == entries
