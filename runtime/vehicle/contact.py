"""Linearised Hertzian wheel-rail contact stiffness.

Hertz's law for two bodies of principal radii ``R_wheel`` (rolling radius) and ``R_rail``
(transverse radius of the rail head), crossed at right angles, in the equivalent-sphere
approximation of Johnson, K. L. (1985), *Contact Mechanics*, Cambridge University Press,
sect. 4.2, eqs. (4.22)-(4.23) with ``R_e = sqrt(R_wheel R_rail)`` (eq. 4.29; Johnson gives
it as within a few per cent of the exact elliptic solution for ``1/5 < R_wheel / R_rail <
5`` — his statement, not checked here):

    P = (4/3) E* sqrt(R_e) delta^(3/2),        E* = E / (2 (1 - nu^2))   (same material)

so the stiffness about the static load ``P0`` is ``k_H = dP/d delta = (3/2) P0 / delta_0 =
(3/2) (4/3 E* sqrt(R_e))^(2/3) P0^(1/3)`` (N/m).  Linearising is valid while the dynamic force
stays small against ``P0`` (no loss of contact).
"""

from __future__ import annotations

import numpy as np


def hertz_stiffness(static_load: float | np.ndarray, wheel_radius: float, rail_radius: float,
                    E: float = 2.1e11, nu: float = 0.3) -> np.ndarray:
    """``k_H`` (N/m) of the linearised Hertz contact at ``static_load`` (N, > 0)."""
    P = np.asarray(static_load, dtype=float)
    for name, value in (("wheel_radius", wheel_radius), ("rail_radius", rail_radius),
                        ("E", E)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"hertz_stiffness: {name} = {value!r} must be > 0")
    if not 0 <= nu < 0.5:
        raise ValueError(f"hertz_stiffness: nu = {nu!r} must be in [0, 0.5)")
    if np.any(~(P > 0)):
        raise ValueError(f"hertz_stiffness: static_load = {P.tolist()!r} N must be > 0")
    E_star = E / (2 * (1 - nu**2))
    C = 4 / 3 * E_star * np.sqrt(np.sqrt(wheel_radius * rail_radius))
    return 1.5 * C ** (2 / 3) * P ** (1 / 3)
