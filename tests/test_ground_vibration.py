"""The ground's vibration beside the track: velocity levels and KB_F against closed forms,
the velocity against the displacement's time derivative, the scenario's [soil] keys, the
command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fourtrack.runtime.ground.levels import KB_CORNER, kb_f, third_octave_levels


def test_levels_and_kb_f_of_a_sine():
    """A steady sine of amplitude A at a band centre, whole periods: its band's level is
    ``20 log10(A / sqrt 2 / 1e-9)`` (to 1e-9 dB), every other band 60 dB lower; the bands'
    mean squares add up to the history's (Parseval); ``KB_F`` settles to ``A / sqrt 2``
    times ``|H_KB| = 1 / sqrt(1 + (5.6 / f)^2)`` (its mean square, to 0.2 %) and its maximum
    exceeds that by no more than the running mean's ripple."""
    dt, A = 1 / 2048, 1e-3
    t = np.arange(0, 4.0, dt)
    for f0 in (10 ** 1.7, 10 ** 1.0):          # 50.1 Hz and 10 Hz
        f0 = round(f0 * 4) / 4                  # whole periods in 4 s
        v = A * np.sin(2 * np.pi * f0 * t)
        centres, L = third_octave_levels(v, dt, 0.5, 500.0)
        i = int(np.argmin(np.abs(centres - f0)))
        assert L[i] == pytest.approx(20 * np.log10(A / np.sqrt(2) / 1e-9), abs=1e-9)
        assert np.all(np.delete(L, i) < L[i] - 60)
        kb = kb_f(v, dt)
        want = A / np.sqrt(2) / np.sqrt(1 + (KB_CORNER / f0) ** 2)
        # in the steady state the running mean square averages to the weighted one, and
        # ripples about it by at most 1 / (2 omega tau) (an exponential mean of a cos 2wt)
        steady = t > 2.0
        assert np.mean(kb[steady] ** 2) == pytest.approx(want ** 2, rel=2e-3)
        assert kb.max() <= want * np.sqrt(1 + 1 / (4 * np.pi * f0 * 0.125)) * 1.001
    # several whole-period sines in different bands: the bands' mean squares add up to
    # sum A_i^2 / 2
    amps, freqs = np.array([1e-4, 3e-4, 2e-5]), np.array([4.0, 31.5, 250.0])
    v = (amps[:, None] * np.sin(2 * np.pi * freqs[:, None] * t)).sum(axis=0)
    centres, L = third_octave_levels(v, dt, 1.0, 500.0)
    assert np.sum(10 ** (L / 10)) * 1e-18 == pytest.approx(np.sum(amps ** 2) / 2, rel=1e-9)


def test_ground_histories_velocity_is_the_time_derivative():
    """A wheel pair at 40 m/s on the ballasted track on profile 3: the velocity (summed from
    ``-v du/dxi`` in the wavenumber domain) equals the displacement's fourth-order difference
    at 1 ms (to 5e-4 of its peak; seen 2.7e-4), at the centre line and 8 m out;
    two wheels give the sum of the two wheels alone (superposition)."""
    from fourtrack.runtime.ground import static_loads
    from fourtrack.runtime.ground import track_on_ground as tog
    from fourtrack.runtime.ground.soil import load_soil
    from fourtrack.runtime.track.track import Track

    track = Track.from_catalog("ballasted_track_ground", "ballasted_track_ground_mezher")
    tg = tog.TrackOnGround(track, load_soil("mezher_profile_3"), 3.0)
    t = np.arange(-0.5, 0.6, 1e-3)
    pts = [[0.0, 0.0], [2.0, 8.0]]
    grid = static_loads.vibration_grid(tg, 40.0, 40.0, 80.0)
    both = static_loads.ground_histories(tg, 40.0, [1e5, 1e5], [0.0, 2.5], pts, t, grid)
    u, dt = both.displacement, t[1] - t[0]
    # Richardson's fourth-order difference from the central ones at dt and 2 dt
    d1 = (u[:, 3:-1] - u[:, 1:-3]) / (2 * dt)
    d2 = (u[:, 4:] - u[:, :-4]) / (4 * dt)
    fd = (4 * d1 - d2) / 3
    for j in range(2):
        peak = np.abs(both.velocity[j]).max()
        assert np.max(np.abs(fd[j] - both.velocity[j, 2:-2])) <= 5e-4 * peak, j
    one = static_loads.ground_histories(tg, 40.0, [1e5], [0.0], pts, t, grid)
    two = static_loads.ground_histories(tg, 40.0, [1e5], [2.5], pts, t, grid)
    np.testing.assert_allclose(both.displacement, one.displacement + two.displacement,
                               rtol=0, atol=1e-12 * np.abs(both.displacement).max())


