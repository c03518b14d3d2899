"""The track at rest: the receptance with its exact parameter derivatives against the
receptance alone (4096 frequencies, slab track), a 4-parameter fit to 200 frequencies with
the exact Jacobian and with finite differences (its baseline), the EN 15461 decay rate."""

import numpy as np

from .run import N_FREQ


class Derivatives:
    params = [0.0, 80.0]
    param_names = ["speed"]

    def setup(self, v):
        from fourtrack.runtime.track.track import Track

        self.track = Track.from_catalog("slab_track", "slab_track_paper")
        self.Om = 2 * np.pi * np.linspace(0.0, 2000.0, N_FREQ)

    def time_receptance_alone(self, v):
        self.track.receptance(self.Om, v)

    def time_receptance_with_12_derivatives(self, v):
        self.track.receptance(self.Om, v, derivatives=True)


class Fit:
    """``fourtrack-fit-4-parameters-200-frequencies-*-jacobian``."""

    params = ["exact", "2-point"]
    param_names = ["jacobian"]
    number, repeat, timeout = 1, 2, 600

    def setup(self, jac):
        from fourtrack.runtime.track.track import Track

        track = Track.from_catalog("slab_track", "slab_track_paper")
        p = track.params
        self.start = Track.from_catalog("slab_track", "slab_track_paper", {
            "k_pad": 2 * p["k_pad"], "c_pad": p["c_pad"] / 2, "k_subgrade": 2 * p["k_subgrade"],
            "c_subgrade": p["c_subgrade"] / 2})
        self.f = np.geomspace(5.0, 2000.0, 200)
        rng = np.random.default_rng(1)
        self.measured = (track.receptance(2 * np.pi * self.f, 0.0)
                         * 10 ** (rng.normal(0, 0.5, self.f.size) / 20)
                         * np.exp(1j * np.deg2rad(rng.normal(0, 3.0, self.f.size))))

    def time_fit(self, jac):
        from fourtrack.runtime.inverse.fitting import fit_receptance

        fit_receptance(self.start, self.f, self.measured,
                       ["k_pad", "c_pad", "k_subgrade", "c_subgrade"], jac)


class Decay:
    def setup(self):
        from fourtrack.runtime.track.track import Track

        self.track = Track.from_catalog("slab_track", "slab_track_paper")

    def time_decay_rate_en15461_18_bands(self):
        from fourtrack.runtime.track.decay import decay_rate

        decay_rate(self.track)
