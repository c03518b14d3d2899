"""The stationary random response on the sleepers: each profile harmonic's sidebands against
the harmonic-irregularity steady state (a second solve in the package, with five times the
harmonics, itself checked against the finite-element rail), the bay-averaged PSD's power
against the RMS summed over the input band (the sidebands moved and folded at 0) and
against harmonics summed by hand, and the RMS against a passage in time over a
realisation (statistical)."""

import numpy as np
import pytest

from fourtrack.runtime import checks
from fourtrack.runtime.excitation.irregularity import Harmonic
from fourtrack.runtime.excitation.spectra import TableSpectrum
from fourtrack.runtime.sleepers.passage import sleeper_passing
from fourtrack.runtime.sleepers.stationary import (
    irregularity_harmonics,
    sleeper_stationary_response,
)
from fourtrack.runtime.sleepers.track import SleeperTrack
from fourtrack.runtime.vehicle.train import Train, Vehicle

TRACK = SleeperTrack.from_catalog("rail_on_sleepers", "rail_on_sleepers_uic60")
BOGIE = Train([Vehicle.from_catalog("bogie_5dof_hertz", "bogie_5dof_hertz_paper")])
#: short-wave roughness (wavelengths 5 cm .. 1 m): at 80 m/s 80 Hz .. 1.6 kHz, where the
#: sleepers' sidebands carry power
ROUGH = TableSpectrum.from_wavelengths([1.0, 0.2, 0.05], [1e-9, 3e-11, 1e-12], name="rough")


def test_each_profile_harmonic_against_the_harmonic_irregularity_steady_state():
    v, f = 80.0, np.array([37.0, 210.0, 950.0])
    out = irregularity_harmonics(TRACK, BOGIE, v, f)
    for i, fi in enumerate(f):
        ref = sleeper_passing(TRACK, BOGIE, v, irregularity=Harmonic(wavelength=v / fi,
                                                                      amplitude=1.0))
        Q = (ref.orders.size - 1) // 2                       # 19 harmonics a side
        keep = slice(Q - 4, Q + 5)
        scale = np.abs(ref.irregularity_force[keep]).max()
        # measured 5e-5, 2.1e-4, 9e-5 (the 4 sidebands against 19, and the tolerances)
        assert np.abs(out.force[i] - ref.irregularity_force[keep]).max() / scale < 1e-3
        rail = ref.irregularity_rail[keep]
        assert np.abs(out.rail[i] - rail).max() / np.abs(rail).max() < 1e-3
        # the contact points ride on the rail and the profile: e = exp(-i kappa l_i) at q = 0
        e = np.exp(-2j * np.pi * fi / v * BOGIE.wheel_positions)
        np.testing.assert_allclose(out.wheel[i, 4] - out.rail[i, 4], e, rtol=0, atol=1e-12)


#: wavelengths 0.2 .. 1 m at 80 m/s: input 80 .. 400 Hz, sleeper passing at 133.3 Hz
V, BAND = 80.0, (2 * np.pi / 1.0, 2 * np.pi / 0.2)
AXIS = np.concatenate([np.geomspace(1e-3, 1.0, 400),
                       np.linspace(1.0, 400 + 4 * V / TRACK.spacing, 100_000)[1:]])


@pytest.fixture(scope="module")
def response():
    return sleeper_stationary_response(TRACK, BOGIE, V, ROUGH, band=BAND, psd_frequency=AXIS)


