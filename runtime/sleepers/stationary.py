"""A stationary random rail profile on the sleepers: the bay-averaged PSDs of a cyclostationary response.

A profile harmonic ``dw = exp(i kappa x)`` under the wheels at ``x = v t - l_i`` excites them
at ``Omega = kappa v`` with the phases ``e_i = exp(-i kappa l_i)`` (the leading wheel's is 1:
the responses are per unit of its excitation, as on a continuous track).  Over the sleepers
the contacts answer at ``Omega + q Omega_d`` (``Omega_d = 2 pi v / d``, ``q = -Q .. Q``): per
input frequency one linear system of the ``2Q + 1`` harmonics of all wheels
(:func:`irregularity_harmonics`; the harmonic-irregularity part of
:func:`~fourtrack.runtime.sleepers.passage.sleeper_passing`, with as many harmonics as the
passage in time takes)::

    w_a + sum_b A^(q_a - q_b)(Omega + q_b Omega_d) K*(Omega + q_b Omega_d) w_b = delta_a0 e,

``w`` the contact points (the rail plus the profile), ``N = -K* w`` the forces, ``A`` the
harmonics between riding points of :func:`~fourtrack.runtime.sleepers.moving.harmonic_transfer`.
For a stationary random profile of one-sided PSD ``G(kappa)`` the input frequencies are
uncorrelated and the response is *cyclostationary*: its statistics repeat every bay (``d /
v`` seconds).  What is reported is its PSD **averaged over a bay** (what Welch's estimate of
a long record tends to): every input frequency ``f'`` of the band puts the power ``|H_q(f')|^2
S(f')`` (``S = G(2 pi f' / v) 2 pi / v`` per Hz, as on a continuous track) at ``|f' + q v /
d|``::

    S_y(f) = sum_q |H_q(f - q v / d)|^2 S(f - q v / d)      (negative arguments folded),

read off the input grid by log-log interpolation.  The RMS is ``sqrt(sum_q int |H_q|^2 S
df')`` over the input grid (the trapezoidal rule in ``log f'``), which is refined where the
power is until its error estimate is below ``rtol`` (:func:`input_grid`; the catalog rail has
no damping of its own and its pinned-pinned peak near 1 kHz is sharp: a short-wave roughness
over it takes some 600 points at 1 %, a track-geometry spectrum below 100 Hz about 140).  It
holds the power that the sidebands fold below the PSD axis, which starts at the band's lowest
frequency; pointwise the PSD carries the interpolation between the input points (about
``rtol``: measured 1 % at 1 %, 0.1-0.2 % at 0.1 %).  Not included: the deterministic lines of
the smooth rail's sleeper passing (:func:`~fourtrack.runtime.sleepers.passage.sleeper_passing`),
which add to the response (linear contact springs: superposition).

Approximations, reported in ``approximations`` and ``rms_error``: the RMS's error estimate
(above), the sidebands beyond ``Q`` are left out
(``truncation``: the share of the power in the outermost kept pair, ``|q| = Q``, largest over
the outputs: the sidebands fall about 10x an order in power, so what is left out is about a
tenth of it), and the wavenumber integrals carry their tolerance (``quadrature_error``,
relative to the point receptance).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks, resources
from fourtrack.runtime.excitation.spectra import Spectrum
from fourtrack.runtime.passage.stationary import StationaryResponse, log_grid_rms
from fourtrack.runtime.sleepers.impulse import OFFSET_EXPONENT
from fourtrack.runtime.sleepers.moving import harmonic_transfer
from fourtrack.runtime.sleepers.track import SleeperTrack
from fourtrack.runtime.vehicle.train import Train

#: Default sidebands a side (the passage in time's default).
HARMONICS = 4
#: Default tolerance of the wavenumber integrals, relative to each frequency's point receptance
#: (a bogie at 80 m/s over the German spectrum: the PSDs within 7e-9 of their peak of those
#: at 1e-4, in 16 s instead of 27 s).
EPSREL_STATIONARY = 1e-3
#: The input grid: log-spaced points to start, the most points, the RMS's relative
#: tolerance its refinement aims at (:func:`input_grid`), and the points measured to be
#: typical (for the time plan).
START_POINTS = 65
MAX_POINTS = 4097
RMS_RTOL = 1e-2
TYPICAL_POINTS = 650
#: Points of the PSD axis.
PSD_POINTS = 2001
#: Measured cost (s) of one input frequency's harmonics for a bogie (three offsets), 2 cores,
#: at the defaults; more offsets grow it like their power ``OFFSET_EXPONENT``.
SECONDS_PER_INPUT = 0.027


@dataclass(frozen=True)
class IrregularityHarmonics:
    """Per unit profile harmonic at each input ``frequency`` (Hz, ``(n,)``): the contact forces
    (N/m), the rail under the wheels and the contact points (m/m) at ``frequency + q v / d``,
    ``(n, 2Q + 1, m)`` for ``orders`` ``q = -Q .. Q``; the vehicles' DOFs ``(n, 2Q + 1,
    n_dofs)`` per vehicle; the integrals' largest error relative to the point receptance."""

    frequency: np.ndarray
    orders: np.ndarray
    sleeper_frequency: float
    force: np.ndarray
    rail: np.ndarray
    wheel: np.ndarray
    vehicle: list[np.ndarray]
    quadrature_error: float


