"""Fitting a track to a measured receptance: synthetic measurements of the paper's slab
track, with and without noise, from a start a factor 2 away; bad measurement files."""

from __future__ import annotations

import numpy as np
import pytest

from fourtrack.runtime.inverse.fitting import MeasurementError, fit_receptance, read_receptance_csv
from fourtrack.runtime.track.track import Track

FREE = ["k_pad", "c_pad", "k_subgrade", "c_subgrade"]
F = np.geomspace(5.0, 2000.0, 200)


def start_track():
    p = Track.from_catalog("slab_track", "slab_track_paper").params
    return Track.from_catalog("slab_track", "slab_track_paper", {
        "k_pad": 2 * p["k_pad"], "c_pad": p["c_pad"] / 2, "k_subgrade": 2 * p["k_subgrade"],
        "c_subgrade": p["c_subgrade"] / 2})


def test_fit_recovers_the_parameters_exactly_without_noise():
    truth = Track.from_catalog("slab_track", "slab_track_paper")
    fit = fit_receptance(start_track(), F, truth.receptance(2 * np.pi * F, 0.0), FREE)
    assert fit.converged and fit.n_jacobians > 0
    for n in FREE:
        assert fit.parameters[n] == pytest.approx(truth.params[n], rel=1e-6), n
    # the same fit with finite-difference Jacobians lands on the same optimum
    fd = fit_receptance(start_track(), F, truth.receptance(2 * np.pi * F, 0.0), FREE,
                        jacobian="2-point")
    for n in FREE:
        assert fd.parameters[n] == pytest.approx(truth.params[n], rel=1e-6), n


def test_fit_with_noise_is_within_five_percent_and_its_errors_are_consistent():
    truth = Track.from_catalog("slab_track", "slab_track_paper")
    rng = np.random.default_rng(7)
    exact = truth.receptance(2 * np.pi * F, 0.0)
    noisy = (exact * 10 ** (rng.normal(0, 0.5, F.size) / 20)
             * np.exp(1j * np.deg2rad(rng.normal(0, 3.0, F.size))))
    fit = fit_receptance(start_track(), F, noisy, FREE)
    for n in FREE:
        err = fit.parameters[n] / truth.params[n] - 1
        assert abs(err) < 0.05, (n, err)
        # the linearised standard error covers the actual error (4 sigma)
        assert abs(fit.parameters[n] - truth.params[n]) < 4 * fit.standard_errors[n], n


@pytest.mark.parametrize("text, message", [
    ("f,re,im\n1,2,3\n", "header"),
    ("frequency_hz,receptance_real,receptance_imag\n10,1e-9,0\n5,1e-9,0\n", "increasing"),
    ("frequency_hz,receptance_real,receptance_imag\n10,nan,0\n20,1e-9,0\n", "not finite"),
    ("frequency_hz,magnitude_m_per_N,phase_deg\n10,-1e-9,0\n20,1e-9,0\n", "> 0"),
    ("frequency_hz,receptance_real,receptance_imag\n10,1e-9\n20,1e-9,0\n", "columns"),
])
def test_bad_measurement_files_are_refused(tmp_path, text, message):
    path = tmp_path / "m.csv"
    path.write_text(text)
    with pytest.raises(MeasurementError, match=message):
        read_receptance_csv(path)


def test_measurement_file_forms_agree(tmp_path):
    value = np.array([1e-9 + 2e-9j, -3e-10 + 1e-10j])
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    rows = list(zip((10, 20), value, strict=True))
    a.write_text("frequency_hz,receptance_real,receptance_imag\n"
                 + "".join(f"{f},{float(v.real)!r},{float(v.imag)!r}\n" for f, v in rows))
    b.write_text("frequency_hz,magnitude_m_per_N,phase_deg\n"
                 + "".join(f"{f},{float(abs(v))!r},{float(np.degrees(np.angle(v)))!r}\n"
                           for f, v in rows))
    np.testing.assert_allclose(read_receptance_csv(a)[1], read_receptance_csv(b)[1], rtol=1e-14)


def test_fit_to_decay_rates_recovers_the_pad(tmp_path):
    """Decay rates of the paper's slab track (EN 15461's sum, its own model) written to a
    file: fitting k_pad and c_pad from a factor 2 away recovers them (1e-6); the exact
    Jacobian of the sum agrees with central differences (1e-6 of its largest value)."""
    from fourtrack.runtime.inverse.fitting import fit_decay, read_decay_csv
    from fourtrack.runtime.track.decay import BANDS_HZ, decay_sum_gradient

    truth = Track.from_catalog("slab_track", "slab_track_paper")
    p = truth.params
    rate, grad, names = decay_sum_gradient(truth, ("k_pad", "c_pad"))
    for i, n in enumerate(names):
        h = 1e-4 * p[n]

        def f(dp, n=n):
            return decay_sum_gradient(Track.from_catalog(
                "slab_track", "slab_track_paper", {n: p[n] + dp}), ())[0]

        fd = (8 * (f(h) - f(-h)) - (f(2 * h) - f(-2 * h))) / (12 * h)
        assert np.max(np.abs(grad[i] - fd)) <= 1e-6 * np.max(np.abs(fd)), n
    path = tmp_path / "decay.csv"
    path.write_text("band_centre_hz,decay_rate_db_per_m\n"
                    + "".join(f"{b!r},{float(r)!r}\n" for b, r in zip(BANDS_HZ, rate,
                                                                       strict=True)))
    bands, measured = read_decay_csv(path)
    start = Track.from_catalog("slab_track", "slab_track_paper",
                               {"k_pad": 2 * p["k_pad"], "c_pad": p["c_pad"] / 2})
    fit = fit_decay(start, bands, measured, ["k_pad", "c_pad"])
    assert fit.converged
    for n in ("k_pad", "c_pad"):
        assert fit.parameters[n] == pytest.approx(p[n], rel=1e-6), n
