"""Scenario files: every validation path names the file, the key and the value."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from fourtrack.runtime.excitation.irregularity import CosineDip, Harmonic, SampledProfile
from fourtrack.study import results
from fourtrack.study.scenario import ScenarioError, load_scenario

BASE = """\
[track]
model = "slab_track"
parameters = "slab_track_paper"
[[vehicles]]
model = "bogie_5dof"
parameters = "bogie_5dof_paper"
position = 0.0
[motion]
speed = 80.0
[irregularity]
type = "cosine_dip"
start = -1.0
length = 2.0
depth = 1.0e-3
[output]
points = [0.0]
"""


def write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_issue_example_loads(tmp_path):
    sc = load_scenario(write(tmp_path, BASE))
    assert sc.speeds == (80.0,) and sc.scalar_speed
    assert sc.irregularity == CosineDip(-1.0, 2.0, 1e-3)
    assert sc.output.points == (0.0,)
    np.testing.assert_array_equal(sc.train.wheel_positions, [0.0, 2.5])
    assert sc.track.params["c_pad"] == 5.0e3


def test_overrides_speeds_outputs_and_sampled_file(tmp_path):
    np.savetxt(tmp_path / "p.csv", np.column_stack([np.arange(5.0), [0, 1e-4, 2e-4, 1e-4, 0]]),
               delimiter=",", header="x_m,dw_m", comments="")
    text = BASE.replace("speed = 80.0", "speeds = [40.0, 80]").replace(
        'parameters = "slab_track_paper"',
        'parameters = "slab_track_paper"\n[track.overrides]\nc_pad = 5.0e4').replace(
        'type = "cosine_dip"\nstart = -1.0\nlength = 2.0\ndepth = 1.0e-3',
        'type = "sampled"\nfile = "p.csv"') + (
        "snapshot_times = [0.0, 0.01]\nsnapshot_x = [-5.0, 5.0, 11]\n"
        'receptance = [1.0, 100.0, 3]\nreceptance_spacing = "log"\ntime_range = [0.0, 0.1]\n')
    sc = load_scenario(write(tmp_path, text))
    assert sc.speeds == (40.0, 80.0) and not sc.scalar_speed
    assert sc.track.params["c_pad"] == 5.0e4
    assert isinstance(sc.irregularity, SampledProfile) and sc.irregularity.dx == 1.0
    assert sc.output.snapshot_x == tuple(np.linspace(-5, 5, 11))
    np.testing.assert_allclose(sc.output.receptance_hz, [1.0, 10.0, 100.0])
    assert sc.output.time_range == (0.0, 0.1)


def test_harmonic_scenario(tmp_path):
    text = BASE.replace('type = "cosine_dip"\nstart = -1.0\nlength = 2.0\ndepth = 1.0e-3',
                        'type = "harmonic"\nwavelength = 0.5\namplitude = 1e-5')
    sc = load_scenario(write(tmp_path, text))
    assert sc.irregularity == Harmonic(0.5, 1e-5, 0.0)


SPECTRUM = BASE.replace('type = "cosine_dip"\nstart = -1.0\nlength = 2.0\ndepth = 1.0e-3',
                        "").replace("[irregularity]\n", "") + (
    '[spectrum]\nname = "german_low"\nwavelength_range = [1.0, 20.0]\n')
FLAT = BASE + '[[wheel_irregularities]]\nwheel = 2\ntype = "flat"\nlength = 0.05\nradius = 0.46\n'
HERTZ = BASE.replace('model = "bogie_5dof"\nparameters = "bogie_5dof_paper"',
                     'model = "bogie_5dof_hertz"\nparameters = "bogie_5dof_hertz_paper"') \
    .replace("position = 0.0", "position = 0.0\n[vehicles.hertz]\nwheel_radius = 0.45\n"
                               "rail_radius = 0.3")


def test_spectrum_wheel_irregularity_and_hertz_scenarios(tmp_path):
    from fourtrack.runtime.excitation.wheel import WheelFlat
    from fourtrack.runtime.vehicle.contact import hertz_stiffness

    sc = load_scenario(write(tmp_path, SPECTRUM))
    assert sc.spectrum.name == "german_low" and not sc.passage
    np.testing.assert_allclose(sc.spectrum_band, (2 * np.pi / 20, 2 * np.pi))
    sc = load_scenario(write(tmp_path, FLAT))
    assert sc.wheel_irregularities == {1: WheelFlat(length=0.05, radius=0.46)}
    sc = load_scenario(write(tmp_path, HERTZ))
    veh = sc.train.vehicles[0]
    k = hertz_stiffness(veh.module.static_wheel_loads(veh.params), 0.45, 0.3)
    assert veh.params["k_H_wheel_1"] == pytest.approx(k[0], rel=1e-14)
    assert veh.params["k_H_wheel_2"] == pytest.approx(k[1], rel=1e-14)


CASES = [
    (SPECTRUM.replace('name = "german_low"', 'name = "german_low"\nfile = "s.csv"'),
     "[spectrum] give exactly one of name"),
    (SPECTRUM.replace('"german_low"', '"german_mid"'), "[spectrum] unknown spectrum 'german_mid'"),
    (SPECTRUM.replace("[1.0, 20.0]", "[20.0, 1.0]"), "[spectrum] wavelength_range = [20.0, 1.0]"),
    (SPECTRUM.replace("[1.0, 20.0]", "[0.1, 20.0]"), "[spectrum] spectrum german_low: band"),
    (FLAT.replace("wheel = 2", "wheel = 3"), "[wheel_irregularities.0] wheel = 3: a wheel number 1 .. 2"),
    (FLAT.replace('type = "flat"', 'type = "dent"'),
     "[wheel_irregularities.0] type = 'dent' is not allowed"),
    (FLAT.replace("length = 0.05", "length = 2.0"),
     "[wheel_irregularities.0] WheelFlat: length = 2 m is not small"),
    (FLAT.replace("length = 0.05", "length = 0.05\norder = 3"),
     "[wheel_irregularities.0] unknown keys ['order']"),
    (BASE.replace("position = 0.0", "position = 0.0\n[vehicles.hertz]\nwheel_radius = 0.45\n"
                                    "rail_radius = 0.3"),
     "[vehicles.0.hertz] model 'bogie_5dof' has no contact springs"),
    (HERTZ.replace("rail_radius = 0.3", "rail_radius = -0.3"),
     "[vehicles.0.hertz] rail_radius = -0.3 must be > 0"),
    ("[extra]\na = 1\n", "unknown tables ['extra']"),
    (BASE.replace('parameters = "slab_track_paper"', 'parameters = "slab_track_paper"\nfoo = 1'),
     "[track] unknown keys ['foo']; allowed: model, overrides, parameters"),
    (BASE.replace('model = "slab_track"', 'model = "no_track"'),
     "[track] unknown track 'no_track'; catalog tracks:"),
    (BASE.replace('parameters = "slab_track_paper"', 'parameters = "nope"'),
     "[track] unknown parameter set 'nope'"),
    (BASE.replace('parameters = "slab_track_paper"',
                  'parameters = "slab_track_paper"\n[track.overrides]\nc_pads = 1.0'),
     "[track] overrides: unknown parameters ['c_pads']"),
    (BASE.replace('parameters = "slab_track_paper"',
                  'parameters = "slab_track_paper"\n[track.overrides]\nk_pad = -1.0'),
     "[track] overrides: k_pad = -1.0"),
    (BASE.replace("position = 0.0", "position = 1.0"),
     "[vehicles] the leading wheel of the train must be at l = 0"),
    (BASE.replace("position = 0.0", 'position = "front"'),
     "[vehicles.0] position = 'front' is not allowed: expected a finite number"),
    (BASE.replace("[[vehicles]]", "[[vehicle]]"), "unknown tables ['vehicle']"),
    (BASE.replace("position = 0.0", "position = 0.0\nspeed = 3.0"),
     "[vehicles.0] unknown keys ['speed']"),
    (BASE.replace("speed = 80.0", "speed = -80.0"), "[motion] speed -80.0 m/s must be > 0"),
    (BASE.replace("speed = 80.0", "speed = 80.0\nspeeds = [1.0]"),
     "[motion] give exactly one of speed"),
    (BASE.replace("speed = 80.0", "speeds = []"), "[motion] speeds = [] is empty"),
    (BASE.replace('type = "cosine_dip"', 'type = "cosine"'),
     "[irregularity] type = 'cosine' is not allowed; allowed: 'cosine_dip', 'harmonic'"),
    (BASE.replace("length = 2.0", "length = -2.0"), "[irregularity] length = -2.0 must be > 0"),
    (BASE.replace("depth = 1.0e-3\n", ""), "[irregularity] missing key 'depth'"),
    (BASE.replace("depth = 1.0e-3", "depth = 1.0e-3\nwavelength = 1.0"),
     "[irregularity] unknown keys ['wavelength']"),
    (BASE.replace('type = "cosine_dip"\nstart = -1.0\nlength = 2.0\ndepth = 1.0e-3',
                  'type = "sampled"\nfile = "none.csv"'), "none.csv"),
    (BASE.replace('type = "cosine_dip"\nstart = -1.0\nlength = 2.0\ndepth = 1.0e-3',
                  'type = "sampled"\nfile = "p.txt"'),
     "[irregularity] file = 'p.txt' must be a .csv file"),
    (BASE + "snapshot_x = [1.0, 0.0, 5]\n", "[output] snapshot_x = [1.0, 0.0, 5.0]"),
    (BASE + "snapshot_times = [0.0]\n", "[output] snapshot_times needs snapshot_x"),
    (BASE + "receptance = [0.0, 10.0, 5]\nreceptance_spacing = \"log\"\n",
     "[output] receptance = [0.0, 10.0, 5.0]: give [f_min, f_max, n]"),
    (BASE + "receptance_spacing = \"cubic\"\n", "[output] receptance_spacing = 'cubic'"),
    (BASE + "tolerance = 0.5\n", "[output] tolerance = 0.5 must be < 0.1"),
    (BASE + "duration = 1.0\n", "[output] unknown keys ['duration']"),
    (BASE + "time_range = [0.0]\n", "[output] time_range = [0.0] is not allowed"),
    (BASE + "f_max = \"high\"\n", "[output] f_max = 'high' is not allowed: expected a finite "
                                  "number or \"auto\""),
    (BASE + "time_range = \"all\"\n", "[output] time_range = 'all' is not allowed"),
    (BASE + "points = 0.0\n", "not valid TOML"),
    (BASE + "bogus = 1\n", "[output] unknown keys ['bogus']"),
    (BASE.replace('type = "cosine_dip"\nstart = -1.0\nlength = 2.0\ndepth = 1.0e-3',
                  'type = "harmonic"\nwavelength = 0.5\namplitude = 1e-5') + "f_max = 1.0\n",
     "[output] f_max does not apply to a harmonic irregularity"),
]


@pytest.mark.parametrize("text, message", CASES)
def test_validation_messages(tmp_path, text, message):
    path = write(tmp_path, text, "study.toml")
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert str(err.value).startswith(str(path))
    assert message in str(err.value)


def test_declaration_file_as_model(tmp_path):
    # a user's track declaration (TOML) is derived on the fly into a temporary module
    from fourtrack.derive.generate import CATALOG

    decl = CATALOG / "tracks" / "rail_euler.toml"
    text = BASE.replace('model = "slab_track"', f'model = "{decl}"').replace(
        'parameters = "slab_track_paper"', 'parameters = "rail_euler_paper"')
    sc = load_scenario(write(tmp_path, text))
    f = np.array([10.0, 100.0])
    ref = load_scenario(write(tmp_path, text.replace(f'"{decl}"', '"rail_euler"'), "r.toml"))
    np.testing.assert_allclose(sc.track.receptance(2 * np.pi * f, 80.0),
                               ref.track.receptance(2 * np.pi * f, 80.0), rtol=1e-13)


def test_common_time_refuses_bad_window_before_solving(tmp_path):
    from fourtrack.runtime.passage.simulation import WindowError

    sc = load_scenario(write(tmp_path, BASE + "time_range = [0.0, 0.2]\n"))
    with pytest.raises(WindowError, match="t_start = 0 s is after the leading wheel"):
        results.common_time(sc)
    sc = load_scenario(write(tmp_path, BASE + "f_max = 100.0\n"))
    with pytest.raises(WindowError, match="f_max = 100 Hz is too coarse"):
        results.common_time(sc)


def test_output_window_is_the_passage(tmp_path):
    sc = load_scenario(write(tmp_path, BASE))
    lo, hi = results.output_window(sc)
    # within point_margin = 10 m of the dip [-1, 1] m or of the point x = 0, last wheel 2.5 m
    assert lo == pytest.approx(-11.0 / 80) and hi == pytest.approx(13.5 / 80)


def test_paper_scenarios_are_valid():
    from fourtrack.study import paper
    from fourtrack.study.scenario import scenario_from_dict

    for fig, text in paper.SCENARIOS.items():
        sc = scenario_from_dict(tomllib.loads(text), source=f"fig{fig}.toml")
        assert sc.speeds == (80.0,) and sc.output.tolerance == 1e-4   # the default


def test_a_planned_study_chooses_no_grid_again(tmp_path, monkeypatch):
    """The study planner fixes every speed's grid (one common time axis) and the run uses
    them as planned: no grid is chosen while the study computes."""
    import fourtrack.runtime.passage.simulation as sim_module
    import fourtrack.runtime.passage.window as window_module
    from fourtrack.study import plan as study

    text = BASE.replace("speed = 80.0", "speeds = [40.0, 80.0]")
    sc = load_scenario(write(tmp_path, text))
    plan = results.plan_passages(sc)
    assert sorted(plan) == [40.0, 80.0]
    g40, g80 = plan[40.0], plan[80.0]
    assert (g40.t0, g40.dt, g40.n, g40.n_out) == (g80.t0, g80.dt, g80.n, g80.n_out)
    calls = []

    def counted(*args, **kwargs):
        calls.append(args)
        return window_module.choose_grid(*args, **kwargs)

    windows = []

    def window_counted(*args, **kwargs):
        windows.append(args)
        return output_window(*args, **kwargs)

    output_window = study.output_window
    monkeypatch.setattr(sim_module, "choose_grid", counted)
    monkeypatch.setattr(study, "choose_grid", counted)
    monkeypatch.setattr(study, "output_window", window_counted)
    ds = results.run(sc, plan=plan)
    assert calls == [] and windows == []
    assert ds.sizes["speed"] == 2
    # and without a plan the same study plans itself (the planner's two passes per speed),
    # the output window once
    results.run(sc)
    assert len(calls) == 4 and len(windows) == 1


@pytest.mark.parametrize("path", sorted(
    (Path(__file__).parent.parent / "examples").glob("*.toml")), ids=lambda p: p.name)
def test_every_example_file_is_valid(path):
    """Each shipped example passes the reader that its command uses (scenario or sweep),
    which validates everything before any computation."""
    from fourtrack.sweeps.file import load_sweep

    data = tomllib.loads(path.read_text())
    (load_sweep if "base" in data else load_scenario)(path)