def irregularity_harmonics(track: SleeperTrack, train: Train, v: float, frequency,
                           harmonics: int = HARMONICS,
                           epsrel: float = EPSREL_STATIONARY) -> IrregularityHarmonics:
    """The responses to a unit profile harmonic ``exp(i 2 pi f x / v)`` at the input
    frequencies ``frequency`` (Hz, > 0) with ``harmonics`` sidebands a side (module
    docstring); linear contact springs (the vehicles' ``K*``)."""
    where = "irregularity_harmonics"
    f = np.atleast_1d(np.asarray(frequency, dtype=float))
    if not (f.ndim == 1 and f.size and np.all(np.isfinite(f)) and np.all(f > 0)):
        raise checks.InputValueError(f"{where}: frequency must be a 1-D array of finite "
                                     "frequencies > 0 (Hz)")
    Q = int(harmonics)
    if not 0 <= Q <= 20:
        raise checks.InputValueError(f"{where}: harmonics = {harmonics!r}; allowed 0 .. 20")
    track._check_damped(where)
    v = checks.real(where, "v", v, "m/s")
    if not v > 0:
        raise checks.InputValueError(f"{where}: v = {v!r} m/s: the train must move (v > 0)")
    track._check_speed(where, v)
    d, l = track.spacing, train.wheel_positions
    m, n, nq = l.size, f.size, 2 * Q + 1
    offsets, pairs = _offsets(train)
    # the systems are assembled and solved a chunk of input frequencies at a time: A and the
    # system take (nq m)^2 complex numbers a frequency each (ICE 3: 1.3 MB)
    chunk = max(1, int(2 ** 26 // (16 * 3 * (nq * m) ** 2)))
    resources.check("the sleepers' random-profile harmonics",
                    resources.BASELINE + 16.0 * n * nq * (offsets.size * (1 + 2 * Q)
                                                          + m * m + 4 * m)
                    + 16.0 * 3 * chunk * (nq * m) ** 2,
                    {"input frequencies": str(n), "sidebands": str(Q), "wheels": str(m)},
                    "give fewer input frequencies, fewer sidebands or fewer vehicles")
    resources.check_time("the sleepers' random-profile harmonics", _seconds(n, Q, offsets.size),
                         {"input frequencies": str(n), "sidebands": str(Q),
                          "wheel offsets": str(offsets.size)},
                         "give fewer input frequencies, fewer sidebands or fewer vehicles")
    Om, Od = 2 * np.pi * f, 2 * np.pi * v / d
    q = np.arange(-Q, Q + 1)
    # per harmonic q_b: the transfers at Omega + q_b Omega_d for the orders q_a - q_b it
    # reads (2Q of the 4Q), and the vehicles' K* there
    T, K, error = [], np.zeros((n, nq, m, m), dtype=complex), 0.0
    for b, qb in enumerate(q):
        need = [int(o) for o in q - qb if o]
        out = harmonic_transfer(track.module, track.params, Om + qb * Od, v, offsets, need,
                                epsrel=epsrel)
        scale = np.abs(out.values[:, offsets == 0, 0]).max(axis=1)
        error = max(error, float(np.max(out.error / scale)))
        T.append((need, out.values))
        K[:, b] = train.wheel_impedance(Om + qb * Od)
    e = np.zeros((n, nq, m), dtype=complex)
    e[:, Q] = np.exp(-2j * np.pi * np.outer(f / v, l))         # exp(-i kappa l_i)
    w = np.empty((n, nq, m), dtype=complex)
    for s in range(0, n, chunk):
        k = slice(s, min(s + chunk, n))
        # A[k, b, a] = A^(q_a - q_b) at Omega_k + q_b Omega_d: M at order 0, else
        # exp(-i 2 pi o l_i / d) S_o
        A = np.zeros((k.stop - k.start, nq, nq, m, m), dtype=complex)
        for b, (need, values) in enumerate(T):
            V = values[k][:, pairs]                          # (chunk, m, m, 1 + len(need))
            for a in range(nq):
                o = a - b
                A[:, b, a] = V[..., 0] if o == 0 else (
                    np.exp(-2j * np.pi * o * l / d)[:, None] * V[..., 1 + need.index(o)])
        # system[(a, i), (b, j)] = delta + sum_k A_ik^(q_a - q_b)(q_b) K*_kj(q_b)
        system = np.einsum("nbaik,nbkj->naibj", A, K[k]).reshape(-1, nq * m, nq * m)
        system += np.eye(nq * m)
        w[k] = np.linalg.solve(system, e[k].reshape(-1, nq * m, 1)).reshape(-1, nq, m)
    force = -np.einsum("nbij,nbj->nbi", K, w)
    Omega = (Om[:, None] + q[None, :] * Od).reshape(-1)
    vehicle = [x.reshape(n, nq, -1) for x in train.vehicle_dofs(Omega, w.reshape(n * nq, m))]
    return IrregularityHarmonics(frequency=f, orders=q, sleeper_frequency=v / d, force=force,
                                 rail=w - e, wheel=w, vehicle=vehicle, quadrature_error=error)


def sleeper_stationary_response(track: SleeperTrack, train: Train, v: float,
                                spectrum: Spectrum, band: tuple[float, float] | None = None,
                                harmonics: int = HARMONICS, epsrel: float = EPSREL_STATIONARY,
                                rtol: float = RMS_RTOL, psd_points: int = PSD_POINTS,
                                psd_frequency: np.ndarray | None = None) -> StationaryResponse:
    """The bay-averaged PSDs and the RMS of the contact forces, wheels, rail under them and
    vehicle DOFs over a stationary random profile (module docstring).

    ``band`` (rad/m) defaults to the spectrum's valid range; the input frequencies ``v kappa
    / 2 pi`` over it are refined where the power is until the error estimate of every RMS is
    below ``rtol`` (relative; :func:`input_grid`), which ``rms_error`` reports.  The PSD
    axis: ``psd_points`` log-spaced from the band's lowest frequency to its highest plus ``Q
    v / d``, or ``psd_frequency`` (Hz, increasing, > 0).
    """
    band = spectrum.valid if band is None else band
    spectrum._check_band(*band)
    fd, Q = v / track.spacing, int(harmonics)
    resources.check_time("the sleepers' random-profile harmonics", _seconds(
        TYPICAL_POINTS, Q, _offsets(train)[0].size),
                         {"input frequencies": f"about {TYPICAL_POINTS} (measured)",
                          "wheels": str(train.n_wheels)},
                         "give a narrower band, fewer sidebands or fewer vehicles")

    def density(H):
        S_in = spectrum.psd(2 * np.pi * H.frequency / v) * 2 * np.pi / v
        out = {"contact_force": H.force, "wheel": H.wheel, "rail": H.rail}
        out |= {f"vehicle_{i + 1}": x for i, x in enumerate(H.vehicle)}
        return {k: np.abs(x) ** 2 * S_in[:, None, None] for k, x in out.items()}, S_in

    lo, hi = v * band[0] / (2 * np.pi), v * band[1] / (2 * np.pi)
    H, err, rounds = input_grid(lambda g: irregularity_harmonics(track, train, v, g, Q, epsrel),
                                lambda H: np.concatenate([P.sum(axis=1) for P in
                                                          density(H)[0].values()], axis=1),
                                lo, hi, rtol)
    P_all, S_in = density(H)
    g = H.frequency
    f = (np.geomspace(g[0], g[-1] + Q * fd, psd_points) if psd_frequency is None
         else np.asarray(psd_frequency, dtype=float))
    psd, rms, rms_err, outer, col = {}, {}, {}, 0.0, 0
    for name, P in P_all.items():
        psd[name] = sum(_shifted(P[:, j], g, f, qj * fd) for j, qj in enumerate(H.orders))
        power = _log_trapezoid(P.sum(axis=1), g)
        k = P.shape[2]
        rms[name], rms_err[name] = np.sqrt(power), err[col:col + k] / (2 * np.sqrt(power))
        col += k
        if Q:
            share = _log_trapezoid(P[:, [0, -1]].sum(axis=1), g) / np.maximum(power, 1e-300)
            outer = max(outer, float(np.max(share)))
    rms["irregularity"], rms_err["irregularity"] = log_grid_rms(S_in[:, None], g)
    inside = (f >= g[0]) & (f <= g[-1])
    S_axis = np.zeros(f.size)
    S_axis[inside] = spectrum.psd(2 * np.pi * f[inside] / v) * 2 * np.pi / v
    return StationaryResponse(
        frequency=f, speed=float(v), psd_irregularity=S_axis,
        psd_contact_force=psd["contact_force"], psd_wheel=psd["wheel"], psd_rail=psd["rail"],
        vehicle_psd=[psd[f"vehicle_{i + 1}"] for i in range(len(H.vehicle))], rms=rms,
        rms_error=rms_err, approximations={"sidebands": Q, "truncation": outer,
                                           "quadrature_error": H.quadrature_error,
                                           "input_frequencies": int(g.size),
                                           "refinements": rounds})


def input_grid(harmonics, integrand, lo: float, hi: float, rtol: float):
    """The input frequencies (Hz) from ``lo`` to ``hi``, refined where the power is.

    Start on ``START_POINTS`` log-spaced points and halve (in ``log f``) every interval; an
    interval's error is then estimated by the change its halving made to its trapezoid (each
    half is given half of it: conservative, the trapezoid's error falls about 4x a halving),
    relative to each output's whole power.  Every further round halves the intervals with the
    largest estimates, as few as leave the sum of the others below ``2 rtol`` for every output
    (the RMS to ``rtol``), until none is needed or ``MAX_POINTS`` are spent.  ``harmonics(g)``
    computes the responses at new points, ``integrand(H)`` the powers ``(n, outputs)`` from
    them.  Returns the merged responses, the absolute error estimate of every output's power
    (the sum of the intervals' estimates) and the rounds made."""
    H = harmonics(np.geomspace(lo, hi, START_POINTS))
    y = integrand(H)
    err = np.full((START_POINTS - 1, y.shape[1]), np.inf)    # absolute, per interval
    rounds = 0
    while H.frequency.size < MAX_POINTS:
        # relative to each output's power as now known
        est = err / np.maximum(_log_trapezoid(y, H.frequency), 1e-300)
        worst = est.max(axis=1)
        order = np.argsort(-worst, kind="stable")
        with np.errstate(invalid="ignore"):         # inf - inf: every interval still unknown
            left = est.sum(axis=0) - np.cumsum(est[order], axis=0)   # after the top j split
            enough = np.all(left <= 2 * rtol, axis=1)
        if np.all(est.sum(axis=0) <= 2 * rtol):
            break
        count = int(np.argmax(enough)) + 1 if enough.any() else order.size
        i = np.sort(order[:min(count, MAX_POINTS - H.frequency.size)])
        rounds += 1
        g = H.frequency
        mid = np.sqrt(g[i] * g[i + 1])
        Hm = harmonics(mid)
        ym = integrand(Hm)
        x0, x1, xm = np.log(g[i]), np.log(g[i + 1]), np.log(mid)
        a, b, c = y[i] * g[i, None], y[i + 1] * g[i + 1, None], ym * mid[:, None]
        coarse = (a + b) / 2 * (x1 - x0)[:, None]
        fine = (a + c) / 2 * (xm - x0)[:, None] + (c + b) / 2 * (x1 - xm)[:, None]
        half = np.abs(fine - coarse) / 2
        # each point carries the estimate of the interval to its right
        carried = np.concatenate([err, np.zeros((1, err.shape[1])), half])
        carried[i] = half
        H, sort = _merge(H, Hm)
        y = np.concatenate([y, ym])[sort]
        err = carried[sort][:-1]
    return H, np.minimum(err.sum(axis=0), _log_trapezoid(y, H.frequency)), rounds


def _merge(H: IrregularityHarmonics, more: IrregularityHarmonics):
    """The two sets of responses as one, sorted by input frequency; and the sorting order of
    their concatenation."""
    order = np.argsort(np.concatenate([H.frequency, more.frequency]), kind="stable")
    join = {name: np.concatenate([getattr(H, name), getattr(more, name)])[order]
            for name in ("frequency", "force", "rail", "wheel")}
    vehicle = [np.concatenate([a, b])[order] for a, b in zip(H.vehicle, more.vehicle,
                                                                strict=True)]
    return IrregularityHarmonics(orders=H.orders, sleeper_frequency=H.sleeper_frequency,
                                 vehicle=vehicle, quadrature_error=max(H.quadrature_error,
                                                                       more.quadrature_error),
                                 **join), order


def _log_trapezoid(y: np.ndarray, g: np.ndarray) -> np.ndarray:
    """``int y df`` along axis 0 by the trapezoidal rule in ``log f``."""
    return np.trapezoid(y * g[:, None], np.log(g), axis=0)


def _offsets(train: Train) -> tuple[np.ndarray, np.ndarray]:
    """The distinct wheel offsets ``xi_ij = l_j - l_i`` (m) and ``pairs[i, j]``, their index."""
    l = train.wheel_positions
    offsets, pairs = np.unique(np.round(l[None, :] - l[:, None], 9), return_inverse=True)
    return offsets, pairs.reshape(l.size, l.size)


def _seconds(points: int, Q: int, offsets: int) -> float:
    """Rough time (s) of ``points`` input frequencies (``SECONDS_PER_INPUT``, scaled by the
    sidebands and by the wheel offsets like the impulse responses')."""
    return SECONDS_PER_INPUT * points * ((2 * Q + 1) / 9) * max(1.0, offsets / 3) ** OFFSET_EXPONENT


def _shifted(P: np.ndarray, g: np.ndarray, f: np.ndarray, shift: float) -> np.ndarray:
    """The density ``P`` ``(n, k)`` of the input grid ``g`` moved to ``|g + shift|`` and read
    at ``f`` (log-log interpolation; 0 outside the input band)."""
    out = np.zeros((f.size, P.shape[1]))
    logP, logg = np.log(np.maximum(P, 1e-300)), np.log(g)     # a zero stays (about) zero
    for source in (f - shift, -f - shift):          # g + shift = f, or = -f (folded)
        inside = (source >= g[0]) & (source <= g[-1])
        if inside.any():
            x = np.log(source[inside])
            out[inside] += np.exp(np.stack([np.interp(x, logg, col) for col in logP.T], axis=1))
    return out
