"""The command line end to end, in a subprocess: JSON against the runtime and closed forms."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fourtrack.runtime.passage.simulation import simulate
from fourtrack.study import results
from fourtrack.study.scenario import load_scenario

# A small study that runs in a few seconds: Euler-Bernoulli rail on pads, quarter car,
# a 5 m dip; tolerance 1e-4 keeps the grid small.
SMALL = """\
[track]
model = "rail_euler"
parameters = "rail_euler_paper"
[[vehicles]]
model = "quarter_car_3dof"
parameters = "quarter_car_3dof_paper"
position = 0.0
[motion]
speed = {speed}
[irregularity]
type = "cosine_dip"
start = -2.0
length = 5.0
depth = 1.0e-3
[output]
points = [0.0, 1.5]
tolerance = 1.0e-4
"""


def fourtrack(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).with_name("fourtrack")
    return subprocess.run([str(exe), *args], cwd=cwd, capture_output=True, text=True,
                          timeout=600)


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("small")
    (folder / "small.toml").write_text(SMALL.format(speed=60.0))
    proc = fourtrack("run", "small.toml", "--format", "json", "--out", "out", cwd=folder)
    assert proc.returncode == 0, proc.stderr
    return folder, json.loads(proc.stdout)


def test_run_json_keys_and_shapes(small_run):
    _, out = small_run
    n = len(out["time_s"])
    assert n > 100 and out["speed_m_s"] == 60.0
    assert [w["position_m"] for w in out["wheels"]] == [0.0]
    for key in ("contact_force_N", "displacement_m", "rail_displacement_m", "irregularity_m"):
        assert len(out["wheels"][0][key]) == n
    assert [p["x_m"] for p in out["points"]] == [0.0, 1.5]
    for p in out["points"]:
        assert len(p["rail_displacement_m"]) == n and len(p["rail_dead_load_m"]) == n


def test_run_json_matches_runtime_api(small_run):
    folder, out = small_run
    sc = load_scenario(folder / "small.toml")
    sim = simulate(sc.track, sc.train, 60.0, sc.irregularity, points=[0.0, 1.5], tol=1e-4,
                   **results.common_time(sc))
    t = np.array(out["time_s"])
    sel = np.isin(np.round(sim.time / sim.grid.dt), np.round(t / sim.grid.dt))
    assert sel.sum() == t.size
    np.testing.assert_allclose(out["wheels"][0]["contact_force_N"], sim.contact_force[sel, 0],
                               rtol=0, atol=1e-9 * np.abs(sim.contact_force).max())
    got = np.array(out["points"][1]["rail_displacement_m"], dtype=float)  # None -> nan
    np.testing.assert_allclose(got, sim.point_displacement[sel, 1], rtol=0, atol=1e-15,
                               equal_nan=True)


def test_run_json_against_closed_forms(small_run):
    _, out = small_run
    t = np.array(out["time_s"])
    w = out["wheels"][0]
    # the profile under the wheel is the cosine dip written out by hand at x = v t
    x = 60.0 * t
    u = (x + 2.0) / 5.0
    dip = np.where((u >= 0) & (u <= 1), 1e-3 * (1 - np.cos(2 * np.pi * u)) / 2, 0.0)
    np.testing.assert_allclose(w["irregularity_m"], dip, rtol=0, atol=1e-15)
    # the contact restriction (eq. 23): wheel = rail + dw, to the run's tolerance
    gap = np.array(w["displacement_m"]) - np.array(w["rail_displacement_m"]) - dip
    assert np.abs(gap).max() < 1e-4 * 1e-3
    # the static load is the weight of the quarter car (Table 2 masses, g = 9.81)
    assert w["static_load_N"] == pytest.approx((880.0 + 745.0 + 5075.0) * 9.81, rel=1e-12)


def test_dead_load_at_walking_pace_is_hetenyi(tmp_path):
    # at v = 0.5 m/s the moving dead load is the static deflection of an Euler-Bernoulli
    # beam on a Winkler foundation (Hetenyi 1946), w = P beta / (2 k) exp(-beta |xi|)
    # (cos beta xi + sin beta |xi|), beta = (k / 4 EI)^1/4, xi = x - v t; speed and damping
    # change it by (v/v_cr)^2 ~ 1e-6 and v c beta / k ~ 1e-4
    (tmp_path / "slow.toml").write_text(SMALL.format(speed=0.5))
    proc = fourtrack("run", "slow.toml", "--format", "json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    t = np.array(out["time_s"])
    P, k, EI = out["wheels"][0]["static_load_N"], 3.3e7, 6.405e6
    beta = (k / (4 * EI)) ** 0.25
    w0 = P * beta / (2 * k)
    xi = np.abs(1.5 - 0.5 * t)
    hetenyi = w0 * np.exp(-beta * xi) * (np.cos(beta * xi) + np.sin(beta * xi))
    np.testing.assert_allclose(out["points"][1]["rail_dead_load_m"], hetenyi, rtol=0,
                               atol=2e-4 * w0)
    assert out["wheels"][0]["rail_dead_load_m"] == pytest.approx(w0, rel=2e-4)


def test_receptance_json_is_beam_on_kelvin_voigt_foundation(tmp_path):
    # v = 0: (1/2pi) ∫ dk / (EI k^4 + s) = 1 / (2 sqrt(2) EI a^3), a = (s / EI)^(1/4),
    # s = k + i Omega c - rhoA Omega^2 (principal root; damping keeps s off the negative axis)
    f = [1.0, 10.0, 100.0, 1000.0]
    proc = fourtrack("receptance", "rail_euler", "--parameters", "rail_euler_paper",
                     "--speeds", "0,80", "--frequencies", ",".join(map(str, f)),
                     "--format", "json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["frequency_hz"] == f and out["speed_m_s"] == [0.0, 80.0]
    Om = 2 * np.pi * np.array(f)
    s = 3.3e7 + 1j * Om * 5.0e3 - 59.982 * Om**2
    a = (s / 6.405e6) ** 0.25
    ref = 1 / (2 * np.sqrt(2) * 6.405e6 * a**3)
    got = np.array(out["receptance_real"][0]) + 1j * np.array(out["receptance_imag"][0])
    np.testing.assert_allclose(got, ref, rtol=1e-10)
    assert len(out["receptance_real"][1]) == 4


def test_receptance_range_writes_figure(tmp_path):
    proc = fourtrack("receptance", "slab_track", "--parameters", "slab_track_paper",
                     "--speeds", "0,80", "--frequency-range", "1", "2000", "300", "--log",
                     "--out", "rec", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "rec" / "receptance.png").stat().st_size > 20_000
    assert (tmp_path / "rec" / "receptance.nc").stat().st_size > 5_000
    rows = np.loadtxt(tmp_path / "rec" / "receptance.csv", delimiter=",", skiprows=1)
    assert rows.shape == (300, 5)


def test_run_writes_figures_and_data(small_run):
    folder, _ = small_run
    out = folder / "out"
    for name, size in (("passage_v60.png", 30_000), ("results.nc", 10_000),
                       ("passage_v60.csv", 10_000), ("scenario.toml", 100)):
        assert (out / name).stat().st_size > size, name
    import xarray as xr

    with xr.open_dataset(out / "results.nc", engine="scipy") as ds:
        assert ds.contact_force.attrs["units"] == "N"
        assert set(ds.contact_force.dims) == {"speed", "time", "wheel"}


@pytest.mark.parametrize("args, message", [
    (("run", "missing.toml"), "missing.toml: cannot read the scenario"),
    (("receptance", "slab_track", "--parameters", "slab_track_paper", "--speeds", "0,x",
      "--frequencies", "1"), "--speeds = '0,x': expected comma-separated numbers"),
    (("receptance", "slab_track", "--parameters", "slab_track_paper"),
     "give exactly one of --frequencies"),
    (("receptance", "slab_track", "--parameters", "nope", "--frequencies", "1"),
     "unknown parameter set 'nope'"),
    (("receptance", "slab_track", "--parameters", "slab_track_paper", "--frequencies", "1",
      "--override", "c_pad=abc"), "--override 'c_pad=abc': expected NAME=VALUE"),
    (("receptance", "slab_track", "--parameters", "slab_track_paper", "--frequencies", "1",
      "--override", "EI_slab=-1"), "EI_slab = -1.0"),
    (("receptance", "slab_track", "--parameters", "slab_track_paper",
      "--frequency-range", "0", "100", "10", "--log"), "--log needs FMIN > 0"),
])
def test_bad_input_exits_2_with_message(tmp_path, args, message):
    proc = fourtrack(*args, cwd=tmp_path)
    assert proc.returncode == 2
    assert message in proc.stderr
    assert "Traceback" not in proc.stderr


def test_bad_scenario_writes_nothing(tmp_path):
    (tmp_path / "bad.toml").write_text(SMALL.format(speed=60.0).replace(
        "tolerance = 1.0e-4", "tolerance = 1.0e-4\nf_max = 5.0"))
    proc = fourtrack("run", "bad.toml", "--out", "out", cwd=tmp_path)
    assert proc.returncode == 2
    assert "f_max = 5 Hz is too coarse" in proc.stderr
    assert not (tmp_path / "out").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_list_parameters_names_every_parameter(tmp_path):
    proc = fourtrack("list", "--parameters", "slab_track_paper", cwd=tmp_path)
    assert proc.returncode == 0
    for name in ("EI_rail", "c_pad", "EI_slab", "k_subgrade"):
        assert f"  {name} " in proc.stdout
    proc = fourtrack("list", cwd=tmp_path)
    assert "slab_track" in proc.stdout and "bogie_5dof_paper" in proc.stdout


def test_list_names_the_spectra_a_scenario_accepts(tmp_path):
    """Every spectrum ``fourtrack list`` prints is one a scenario's ``[spectrum] name`` takes
    (typed here: the six FRA classes and the two German levels)."""
    from fourtrack.runtime.excitation.spectra import builtin

    proc = fourtrack("list", cwd=tmp_path)
    listed = proc.stdout.split("irregularity spectra")[1].split("\n")[1:]
    section = []
    for line in listed:          # the section's indented lines, up to the next heading
        if line and not line.startswith(" "):
            break
        section.append(line)
    names = [line.split()[0] for line in section if line.strip()]
    assert names == [f"fra_class_{c}" for c in range(1, 7)] + ["german_low", "german_high"]
    for name in names:
        assert builtin(name).name == name


def test_version_is_the_installed_distribution(tmp_path):
    from importlib.metadata import version

    proc = fourtrack("--version", cwd=tmp_path)
    assert proc.returncode == 0
    assert proc.stdout.strip() == f"fourtrack {version('fourtrack')}"


def test_paper_reproduces_figures_5_to_7(tmp_path):
    proc = fourtrack("paper", "--out", "paper", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "paper"
    for name in ("fig5_receptance", "fig6_passage", "fig7_passage", "fig6_snapshot",
                 "fig7_snapshot"):
        assert (out / f"{name}.png").stat().st_size > 30_000, name
    for name in ("fig5_receptance.nc", "fig5_receptance.csv", "fig6.nc", "fig7.nc",
                 "fig7_passage_v80.csv", "fig7.toml", "summary.txt"):
        assert (out / name).stat().st_size > 300, name
    assert "Fig. 7" in proc.stdout and "contact residual" in proc.stdout
    import xarray as xr

    with xr.open_dataset(out / "fig7.nc", engine="scipy") as ds:
        d = ds.isel(speed=0).load()
    # the paper's text: the second wheelset reaches the dip at t = 0.01875 s, yet it carries
    # dynamic force before that (interaction through track and bogie)
    before = d.contact_force.isel(wheel=1).where(d.time < 0.01875, drop=True)
    assert np.abs(before).max() > 0.01 * np.abs(d.contact_force.isel(wheel=1)).max()
    assert float(d.contact_residual) < 1e-4 * 1e-3
    # the printed summary is the data: peak |N| per wheel (kN, 2 decimals), static load,
    # residual, as in the netCDF file
    import re

    line = next(x for x in proc.stdout.splitlines() if x.startswith("Fig. 7"))
    peaks, static, residual = re.match(r"Fig\. 7\s+\[([^\]]*)\]\s+(\S+)\s+(\S+)", line).groups()
    np.testing.assert_allclose([float(p) for p in peaks.split(",")],
                               np.abs(d.contact_force).max("time").values / 1e3, atol=0.006)
    assert float(static) == pytest.approx(float(d.static_load[0]) / 1e3, abs=0.006)
    assert float(residual) == pytest.approx(float(d.contact_residual), rel=0.01)
    # the same study from the written scenario file gives the same forces
    proc = fourtrack("run", str(out / "fig7.toml"), "--format", "json", cwd=tmp_path)
    again = json.loads(proc.stdout)
    np.testing.assert_allclose(again["wheels"][1]["contact_force_N"],
                               d.contact_force.isel(wheel=1).values, rtol=0, atol=1e-6)


def test_run_spectrum_json_rms_of_the_profile_is_its_band_variance(tmp_path):
    from fourtrack.runtime.excitation.spectra import builtin

    text = SMALL.format(speed=50.0).split("[irregularity]")[0] + (
        '[spectrum]\nname = "fra_class_6"\nwavelength_range = [2.0, 30.0]\n')
    (tmp_path / "rnd.toml").write_text(text)
    proc = fourtrack("run", "rnd.toml", "--format", "json", "--out", "rnd", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    st = json.loads(proc.stdout)["stationary"]
    ref = np.sqrt(builtin("fra_class_6").variance(2 * np.pi / 30, 2 * np.pi / 2))
    assert st["rms_irregularity_m"][0] == pytest.approx(ref, rel=1e-4)
    assert len(st["rms_contact_force_N"][0]) == 1 and st["rms_contact_force_N"][0][0] > 0
    assert len(st["psd_contact_force_N2_per_Hz"][0][0]) == len(st["psd_frequency_hz"])
    assert (tmp_path / "rnd" / "stationary.png").stat().st_size > 30_000
    # every vehicle DOF: the quarter car's wheel DOF is the wheel; the suspension filters the
    # body's motion at these wavelengths (2-30 m at 50 m/s: 1.7-25 Hz, above the body modes)
    assert st["vehicle_dofs"][-1].endswith("wheel.heave")
    rms = st["rms_vehicle_displacement"][0]
    assert rms[-1] == pytest.approx(st["rms_wheel_displacement_m"][0][0], rel=1e-12)
    assert rms[0] < rms[-1]


def test_progress_bar_only_on_a_terminal():
    import io

    from fourtrack.progress import Progress

    class Tty(io.StringIO):
        def isatty(self):
            return True

    pipe, tty = io.StringIO(), Tty()
    for stream in (pipe, tty):
        with Progress(2, "speeds", "speed", stream=stream) as bar:
            bar.step("v = 40 m/s")
            bar.step("v = 80 m/s")
    assert pipe.getvalue() == ""
    last = tty.getvalue().rsplit("\r", 1)[-1]
    assert last.startswith("speeds: 100%") and "2/2" in last and "v = 80 m/s" in last
    assert tty.getvalue().endswith("\n")


def test_receptance_of_a_declaration_equals_the_catalog_module(capsys):
    """`fourtrack receptance DECL.toml` derives the declaration (once, into the cache) and
    gives the catalog module's numbers: the same topology, derived twice."""
    from fourtrack.cli import main
    from fourtrack.derive.generate import CATALOG

    args = ["--parameters", "rail_euler_paper", "--speeds", "0,50", "--frequencies",
            "10,100,1000", "--format", "json"]
    assert main(["receptance", str(CATALOG / "tracks" / "rail_euler.toml"), *args]) == 0
    declared = json.loads(capsys.readouterr().out)
    assert main(["receptance", "rail_euler", *args]) == 0
    catalog = json.loads(capsys.readouterr().out)
    for key in ("receptance_real", "receptance_imag"):
        np.testing.assert_allclose(declared[key], catalog[key], rtol=1e-12, atol=0)


