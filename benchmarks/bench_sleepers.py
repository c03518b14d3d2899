"""The rail on discrete sleepers (``rail_on_sleepers_uic60``): the receptance at rest over a
sleeper and at mid-span (4096 frequencies, exact residues) beside a finite-element rail of
240 bays at the same accuracy (Richardson of 48 and 96 elements a bay, timed on 8
frequencies and scaled to 4096); the moving harmonic load with its Floquet harmonics
``n = -2 .. 2`` (4096 frequencies, one speed, the default tolerance 1e-6; residues beside the
quadrature alone and the time-domain finite-element rail); the deflection under a moving
constant load at 32 positions across a bay with its profile (``fourtrack moving-load``'s work
for one speed, beside the finite-element rail); the steady sleeper-passing forces; a bogie
over a rail dip on the sleepers in time, beside the finite-element rail; the bay-averaged
PSDs over a random profile."""

import sys
from pathlib import Path

import numpy as np

from .run import N_FREQ


def _track():
    from fourtrack.runtime.sleepers.track import SleeperTrack

    return SleeperTrack.from_catalog("rail_on_sleepers", "rail_on_sleepers_uic60")


class Rest:
    def setup(self):
        self.track = _track()
        self.Om = 2 * np.pi * np.linspace(5.0, 5000.0, N_FREQ)

    def time_fourtrack_rest_receptance_4096_two_positions(self):
        self.track.receptance(self.Om, 0.0)
        self.track.receptance(self.Om, self.track.spacing / 2)


class RestFiniteElement:
    """``track_baseline_*``: the finite-element rail of ``tests/fe_rail.py`` (two meshes and
    Richardson, both positions), timed on 8 frequencies and scaled to 4096."""

    number, repeat, timeout = 1, 1, 900
    unit = "seconds"

    def setup(self):
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        from fe_rail import FiniteRail

        p = _track().params
        self.meshes = [FiniteRail(p, n_bays=120, per_bay=n) for n in (48, 96)]
        self.Om = 2 * np.pi * np.linspace(5.0, 5000.0, 8)

    def track_baseline_finite_element_240_bays_scaled_to_4096(self):
        import time

        t = time.perf_counter()
        for fe in self.meshes:
            for w in self.Om:
                fe.receptance(w, [(0.0, 0.0), (0.3, 0.3)])
        return (time.perf_counter() - t) * N_FREQ / self.Om.size


class Moving:
    """The default (residues at the moving Floquet poles, the quadrature where a frequency's
    poles are not confirmed complete) at 30, 80 and 120 m/s, beside the quadrature alone (the
    former default, the test's second method) at 30 m/s; the share of frequencies done by
    residues and the largest error estimate."""

    number, repeat, timeout = 1, 2, 900

    def setup(self):
        self.track = _track()
        self.Om = 2 * np.pi * np.linspace(0.0, 5000.0, N_FREQ)

    def time_fourtrack_moving_harmonics_4096_at_30_m_s(self):
        self.track.moving_receptance(self.Om, 30.0, 0.0)

    def time_fourtrack_moving_harmonics_4096_at_80_m_s(self):
        self.track.moving_receptance(self.Om, 80.0, 0.0)

    def time_fourtrack_moving_harmonics_4096_at_120_m_s(self):
        self.track.moving_receptance(self.Om, 120.0, 0.0)

    def time_baseline_quadrature_moving_harmonics_4096_at_30_m_s(self):
        self.track.moving_receptance(self.Om, 30.0, 0.0, method="quadrature")

    def track_moving_harmonics_largest_relative_error_estimate(self):
        out = self.track.moving_receptance(self.Om, 30.0, 0.0)
        return float(np.max(out.error / np.max(np.abs(out.values), axis=1)))

    def track_moving_harmonics_share_by_residues_30_m_s(self):
        return float(np.mean(self.track.moving_receptance(self.Om, 30.0, 0.0).poles > 0))

    def track_moving_harmonics_share_by_residues_80_m_s(self):
        return float(np.mean(self.track.moving_receptance(self.Om, 80.0, 0.0).poles > 0))

    def track_moving_harmonics_share_by_residues_120_m_s(self):
        return float(np.mean(self.track.moving_receptance(self.Om, 120.0, 0.0).poles > 0))

    def track_moving_harmonics_smallest_reported_over_true_error_60_m_s(self):
        # the reported error is an estimate: its smallest ratio to the true error (against
        # the quadrature at 1e-10) over 161 frequencies to 5 kHz, the load 0.45 m past a
        # sleeper (below 1: the estimate fell short somewhere)
        f = 2 * np.pi * np.linspace(3.0, 4999.0, 161)
        ref = self.track.moving_receptance(f, 60.0, 0.45, epsrel=1e-10, method="quadrature")
        out = self.track.moving_receptance(f, 60.0, 0.45)
        true = np.abs(out.values - ref.values).max(axis=1)
        by_residues = out.poles > 0
        return float(np.min(out.error[by_residues] / true[by_residues]))

    def time_fourtrack_moving_load_32_positions_and_profile_one_speed(self):
        from fourtrack.study.sleepers import moving_load_json

        moving_load_json(self.track, [30.0], 32)


