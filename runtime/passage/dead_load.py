"""The moving dead load (eqs. 21-22): the train's static wheel loads riding on the track at
the train's speed.  Exact (residues at ``Omega = 0``); the deflection is constant in the
moving frame, so the vehicles do not move (the paper's section 4)."""

from __future__ import annotations

import numpy as np

from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train


def dead_load(track: Track, train: Train, v: float, x: np.ndarray, t: np.ndarray,
              layer: int = 0, g: float = 9.81, poles=None) -> np.ndarray:
    """Moving dead load (eq. 22): deflection of ``layer`` at ``x`` (m) and times ``t`` (s).

    ``w(x, t) = sum_i G_i G_layer(x - v t + l_i, Omega = 0, v)``; broadcasts ``x`` against
    ``t``.  Exact (residues); at ``v = 0`` the static deflection.  ``poles``: the track's
    pole expansion at ``Omega = 0`` and ``v`` (:func:`static_poles`), if already at hand.
    """
    loads = train.static_wheel_loads(g)
    xi = np.asarray(x, dtype=float) - v * np.asarray(t, dtype=float)
    poles = static_poles(track, v) if poles is None else poles
    total = 0.0
    for load, l in zip(loads, train.wheel_positions, strict=True):
        total = total + load * poles.greens(xi + l, layer)[0]
    return np.real(total)


def static_poles(track: Track, v: float):
    """The track's pole expansion at ``Omega = 0`` (the moving dead load's), checked against
    the critical speeds."""
    track.check_speed(v)
    return track.poles(np.zeros(1), v)


def _dead_load_under_wheels(track: Track, train: Train, v: float, g: float, poles
                            ) -> tuple[np.ndarray, np.ndarray]:
    """Static wheel loads (N) and the rail under each wheel from them (m): ``sum_j G_j
    A_ij(Omega = 0)``, constant in the moving frame."""
    static = train.static_wheel_loads(g)
    A0 = poles.matrix(train.wheel_positions)[0]
    return static, np.real(A0) @ static


def _snapshot_dead_load(track: Track, train: Train, v: float, sx: np.ndarray, st: np.ndarray,
                        g: float, poles) -> np.ndarray:
    """Moving dead load of every layer along ``sx`` at the times ``st``, (n_t, layers, n_x)."""
    layers = range(len(track.layers))
    return np.array([[dead_load(track, train, v, sx, ts, layer, g, poles) for layer in layers]
                     for ts in st]).reshape(st.size, len(layers), sx.size)
