"""The moving-contact receptance ``alpha(Omega, v)`` of the slab track (Table 1), 4096
frequencies 0-2 kHz at 80 m/s: fourtrack's residues and its adaptive quadrature beside the
methods a user would otherwise use (``numpy.linalg.eigvals`` residues, ``scipy.integrate.quad``
per frequency, ``quad_vec``).  The slow baselines are timed on 20 frequencies and scaled to
4096 (the row's name says so); ``track_error_*`` rows give each method's largest error
against 30-digit mpmath at those 20 frequencies (the two peaks included)."""

import numpy as np

from .run import (
    N_FREQ,
    V,
    baseline_eigvals,
    baseline_quad,
    baseline_quad_vec,
    mpmath_reference,
    relerr,
)


def _setup():
    from fourtrack.runtime.track import receptance as rec
    from fourtrack.runtime.track.track import Track

    track = Track.from_catalog("slab_track", "slab_track_paper")
    Om = 2 * np.pi * np.linspace(0.0, 2000.0, N_FREQ)
    mag = np.abs(track.receptance(Om, V))
    peaks = np.nonzero((mag[1:-1] > mag[:-2]) & (mag[1:-1] > mag[2:]))[0] + 1
    sample = np.unique(np.r_[np.linspace(0, N_FREQ - 1, 18).astype(int), peaks[:2]])
    return track, rec, Om, sample


class Receptance:
    """``fourtrack-receptance-residues`` and its baselines, all 4096 frequencies."""

    number, repeat, timeout = 1, 5, 600

    def setup(self):
        self.track, self.rec, self.Om, self.sample = _setup()

    def time_fourtrack_residues(self):
        self.track.receptance(self.Om, V)

    def time_baseline_eigvals(self):
        baseline_eigvals(self.track, self.Om, V)

    def time_baseline_quad_vec_1e_9(self):
        baseline_quad_vec(self.track, self.Om, V)

    def time_fourtrack_quadrature(self):
        self.rec.greens_function_quad(self.track.module, self.track.params, 0.0, self.Om, V)


class ReceptanceQuadPerFrequency:
    """``baseline-receptance-quad-*``: ``scipy.integrate.quad`` per frequency, timed on the 20
    sample frequencies; ``track_*_scaled_to_4096`` gives the time it would take for all."""

    number, repeat, timeout = 1, 1, 900
    unit = "seconds"

    def setup(self):
        self.track, _, Om, sample = _setup()
        self.Om = Om[sample]

    def track_baseline_quad_default_scaled_to_4096(self):
        import time

        t = time.perf_counter()
        baseline_quad(self.track, self.Om, V)
        return (time.perf_counter() - t) * N_FREQ / self.Om.size

    def track_baseline_quad_1e_10_scaled_to_4096(self):
        import time

        t = time.perf_counter()
        baseline_quad(self.track, self.Om, V, epsabs=0, epsrel=1e-10)
        return (time.perf_counter() - t) * N_FREQ / self.Om.size


class ReceptanceError:
    """Largest relative error of each method against 30-digit mpmath (20 frequencies)."""

    number, repeat, timeout = 1, 1, 900
    unit = "relative error"

    def setup(self):
        self.track, self.rec, Om, self.sample = _setup()
        self.Om = Om
        self.ref = mpmath_reference(self.track, Om[self.sample], V)

    def track_error_fourtrack_residues(self):
        return relerr(self.track.receptance(self.Om, V)[self.sample], self.ref)

    def track_error_baseline_eigvals(self):
        return relerr(baseline_eigvals(self.track, self.Om, V)[self.sample], self.ref)

    def track_error_baseline_quad_default(self):
        return relerr(baseline_quad(self.track, self.Om[self.sample], V), self.ref)


class Scaling:
    """``fourtrack-scaling-*``: the receptance at 1k-64k frequencies; all layers' residues of
    the one-, two- and three-layer catalog tracks."""

    params = [1024, 4096, 16384, 65536]
    param_names = ["frequencies"]

    def setup(self, n):
        from fourtrack.runtime.track.track import Track

        self.track = Track.from_catalog("slab_track", "slab_track_paper")
        self.Om = 2 * np.pi * np.linspace(0.0, 2000.0, n)

    def time_receptance(self, n):
        self.track.receptance(self.Om, V)


class DeepStacks:
    """``fourtrack-receptance-slab_track_hbl``: the four-layer catalog track (residues)."""

    def setup(self):
        from fourtrack.runtime.track.track import Track

        self.hbl = Track.from_catalog("slab_track_hbl", "slab_track_hbl_german")
        self.Om = 2 * np.pi * np.linspace(0.0, 2000.0, N_FREQ)

    def time_receptance_slab_track_hbl(self):
        self.hbl.receptance(self.Om, V)
