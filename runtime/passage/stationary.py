"""Stationary random response: transfer functions, PSDs, RMS values, one-third-octave bands.

A stationary random rail profile with one-sided PSD ``G(kappa)`` (m^2/(rad/m), see
:mod:`~fourtrack.runtime.excitation.spectra`) is seen by the leading wheel, at speed ``v``, as a random
signal of one-sided PSD ``G(2 pi f / v) 2 pi / v`` per Hz; every other wheel sees the same
signal delayed by ``l_i / v``.  The delays are inside the transfer functions (eq. 41), so for
any output ``y``, ``S_y(f) = |H_y(f)|^2 G(2 pi f / v) 2 pi / v`` (one-sided, unit^2/Hz), where
``H_y`` is the response of ``y`` per unit of the leading wheel's excitation (eq. 42 with
``dw = 1``).

The RMS is ``sqrt(∫ S_y df)`` over the frequencies of the spectrum's valid band, by the
trapezoidal rule on a logarithmic grid; the same sum on every other grid point estimates its
error (``rms_error``, stated in every result).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks
from fourtrack.runtime.excitation.spectra import BAND_EDGE, Spectrum, third_octave_bands
from fourtrack.runtime.passage.interaction import contact_response
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train


@dataclass(frozen=True)
class StationaryResponse:
    """PSDs (one-sided, per Hz) and RMS values of the outputs, wheels front to back.

    ``psd_*`` have shape ``(n_f, m)``; ``vehicle_psd`` ``(n_f, n_dofs)`` per vehicle;
    ``rms[name]`` the RMS over the band, ``rms_error[name]`` its estimated quadrature error.
    """

    frequency: np.ndarray          # Hz
    speed: float
    psd_irregularity: np.ndarray   # (n_f,) m^2/Hz, the profile as seen by any wheel
    psd_contact_force: np.ndarray  # N^2/Hz
    psd_wheel: np.ndarray          # m^2/Hz
    psd_rail: np.ndarray           # m^2/Hz, rail at the moving contacts
    vehicle_psd: list[np.ndarray]  # per vehicle (n_f, n_dofs), m^2/Hz or rad^2/Hz
    rms: dict
    rms_error: dict
    #: further approximations by name (a rail on sleepers: its sidebands' truncation)
    approximations: dict | None = None

    def band_levels(self, name: str, reference: float) -> tuple[np.ndarray, np.ndarray]:
        """One-third-octave band levels ``10 log10(∫_band S df / reference^2)`` (dB) of output
        ``name`` (``"contact_force"``, ``"wheel"``, ``"rail"``, ``"irregularity"``); returns
        ``(centre frequencies Hz, levels (n_bands, m) dB)``; bands inside the grid only."""
        S = getattr(self, f"psd_{name}")
        S = S if S.ndim == 2 else S[:, None]
        f = self.frequency
        centres = third_octave_bands(f[0] * BAND_EDGE, f[-1] / BAND_EDGE)
        levels = []
        for fc in centres:
            lo, hi = fc / BAND_EDGE, fc * BAND_EDGE
            fine = np.geomspace(lo, hi, 1025)
            band = np.stack([np.interp(np.log(fine), np.log(f), S[:, j]) for j in
                             range(S.shape[1])], axis=1)
            levels.append(10 * np.log10(np.trapezoid(band, fine, axis=0) / reference**2))
        return centres, np.array(levels)


def transfer_functions(track: Track, train: Train, v: float, frequency: np.ndarray):
    """Eq. 42 per unit of the leading wheel's excitation: a ContactResponse whose ``force``,
    ``wheel``, ``rail`` are ``H`` (N/m, m/m, m/m) at ``frequency`` (Hz)."""
    Om = 2 * np.pi * np.asarray(frequency, dtype=float)
    return contact_response(track, train, v, Om, np.ones(Om.size))


def log_grid_rms(S: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``sqrt(int S df)`` along axis 0 by the trapezoidal rule in ``log f``, and the
    difference to the same rule on every other point (the error estimate)."""
    x = np.log(f)
    full = np.trapezoid(S * f[:, None], x, axis=0)
    half = np.trapezoid(S[::2] * f[::2, None], x[::2], axis=0)
    return np.sqrt(full), np.abs(np.sqrt(half) - np.sqrt(full))


def stationary_response(track: Track, train: Train, v: float, spectrum: Spectrum,
                        band: tuple[float, float] | None = None, n: int = 4001
                        ) -> StationaryResponse:
    """PSDs and RMS of contact forces, wheel and rail displacements and vehicle DOFs.

    ``band`` (rad/m) defaults to the spectrum's valid range; the frequencies are
    ``v kappa / 2 pi`` over it, ``n`` log-spaced points (odd, for the error estimate).
    """
    if not isinstance(track, Track):
        raise checks.InputValueError(
            f"stationary_response: track is a {type(track).__name__}; on a rail on sleepers "
            "the response is cyclostationary: use sleeper_stationary_response")
    band = spectrum.valid if band is None else band
    spectrum._check_band(*band)
    n = n + 1 - n % 2
    f = np.geomspace(v * band[0] / (2 * np.pi), v * band[1] / (2 * np.pi), n)
    H = transfer_functions(track, train, v, f)
    S_in = spectrum.psd(2 * np.pi * f / v) * 2 * np.pi / v
    psd = {name: np.abs(getattr(H, attr)) ** 2 * S_in[:, None]
           for name, attr in (("contact_force", "force"), ("wheel", "wheel"), ("rail", "rail"))}
    vehicle = [np.abs(d) ** 2 * S_in[:, None] for d in train.vehicle_dofs(H.Omega, H.wheel)]
    rms, err = {}, {}
    for name, S in [*psd.items(), ("irregularity", S_in[:, None])]:
        rms[name], err[name] = log_grid_rms(S, f)
    for i, Sv in enumerate(vehicle):
        rms[f"vehicle_{i + 1}"], err[f"vehicle_{i + 1}"] = log_grid_rms(Sv, f)
    return StationaryResponse(frequency=f, speed=float(v), psd_irregularity=S_in,
                              psd_contact_force=psd["contact_force"], psd_wheel=psd["wheel"],
                              psd_rail=psd["rail"], vehicle_psd=vehicle, rms=rms,
                              rms_error=err)