class MovingFiniteElement:
    """``track_baseline_*``: the moving loads on the time-domain finite-element rail of
    ``tests/fe_rail.py`` at the tests' settings (120 bays, 24 elements a bay, Newmark at 32
    steps an element, 20 bays run): the harmonic load at 410 Hz and 30 m/s, one frequency
    (its ``W_0`` within 6e-3, the sidebands within 2e-4 of ``W_0``), scaled to 4096; the
    constant load at 30 m/s (24 positions a bay under the load, within 1.5e-4; no profile)."""

    number, repeat, timeout = 1, 1, 900
    unit = "seconds"

    def setup(self):
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        from fe_rail import MovingFiniteRail

        self.fe = MovingFiniteRail(_track().params, n_bays=60, per_bay=24)

    def track_baseline_finite_element_moving_harmonic_one_frequency_scaled_to_4096(self):
        import time

        t = time.perf_counter()
        self.fe.moving_harmonic_load(30.0, 410.0, 20)
        return (time.perf_counter() - t) * N_FREQ

    def track_baseline_finite_element_moving_constant_load_one_speed(self):
        import time

        t = time.perf_counter()
        self.fe.moving_constant_load(30.0, -6.0, 20)
        return time.perf_counter() - t


class Passing:
    """``fourtrack sleeper-passing``'s work at the defaults (``f_max`` 2500 Hz): the paper's
    bogie at 80 m/s (19 harmonics) and the four-car Manchester benchmark train (16 wheels,
    63 offsets between them) at 80 m/s."""

    number, repeat, timeout = 1, 1, 900

    def setup(self):
        from fourtrack.runtime.vehicle.formation import load_train
        from fourtrack.runtime.vehicle.train import Train, Vehicle

        self.track = _track()
        self.bogie = Train([Vehicle.from_catalog("bogie_5dof_hertz", "bogie_5dof_hertz_paper")])
        self.train = load_train("manchester_benchmark_train").train

    def time_fourtrack_sleeper_passing_bogie_80_m_s(self):
        from fourtrack.runtime.sleepers.passage import sleeper_passing

        sleeper_passing(self.track, self.bogie, 80.0)

    def time_fourtrack_sleeper_passing_4_car_train_80_m_s(self):
        from fourtrack.runtime.sleepers.passage import sleeper_passing

        sleeper_passing(self.track, self.train, 80.0)


class PassingFiniteElement:
    """``track_baseline_*``: the same bogie on the time-domain finite-element rail of
    ``tests/fe_rail.py`` (120 bays, 24 elements a bay, 16 bays run from the static state:
    the test's settings, which meet the Floquet solution to about 1 %)."""

    number, repeat, timeout = 1, 1, 900
    unit = "seconds"

    def setup(self):
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        from fe_rail import BogieOnFiniteRail

        from fourtrack.runtime.vehicle.train import Vehicle

        self.fe = BogieOnFiniteRail(_track().params, n_bays=60, per_bay=24)
        self.q = dict(Vehicle.from_catalog("bogie_5dof_hertz", "bogie_5dof_hertz_paper").params)

    def track_baseline_finite_element_bogie_16_bays_80_m_s(self):
        import time

        t = time.perf_counter()
        self.fe.passage(self.q, 80.0, -8 * self.fe.d, 16, sub=8)
        return time.perf_counter() - t


