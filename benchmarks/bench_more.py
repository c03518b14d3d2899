"""The rest of the side-by-side harness's rows as asv benchmarks: big trains and the dense
solve they replace (each in a new process, with its peak memory), trains at tolerance 1e-6,
deep stacks (generation in a new process, receptance), sweeps on Dask and in process, trains
on the ground, ``K_g`` at 512 x 256, and ``fourtrack run`` of the soft-soil example."""

import tempfile
from pathlib import Path

import numpy as np

from .run import (
    N_FREQ,
    PASSAGE_SWEEP,
    RECEPTANCE_SWEEP,
    V,
    deep_declaration,
    deep_params,
    sweep_time,
    train_run,
)

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


class BigTrains:
    """``fourtrack-train-*`` in a new process each: ``track_seconds`` is the passage's wall
    time, ``track_peak_gib`` the process's peak memory.  32 cars (128 wheelsets) and 100
    freight wagons at the defaults; the dense m x m solve (the previous method) for 1, 2 and
    8 cars (its baseline); 1 and 2 cars at tolerance 1e-6."""

    params = ["32-cars", "100-wagons-freight", "1-car-dense", "2-cars-dense", "8-cars-dense",
              "1-car-tol-1e-6", "2-cars-tol-1e-6"]
    param_names = ["train"]
    number, repeat, timeout = 1, 1, 1800
    unit = "seconds"

    def _run(self, train):
        cars = int(train.split("-")[0])
        if "freight" in train:
            return train_run(cars, 1e-4, spacing=15.0)
        if "dense" in train:
            return train_run(cars, 1e-4, method="dense")
        return train_run(cars, 1e-6 if "1e-6" in train else 1e-4)

    def track_seconds(self, train):
        return self._run(train)["time"]

    def track_peak_gib(self, train):
        return self._run(train)["peak"] / 2 ** 30


class DeepStackGeneration:
    """``fourtrack-generate-layers-N`` (a new process: ``fourtrack generate DECL --out DIR``)
    and ``fourtrack-receptance-layers-N`` (residues, 4096 frequencies, 80 m/s)."""

    params = [4, 8, 16]
    param_names = ["layers"]
    number, repeat, timeout = 1, 1, 600

    def setup(self, n):
        self.tmp = tempfile.TemporaryDirectory()
        self.decl = Path(self.tmp.name) / f"deep{n}.toml"
        self.decl.write_text(deep_declaration(n))

    def teardown(self, n):
        self.tmp.cleanup()

    def time_generate(self, n):
        import subprocess
        import sys

        exe = Path(sys.executable).with_name("fourtrack")
        subprocess.run([str(exe), "generate", str(self.decl), "--out", self.tmp.name],
                       check=True, capture_output=True)

    def time_receptance(self, n):
        from fourtrack.runtime.catalog.models import load_track
        from fourtrack.runtime.track import receptance as rec

        module = Path(self.tmp.name) / f"deep{n}.py"
        if not module.exists():
            self.time_generate(n)
        mod = load_track(module, trusted=True)
        rec.receptance(mod, deep_params(n), 2 * np.pi * np.linspace(0.0, 2000.0, N_FREQ), V)


class Sweeps:
    """``fourtrack-sweep-*``: 10,000 receptance designs with 2 and 1 Dask workers and in this
    process; 200 passages (speed x pad stiffness) on 2 workers."""

    params = ["receptance-10000-w2", "receptance-10000-w1", "receptance-10000-w0",
              "passages-200-w2"]
    param_names = ["sweep"]
    number, repeat, timeout = 1, 1, 1800
    unit = "seconds"

    def track_seconds(self, sweep):
        workers = int(sweep[-1])
        if sweep.startswith("receptance"):
            text = RECEPTANCE_SWEEP.format(n_freq=4096, samples=10_000, batch="")
        else:
            text = PASSAGE_SWEEP.format(speeds=np.linspace(40.0, 130.0, 10).tolist(),
                                        k_pads=np.geomspace(1.5e7, 1.5e8, 20).tolist())
        with tempfile.TemporaryDirectory() as tmp:
            return sweep_time(text, workers, Path(tmp))[0]


class GroundMore:
    """``K_g`` at 512 x 256; trains of 1 and 4 cars on the ground (the table built once,
    outside); ``fourtrack run examples/soft_soil_dip.toml`` (2 speeds) as the CLI runs it."""

    number, repeat, timeout = 1, 1, 1800

    def setup(self):
        import fourtrack
        from fourtrack.runtime.ground import moving_green
        from fourtrack.runtime.ground import track_on_ground as tog
        from fourtrack.runtime.ground.soil import load_soil

        self.soil = load_soil("mezher_profile_3")
        track = fourtrack.Track.from_catalog("ballasted_track_ground",
                                             "ballasted_track_ground_mezher")
        self.tg = tog.TrackOnGround(track, self.soil, 3.0)
        self.table = moving_green.stiffness_table(self.tg)
        self.dip = fourtrack.CosineDip(10.0, 2.0, 1e-3)
        self.trains = {cars: fourtrack.Train(tuple(
            fourtrack.Vehicle.from_catalog("car_10dof", "car_10dof_paper_table3", 25.0 * i)
            for i in range(cars))) for cars in (1, 4)}

    def time_ground_stiffness_512x256(self):
        from fourtrack.runtime.ground import stiffness

        W = 2 * np.pi * np.linspace(0.1, 100.0, 512)
        K = np.geomspace(0.01, 20.0, 256)
        stiffness.equivalent_stiffness(self.soil.layers, K[None, :], W[:, None], 3.0)

    def time_ground_passage_1_car_dip_70(self):
        from fourtrack.runtime.ground import passage as ground_passage

        ground_passage.simulate(self.tg, self.trains[1], 70.0, self.dip, table=self.table)

    def time_ground_passage_4_cars_dip_70(self):
        from fourtrack.runtime.ground import passage as ground_passage

        ground_passage.simulate(self.tg, self.trains[4], 70.0, self.dip, table=self.table)

    def time_ground_run_soft_soil_dip_2_speeds(self):
        from fourtrack.study import results
        from fourtrack.study.scenario import load_scenario

        scen = load_scenario(EXAMPLES / "soft_soil_dip.toml")
        results.run(scen, plan=results.plan_passages(scen))