SCENARIO = """
[track]
model = "ballasted_track_ground"
parameters = "ballasted_track_ground_mezher"
{soil}
[[vehicles]]
model = "bogie_5dof"
parameters = "bogie_5dof_paper"
[motion]
speed = 50.0
[output]
ground_points = [[0.0, 5.0]]
"""
SOIL = '[soil]\nparameters = "soft_half_space"\ncontact_width = 3.0\n'


def test_scenario_soil_keys_are_validated(tmp_path):
    from fourtrack.study.scenario import ScenarioError, load_scenario

    def load(text):
        p = tmp_path / "s.toml"
        p.write_text(text)
        return load_scenario(p)

    s = load(SCENARIO.format(soil=SOIL))
    assert s.soil.name == "soft_half_space" and s.contact_width == 3.0
    assert s.output.ground_points == ((0.0, 5.0),)
    with pytest.raises(ScenarioError, match="rests on a run-time foundation"):
        load(SCENARIO.format(soil=""))
    with pytest.raises(ScenarioError, match="contact_width"):
        load(SCENARIO.format(soil='[soil]\nparameters = "soft_half_space"\n'))
    with pytest.raises(ScenarioError, match="unknown soil"):
        load(SCENARIO.format(soil='[soil]\nparameters = "peat"\ncontact_width = 3.0\n'))
    winkler = SCENARIO.format(soil=SOIL).replace("ballasted_track_ground_mezher",
                                                 "slab_track_paper").replace(
        'model = "ballasted_track_ground"', 'model = "slab_track"')
    with pytest.raises(ScenarioError, match="Kelvin-Voigt foundation"):
        load(winkler)
    with pytest.raises(ScenarioError, match="ground_points"):
        load(SCENARIO.format(soil=SOIL).replace("[[0.0, 5.0]]", "[[0.0]]"))
    # a passage over an irregularity on a soil is refused by run, with what to use instead
    from fourtrack.runtime.ground.track_on_ground import GroundError
    from fourtrack.study.plan import plan_passages

    with pytest.raises(GroundError, match="ground-vibration"):
        plan_passages(s)


def test_ground_vibration_command(tmp_path, capsys):
    """The command's JSON: histories, levels and KB_Fmax per speed and point; the velocity's
    peak is the largest of its history; figures written."""
    from fourtrack.cli import main

    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.format(soil=SOIL))
    assert main(["ground-vibration", str(path), "--format", "json", "--out",
                 str(tmp_path / "out")]) == 0
    doc = json.loads(capsys.readouterr().out)
    r = doc["results"][0]
    assert doc["speeds_m_s"] == [50.0] and doc["ground_points_m"] == [[0.0, 5.0]]
    assert r["peak_velocity_m_s"][0] == pytest.approx(np.abs(r["velocity_m_s"][0]).max())
    assert 0 < r["kb_f_max_m_s"][0] < r["peak_velocity_m_s"][0]
    assert len(r["band_centre_hz"]) == len(r["velocity_level_db"][0])
    assert (tmp_path / "out" / "ground_vibration_v50.png").is_file()
