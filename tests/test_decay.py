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


def test_limits_from_a_users_file_fill_limit_and_passes(tmp_path):
    """``--limits FILE``: each band's limit is the file's row of the same band (matched by
    band number: 1000 * 10^(n/10)), ``passes`` is ``rate >= limit`` (here limits half and
    twice the computed rates, alternately), ``null`` where the rate is not valid or the
    file gives no limit; the source is carried into the JSON."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    track = Track.from_catalog("slab_track", "slab_track_paper")
    d = decay_rate(track)
    valid = np.isfinite(d.decay_rate_db_per_m)
    bands = d.band_centre_hz[valid][:6]
    factor = np.where(np.arange(bands.size) % 2 == 0, 0.5, 2.0)
    limits = d.decay_rate_db_per_m[valid][:6] * factor
    invalid = float(d.band_centre_hz[~valid][0])
    rows = [f"{f:g},{float(lim)!r}" for f, lim in zip(bands, limits, strict=True)]
    rows.append(f"{invalid:g},0.1")
    path = tmp_path / "limits.csv"
    path.write_text("# my own limits\n# source: a test's numbers, not ISO 3095\n"
                    "band_centre_hz,limit_db_per_m\n" + "\n".join(rows) + "\n")
    out = subprocess.run([sys.executable, "-m", "fourtrack.cli", "decay", "slab_track",
                          "--parameters", "slab_track_paper", "--limits", str(path),
                          "--format", "json"], capture_output=True, text=True, timeout=300,
                         cwd=Path(__file__).resolve().parents[1])
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc["limits_source"] == "a test's numbers, not ISO 3095"
    got = dict(zip(doc["band_centre_hz"], zip(doc["iso3095_limit_db_per_m"], doc["passes"],
                                               strict=True), strict=True))
    for f, lim, fac in zip(bands, limits, factor, strict=True):
        assert got[f][0] == pytest.approx(lim, rel=1e-12)
        assert got[f][1] is bool(fac < 1)
    assert got[invalid] == (0.1, None)           # a limit, but no valid rate to compare
    others = set(doc["band_centre_hz"]) - set(bands) - {invalid}
    assert all(got[f] == (None, None) for f in others)


@pytest.mark.parametrize("text, words", [
    ("band_centre_hz,limit_db_per_m\n100,2\n", "no '# source: ...' line"),
    ("# source:\nband_centre_hz,limit_db_per_m\n100,2\n", "no '# source: ...' line"),
    ("# source: x\nband,limit\n100,2\n", "expected band_centre_hz,limit_db_per_m"),
    ("# source: x\nband_centre_hz,limit_db_per_m\n100,-2\n", "limits must be > 0 dB/m"),
    ("# source: x\nband_centre_hz,limit_db_per_m\n100,2\n101,2\n", "the same one-third-octave"),
    ("# source: x\nband_centre_hz,limit_db_per_m\n107,2\n", "not a one-third-octave centre"),
])
def test_a_limits_file_without_source_or_off_the_band_grid_is_refused(tmp_path, text, words):
    from fourtrack.runtime.checks import InputValueError
    from fourtrack.study.track_at_rest import read_decay_limits

    path = tmp_path / "limits.csv"
    path.write_text(text)
    with pytest.raises(InputValueError, match=words):
        read_decay_limits(path)