class DipPassage:
    """A rail dip on the sleepers in time (``sleeper_track_passage`` at its defaults: four
    Floquet harmonics, 0.1 s of memory, dt = 1e-4 s, linear springs): the paper's bogie at
    80 m/s over a 0.3 mm, 2 m cosine dip, 0.33 s of passage; beside it
    ``track_baseline_*``: the finite-element rail of ``tests/fe_rail.py`` over the same dip
    (90 bays, 24 elements a bay, 44 bays run from its static state: the test's settings, 1.5
    to 1.8 % from it); and the four-car Manchester benchmark train and the eight-car ICE 3
(the issue's whole train) over the same dip."""

    number, repeat, timeout = 1, 1, 900
    unit = "seconds"

    def setup(self):
        from fourtrack.runtime.excitation.irregularity import CosineDip
        from fourtrack.runtime.vehicle.train import Train, Vehicle

        self.track = _track()
        self.vehicle = Vehicle.from_catalog("bogie_5dof_hertz", "bogie_5dof_hertz_paper")
        self.bogie = Train([self.vehicle])
        self.dip = CosineDip(start=2.0, length=2.0, depth=3e-4)

    def time_fourtrack_bogie_over_2_m_dip_80_m_s_on_sleepers(self):
        from fourtrack.runtime.contact.sleepers import sleeper_track_passage

        sleeper_track_passage(self.track, self.bogie, 80.0, self.dip, t_end=0.195)

    def time_fourtrack_4_car_train_over_2_m_dip_80_m_s_on_sleepers_hertz(self):
        from fourtrack.runtime.contact.hertz import hertz_coefficient
        from fourtrack.runtime.contact.sleepers import sleeper_track_passage
        from fourtrack.runtime.vehicle.formation import load_train

        # a whole train (16 wheels, 63 distances between them): its rigid wheels need
        # Hertz's law, at the defaults otherwise
        sleeper_track_passage(self.track, load_train("manchester_benchmark_train").train, 80.0,
                              self.dip, law="hertz", coefficient=hertz_coefficient(0.46, 0.3))

    def time_fourtrack_ice3_8car_over_2_m_dip_80_m_s_on_sleepers_hertz(self):
        from fourtrack.runtime.contact.hertz import hertz_coefficient
        from fourtrack.runtime.contact.sleepers import sleeper_track_passage
        from fourtrack.runtime.vehicle.formation import load_train

        # the whole 8-car train (32 wheels, 135 distances between them), Hertz
        sleeper_track_passage(self.track, load_train("ice3_8car").train, 80.0, self.dip,
                              law="hertz", coefficient=hertz_coefficient(0.46, 0.3))

    def track_baseline_finite_element_bogie_over_2_m_dip_44_bays(self):
        import time

        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        from fe_rail import BogieOnFiniteRail

        t = time.perf_counter()
        fe = BogieOnFiniteRail(self.track.params, n_bays=90, per_bay=24)
        fe.passage(dict(self.vehicle.params), 80.0, -18 * fe.d, 44, sub=8,
                   irregularity=self.dip.profile)
        return time.perf_counter() - t


class RandomProfile:
    """A ``[spectrum]`` on the sleepers at its defaults (bay-averaged PSDs, four sidebands a
    side, the input grid refined to 1 % of the RMS): the paper's bogie at 80 m/s over the
    German high-disturbance profile (1 m to 50 m) and over a short-wave roughness (1 m to
    5 cm, across the rail's pinned-pinned peak), and the four-car Manchester benchmark train
    over the German profile; the input frequencies the refinement took beside them."""

    number, repeat, timeout = 1, 1, 900

    def setup(self):
        from fourtrack.runtime.excitation.spectra import TableSpectrum, builtin
        from fourtrack.runtime.vehicle.formation import load_train
        from fourtrack.runtime.vehicle.train import Train, Vehicle

        self.track = _track()
        self.bogie = Train([Vehicle.from_catalog("bogie_5dof_hertz", "bogie_5dof_hertz_paper")])
        self.train = load_train("manchester_benchmark_train").train
        self.german = builtin("german_high")
        self.band = (2 * np.pi / 50.0, 2 * np.pi / 1.0)
        self.rough = TableSpectrum.from_roughness_levels([1.0, 0.2, 0.05], [20.0, 10.0, 0.0])

    def _run(self, train, spectrum, band=None):
        from fourtrack.runtime.sleepers.stationary import sleeper_stationary_response

        return sleeper_stationary_response(self.track, train, 80.0, spectrum, band)

    def time_fourtrack_random_profile_bogie_80_m_s_german_high(self):
        self._run(self.bogie, self.german, self.band)

    def time_fourtrack_random_profile_bogie_80_m_s_short_wave_roughness(self):
        self._run(self.bogie, self.rough)

    def time_fourtrack_random_profile_4_car_train_80_m_s_german_high(self):
        self._run(self.train, self.german, self.band)

    def track_random_profile_input_frequencies_short_wave_roughness(self):
        return self._run(self.bogie, self.rough).approximations["input_frequencies"]