def test_results_record_every_parameter_value_and_its_origin(tmp_path):
    """Provenance: the receptance's netCDF and JSON name the override and hold every value
    with its unit and origin; the values not overridden are the preset file's (read here
    with tomllib, not through the package)."""
    import json
    import tomllib

    import xarray as xr

    root = Path(__file__).resolve().parents[1]
    preset = tomllib.loads((root / "runtime" / "catalog" / "presets" / "slab_track_paper.toml").read_text())
    args = ("receptance", "slab_track", "--parameters", "slab_track_paper",
            "--frequencies", "10,100", "--override", "c_pad=5e4")
    assert fourtrack(*args, "--out", "out", cwd=tmp_path).returncode == 0
    with xr.open_dataset(tmp_path / "out" / "receptance.nc") as ds:
        attrs = dict(ds.attrs)
    assert attrs["track_parameters"] == "slab_track_paper + override c_pad=50000"
    proc = fourtrack(*args, "--format", "json", cwd=tmp_path)
    for values in (json.loads(attrs["track_parameter_values"]),
                   json.loads(proc.stdout)["parameters"]["track"]):
        by_name = {p["name"]: p for p in values}
        assert set(by_name) == set(preset["parameters"])
        assert by_name["c_pad"] == {"name": "c_pad", "value": 5e4, "unit": "N s/m^2",
                                    "from": "override"}
        for name, entry in preset["parameters"].items():
            if name != "c_pad":
                assert by_name[name] == {"name": name, "value": entry["value"],
                                         "unit": entry["unit"], "from": "slab_track_paper"}


