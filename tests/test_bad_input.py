"""Bad input at every entry point: a clear refusal, never a traceback, nothing written.

Each case is one distinct bad input.  Command-line cases run ``fourtrack.cli.main`` in
process and assert exit code 2, a one-line ``fourtrack: error:`` message that names the
option, key or file and the value (the fragments given), no traceback, and that ``--out``
was not created.  API cases assert the package's own exception class and the fragments.
(Scenario-table cases beyond these are in ``tests/test_scenario.py``.)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import small_scenario

import fourtrack
from fourtrack.cli import main
from fourtrack.runtime import checks
from fourtrack.runtime.catalog.parameters import ParameterError
from fourtrack.runtime.excitation.irregularity import IrregularityError
from fourtrack.runtime.excitation.spectra import SpectrumError
from fourtrack.runtime.excitation.wheel import WheelIrregularityError
from fourtrack.runtime.passage.interaction import InteractionError
from fourtrack.runtime.vehicle.train import TrainError

ROOT = Path(__file__).resolve().parents[1]

GOOD = small_scenario()

# (scenario text edit: (old, new), message fragments)
SCENARIO_EDITS = [
    (("speed = 60.0", "speeds = [80.0, 80.0, 40.0]"), ["[motion]", "a speed is repeated"]),
    (("speed = 60.0", "speeds = [40.0, 40.0]"), ["[motion]", "[40.0, 40.0]"]),
    (("speed = 60.0", "speed = 0.0"), ["[motion]", "speed 0.0 m/s must be > 0"]),
    (("points = [0.0]", "points = [0.0]\nsnapshot_x = [-1.0, 1.0, 5]"),
     ["[output]", "snapshot_x needs snapshot_times"]),
    (("depth = 1.0e-3", "depth = 10.0"), ["depth = 10 m over length = 5 m", "slope"]),
    (("length = 5.0", 'length = "5"'), ["length = '5'"]),
    (("start = -2.0", "start = nan"), ["start"]),
    (("points = [0.0]", "points = [1.0e6]"),
     ["memory budget", "to cover the fixed points at x = 1e+06"]),
    (("points = [0.0]", "points = [0.0]\ntime_range = [-1.0e5, 1.0e5]"),
     ["memory budget", "time_range = [-100000, 100000] s"]),
    (("tolerance = 1.0e-3", "tolerance = 1.0e-15"), ["memory budget", "tolerance 1e-15"]),
    (("tolerance = 1.0e-3", "tolerance = 0.0"), ["tolerance"]),
    (('model = "rail_euler"', 'model = "../h.py"'), ["h.py", "run code"]),
    (('parameters = "quarter_car_3dof_paper"', 'parameters = "bogie_5dof_paper"'),
     ["bogie_5dof_paper"]),
    (("position = 0.0", "position = 0.0\n[vehicles.overrides]\nm_w = -880.0"), ["m_w"]),
    (('parameters = "rail_euler_paper"', 'parameters = "rail_euler_paper"\n'
      '[track.overrides]\nc_support = 0.0'), ["real wavenumber axis", "undamped"]),
    (("position = 0.0", "position = 0.0\n[vehicles.overrides]\nm_w = 880.0\nm_w = 1.0"),
     ["not valid TOML"]),
]


def write(folder: Path, text: str, name: str = "s.toml") -> Path:
    path = folder / name
    path.write_text(text)
    return path


def run_cli(argv: list[str], capsys) -> tuple[int, str]:
    code = main(argv)
    err = capsys.readouterr().err
    return code, err


def assert_refused(code: int, err: str, fragments: list[str], out: Path | None = None) -> None:
    assert code == 2, err
    assert err.startswith("fourtrack: error:"), err
    assert "Traceback" not in err
    for f in fragments:
        assert f in err, (f, err)
    if out is not None:
        assert not out.exists(), out


@pytest.mark.parametrize("edit, fragments", SCENARIO_EDITS)
def test_run_refuses_bad_scenarios(tmp_path, capsys, monkeypatch, edit, fragments):
    monkeypatch.setenv("FOURTRACK_MEMORY_GB", "2")
    (tmp_path / "h.py").write_text("raise SystemExit('executed!')\n")
    old, new = edit
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new, 1))
    code, err = run_cli(["run", str(path), "--out", str(tmp_path / "out")], capsys)
    assert_refused(code, err, [str(path), *fragments], tmp_path / "out")


FILES = {
    "binary.toml": b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR",
    "latin1.toml": "[track]\nmodel = \"caf\xe9\"\n".encode("latin-1"),
    "empty.toml": b"",
    "list.toml": b"[[track]]\nmodel = 1\n",
}


@pytest.mark.parametrize("name, fragments", [
    ("binary.toml", ["not a UTF-8 text file"]), ("latin1.toml", ["not a UTF-8 text file"]),
    ("empty.toml", ["[track]"]), ("list.toml", ["track"]),
    ("missing.toml", ["cannot read the scenario"]),
])
def test_run_refuses_unreadable_scenarios(tmp_path, capsys, name, fragments):
    if name in FILES:
        (tmp_path / name).write_bytes(FILES[name])
    code, err = run_cli(["run", str(tmp_path / name)], capsys)
    assert_refused(code, err, [name, *fragments])


@pytest.mark.parametrize("text, fragments", [
    ("", ["no data rows"]),
    ("0.0,1e-4\n", ["1 data row", "at least 2"]),
    ("0.0,1e-4,3\n0.1,2e-4,3\n", ["expected 2 columns"]),
    ("0.0,1e-4\n0.1,2e-4\n0.3,0.0\n", ["uniform grid"]),
    ("x,dw\n0.0,a\n0.1,b\n", ["cannot read two numeric columns"]),
    ("0.0,1e-4\n0.1,nan\n", ["finite"]),
])
def test_sampled_profiles(tmp_path, capsys, text, fragments):
    (tmp_path / "p.csv").write_text(text)
    scenario = GOOD.replace('type = "cosine_dip"\nstart = -2.0\nlength = 5.0\ndepth = 1.0e-3',
                            'type = "sampled"\nfile = "p.csv"')
    path = write(tmp_path, scenario)
    code, err = run_cli(["run", str(path)], capsys)
    assert_refused(code, err, fragments)


@pytest.mark.parametrize("argv, fragments", [
    (["--speeds", "80,,40", "--frequencies", "10"], ["--speeds", "'80,,40'", "no empty"]),
    (["--speeds", "-80", "--frequencies", "10"], ["--speeds -80", ">= 0 m/s"]),
    (["--speeds", "80,80", "--frequencies", "10"], ["--speeds", "repeated"]),
    (["--frequencies", "10", "--log"], ["--log", "does not apply to --frequencies"]),
    (["--frequencies", "-10"], ["--frequencies", "must be >= 0"]),
    (["--frequencies", "nan"], ["--frequencies", "finite"]),
    (["--frequency-range", "10", "1", "5"], ["--frequency-range 10 1 5", "FMIN < FMAX"]),
    (["--frequency-range", "0", "100", "5", "--log"], ["--log needs FMIN > 0"]),
    (["--frequency-range", "1", "100", "2.5"], ["integer N"]),
    (["--frequency-range", "1", "100", "1e12"], ["memory budget"]),
    (["--frequencies", "10", "--frequency-range", "1", "2", "3"], ["exactly one of"]),
    ([], ["exactly one of"]),
    (["--frequencies", "10", "--override", "k_pad"], ["--override 'k_pad'", "NAME=VALUE"]),
    (["--frequencies", "10", "--override", "k_pad=1e9", "--override", "k_pad=2e9"],
     ["--override k_pad is given twice"]),
    (["--frequencies", "10", "--override", "k_pads=1e9"], ["k_pads"]),
    (["--frequencies", "10", "--override", "k_pad=-1e9"], ["k_pad"]),
])
def test_receptance_options(tmp_path, capsys, monkeypatch, argv, fragments):
    monkeypatch.setenv("FOURTRACK_MEMORY_GB", "2")
    out = tmp_path / "out"
    code, err = run_cli(["receptance", "rail_euler", "--parameters", "rail_euler_paper",
                         *argv, "--out", str(out)], capsys)
    assert_refused(code, err, fragments, out)


@pytest.mark.parametrize("make, fragments", [
    (lambda d: (d / "f").write_text("x"), ["exists and is not a folder"]),
    (lambda d: (d / "f").mkdir() or (d / "f" / "old.nc").write_text("x"),
     ["not empty", "old.nc", "--force"]),
])
def test_out_folders_are_checked_before_computing(tmp_path, capsys, make, fragments):
    make(tmp_path)
    path = write(tmp_path, GOOD)
    code, err = run_cli(["run", str(path), "--out", str(tmp_path / "f")], capsys)
    assert_refused(code, err, ["--out", *fragments])


def test_out_under_a_file_and_force_only_on_our_folders(tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    path = write(tmp_path, GOOD)
    code, err = run_cli(["run", str(path), "--out", str(tmp_path / "file" / "sub")], capsys)
    assert_refused(code, err, ["is a file, not a folder"])
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "thesis.tex").write_text("precious")
    code, err = run_cli(["run", str(path), "--out", str(tmp_path / "mine"), "--force"], capsys)
    assert_refused(code, err, ["--force replaces only an earlier fourtrack output"])
    assert (tmp_path / "mine" / "thesis.tex").read_text() == "precious"


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
@pytest.mark.parametrize("argv", [
    ["receptance", "rail_euler", "--parameters", "rail_euler_paper", "--speeds", "0",
     "--frequencies", "10"],
    ["sweep", str(ROOT / "examples" / "pad_stiffness_sweep.toml"), "--workers", "0"],
])
def test_out_where_no_folder_can_be_made(capsys, argv):
    """/proc takes no new folder (even for root, whom os.access lets write anywhere)."""
    code, err = run_cli([*argv, "--out", "/proc/fourtrack-out"], capsys)
    assert_refused(code, err, ["--out /proc/fourtrack-out", "a folder cannot be created in "
                               "/proc"])


def test_force_replaces_an_earlier_output_with_a_manifest(tmp_path, capsys):
    path = write(tmp_path, GOOD)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-plots"]) == 0
    first = sorted(p.name for p in out.iterdir())
    assert "fourtrack-manifest.json" in first
    (out / "stale.csv").write_text("an earlier run's file")
    # the folder is an earlier output (it has our manifest): --force replaces it whole
    assert main(["run", str(path), "--out", str(out), "--no-plots", "--force"]) == 0
    assert sorted(p.name for p in out.iterdir()) == first
    capsys.readouterr()


@pytest.mark.parametrize("edit, fragments", [
    (('mass = "m_c"', 'mass = "lambda"'), ["'lambda' is reserved"]),
    (('mass = "m_c"', 'mass = "class"'), ["'class' is reserved"]),
    (('mass = "m_c"', 'mass = "np"'), ["'np' is reserved"]),
    (('between = ["car", "bogie"]', 'between = ["car", "nobody"]'), ["nobody"]),
    (('name = "quarter_car_3dof"', 'name = "Quarter Car"'), ["Quarter Car"]),
])
def test_generate_refuses_bad_vehicle_declarations(tmp_path, capsys, edit, fragments):
    text = (ROOT / "derive" / "catalog" / "vehicles" / "quarter_car_3dof.toml").read_text()
    assert edit[0] in text
    path = write(tmp_path, text.replace(*edit), "v.toml")
    out = tmp_path / "gen"
    code, err = run_cli(["generate", str(path), "--out", str(out)], capsys)
    assert_refused(code, err, fragments, out)


def test_generate_refuses_a_binary_declaration(tmp_path, capsys):
    (tmp_path / "d.toml").write_bytes(b"\x89PNG\x00\x01")
    code, err = run_cli(["generate", str(tmp_path / "d.toml"), "--out", str(tmp_path / "g")],
                        capsys)
    assert_refused(code, err, ["d.toml", "not a UTF-8 text file"], tmp_path / "g")


@pytest.mark.parametrize("argv, fragments", [
    (["generate", "--check", "x.toml"], ["--check applies to the catalog"]),
    (["generate", "--out", "somewhere"], ["--out needs a declaration"]),
    (["list", "--parameters", "nope"], ["unknown parameter set 'nope'"]),
    (["receptance", "no_track", "--parameters", "rail_euler_paper", "--frequencies", "1"],
     ["no_track"]),
    (["receptance", "rail_euler", "--parameters", "slab_track_paper", "--frequencies", "1"],
     ["slab_track"]),
])
def test_other_commands(tmp_path, capsys, monkeypatch, argv, fragments):
    monkeypatch.chdir(tmp_path)
    code, err = run_cli(argv, capsys)
    assert_refused(code, err, fragments)


def test_parameter_file_for_another_model(tmp_path, capsys):
    text = (ROOT / "runtime" / "catalog" / "presets" / "rail_euler_paper.toml").read_text()
    path = write(tmp_path, text.replace('model = "rail_euler"', 'model = "slab_track"'),
                 "p.toml")
    code, err = run_cli(["receptance", "rail_euler", "--parameters", str(path),
                         "--frequencies", "10"], capsys)
    assert_refused(code, err, ["p.toml", "model = 'slab_track'", "'rail_euler'"])


def test_internal_errors_are_one_line_with_a_hint(capsys, monkeypatch):
    from fourtrack.cli import catalog

    def broken(args):
        raise RuntimeError("something inside broke\nsecond line")

    monkeypatch.setattr(catalog, "list_catalog", broken)
    code = main(["list"])
    err = capsys.readouterr().err
    assert code == 1 and err.count("\n") == 1
    assert "internal error: RuntimeError: something inside broke" in err and "--debug" in err
    with pytest.raises(RuntimeError):
        main(["--debug", "list"])


def test_broken_pipe_is_quiet():
    import subprocess
    import sys

    exe = Path(sys.executable).with_name("fourtrack")
    proc = subprocess.run(f"'{exe}' list | head -1", shell=True, capture_output=True,
                          text=True, timeout=120)
    assert proc.stderr == "" and proc.stdout.startswith("tracks:")


# --- the Python API: the package's own exception classes, checked at construction ---------

@pytest.fixture(scope="module")
def parts():
    track = fourtrack.Track.from_catalog("rail_euler", "rail_euler_paper")
    bogie = fourtrack.Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper")
    return track, bogie, fourtrack.Train((bogie,)), fourtrack.CosineDip(-1.0, 2.0, 1e-3)


API = [
    (lambda p: fourtrack.simulate(p[0], p[2], 0.0, p[3]), InteractionError, "v = 0.0 m/s"),
    (lambda p: fourtrack.simulate(p[0], p[2], float("inf"), p[3]), InteractionError, "inf"),
    (lambda p: fourtrack.simulate(p[0], p[1], 80.0, p[3]), checks.InputTypeError,
     "Train((vehicle,))"),
    (lambda p: fourtrack.simulate(p[2], p[2], 80.0, p[3]), checks.InputTypeError,
     "track must be a Track"),
    (lambda p: fourtrack.simulate(p[0], p[2], 80.0, fourtrack.Harmonic(1.0, 1e-5)),
     checks.InputTypeError, "use steady_state"),
    (lambda p: fourtrack.simulate(p[0], p[2], 80.0, "dip"), checks.InputTypeError,
     "irregularity must be"),
    (lambda p: fourtrack.simulate(p[0], p[2], "80", p[3]), checks.InputTypeError, "v = '80'"),
    (lambda p: fourtrack.simulate(p[0], p[2], 80.0, p[3], tol=0.5), ValueError, "tol = 0.5"),
    (lambda p: fourtrack.steady_state(p[0], p[2], 80.0, p[3]), checks.InputTypeError,
     "irregularity must be a Harmonic"),
    (lambda p: fourtrack.CosineDip(-1.0, "2", 1e-3), checks.InputTypeError, "length = '2'"),
    (lambda p: fourtrack.CosineDip(-1.0, 2.0, True), checks.InputTypeError, "depth = True"),
    (lambda p: fourtrack.CosineDip(-1.0, 0.0, 1e-3), IrregularityError, "length = 0.0"),
    (lambda p: fourtrack.CosineDip(-1.0, 2.0, 0.1), IrregularityError, "slope"),
    (lambda p: fourtrack.Harmonic(-1.0, 1e-5), IrregularityError, "wavelength = -1.0"),
    (lambda p: fourtrack.Harmonic(1.0, float("nan")), IrregularityError, "amplitude = nan"),
    (lambda p: fourtrack.SampledProfile(0.0, 0.1, [1e-4]), IrregularityError, ">= 2 samples"),
    (lambda p: fourtrack.SampledProfile(0.0, "0.1", [0, 1e-4]), checks.InputTypeError,
     "dx = '0.1'"),
    (lambda p: fourtrack.WheelFlat(0.05, 0.46, depth=0.5), WheelIrregularityError,
     "not smaller than the radius"),
    (lambda p: fourtrack.WheelFlat(-0.05, 0.46), WheelIrregularityError, "length = -0.05"),
    (lambda p: fourtrack.PolygonalWheel(0, 1e-5, 0.46), WheelIrregularityError, "order = 0"),
    (lambda p: fourtrack.PolygonalWheel(3, 1.0, 0.46), WheelIrregularityError, "amplitude"),
    (lambda p: fourtrack.Train(p[1]), checks.InputTypeError, "Train((vehicle,))"),
    (lambda p: fourtrack.Train(()), TrainError, "at least one vehicle"),
    (lambda p: fourtrack.Train((p[1], "car")), checks.InputTypeError, "vehicles[1]"),
    (lambda p: fourtrack.Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper",
                                              overrides={"a": 0.0}), TrainError,
     "same place"),
    (lambda p: fourtrack.Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper",
                                              position="front"), checks.InputTypeError,
     "position = 'front'"),
    (lambda p: fourtrack.Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper",
                                              overrides={"m_w": -1.0}), ParameterError, "m_w"),
    (lambda p: p[0].receptance(np.array([1.0, np.nan]), 0.0), checks.InputValueError,
     "finite"),
    (lambda p: p[0].receptance(np.ones((2, 2)), 0.0), checks.InputValueError, "1-D"),
    (lambda p: p[0].receptance(["a"], 0.0), checks.InputTypeError, "numbers"),
    (lambda p: p[0].receptance(np.ones(2), float("nan")), ValueError, "v = nan"),
    (lambda p: fourtrack.spectrum("german_mid"), SpectrumError, "german_mid"),
]


@pytest.mark.parametrize("call, error, fragment", API)
def test_api_refuses_with_its_own_errors(parts, call, error, fragment):
    with pytest.raises(error) as info:
        call(parts)
    assert type(info.value).__module__.startswith("fourtrack"), type(info.value)
    assert fragment in str(info.value)


@pytest.mark.parametrize("argv, fragments", [
    (["receptance", "slab_track", "--parameters", "slab_track_paper", "--speeds", "0",
      "--frequencies", "10,20"], ["slab_track", "v = 0 m/s", "f = 10 to 20 Hz", "ill-conditioned"]),
    (["critical-speed", "slab_track", "--parameters", "slab_track_paper"],
     ["slab_track", "were not found", "degree 8"]),
])
def test_a_root_finder_failure_is_an_input_error_naming_the_track(monkeypatch, capsys, argv,
                                                                 fragments):
    """Poles that the root finder cannot find (a deep or ill-conditioned stack) end in exit 2
    with one line naming the track, the speed and the frequencies, not an internal error."""
    from fourtrack.runtime.track import stack

    def fail(self, degree):
        raise ArithmeticError("the poles did not converge at 1 of 2 frequencies")

    monkeypatch.setattr(stack.MovingStack, "poles", fail)
    code, err = run_cli(argv, capsys)
    assert code == 2 and "internal error" not in err, err
    for fragment in fragments:
        assert fragment in err, (fragment, err)


def test_the_critical_speed_scan_is_planned_in_time(monkeypatch, capsys):
    """The undamped track's scan is estimated before it starts and refused over the limit,
    naming the layers, the degree and the speeds, with what to change."""
    monkeypatch.setenv("FOURTRACK_MAX_MINUTES", "1e-6")
    code, err = run_cli(["critical-speed", "slab_track", "--parameters", "slab_track_paper"],
                        capsys)
    assert code == 2, err
    for fragment in ("critical-speed scan", "layers: 2", "degree in k: 8", "4001 up to 2000 m/s",
                     "FOURTRACK_MAX_MINUTES", "--speed-range"):
        assert fragment in err, (fragment, err)


def test_critical_speed_prints_no_raw_numpy_warning(capsys):
    """The dispersion view's bisection meets the undamped continued fraction's poles (a
    division by zero there, which its root test rejects): no numpy warning reaches the user."""
    from fourtrack.cli import app

    app._WARNED.clear()
    code, err = run_cli(["critical-speed", "slab_track_hbl", "--parameters",
                         "slab_track_hbl_german"], capsys)
    assert code == 0 and "warning" not in err, err
