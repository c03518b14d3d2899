"""Every reader of a user's file refuses, before parsing and naming the file, what is not a
regular text file of bounded size and nesting (runtime/inputs.py, issue 31's first point)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from fourtrack.runtime.inputs import MAX_DEPTH, InputFileError, nesting_depth, read_toml

ROOT = Path(__file__).resolve().parents[1]
DEEP = "x = " + "[" * 200 + "]" * 200 + "\n"


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "fourtrack.cli", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=120)


def test_nesting_depth_skips_strings_and_comments():
    assert nesting_depth('a = [[1, 2], {b = [3]}]\n') == 3
    assert nesting_depth('a = "[[[[[["  # [[[[[[\nb = \'[[[[\'\nc = """[[[\n["""\n') == 0
    assert nesting_depth('a = "x\\"[[[["\nb = [1]\n') == 1
    assert nesting_depth("[table]\n[[array]]\n") == 2


def test_the_reader_refuses_devices_folders_fifos_size_and_depth(tmp_path):
    with pytest.raises(InputFileError, match="character device"):
        read_toml("/dev/zero", "scenario")
    link = tmp_path / "link.toml"
    link.symlink_to("/dev/zero")
    with pytest.raises(InputFileError, match=r"link\.toml: a character device"):
        read_toml(link, "scenario")
    with pytest.raises(InputFileError, match="a folder"):
        read_toml(tmp_path, "parameter file")
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    with pytest.raises(InputFileError, match="FIFO"):
        read_toml(fifo, "soil file")
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * (1 << 20) + "\n")
    with pytest.raises(InputFileError, match="bytes; a scenario is at most 1048576 bytes"):
        read_toml(big, "scenario")
    deep = tmp_path / "deep.toml"
    deep.write_text(DEEP)
    with pytest.raises(InputFileError, match=f"nested 200 deep; .* at most {MAX_DEPTH}"):
        read_toml(deep, "scenario")
    ok = tmp_path / "ok.toml"
    ok.write_text("a = " + "[" * MAX_DEPTH + "]" * MAX_DEPTH + "\n")
    assert read_toml(ok, "scenario")[0]["a"]


@pytest.mark.parametrize("command", [
    ("run", "{f}"),
    ("sweep", "{f}"),
    ("receptance", "slab_track", "--parameters", "{f}", "--frequencies", "10"),
    ("critical-speed", "ballasted_track_ground", "--parameters",
     "ballasted_track_ground_mezher", "--soil", "{f}", "--contact-width", "3.0"),
    ("generate", "{f}", "--out", "{tmp}"),
    ("list", "--train", "{f}"),
])
def test_every_command_refuses_a_device_and_deep_nesting(tmp_path, command):
    link = tmp_path / "input.toml"
    link.symlink_to("/dev/zero")
    r = run_cli(*[c.format(f=link, tmp=tmp_path / "out") for c in command])
    assert r.returncode == 2, r.stderr
    assert "input.toml" in r.stderr and "character device" in r.stderr
    assert "Traceback" not in r.stderr
    link.unlink()
    link.write_text(DEEP)
    r = run_cli(*[c.format(f=link, tmp=tmp_path / "out") for c in command])
    assert r.returncode == 2, r.stderr
    assert "nested 200 deep" in r.stderr and "Traceback" not in r.stderr


def test_csv_inputs_refuse_devices(tmp_path):
    link = tmp_path / "measured.csv"
    link.symlink_to("/dev/zero")
    r = run_cli("fit", "slab_track", "--parameters", "slab_track_paper", "--receptance",
                str(link), "--free", "k_pad")
    assert r.returncode == 2 and "measured.csv: a character device" in r.stderr
    from fourtrack.runtime.excitation.irregularity import IrregularityError, SampledProfile

    with pytest.raises(IrregularityError, match="character device"):
        SampledProfile.from_csv(link)


@pytest.mark.parametrize("args, words", [
    (("decay", "slab_track", "--parameters", "slab_track_paper", "--bay", "1e9"),
     "--bay 1e+09: the sleeper bay must be 0.1 to 2 m"),
    (("critical-speed", "ballasted_track_ground", "--parameters",
      "ballasted_track_ground_mezher", "--soil", "soft_half_space", "--contact-width", "1e9"),
     "must be 0.1 to 20 m"),
    (("critical-speed", "ballasted_track_ground", "--parameters",
      "ballasted_track_ground_mezher", "--soil", "soft_half_space", "--contact-width", "3",
      "--speed-range", "1", "1e9"), "VMAX <= 2000 m/s"),
    (("sweep", "examples/pad_stiffness_sweep.toml", "--workers", "1000"),
     "--workers 1000: at most"),
])
def test_inputs_that_size_the_work_are_bounded_before_it_starts(args, words):
    r = run_cli(*args)
    assert r.returncode == 2, r.stderr
    assert words in r.stderr and "Traceback" not in r.stderr


def test_a_scenario_contact_width_is_bounded(tmp_path):
    from fourtrack.study.scenario import ScenarioError, load_scenario

    text = (ROOT / "examples" / "ground_vibration_dip.toml").read_text()
    assert "contact_width" in text
    import re

    bad = re.sub(r"contact_width\s*=\s*[0-9.eE+-]+", "contact_width = 1e-9", text)
    path = tmp_path / "scenario.toml"
    path.write_text(bad)
    with pytest.raises(ScenarioError, match="contact_width = 1e-09 m: .* 0.1 to 20 m"):
        load_scenario(path)


@pytest.mark.parametrize("command", ["receptance", "decay", "dispersion", "fit"])
def test_a_track_on_a_soil_is_refused_by_the_commands_without_a_soil(command):
    extra = {"receptance": ["--frequencies", "10"], "decay": [],
             "dispersion": ["--frequency-range", "1", "10", "3"],
             "fit": ["--receptance", "x.csv", "--free", "k_pad"]}[command]
    r = run_cli(command, "ballasted_track_ground", "--parameters",
                "ballasted_track_ground_mezher", *extra)
    assert r.returncode == 2 and "rests on a soil" in r.stderr, r.stderr


@pytest.mark.parametrize("command", ["receptance", "dispersion"])
def test_an_infinite_frequency_range_is_named_as_such(command):
    r = run_cli(command, "slab_track", "--parameters", "slab_track_paper",
                "--frequency-range", "1", "inf", "10")
    assert r.returncode == 2 and "--frequency-range 1 inf 10" in r.stderr, r.stderr
    assert "warning" not in r.stderr


@pytest.mark.parametrize("old, new, words", [
    ("poisson_ratio = 0.3333333333333333", "poisson_ratio = -1.0",
     "poisson_ratio = -1.0 must lie between -1 and 0.5"),
    ("damping_ratio = 0.03", "damping_ratio = 0.0", "damping_ratio = 0 is below 0.005"),
    ("shear_wave_speed = 100.0", "shear_wave_speed = -5.0", "shear_wave_speed = -5.0 must be > 0"),
])
def test_soil_files_are_refused_with_the_file_and_the_value_named(tmp_path, old, new, words):
    from fourtrack.runtime.ground.soil import SOILS, SoilError, load_soil

    text = (SOILS / "soft_half_space.toml").read_text()
    assert old in text
    path = tmp_path / "my_soil.toml"
    path.write_text(text.replace(old, new))
    with pytest.raises(SoilError, match=f"my_soil.toml: .*{words}"):
        load_soil(path)


SWEEP = """[base.track]
model = "slab_track"
parameters = "slab_track_paper"
[[base.vehicles]]
model = "quarter_car_3dof"
parameters = "quarter_car_3dof_paper"
[base.motion]
speed = 80.0
[base.irregularity]
type = "cosine_dip"
start = -1.0
length = 2.0
depth = 1.0e-3
[output]
metrics = ["peak_contact_force"]
"""


def test_a_sweep_axis_of_lists_runs_and_labels_its_coordinate(tmp_path):
    from fourtrack.sweeps.file import load_sweep

    path = tmp_path / "s.toml"
    path.write_text(SWEEP + '[[axes]]\nkey = "output.time_range"\n'
                    "values = [[-0.05, 0.2], [-0.05, 0.3]]\n")
    assert load_sweep(path).shape == (2,)         # was: TypeError: unhashable type: 'list'
    out = run_cli("sweep", str(path), "--format", "json")
    assert out.returncode == 0, out.stderr
    assert '"values": [[-0.05, 0.2], [-0.05, 0.3]]' in out.stdout


@pytest.mark.parametrize("axes, words", [
    ('[[axes]]\nkey = "motion.speeds"\nvalues = [[40.0, 80.0], [60.0, 100.0]]\n',
     ["motion.speeds", "cannot be an axis", "motion.speed"]),
    ('[[axes]]\nkey = "motion.speed"\nvalues = [' + ", ".join(str(10.0 + i) for i in
                                                            range(10001)) + "]\n",
     ["10001 values", "at most 10000"]),
    ("".join(f'[[axes]]\nkey = "track.overrides.{k}"\nvalues = ['
             + ", ".join(str(1e7 * (1 + i)) for i in range(101)) + "]\n"
             for k in ("k_pad", "k_subgrade", "c_pad")),
     ["1.03e+06 points", "at most 1e+06"]),
    ('[random]\nsamples = 200000000\n[[random.parameters]]\nkey = "motion.speed"\n'
     'distribution = "uniform"\nbounds = [40.0, 80.0]\n', ["samples = 200000000", "2 to 1e+06"]),
])
def test_sweep_sizes_are_bounded_before_any_value_is_checked(tmp_path, axes, words):
    path = tmp_path / "s.toml"
    path.write_text(SWEEP + axes)
    out = run_cli("sweep", str(path), "--format", "json")
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr
    for w in words:
        assert w in out.stderr, (w, out.stderr)


GROUND = (ROOT / "examples" / "ground_vibration_dip.toml").read_text()


@pytest.mark.parametrize("points, words", [
    ("[[11.0, 1e6]]", ["[11, 1e+06] m is too far", "|y| at most 500 m"]),
    ("[" + ", ".join(f"[{i}.0, 10.0]" for i in range(101)) + "]", ["101 points", "at most 100"]),
    ("[[-1500.0, 10.0], [1500.0, 10.0]]", ["span more than 2000 m"]),
])
def test_ground_points_are_bounded_when_the_scenario_is_read(tmp_path, points, words):
    import re

    path = tmp_path / "g.toml"
    path.write_text(re.sub(r"ground_points = .*", f"ground_points = {points}", GROUND))
    out = run_cli("ground-vibration", str(path), "--format", "json")
    assert out.returncode == 2, out.stderr
    for w in words:
        assert w in out.stderr, (w, out.stderr)


def test_ground_vibration_refuses_what_it_does_not_compute_and_a_long_run(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text(GROUND + '\n[spectrum]\nname = "german_high"\n')
    out = run_cli("ground-vibration", str(path), "--format", "json")
    assert out.returncode == 2 and "does not compute [spectrum]" in out.stderr, out.stderr
    # the example's estimate (a passage, 3 points, 4000 samples: about 1 minute) against a
    # limit of 0.1 minute: refused before any work, the estimate and its drivers named
    path.write_text(GROUND)
    env = {**os.environ, "FOURTRACK_MAX_MINUTES": "0.1"}
    out = subprocess.run([sys.executable, "-m", "fourtrack.cli", "ground-vibration", str(path),
                          "--format", "json"], capture_output=True, text=True, cwd=ROOT,
                         timeout=120, env=env)
    assert out.returncode == 2, out.stderr
    for w in ("would take about", "ground points: 3", "FOURTRACK_MAX_MINUTES"):
        assert w in out.stderr, (w, out.stderr)
    env["FOURTRACK_MAX_MINUTES"] = "soon"
    out = subprocess.run([sys.executable, "-m", "fourtrack.cli", "ground-vibration", str(path),
                          "--format", "json"], capture_output=True, text=True, cwd=ROOT,
                         timeout=120, env=env)
    assert out.returncode == 2 and "FOURTRACK_MAX_MINUTES = 'soon'" in out.stderr, out.stderr


@pytest.mark.parametrize("rows, words", [
    ("100,3\n101,2.9\n200,1\n", "bands 100 and 101 Hz are the same one-third-octave band"),
    ("100,3\n103,2.9\n200,1\n", "band 103 Hz is not a one-third-octave centre"),
    ("100,3\n1000000,0.1\n", "band 1e+06 Hz is outside the one-third-octave bands 50 to 10000"),
    ("20,3\n100,0.1\n", "band 20 Hz is outside"),
])
def test_decay_bands_off_the_one_third_octave_grid_are_refused_not_merged(tmp_path, rows, words):
    from fourtrack.runtime.inverse.fitting import MeasurementError, read_decay_csv

    path = tmp_path / "decay.csv"
    path.write_text("band_centre_hz,decay_rate_db_per_m\n" + rows)
    with pytest.raises(MeasurementError, match=words.replace("+", r"\+")):
        read_decay_csv(path)


def test_every_nominal_one_third_octave_centre_is_accepted(tmp_path):
    from fourtrack.runtime.inverse.fitting import read_decay_csv

    # IEC 61260's nominal centres, 50 Hz to 10 kHz, typed from the standard's rounding
    nominal = [50, 63, 80, 100, 125, 160, 200, 250, 315, 400, 500, 630, 800, 1000, 1250, 1600,
               2000, 2500, 3150, 4000, 5000, 6300, 8000, 10000]
    path = tmp_path / "decay.csv"
    path.write_text("band_centre_hz,decay_rate_db_per_m\n"
                    + "".join(f"{f},1.0\n" for f in nominal))
    assert read_decay_csv(path)[0].tolist() == nominal


def _soil_of(n_layers: int) -> str:
    layer = ("[[layers]]\nthickness = 1.0\nyoungs_modulus = 30.0e6\npoisson_ratio = 0.35\n"
             "density = 2000.0\ndamping_ratio = 0.05\n")
    return (layer * n_layers + "[half_space]\nyoungs_modulus = 75.0e6\npoisson_ratio = 0.4\n"
            "density = 2000.0\ndamping_ratio = 0.05\n")


def test_a_soil_of_many_layers_is_bounded_and_its_time_planned(tmp_path):
    path = tmp_path / "deep_soil.toml"
    path.write_text(_soil_of(51))
    args = ("critical-speed", "ballasted_track_ground", "--parameters",
            "ballasted_track_ground_mezher", "--soil", str(path), "--contact-width", "3")
    out = run_cli(*args)
    assert out.returncode == 2 and "51 layers; at most 50" in out.stderr, out.stderr
    # 20 layers: the table's estimate (about 1.4 minutes here) against a limit of 0.1 minute,
    # refused before the table is built
    path.write_text(_soil_of(20))
    env = {**os.environ, "FOURTRACK_MAX_MINUTES": "0.1"}
    out = subprocess.run([sys.executable, "-m", "fourtrack.cli", *args], capture_output=True,
                         text=True, cwd=ROOT, timeout=120, env=env)
    assert out.returncode == 2, out.stderr
    for w in ("the ground's flexibility table would take about", "soil layers: 20",
              "Use fewer soil layers"):
        assert w in out.stderr, (w, out.stderr)


def test_an_integer_beyond_64_bits_is_not_valid_toml(tmp_path):
    """TOML's integers are 64-bit (its specification); Python's reader takes any size, and
    ``float()`` of one beyond 1e308 overflows deep in a reader: refused where it is read."""
    path = tmp_path / "big.toml"
    path.write_text("a = 1\n[b]\nc = [1, " + "9" * 400 + "]\n")
    with pytest.raises(InputFileError, match=r"the integer 9{20}\.\.\. at b\.c\[1\] is beyond "
                                             "64 bits"):
        read_toml(path, "scenario")
    path.write_text(f"a = {2**63 - 1}\nb = {-2**63}\n")
    assert read_toml(path, "scenario")[0] == {"a": 2**63 - 1, "b": -2**63}


def test_a_hertz_passage_plans_its_time_steps():
    """The time steps' estimate (the example's: about 0.5 s) against a limit of 0.005
    minute: refused before the steps run, with its drivers named."""
    env = {**os.environ, "FOURTRACK_MAX_MINUTES": "0.005"}
    out = subprocess.run([sys.executable, "-m", "fourtrack.cli", "run",
                          "examples/wheel_flat_hertz.toml"], capture_output=True, text=True,
                         cwd=ROOT, timeout=300, env=env)
    assert out.returncode == 2, out.stderr
    for w in ("the nonlinear passage's time steps would take about", "time steps:",
              "wheels: 2", "Shorten the passage"):
        assert w in out.stderr, (w, out.stderr)


def test_a_linear_passage_plans_its_time_before_any_solve():
    """The passage's estimate (the example's at 40 m/s: about 3 s on its 92160-sample grid)
    against a limit of 0.01 minute: refused by the study's plan, with its grid named."""
    env = {**os.environ, "FOURTRACK_MAX_MINUTES": "0.01"}
    out = subprocess.run([sys.executable, "-m", "fourtrack.cli", "run",
                          "examples/bogie_dip.toml"], capture_output=True, text=True,
                         cwd=ROOT, timeout=300, env=env)
    assert out.returncode == 2, out.stderr
    for w in ("the passage at v = 40 m/s would take about", "FFT grid: 9.216e+04 samples",
              "track: 2 layers", "loosen the tolerance"):
        assert w in out.stderr, (w, out.stderr)
