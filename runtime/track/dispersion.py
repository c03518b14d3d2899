"""Free waves of the track at rest: dispersion curves and the decay of every wave.

At ``v = 0`` the kernel ``w_1 / p = num(k) / den(k)`` has poles at the wavenumbers of the
track's free waves at frequency ``omega``: ``den(k, omega) = det K'(k, omega) = 0``.  The
stack is even in ``k`` (every beam and layer equation is), so the roots come in pairs
``+-k``; each pair is reported once as ``|Re k| + i |Im k|``: ``Re k`` the wavenumber of the
wave's oscillation (``2 pi`` over its wavelength), ``Im k`` its decay along the rail
(neper/m): ``20 log10(e) |Im k| = 8.686 |Im k|`` dB/m.  The branches are sorted by real part
(purely evanescent waves, ``Re k = 0``, first).

The roots are those of the residue path (``runtime/track/stack.py``, ``runtime/track/roots.py``), so they
carry its accuracy (tested against the closed-form wavenumbers of an Euler-Bernoulli rail on a
Kelvin-Voigt foundation to 1e-10 relative).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks
from fourtrack.runtime.track import stack
from fourtrack.runtime.track.track import Track

#: ``20 log10(e)``: dB per neper of amplitude.
DB_PER_NEPER = 20.0 / np.log(10.0)


def undamped_parameters(track: Track) -> dict[str, float]:
    """The track's parameters with every viscous damping (unit N s/m^2) set to zero."""
    table = track.module.PARAMETERS
    return {n: (0.0 if table[n][0] == "N s/m^2" else v) for n, v in track.params.items()}


@dataclass(frozen=True)
class Dispersion:
    """Free wavenumbers ``k`` (rad/m) of the track at rest, one per ``+-k`` pair.

    Attributes
    ----------
    Omega : ndarray (n,)
        Angular frequencies (rad/s).
    wavenumbers : ndarray (n, branches)
        ``|Re k| + i |Im k|`` of every pair, sorted by real part.
    """

    Omega: np.ndarray
    wavenumbers: np.ndarray

    @property
    def decay_db_per_m(self) -> np.ndarray:
        """Decay of every wave along its way, ``8.686 |Im k|`` (dB/m), shape (n, branches)."""
        return DB_PER_NEPER * np.abs(self.wavenumbers.imag)

    def least_decay_db_per_m(self) -> np.ndarray:
        """Decay (dB/m) of the wave that decays least: the one that carries vibration
        farthest along the rail and sets the decay a hammer test measures far away."""
        return self.decay_db_per_m.min(axis=1)


def dispersion(track: Track, Omega: np.ndarray, undamped: bool = False) -> Dispersion:
    """The free waves of ``track`` at rest at the angular frequencies ``Omega`` (rad/s).

    ``undamped``: every viscous damping set to zero (real wavenumbers for propagating waves,
    imaginary ones for evanescent waves).
    """
    Omega = checks.frequencies("dispersion", Omega).astype(float)
    params = undamped_parameters(track) if undamped else dict(track.params)
    ms = stack.MovingStack.of(track.module, Omega, 0.0, params)
    degree = ms.degree()      # at v = 0 the mass layers' v-terms vanish: a lower degree
    roots = ms.roots(degree)
    scale = np.abs(roots).max(axis=1, keepdims=True)
    tiny = 1e-9 * scale
    keep = (roots.real > tiny) | ((np.abs(roots.real) <= tiny) & (roots.imag > 0))
    if not np.all(keep.sum(axis=1) == degree // 2):
        raise ArithmeticError("dispersion: the free wavenumbers did not come in +-k pairs; "
                              "the stack may be too ill-conditioned at these frequencies")
    k = roots[keep].reshape(Omega.size, degree // 2)
    # one of each pair, on an axis where it is within rounding of it
    re = np.where(np.abs(k.real) <= tiny, 0.0, np.abs(k.real))
    im = np.where(np.abs(k.imag) <= tiny, 0.0, np.abs(k.imag))
    k = re + 1j * im
    k = np.take_along_axis(k, np.argsort(k.real, axis=1, kind="stable"), axis=1)
    return Dispersion(Omega=Omega, wavenumbers=k)
