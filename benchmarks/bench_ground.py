"""The ground under the track (soil profile 3, the ballasted track of Mezher et al.): ``K_g``
at 512 x 64 points against the adaptive ``quad_vec`` rule per point (its baseline), the moving
dead load at 10 speeds, a bogie's passage over a dip on the soil against one frequency of
Green's functions with ``K_g`` afresh at every node (its baseline), and the ground vibration
examples end to end as the command line computes them."""

from pathlib import Path

import numpy as np

import fourtrack

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _soil_and_track():
    from fourtrack.runtime.ground import track_on_ground as tog
    from fourtrack.runtime.ground.soil import load_soil
    from fourtrack.runtime.track.track import Track

    soil = load_soil("mezher_profile_3")
    track = Track.from_catalog("ballasted_track_ground", "ballasted_track_ground_mezher")
    return soil, track, tog.TrackOnGround(track, soil, 3.0)


class Stiffness:
    number, repeat, timeout = 1, 2, 600

    def setup(self):
        self.soil, _, _ = _soil_and_track()
        self.W = 2 * np.pi * np.linspace(0.1, 100.0, 512)
        self.K = np.geomspace(0.01, 20.0, 64)

    def time_fourtrack_ground_stiffness_512x64(self):
        from fourtrack.runtime.ground import stiffness

        stiffness.equivalent_stiffness(self.soil.layers, self.K[None, :], self.W[:, None], 3.0)

    def time_baseline_ground_stiffness_quad_vec_4_points(self):
        from fourtrack.runtime.ground import stiffness

        stiffness.equivalent_stiffness_quad(self.soil.layers, self.K[[3, 20, 40, 60]],
                                            self.W[[0, 100, 300, 511]], 3.0)


class DeadLoad:
    number, repeat, timeout = 1, 1, 600

    def setup(self):
        _, _, self.tg = _soil_and_track()

    def time_ground_dead_load_10_speeds(self):
        from fourtrack.runtime.ground import track_on_ground as tog

        tog.amplification(self.tg, np.linspace(20.0, 120.0, 10),
                          tog.SpeedGrid.build(self.tg, 20.0, 120.0))


class Passage:
    number, repeat, timeout = 1, 1, 900

    def setup(self):
        from fourtrack.runtime.ground import moving_green
        from fourtrack.runtime.ground import passage as ground_passage

        _, _, self.tg = _soil_and_track()
        self.gp, self.mg = ground_passage, moving_green
        bogie = fourtrack.Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper")
        self.train = fourtrack.Train((bogie,))
        self.dip = fourtrack.CosineDip(10.0, 2.0, 1e-3)
        self.xi = ground_passage.separations(self.train.wheel_positions)[0]

    def time_fourtrack_ground_passage_bogie_dip_70(self):
        self.gp.simulate(self.tg, self.train, 70.0, self.dip)

    def time_baseline_ground_green_direct_Kg_per_frequency(self):
        Om, v, tg, xi = 300.0, 70.0, self.tg, self.xi
        edges = np.unique(np.concatenate([[0.0], np.geomspace(1e-3, 40.0, 360), [Om / v]]))
        t, wt = np.polynomial.legendre.leggauss(8)
        half = 0.5 * np.diff(edges)[:, None]
        k = (0.5 * (edges[1:] + edges[:-1])[:, None] + half * t).ravel()
        wk = (half * wt).ravel()
        sum((tg.kernel(k, Om - s * v * k) * wk) @ np.exp(1j * s * np.outer(k, xi))
            for s in (1.0, -1.0))


class Studies:
    """The examples end to end, as ``fourtrack ground-vibration`` / ``critical-speed`` run them."""

    number, repeat, timeout = 1, 1, 1200

    def time_ground_vibration_3_distances_quasi_static(self):
        from fourtrack.study import ground_vibration
        from fourtrack.study.scenario import load_scenario

        ground_vibration.study(load_scenario(EXAMPLES / "soft_soil_passage.toml"))

    def time_ground_vibration_bogie_dip_70_3_distances(self):
        from fourtrack.study import ground_vibration
        from fourtrack.study.scenario import load_scenario

        ground_vibration.study(load_scenario(EXAMPLES / "ground_vibration_dip.toml"))

    def time_critical_speed_study_profile_3(self):
        from fourtrack.study import critical_speed

        soil, track, _ = _soil_and_track()
        critical_speed.study(track, soil, 3.0)
