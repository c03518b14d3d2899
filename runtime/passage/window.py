"""The time window of a passage and its FFT frequency grid.

The moving-frame response is computed on the FFT grid ``Omega_q = 2 pi q / T`` and brought
back to time by an inverse real FFT over a window of length ``T`` from ``t0``.  Two windows:

``exponential`` (default; Kausel's exponential window)
    The spectra are evaluated on the shifted line ``Omega_q - i eps``: the transform of
    ``x(t) exp(-eps t)``, whose wrap-around is damped by ``exp(-eps T)``; multiplying the
    inverse FFT by ``exp(eps t)`` restores ``x``.  The response is causal (zero before the
    leading wheel reaches the irregularity, which is after ``t0``), so the wrap-around error
    is at most ``exp(-eps T) / (1 - exp(-eps T))`` of the peak, uniformly, whatever the
    damping of the vehicle (undamped suspensions too).  Only the output window
    ``[t0, t0 + T_out]`` is returned: there the restoring factor amplifies the frequency
    truncation error by at most ``exp(eps T_out) = e^2``, which the grid compensates
    (``eps = 2 / T_out``, ``T = ln(2 / tol) / eps``, ``f_max`` times ``e``).  The period
    is shorter when the vehicles are damped: after the last wheel leaves the irregularity
    (at ``t_last``) the response decays by itself, at least like ``exp(-sigma (t -
    t_last))`` with ``sigma`` the decay rate of the least damped vehicle mode (wheels held:
    an assumption about the coupled system, the one the plain window makes too; one car on
    ``slab_track``, measured once, decayed at 0.67 1/s against sigma = 0.60), so ``T`` with
    ``(sigma + eps) T = ln(2 / tol) + sigma (t_last - t0)`` (at least ``T_out``) keeps the
    wrap-around below ``tol / 2`` of the peak: 21 s instead of 55 s for 32 cars, and the
    period grows like ``T_out`` plus a constant instead of ``5 T_out``.  Tested
    (``tests/test_trains.py``): four cars, this period against the window's alone, within
    ``tol / 2`` of the peak (6e-8 seen), and a period that assumes the response dies within
    20 ms is caught (1.5e-2 seen).  Shifting
    ``Omega`` adds damping to every mass term of track and vehicle (``omega -> omega - i
    eps``), so the poles in ``k`` move away from the real axis, never across it.
``plain``
    Real frequencies; the window covers the passage plus ``ln(1/tol) / sigma``, ``sigma``
    the decay rate of the least damped vehicle mode (wheels held), so that the response has
    decayed before it wraps around; undamped vehicles and short windows are refused.  It is
    kept as the independent check of the exponential window (they agree to ``tol``, tested;
    forces on a band wide enough that the Gibbs ringing near curvature jumps, which the
    exponential window amplifies up to ``e^2``, stays below it).

Both truncate in frequency where the discarded tail of the irregularity's spectrum changes
the profile by less than ``tol`` of its depth (cosine dip: spectrum ``~ u^-3``, tail
``~ 1 / (2 pi u^2)``), or at the profile's Nyquist frequency for sampled data; a coarser
``f_max`` is refused.

What a grid at ``tol`` buys in displacements and forces is stated (and tested) in
:mod:`~fourtrack.runtime.passage.simulation`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import resources
from fourtrack.runtime.excitation.irregularity import CosineDip, SampledProfile
from fourtrack.runtime.vehicle.train import Train


class WindowError(ValueError):
    """The requested time window or frequency grid cannot resolve the response."""


#: Default accuracy target of passages (what it buys: :mod:`~fourtrack.runtime.passage.simulation`).
DEFAULT_TOL = 1e-4

#: Bound (bytes) on the temporaries of one block of inverse transforms in :meth:`Grid.to_time`.
TO_TIME_BYTES = resources.TO_TIME_BYTES


@dataclass(frozen=True)
class Grid:
    """Time window and its FFT frequency grid.

    ``decay`` is the ``eps`` (1/s) of the exponential window (0: plain window); ``n_out``
    the number of samples returned from ``t0`` (the accurate part; default all ``n``).
    """

    t0: float
    dt: float
    n: int
    decay: float = 0.0
    n_out: int | None = None

    @property
    def duration(self) -> float:
        """Length ``T`` (s) of the FFT window."""
        return self.n * self.dt

    @property
    def n_time(self) -> int:
        return self.n if self.n_out is None else self.n_out

    @property
    def time(self) -> np.ndarray:
        """The output times (s)."""
        return self.t0 + self.dt * np.arange(self.n_time)

    @property
    def Omega(self) -> np.ndarray:
        """``2 pi q / T - i eps`` (rad/s): where every spectrum is evaluated."""
        Om = 2 * np.pi * np.fft.rfftfreq(self.n, self.dt)
        return Om - 1j * self.decay if self.decay else Om

    def to_time(self, spectrum: np.ndarray) -> np.ndarray:
        """Inverse transform ``(1/2pi) ∫ F(Omega) exp(i Omega t) dOmega`` on the window.

        ``spectrum`` has the frequency axis first, ``(n_Omega, ...)``, evaluated at
        :attr:`Omega`; returns ``(n_time, ...)``.  Real signals: ``F(-Omega*) = F(Omega)*``.
        """
        shape = (-1,) + (1,) * (spectrum.ndim - 1)
        phase = np.exp(1j * self.Omega.real * self.t0).reshape(shape)
        flat = spectrum.reshape(spectrum.shape[0], -1)
        out = np.empty((self.n_time, flat.shape[1]))
        # a few columns at a time: the full-length inverse transform is needed only in part
        # (the output window), so its temporaries stay bounded by TO_TIME_BYTES
        step = max(1, int(TO_TIME_BYTES // (24 * self.n)))
        for c in range(0, flat.shape[1], step):
            block = flat[:, c:c + step] * phase.reshape(-1, 1)
            out[:, c:c + step] = np.fft.irfft(block, n=self.n, axis=0)[:self.n_time]
        out = out.reshape((self.n_time,) + spectrum.shape[1:])
        out /= self.dt
        if self.decay:
            out *= np.exp(self.decay * self.time).reshape(shape)
        return out


def next_fast_len(n: int) -> int:
    """The smallest even ``2^a 3^b 5^c >= n``: a length the FFT handles fast."""
    best = 2 ** int(np.ceil(np.log2(max(n, 2))))
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            m = p35
            while m < n or m % 2:
                m *= 2
            best = min(best, m)
            p35 *= 3
        p5 *= 5
    return best


def _needed_f_max(irregularity, v: float, tol: float) -> float:
    """The frequency (Hz) up to which the irregularity's spectrum must be resolved."""
    if isinstance(irregularity, CosineDip):
        return irregularity.resolved_wavenumber(tol) * v / (2 * np.pi)
    if isinstance(irregularity, SampledProfile):
        return v / (2 * irregularity.dx)
    raise WindowError(f"no time window for irregularity {type(irregularity).__name__}")


