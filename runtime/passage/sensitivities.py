"""Exact derivatives of a passage's dynamic contact forces with respect to every track
parameter: the receptance's pole derivatives (:mod:`fourtrack.runtime.track.sensitivities`)
carried through the contact solve of eq. 42.

Exact up to rounding: tested against fourth-order central differences of ``simulate``'s
contact forces for all 12 parameters of the slab track under the bogie (1e-8).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from fourtrack.runtime import resources
from fourtrack.runtime.passage.interaction import excitation, times_blocks, vehicle_forces
from fourtrack.runtime.passage.simulation import irregularity_spectrum
from fourtrack.runtime.passage.window import DEFAULT_TOL, choose_grid
from fourtrack.runtime.track.sensitivities import pole_gradient
from fourtrack.runtime.track.track import Track


@dataclass(frozen=True)
class PassageGradient:
    """Dynamic contact forces of a passage and their exact parameter derivatives.

    ``time`` (n_t,) s, ``contact_force`` (n_t, m) N, ``gradient`` (P, n_t, m) N per SI unit
    of each parameter in ``names``, on the grid ``grid`` (that of :func:`simulate`)."""

    time: np.ndarray
    contact_force: np.ndarray
    gradient: np.ndarray
    names: tuple[str, ...]
    grid: object


def contact_force_gradient(track: Track, train, v: float, irregularity, tol: float | None = None,
                           parameters: tuple[str, ...] | None = None,
                           grid=None) -> PassageGradient:
    """The passage's dynamic contact forces (as :func:`~fourtrack.runtime.passage.simulation.simulate`
    computes them, on the same grid) and their exact derivatives with respect to the track's
    parameters.

    Through the contact solve (eq. 42, ``S w = b dw`` with ``S = I + A K*``): ``K*`` and the
    excitation do not depend on the track, so ``dw = S^-1 (dA/dp) N`` and ``dN = -K* dw``,
    with ``dA_ij / dp = dG(l_j - l_i) / dp`` from the poles' derivatives.  The ``m x m``
    system is solved densely per frequency, so this is for a vehicle or a few (the memory
    plan refuses what does not fit).
    """
    tol = DEFAULT_TOL if tol is None else tol
    if grid is None:
        grid = choose_grid(train, v, irregularity, tol)
    grid = replace(grid, t0=np.floor(grid.t0 / grid.dt + 1e-9) * grid.dt)   # as simulate
    names = tuple(track.module.PARAMETERS) if parameters is None else tuple(parameters)
    positions = train.wheel_positions
    m, B, P = positions.size, grid.Omega.size, len(names)
    resources.check("contact_force_gradient", resources.BASELINE + 16.0 * B * (4 * P * m * m
                                                                                + P * m + 8 * m),
                    {"frequencies": f"{B}", "wheels": f"{m}", "parameters": f"{P}"},
                    "Use fewer parameters, a shorter train or a coarser tolerance.")
    Omega = grid.Omega
    g = pole_gradient(track, Omega, v, names)
    xi = positions[None, :] - positions[:, None]
    A = g.greens(xi)                                           # (B, m, m)
    dA = g.greens_gradient(xi)                                 # (P, B, m, m)
    blocks = train.wheel_impedance_blocks(Omega)
    S = times_blocks(A, blocks)
    S += np.eye(m)
    dw = irregularity_spectrum(irregularity, Omega, v)
    wheel = np.linalg.solve(S, excitation(Omega, positions, v, dw, None)[..., None])[..., 0]
    force = vehicle_forces(blocks, wheel)
    dwheel = np.linalg.solve(S[None], (dA @ force[None, ..., None]))[..., 0]   # (P, B, m)
    dforce = np.stack([vehicle_forces(blocks, dwheel[p]) for p in range(P)])   # -K* dw
    return PassageGradient(time=grid.time, contact_force=grid.to_time(force),
                           gradient=np.stack([grid.to_time(dforce[p]) for p in range(P)]),
                           names=names, grid=grid)