def test_the_bay_averaged_psd_against_the_harmonics_summed_by_hand(response):
    v, axis, r = V, AXIS, response
    fd = v / TRACK.spacing
    # the power on the axis (the sidebands moved by q v / d, those below 0 folded) against
    # the input band's sum, within the stated error (measured 1e-4 and 1e-3 of the RMS)
    for name in ("contact_force", "rail", "wheel"):
        on_axis = np.sqrt(np.trapezoid(getattr(r, f"psd_{name}"), axis, axis=0))
        assert np.all(np.abs(on_axis - r.rms[name]) <= r.rms_error[name] + 1e-4 * r.rms[name])
    # 30 Hz lies below the band: all of its power is sidebands, from 163 Hz (q = -1), 297 Hz
    # (q = -2), and folded from 103, 237 and 370 Hz (q = -1, -2, -3: f' + q v / d = -30 Hz);
    # summed here from the harmonics computed at exactly those input frequencies
    f, g, q = 30.0, [], []
    for qq in range(-4, 5):
        for source in (f - qq * fd, -f - qq * fd):
            if 80.0 <= source <= 400.0:
                g.append(source)
                q.append(qq)
    H = irregularity_harmonics(TRACK, BOGIE, v, np.array(g))
    S_in = ROUGH.psd(2 * np.pi * np.array(g) / v) * 2 * np.pi / v
    by_hand = sum(np.abs(H.force[k, qq + 4]) ** 2 * S_in[k] for k, qq in enumerate(q))
    assert len(g) == 5
    at = np.argmin(np.abs(axis - f))
    # pointwise the PSD carries the interpolation between the input points (refined for the
    # RMS): measured 1.1 % and 0.9 % here, 0.08 % and 0.2 % at rtol = 1e-3
    np.testing.assert_allclose(r.psd_contact_force[at], by_hand, rtol=2e-2)
    assert r.approximations["sidebands"] == 4 and r.approximations["truncation"] < 1e-3


def test_the_rms_against_a_passage_in_time_over_a_realisation(response):
    # a second method: the time-domain passage (periodically modulated impulse responses,
    # linear springs) over a 48 m realisation of the same band, less the smooth rail's
    # sleeper-passing forces (superposition), its mean square over 0.43 s after the entry
    # transient.  A statistical check: about 0.43 s x 320 Hz of record, so about 5 % on the
    # RMS (measured with seeds 1, 2, 3: 1.015 / 0.975, 1.041 / 1.032, 1.019 / 1.011)
    from fourtrack.runtime.contact.sleepers import sleeper_track_passage
    from fourtrack.runtime.excitation.spectra import realisation

    steady = sleeper_passing(TRACK, BOGIE, V)
    profile = realisation(ROUGH, 48.0, 0.01, 1, band=BAND, x0=0.0)
    p = sleeper_track_passage(TRACK, BOGIE, V, profile, t_start=0.0, t_end=0.6)
    smooth = steady.static_load + (np.exp(2j * np.pi * np.outer(p.time, steady.frequency))
                                   @ steady.force).real
    late = (p.time >= 0.15) & (p.time <= 0.58)
    rms = np.sqrt(np.mean((p.total_contact_force - smooth)[late] ** 2, axis=0))
    np.testing.assert_allclose(rms, response.rms["contact_force"], rtol=0.12)


def test_the_scenario_gives_the_function_s_psds():
    # plumbing: a [spectrum] scenario on the sleepers is the function's response per speed
    from pathlib import Path

    import fourtrack
    from fourtrack.runtime.excitation.spectra import builtin

    path = Path(__file__).parent.parent / "examples" / "random_profile_sleepers.toml"
    ds = fourtrack.run_scenario(path)
    sc = fourtrack.load_scenario(path)
    for s, v in enumerate(sc.speeds):
        r = sleeper_stationary_response(sc.track, sc.train, v, builtin("german_high"),
                                        sc.spectrum_band)
        np.testing.assert_allclose(ds.rms_contact_force.values[s], r.rms["contact_force"],
                                   rtol=1e-12)
    assert "averaged over a bay" in ds.attrs["stationary_accuracy"]
    assert ds.attrs["stationary_sidebands"] == 4
    assert 0 < ds.attrs["stationary_sideband_truncation"] < 1e-4


def test_bad_input_is_refused_by_name():
    with pytest.raises(checks.InputValueError, match="frequency must be"):
        irregularity_harmonics(TRACK, BOGIE, 80.0, [0.0, 10.0])
    with pytest.raises(checks.InputValueError, match="v = -1.0 m/s"):
        irregularity_harmonics(TRACK, BOGIE, -1.0, [10.0])
    with pytest.raises(checks.InputValueError, match="harmonics = 30"):
        irregularity_harmonics(TRACK, BOGIE, 80.0, [10.0], harmonics=30)
    # the continuous track's function names the sleepers' own
    from fourtrack.runtime.passage.stationary import stationary_response

    with pytest.raises(checks.InputValueError, match="use sleeper_stationary_response"):
        stationary_response(TRACK, BOGIE, 80.0, ROUGH)
