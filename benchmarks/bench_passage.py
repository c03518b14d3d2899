"""Passages at the sizes users run, through the public API only (so that any two commits
compare): the paper's Fig. 7 bogie over the 2 m dip at 80 m/s, with and without the fixed
point ``x = 0``, at the default tolerance and at 1e-6; whole trains of the catalog car."""

from pathlib import Path

import fourtrack


def _track_and_bogie():
    track = fourtrack.Track.from_catalog("slab_track", "slab_track_paper")
    bogie = fourtrack.Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper")
    return track, fourtrack.Train((bogie,)), fourtrack.CosineDip(-1.0, 2.0, 1e-3)


class Fig7Passage:
    """``fourtrack-fig7-passage``: ``simulate`` of the Fig. 7 bogie, as a user calls it."""

    params = (["no-point", "fixed-point-x0"], [1e-4, 1e-6])
    param_names = ["output", "tolerance"]
    number, repeat, warmup_time, timeout = 1, 3, 0, 300

    def setup(self, output, tolerance):
        self.track, self.train, self.dip = _track_and_bogie()
        self.points = [0.0] if output == "fixed-point-x0" else []

    def time_simulate(self, output, tolerance):
        fourtrack.simulate(self.track, self.train, 80.0, self.dip, points=self.points,
                           tol=tolerance)


def _fig7_scenario() -> str:
    try:
        from fourtrack.study import paper
    except ImportError:                       # the layout before the subpackages
        from fourtrack import paper
    return paper.SCENARIOS[7]


class Fig7EndToEnd:
    """``fourtrack-fig7-end-to-end``: the paper's Fig. 7 scenario (fixed point and snapshot),
    scenario in, Dataset out, in process and as ``fourtrack run`` in a new process."""

    number, repeat, warmup_time, timeout = 1, 3, 0, 300

    def setup(self):
        self.path = Path("/tmp/fourtrack-asv-fig7.toml")
        self.path.write_text(_fig7_scenario())

    def time_warm(self):
        fourtrack.run_scenario(self.path)

    def time_cold(self):
        """``fourtrack run --format json`` in a new process."""
        import subprocess
        import sys

        exe = Path(sys.executable).with_name("fourtrack")
        subprocess.run([str(exe), "run", str(self.path), "--format", "json"], check=True,
                       capture_output=True)


class Trains:
    """``fourtrack-train-N-wheelsets``: whole trains of the catalog car (Table 3 bogies, cars
    26.4 m apart) at 80 m/s over a 2 m, 1 mm dip, at the defaults, with and without a fixed
    point."""

    params = ([1, 2, 8], [False, True])
    param_names = ["cars", "fixed_point"]
    number, repeat, warmup_time, timeout = 1, 2, 0, 600

    def setup(self, cars, fixed_point):
        self.track = fourtrack.Track.from_catalog("slab_track", "slab_track_paper")
        self.train = fourtrack.Train(tuple(
            fourtrack.Vehicle.from_catalog("car_10dof", "car_10dof_paper_table3", 26.4 * i)
            for i in range(cars)))
        self.dip = fourtrack.CosineDip(1.0, 2.0, 1e-3)
        self.points = [1.0] if fixed_point else []

    def time_simulate(self, cars, fixed_point):
        fourtrack.simulate(self.track, self.train, 80.0, self.dip, points=self.points)

    def peakmem_simulate(self, cars, fixed_point):
        fourtrack.simulate(self.track, self.train, 80.0, self.dip, points=self.points)


ICE3_DIP = """train = "ice3_8car"
[track]
model = "slab_track"
parameters = "slab_track_paper"
[motion]
speed = 83.333333
[irregularity]
type = "cosine_dip"
start = -1.0
length = 2.0
depth = 1.0e-3
"""


class RealTrain:
    """``fourtrack-ice3-8car-300kmh``: the ICE 3 by name (32 axles, 200.3 m) at 300 km/h over
    the 2 m dip on the slab track, at the defaults: the solve (``simulate``), ``fourtrack
    run`` end to end in a new process as typed (the table; the issue's target, <= 3 s) and
    with ``--out`` (files and figures included)."""

    number, repeat, warmup_time, timeout = 1, 2, 0, 600

    def setup(self):
        if not hasattr(fourtrack, "load_train"):
            raise NotImplementedError("no train presets before this commit")
        self.path = Path("/tmp/fourtrack-asv-ice3.toml")
        self.path.write_text(ICE3_DIP)
        self.track = fourtrack.Track.from_catalog("slab_track", "slab_track_paper")
        self.train = fourtrack.load_train("ice3_8car").train

    def time_simulate(self):
        fourtrack.simulate(self.track, self.train, 83.333333, fourtrack.CosineDip(-1.0, 2.0,
                                                                                   1e-3))

    def time_run_cli_defaults(self):
        import subprocess
        import sys

        exe = Path(sys.executable).with_name("fourtrack")
        subprocess.run([str(exe), "run", str(self.path)], check=True, capture_output=True)

    def time_run_cli(self):
        import subprocess
        import sys
        import tempfile

        exe = Path(sys.executable).with_name("fourtrack")
        with tempfile.TemporaryDirectory() as out:
            subprocess.run([str(exe), "run", str(self.path), "--out", out, "--force"],
                           check=True, capture_output=True)


class Imports:
    """``fourtrack-import-*``: import time of the runtime and of the command line (a new
    process each; sympy must not be imported)."""

    def timeraw_import_runtime(self):
        return "import fourtrack; fourtrack.simulate, fourtrack.Track"

    def timeraw_import_cli(self):
        return "import fourtrack.cli"
