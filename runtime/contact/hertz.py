"""Hertz's law with loss of contact, and its solve at each time step.

The total contact force of a wheel is ``P = C_H delta^(3/2)`` for a compression
``delta > 0`` and ``P = 0`` when the wheel lifts off (``delta <= 0``): the contact carries no
tension.  ``C_H = (4/3) E* sqrt(R_e)`` for a wheel of rolling radius ``R_wheel`` on a rail
head of transverse radius ``R_rail`` (Johnson, K. L. (1985), *Contact Mechanics*, sect. 4.2,
equivalent sphere ``R_e = sqrt(R_wheel R_rail)``, ``E* = E / (2 (1 - nu^2))``: the same law
:func:`~fourtrack.runtime.vehicle.contact.hertz_stiffness` linearises).  At the static load
``P0`` the compression is ``delta_0 = (P0 / C_H)^(2/3)``.

Each step solves, for the dynamic forces ``N = P - P0`` of all wheels at once,

    N + P0 = C_H [delta_0 + c - S N]_+^(3/2)

(``c``: the compression change with ``N = 0``, ``S``: the step's compliance of wheels and
rail) by Newton's method from the previous step's forces.  The law is monotone and ``S``
positive definite, so the root is unique; a step into tension stops at ``N = -P0`` (no
contact).
"""

from __future__ import annotations

import numpy as np

from fourtrack.runtime.vehicle.contact import hertz_stiffness


class ContactSolveError(RuntimeError):
    """Newton's method did not converge at a time step."""


def hertz_coefficient(wheel_radius: float, rail_radius: float, E: float = 2.1e11,
                      nu: float = 0.3) -> float:
    """``C_H`` (N/m^1.5) of Hertz's law (module docstring)."""
    # k_H = (3/2) C^(2/3) P^(1/3): at P = 1 N it gives C directly
    return float((hertz_stiffness(1.0, wheel_radius, rail_radius, E, nu) / 1.5) ** 1.5)


def static_compression(P0: np.ndarray, C_H: np.ndarray) -> np.ndarray:
    """``delta_0 = (P0 / C_H)^(2/3)`` (m)."""
    return (np.asarray(P0, dtype=float) / C_H) ** (2 / 3)


def linearised_stiffness(P0: np.ndarray, C_H: np.ndarray) -> np.ndarray:
    """``dP/d delta`` at the static load: ``(3/2) C_H^(2/3) P0^(1/3)`` (N/m)."""
    return 1.5 * np.asarray(C_H, dtype=float) ** (2 / 3) * np.asarray(P0, dtype=float) ** (1 / 3)


def solve_forces(c: np.ndarray, S: np.ndarray, P0: np.ndarray, C_H: np.ndarray,
                 d0: np.ndarray, N: np.ndarray, rtol: float = 1e-10,
                 max_iter: int = 60) -> np.ndarray:
    """The dynamic forces ``N`` (N) of the step equation (module docstring), from the guess
    ``N``.

    Newton's steps take the Jacobian's diagonal only while that converges (within one step
    the wheels barely feel each other: waves between them take tens of steps), the whole
    Jacobian after a few iterations."""
    # called at every time step of every wheel: array methods, not numpy's function
    # wrappers (a third of this function's time on 32 wheels)
    scale = rtol * P0.max()
    diag = S.diagonal()
    base = d0 + c
    for it in range(max_iter):
        root = np.sqrt((base - S @ N).clip(0.0))
        g = N + P0 - C_H * (root * root * root)
        if np.abs(g).max() <= scale:
            return N
        slope = 1.5 * C_H * root
        if it < 8:
            step = g / (1.0 + slope * diag)
        else:
            J = S * slope[:, None]
            J.flat[::J.shape[0] + 1] += 1.0
            step = np.linalg.solve(J, g)
        N = np.maximum(N - step, -P0)        # no tension: the force never drops below -P0
    raise ContactSolveError(f"the contact forces did not converge in {max_iter} Newton "
                            f"iterations (residual {np.max(np.abs(g)):.3g} N)")
