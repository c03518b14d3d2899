"""What a vibration survey reports of a velocity history: one-third-octave band levels and
the running RMS of DIN 4150-2.

- Velocity levels ``L_v = 20 log10(v_rms / v_0)`` dB re ``v_0 = 1e-9 m/s`` in one-third-octave
  bands (base-10 centres ``10^(n/10)`` Hz, edges ``f_c 10^(+-1/20)``), each band's mean square
  the part of the history's (Parseval over its discrete Fourier transform) in the band: the
  bands' mean squares add up to the history's.
- ``KB_F(t)`` (DIN 4150-2): the velocity weighted by the first-order high-pass ``H(f) = i f /
  (f_0 + i f)``, ``f_0 = 5.6 Hz`` (``|H| = 1 / sqrt(1 + (f_0 / f)^2)``, applied in the
  frequency domain on the history padded to twice its length), then the exponential running
  RMS with the time constant ``tau = 0.125 s`` ("fast"); ``KB_Fmax`` its largest value.
"""

from __future__ import annotations

import numpy as np

from fourtrack.runtime import checks
from fourtrack.runtime.excitation.spectra import BAND_EDGE, third_octave_bands

#: Reference velocity (m/s) of velocity levels.
V_REF = 1e-9
#: DIN 4150-2's weighting corner (Hz) and the "fast" time constant (s).
KB_CORNER, KB_TAU = 5.6, 0.125


def _history(where: str, velocity, dt: float) -> tuple[np.ndarray, float]:
    v = np.asarray(velocity, dtype=float)
    dt = checks.real(where, "dt", dt, "s")
    if v.ndim < 1 or v.shape[-1] < 2 or not np.all(np.isfinite(v)):
        raise checks.InputValueError(f"{where}: velocity must be a finite history of at least "
                                     "2 samples (last axis)")
    if not (np.isfinite(dt) and dt > 0):
        raise checks.InputValueError(f"{where}: dt = {dt!r} s must be > 0")
    return v, dt


def third_octave_levels(velocity, dt: float, f_low: float = 1.0, f_high: float = 80.0
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Band centres (Hz) from ``f_low`` to ``f_high`` that the history resolves (its length
    gives the lowest, its sampling the highest) and the velocity levels (dB re 1e-9 m/s) of
    ``velocity`` (m/s, last axis time, step ``dt`` s) in them; ``-inf`` for an empty band."""
    v, dt = _history("third_octave_levels", velocity, dt)
    n = v.shape[-1]
    f = np.fft.rfftfreq(n, dt)
    X = np.fft.rfft(v, axis=-1)
    # one-sided mean-square density per bin: 2 |X|^2 / n^2 (the mean and Nyquist bins once)
    ms = 2.0 * np.abs(X) ** 2 / n ** 2
    ms[..., 0] /= 2
    if n % 2 == 0:
        ms[..., -1] /= 2
    centres = third_octave_bands(max(f_low, BAND_EDGE / (n * dt)), min(f_high, 0.5 / dt
                                                                       / BAND_EDGE))
    lo, hi = centres / BAND_EDGE, centres * BAND_EDGE
    inside = (f[None, :] >= lo[:, None]) & (f[None, :] < hi[:, None])       # (bands, bins)
    band_ms = ms @ inside.T.astype(float)
    with np.errstate(divide="ignore"):
        return centres, 10 * np.log10(band_ms / V_REF ** 2)


def kb_f(velocity, dt: float) -> np.ndarray:
    """``KB_F(t)`` (m/s) of DIN 4150-2 for ``velocity`` (m/s, last axis time, step ``dt`` s)."""
    from scipy.signal import lfilter

    v, dt = _history("kb_f", velocity, dt)
    n = v.shape[-1]
    f = np.fft.rfftfreq(2 * n, dt)
    H = 1j * f / (KB_CORNER + 1j * f)
    kb = np.fft.irfft(np.fft.rfft(v, 2 * n, axis=-1) * H, 2 * n, axis=-1)[..., :n]
    a = np.exp(-dt / KB_TAU)
    return np.sqrt(lfilter([1 - a], [1, -a], kb ** 2, axis=-1))