#: ``exp(eps T_out)``: the exponential window's largest amplification in the output window.
AMPLIFICATION = np.e**2


def choose_grid(train: Train, v: float, irregularity, tol: float = DEFAULT_TOL,
                f_max: float | None = None, duration: float | None = None,
                t_start: float | None = None, window: str = "exponential",
                margin: float = 10.0, period: float | None = None) -> Grid:
    """The time window and frequency grid that resolve the passage to ``tol``.

    ``window = "exponential"``: ``t_start`` and ``duration`` (s) set the output window,
    any window that starts before the leading wheel reaches the irregularity; by default
    from a little before that instant until the last wheel is ``margin`` (m) past it.
    ``window = "plain"``: the FFT window itself, which must let the slowest vehicle mode
    decay to ``tol``.  ``f_max`` (Hz) may be given; an insufficient value is refused with
    the value required.  ``period`` (s; exponential window) is a least FFT period: passages
    at several speeds share one grid (the longest period any of them needs).
    """
    x_a, x_b = irregularity.extent
    positions = train.wheel_positions
    first = x_a / v
    last = (x_b + positions[-1]) / v
    if window not in ("exponential", "plain"):
        raise WindowError(f"window = {window!r}; allowed: 'exponential', 'plain'")
    if t_start is not None and t_start > first:
        raise WindowError(
            f"t_start = {t_start:g} s is after the leading wheel reaches the irregularity "
            f"(t = {first:.4g} s)")
    exponential = window == "exponential"
    tol_f = tol / AMPLIFICATION if exponential else tol
    needed_f = _needed_f_max(irregularity, v, tol_f)
    if f_max is not None and f_max < needed_f:
        raise WindowError(
            f"f_max = {f_max:g} Hz is too coarse for the irregularity at v = {v:g} m/s: its "
            f"spectrum needs up to {needed_f:.4g} Hz for tol = {tol:g}")
    f_top = needed_f if f_max is None else float(f_max)
    if exponential:
        end = last + margin / v
        t0 = first - 0.05 * (end - first) if t_start is None else float(t_start)
        T_out = end - t0 if duration is None else float(duration)
        if not T_out > 0:
            raise WindowError(f"duration = {T_out!r} s must be > 0")
        eps = np.log(AMPLIFICATION) / T_out
        T = np.log(2 / tol) / eps
        sigma, _ = train.slowest_decay()
        if sigma > 0:
            # after the last wheel leaves the irregularity the response also decays by
            # itself, at least like exp(-sigma (t - last)): the wrap-around of x(t + T)
            # into t >= t0 is then below exp(-eps T - sigma (t0 + T - last)) of the peak
            # (and a little longer than the output window, which must fit in the period)
            T = max(T_out + 2 / f_top,
                    min(T, (np.log(2 / tol) + sigma * (last - t0)) / (sigma + eps)))
        if period is not None:
            T = max(T, float(period))
        n = next_fast_len(int(np.ceil(2 * f_top * T)) + 2)
        dt = T / n
        return Grid(t0=t0, dt=dt, n=n, decay=eps, n_out=int(np.floor(T_out / dt)) + 1)
    sigma, f_mode = train.slowest_decay()
    if not sigma > 0:
        raise WindowError(
            f"a vehicle mode at {f_mode:.3g} Hz is undamped: the response never decays and no "
            "plain time window avoids wrap-around; use the exponential window or give the "
            "suspension some damping")
    decay = np.log(1 / tol) / sigma
    t0 = first - 0.05 * (last - first + decay) if t_start is None else float(t_start)
    if duration is not None and t0 + duration < last + decay:
        raise WindowError(
            f"time window of {duration:g} s is too short: the response must decay to {tol:g} "
            f"(slowest vehicle mode {f_mode:.3g} Hz decays at {sigma:.3g} 1/s), which needs "
            f"{last + decay - t0:.4g} s from t_start = {t0:.4g} s")
    T = last + decay - t0 if duration is None else float(duration)
    n = next_fast_len(int(np.ceil(2 * f_top * T)) + 2)
    return Grid(t0=t0, dt=T / n, n=n)
