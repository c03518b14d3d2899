"""Nonlinear contact (Hertz's law with loss of contact), as users run it.

- ``examples/wheel_flat_hertz.toml`` end to end (scenario to Dataset) beside the linear
  ``examples/wheel_flat.toml`` (the target: at most 3x);
- the ICE 3 (``ice3_8car``, 32 wheelsets coupled through the track) with a 40 mm flat on
  its leading wheel at 50 m/s on the slab track, 2 s of passage at 20 kHz (the target: at
  most 20 s and 2 GB);
- beside them the finite-element baseline of the tests (``tests/fe_contact.py``: a
  Timoshenko rail of 30 m, 0.025 m elements, Newmark, the same Hertz law) for a 50 mm flat at
  30 m/s on the quarter car, 0.03 s at 1e-5 s, against the package on the same case: both
  within 1 % of each other's peak force (the tests).
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


class WheelFlatExample:
    number, repeat, warmup_time, timeout = 1, 2, 0, 600

    def setup(self):
        from fourtrack.study import scenario

        self.linear = scenario.load_scenario(ROOT / "examples" / "wheel_flat.toml")
        self.hertz = scenario.load_scenario(ROOT / "examples" / "wheel_flat_hertz.toml")

    def time_run_linear_wheel_flat(self):
        import warnings

        from fourtrack.study import results

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            results.run(self.linear)

    def time_run_hertz_wheel_flat(self):
        from fourtrack.study import results

        results.run(self.hertz)


def _ice3_flat():
    import fourtrack

    track = fourtrack.Track.from_catalog("slab_track", "slab_track_paper")
    train = fourtrack.load_train("ice3_8car").train
    flat = fourtrack.WheelFlat(length=0.04, radius=0.46, start=1.0)
    return track, train, {0: flat}, fourtrack.hertz_coefficient(0.46, 0.30)


class TrainFlat:
    number, repeat, warmup_time, timeout = 1, 1, 0, 900

    def setup(self):
        self.args = _ice3_flat()

    def _run(self):
        import fourtrack

        track, train, wheels, C = self.args
        fourtrack.hertz_passage(track, train, 50.0, C, t_end=2.0, wheel_irregularities=wheels,
                                time_step=5e-5, tol=1e-4)

    def time_hertz_ice3_8car_flat_2s_at_20kHz(self):
        self._run()

    def peakmem_hertz_ice3_8car_flat_2s_at_20kHz(self):
        self._run()


class FiniteElementBaseline:
    number, repeat, warmup_time, timeout = 1, 1, 0, 600

    def setup(self):
        sys.path.insert(0, str(ROOT / "tests"))
        from fe_contact import MovingWheelOnRail

        import fourtrack

        self.track = fourtrack.Track.from_catalog("rail_timoshenko", "rail_timoshenko_paper",
                                                  overrides={"c_support": 5e4})
        self.vehicle = fourtrack.Vehicle.from_catalog("quarter_car_3dof",
                                                      "quarter_car_3dof_paper")
        self.train = fourtrack.Train((self.vehicle,))
        self.fe = MovingWheelOnRail(dict(self.track.params), length=30.0, h=0.025)
        self.flat = fourtrack.WheelFlat(length=0.05, radius=0.46, start=0.2)
        self.C = fourtrack.hertz_coefficient(0.46, 0.30)

    def time_baseline_fe_rail_quarter_car_flat_30_m_s(self):
        mod, p = self.vehicle.module, self.vehicle.params
        veh = (mod.mass_matrix(p), mod.damping_matrix(p), mod.stiffness_matrix(p), 2)
        self.fe.passage(veh, self.train.static_wheel_loads()[0], self.C, 30.0,
                        self.flat.profile, 0.25 / 30.0 + 0.01, 1e-5)

    def time_hertz_rail_quarter_car_flat_30_m_s(self):
        import fourtrack

        fourtrack.hertz_passage(self.track, self.train, 30.0, self.C, t_end=0.25 / 30 + 0.01,
                                wheel_irregularities={0: self.flat}, time_step=1e-5,
                                tol=1e-5)
