"""Conservation of energy in steady state: power fed in at the moving contacts equals the
power dissipated in the vehicle's dampers plus that dissipated in the track's dampers over
the whole infinite track (Parseval in the wavenumber domain)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate

from fourtrack.runtime import stack
from fourtrack.runtime.interaction import contact_response
from fourtrack.runtime.irregularity import Harmonic
from fourtrack.runtime.receptance import PoleExpansion
from fourtrack.runtime.track import Track
from fourtrack.runtime.train import Train, Vehicle


def track_dissipation(track, N, positions, Omega, v):
    """Time-averaged power (W) in every Kelvin-Voigt layer of the infinite track.

    In the moving frame the track field is W(xi) e^{i Omega t}; a material point's velocity
    has the amplitude (i Omega - v d/dxi) W, i.e. i omega W(k) with omega = Omega - v k, so
    P = 1/2 sum_j c_j (1/2pi) ∫ omega^2 |sum_i N_i e^{i k l_i}|^2 |(R_j - R_j+1)/D1|^2 dk.
    """
    mod, p = track.module, track.params

    def integrand(k):
        w = Omega - v * k
        load = np.abs(np.sum(N * np.exp(1j * k * positions))) ** 2
        R = np.append(stack.layer_ratios(mod, k, w, p), 0.0)
        D = stack.D1(mod, k, w, p)
        rel = np.abs((R[:-1] - R[1:]) / D) ** 2
        c = np.array([p[f"c_{s}"] for s in mod.SUPPORTS])
        return 0.5 * w**2 * load * np.sum(c * rel) / (2 * np.pi)

    total = 0.0
    edges = [-np.inf, -60, -20, -10, -5, -2, 0, 2, 5, 10, 20, 60, np.inf]
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        val, _ = integrate.quad(integrand, a, b, limit=2000, epsabs=0, epsrel=1e-10)
        total += val
    return total


@pytest.mark.parametrize("v, wavelength", [(40.0, 3.0), (80.0, 0.9), (120.0, 7.0)])
def test_power_balance_bogie_on_euler_rail(v, wavelength):
    track = Track.from_catalog("rail_euler", "rail_euler_paper")
    bogie = Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper")
    train = Train((bogie,))
    irr = Harmonic(wavelength=wavelength, amplitude=1e-4, phase=0.3)
    kappa = irr.wavenumber
    Om = np.array([kappa * v])
    resp = contact_response(track, train, v, Om, np.array([irr.complex_amplitude]))
    N = resp.force[0]
    l = resp.positions
    # slope of the deformed rail at each contact: W'(-l_i) = sum_j N_j G'(l_j - l_i)
    poles = resp.poles
    dpoles = PoleExpansion(roots=poles.roots, residues=poles.residues * 1j * poles.roots[None])
    slope_rail = (dpoles.greens(l[None, :] - l[:, None])[0] @ N)
    slope_irr = 1j * kappa * irr.complex_amplitude * np.exp(-1j * kappa * l)
    p_in = -v * 0.5 * np.real(np.sum(N * np.conj(slope_rail + slope_irr)))
    # vehicle dampers: all DOFs harmonic at Omega in the vehicle's frame
    u = np.concatenate([bogie.free_dofs(Om, resp.wheel)[0], resp.wheel[0]])
    C = bogie.module.damping_matrix(bogie.params)
    p_vehicle = 0.5 * Om[0] ** 2 * np.real(np.conj(u) @ C @ u)
    p_track = track_dissipation(track, N, l, Om[0], v)
    assert p_in > 0 and p_vehicle > 0 and p_track > 0
    assert p_vehicle + p_track == pytest.approx(p_in, rel=1e-6)
    print(f"v={v} lambda={wavelength}: in {p_in:.6e} W, vehicle {p_vehicle:.6e} W, "
          f"track {p_track:.6e} W, imbalance {(p_vehicle + p_track) / p_in - 1:.2e}")