def test_decay_dispersion_fit_commands(tmp_path):
    """The three track-at-rest commands: JSON keys of the interface, and the fit recovers a
    pad stiffness from a receptance file written by ``fourtrack receptance`` itself."""
    from fourtrack.runtime.track.track import Track

    def run(*argv):
        out = subprocess.run([sys.executable, "-m", "fourtrack.cli", *argv],
                             capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout)

    from importlib import resources

    import jsonschema

    def schema(name):
        return json.loads((resources.files("fourtrack") / "schemas" / name).read_text())

    d = run("decay", "rail_euler", "--parameters", "rail_euler_paper", "--format", "json")
    jsonschema.validate(d, schema("decay.schema.json"))
    for key in ("band_centre_hz", "decay_rate_db_per_m", "exact_decay_db_per_m",
                "iso3095_limit_db_per_m", "passes"):
        assert len(d[key]) == 18, key
    q = run("dispersion", "rail_euler", "--parameters", "rail_euler_paper",
            "--frequency-range", "10", "1000", "5", "--format", "json")
    assert np.shape(q["wavenumber_real_rad_per_m"]) == (5, 2)
    jsonschema.validate(q, schema("dispersion.schema.json"))
    rec = run("receptance", "rail_euler", "--parameters", "rail_euler_paper",
              "--frequency-range", "5", "2000", "200", "--log", "--format", "json")
    path = tmp_path / "measured.csv"
    path.write_text("frequency_hz,receptance_real,receptance_imag\n" + "".join(
        f"{f!r},{a!r},{b!r}\n" for f, a, b in zip(rec["frequency_hz"], rec["receptance_real"][0],
                                                  rec["receptance_imag"][0], strict=True)))
    fit = run("fit", "rail_euler", "--parameters", "rail_euler_paper", "--override",
              "k_support=1.5e8", "--receptance", str(path), "--free", "k_support",
              "--format", "json")
    jsonschema.validate(fit, schema("fit.schema.json"))
    k = Track.from_catalog("rail_euler", "rail_euler_paper").params["k_support"]
    assert fit["converged"] and fit["parameters"]["k_support"] == pytest.approx(k, rel=1e-6)
    assert set(fit) >= {"parameters", "standard_errors", "cost", "n_evaluations", "converged"}
    bad = subprocess.run([sys.executable, "-m", "fourtrack.cli", "fit", "rail_euler",
                          "--parameters", "rail_euler_paper", "--receptance", str(path),
                          "--free", "k_nothing"], capture_output=True, text=True)
    assert bad.returncode == 2 and "k_nothing" in bad.stderr
