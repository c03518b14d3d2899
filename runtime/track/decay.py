"""Track decay rate from transfer receptances, as a hammer test measures it (EN 15461).

A hammer test excites the rail at ``x_0 = 0`` and measures the response at positions ``x_n``
along it (here, equivalently by reciprocity, the transfer receptances ``G(x_n, omega)`` of
the track at rest, from the residue Green's function).  For one propagating wave,
``|G(x)|^2 = |G(0)|^2 exp(-2 beta x)`` and ``integral_0^inf |G(x)/G(0)|^2 dx = 1 / (2 beta)``,
so the decay ``8.686 beta`` dB/m is ``4.343 / integral``; the standard's estimate replaces the
integral by the sum over the measured positions::

    DR = 4.343 / sum_n |A(x_n)|^2 / |A(x_0)|^2  dx_n        (dB/m),

``dx_n`` being the length each position stands for (half the distance to each neighbour;
half the first and the last interval at the ends), ``|A|^2`` the band average (one-third
octave bands) of the squared transfer function.  Rules of validity applied here: the
response at the farthest position must be at least 10 dB below the direct one (otherwise the
sum is cut off too early and overestimates the decay: the band is reported as not valid,
``NaN``).  ``4.343 / x_N`` is the least decay the positions can show (nothing decaying).

The positions are multiples of the sleeper bay ``a`` (default 0.6 m): 24 positions from
the excitation to 66 bays (39.6 m at 0.6 m), denser near it,
``0, 1/2, 1, 3/2, 2, 5/2, 3, 7/2, 4, 5, 6, 7, 8, 10, 12, 16, 20, 24, 30, 36, 42, 48, 54, 66``
-- the pattern implemented for EN 15461 (not checked here against the standard's text:
compare with your copy, and give your own ``positions_bays`` where a measurement differs).  The track here is
continuously supported, so whether a position is above a sleeper or between two does not
matter (a discretely supported track's pinned-pinned effects are outside the model).

Beside it, the exact decay of the wave that decays least, ``8.686 |Im k|`` from the same
poles (:mod:`fourtrack.runtime.track.dispersion`), at the band's centre: what the sum tends to when
the positions are dense and far, in bands where that one wave carries the response.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks
from fourtrack.runtime.track.dispersion import dispersion
from fourtrack.runtime.track.track import Track

#: Positions of EN 15461, in sleeper bays from the excitation point.
POSITIONS_BAYS = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0,
                  16.0, 20.0, 24.0, 30.0, 36.0, 42.0, 48.0, 54.0, 66.0)
#: Nominal one-third-octave centre frequencies (Hz) of the decay rate's bands.
BANDS_HZ = (100.0, 125.0, 160.0, 200.0, 250.0, 315.0, 400.0, 500.0, 630.0, 800.0, 1000.0,
            1250.0, 1600.0, 2000.0, 2500.0, 3150.0, 4000.0, 5000.0)
#: The farthest response must be this far (dB) below the direct one for a valid band.
FAR_LEVEL_DB = -10.0


def exact_band_centres(nominal: np.ndarray) -> np.ndarray:
    """Base-2 one-third-octave centres ``1000 * 2^(n/3)`` nearest the nominal ones (Hz)."""
    n = np.round(3 * np.log2(np.asarray(nominal, dtype=float) / 1000.0))
    return 1000.0 * 2.0 ** (n / 3)


#: The one-third-octave bands a measured decay rate may be given in (Hz), and how far a
#: centre may lie from the exact base-2 one (nominal centres differ from it by < 1 %).
BAND_RANGE_HZ = (50.0, 10_000.0)
BAND_TOLERANCE = 0.015


def check_band_centres(bands_hz, where: str, error=checks.InputValueError) -> None:
    """Refuse (``error``) band centres that are not one-third-octave centres (within
    1.5 % of ``1000 * 10^(n/10)``) in :data:`BAND_RANGE_HZ`, or two rows in one band: a
    band is never merged into its neighbour (101 and 102 Hz are not the 100 Hz band twice)."""
    f = np.asarray(bands_hz, dtype=float)
    lo, hi = BAND_RANGE_HZ
    outside = f[(f < lo / (1 + BAND_TOLERANCE)) | (f > hi * (1 + BAND_TOLERANCE))]
    if outside.size:
        raise error(f"{where}: band {outside[0]:g} Hz is outside the one-third-octave bands "
                    f"{lo:g} to {hi:g} Hz that a decay rate is measured in")
    # the nominal centres are the base-ten ones 1000 * 10^(n/10) rounded (160 for 158.5 Hz:
    # within 1 %; the base-two centres are up to 1.6 % away from them)
    n = np.round(10 * np.log10(f / 1000.0))
    exact = 1000.0 * 10.0 ** (n / 10)
    off = np.abs(f / exact - 1) > BAND_TOLERANCE
    if off.any():
        g = float(f[off][0])
        raise error(f"{where}: band {g:g} Hz is not a one-third-octave centre (the nearest "
                    f"is {float(exact[off][0]):.4g} Hz); give the bands' nominal centres "
                    "(..., 80, 100, 125, 160, ... Hz)")
    same = np.nonzero(np.diff(n) == 0)[0]
    if same.size:
        i = int(same[0])
        raise error(f"{where}: bands {f[i]:g} and {f[i + 1]:g} Hz are the same one-third-octave "
                    f"band ({float(exact[i]):.4g} Hz); give one rate per band")


def read_band_table(path, what: str, header: tuple[str, str], values: str,
                    error=checks.InputValueError, min_rows: int = 1
                    ) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """``(band_centre_hz, values, comments)`` of a CSV of one-third-octave bands: the
    ``header``, rows of two numbers (bands finite, > 0 Hz, increasing, on the band grid of
    :func:`check_band_centres`; ``values`` > 0), lines starting with ``#`` returned as
    ``comments`` (without the ``#``).  Read by :func:`~fourtrack.runtime.inputs.read_text`;
    every refusal is an ``error`` naming the file."""
    from fourtrack.runtime.inputs import MAX_CSV_BYTES, InputFileError, read_text

    try:
        text = read_text(path, what, MAX_CSV_BYTES)
    except InputFileError as exc:
        raise error(str(exc)) from None
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    comments = [line[1:].strip() for line in lines if line.startswith("#")]
    rows = [line for line in lines if not line.startswith("#")]
    if not rows or tuple(h.strip() for h in rows[0].split(",")) != header:
        raise error(f"{path}: header {rows[0] if rows else ''!r}: expected {','.join(header)}")
    try:
        data = np.array([[float(x) for x in line.split(",")] for line in rows[1:]])
    except ValueError:
        raise error(f"{path}: every row must be two numbers") from None
    if data.ndim != 2 or data.shape[1] != 2 or data.shape[0] < min_rows:
        raise error(f"{path}: give at least {'two rows' if min_rows == 2 else 'one row'} of "
                    "two numbers")
    f, value = data[:, 0], data[:, 1]
    if not np.all(np.isfinite(data)) or np.any(f <= 0) or np.any(np.diff(f) <= 0):
        raise error(f"{path}: bands must be finite, > 0 Hz and increasing")
    if np.any(value <= 0):
        raise error(f"{path}: {values} must be > 0 dB/m (got {float(value[value <= 0][0]):g})")
    check_band_centres(f, str(path), error)
    return f, value, comments


def interval_lengths(x: np.ndarray) -> np.ndarray:
    """``dx_n``: half the distance to each neighbour (m), half an interval at each end."""
    x = np.asarray(x, dtype=float)
    dx = np.empty_like(x)
    dx[0] = (x[1] - x[0]) / 2
    dx[-1] = (x[-1] - x[-2]) / 2
    dx[1:-1] = (x[2:] - x[:-2]) / 2
    return dx


@dataclass(frozen=True)
class DecayRate:
    """The decay rate per band (dB/m) and what it rests on."""

    band_centre_hz: np.ndarray        # nominal
    decay_rate_db_per_m: np.ndarray   # EN 15461 sum; NaN where not valid
    exact_decay_db_per_m: np.ndarray  # 8.686 |Im k| of the least-decaying wave, band centre
    far_level_db: np.ndarray          # 10 log10 |A(x_N)|^2 / |A(x_0)|^2 per band
    positions_m: np.ndarray
    minimum_db_per_m: float           # 4.343 / x_N


def _positions_and_frequencies(bay, positions_bays, bands_hz, per_band):
    bay = checks.real("decay_rate", "bay", bay, "m")
    if not bay > 0:
        raise checks.InputValueError(f"decay_rate: bay = {bay!r} m must be > 0")
    xb = np.asarray(positions_bays, dtype=float)
    if xb.ndim != 1 or xb.size < 3 or xb[0] != 0 or np.any(np.diff(xb) <= 0):
        raise checks.InputValueError(
            f"decay_rate: positions_bays = {list(np.atleast_1d(xb))!r} must start at 0 and "
            "increase (at least three positions)")
    centre = exact_band_centres(np.asarray(bands_hz, dtype=float))
    lo, hi = centre * 2 ** (-1 / 6), centre * 2 ** (1 / 6)
    t = (np.arange(per_band) + 0.5) / per_band
    return xb * bay, centre, lo[:, None] * (hi / lo)[:, None] ** t[None, :]  # f (bands, per)


def decay_sum_gradient(track: Track, parameters=None, bay: float = 0.6,
                       positions_bays=POSITIONS_BAYS, bands_hz=BANDS_HZ, per_band: int = 16
                       ) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """EN 15461's sum (dB/m per band, without the validity rule) and its exact derivatives
    with respect to the track's parameters, ``(rate (bands,), gradient (P, bands), names)``:
    ``d|G|^2 = 2 Re(conj(G) dG)`` from the poles' derivatives
    (:func:`~fourtrack.runtime.track.sensitivities.pole_gradient`), through the sum's ratios."""
    from fourtrack.runtime.track.sensitivities import pole_gradient

    x, _, f = _positions_and_frequencies(bay, positions_bays, bands_hz, per_band)
    g = pole_gradient(track, 2 * np.pi * f.reshape(-1), 0.0, parameters, upper_only=True)
    G = g.greens(x)                                                   # (B, n)
    dG = g.greens_gradient(x)                                         # (P, B, n)
    shape = f.shape + (x.size,)
    power = (np.abs(G) ** 2).reshape(shape).mean(axis=1)              # (bands, n)
    dpower = (2 * (np.conj(G) * dG).real).reshape((dG.shape[0],) + shape).mean(axis=2)
    dx = interval_lengths(x)
    total = (power / power[:, :1] * dx).sum(axis=1)
    dtotal = ((dpower * power[:, :1] - power * dpower[..., :1]) / power[:, :1] ** 2
              * dx).sum(axis=-1)                                      # (P, bands)
    c = 10 * np.log10(np.e)
    return c / total, -c * dtotal / total ** 2, g.names


def decay_rate(track: Track, bay: float = 0.6, positions_bays=POSITIONS_BAYS,
               bands_hz=BANDS_HZ, per_band: int = 16) -> DecayRate:
    """EN 15461's decay rate of ``track`` at rest in one-third-octave bands.

    ``per_band`` log-spaced frequencies per band average ``|G(x_n)|^2`` over it.
    """
    x, centre, f = _positions_and_frequencies(bay, positions_bays, bands_hz, per_band)
    nominal = np.asarray(bands_hz, dtype=float)
    G = track.poles(2 * np.pi * f.reshape(-1), 0.0).greens(x)       # (bands * per_band, n)
    power = (np.abs(G) ** 2).reshape(f.shape + (x.size,)).mean(axis=1)  # (bands, n)
    ratio = power / power[:, :1]
    total = (ratio * interval_lengths(x)).sum(axis=1)
    far = 10 * np.log10(ratio[:, -1])
    rate = np.where(far <= FAR_LEVEL_DB, 10 * np.log10(np.e) / total, np.nan)
    exact = dispersion(track, 2 * np.pi * centre).least_decay_db_per_m()
    return DecayRate(band_centre_hz=nominal, decay_rate_db_per_m=rate,
                     exact_decay_db_per_m=exact, far_level_db=far, positions_m=x,
                     minimum_db_per_m=float(10 * np.log10(np.e) / x[-1]))

