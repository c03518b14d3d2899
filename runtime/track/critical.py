"""Critical speeds of a track: where a moving constant load resonates.

A constant load moving at ``v`` excites free waves whose phase velocity equals ``v``: on the
undamped track (every ``c_*`` set to zero), ``D1(k, omega = -v k) = 0`` then has real roots
``k``.  The critical speeds are the speeds at which real roots first appear (the minima of
the phase velocity of each dispersion branch).  For an Euler–Bernoulli beam on a Winkler
foundation the lowest is ``(4 k EI / rhoA^2)^(1/4)``.

A ``mass`` layer (smeared sleepers, a ballast mass) has no bending stiffness: its local
resonance ``omega_0 = sqrt(k_above + k_below) / m`` is a flat dispersion branch that the
line ``omega = v k`` crosses at every speed (at ``k = omega_0 / v``).  Those real roots are
present from the lowest speed on; they are not critical speeds of the beams, and the count
starts above them.  :func:`local_resonances` gives their frequencies.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import ModuleType

import numpy as np

from fourtrack.runtime import resources
from fourtrack.runtime.track import stack


def _undamped(module: ModuleType, params: Mapping[str, float]) -> dict[str, float]:
    return {n: (0.0 if n.startswith("c_") else float(x)) for n, x in params.items()
            if n in module.PARAMETERS}


def _n_real_roots(module: ModuleType, params: Mapping[str, float], v: np.ndarray) -> np.ndarray:
    ms = stack.MovingStack.of(module, np.zeros_like(v), v, params)
    # the roots continued along the speeds from companion solves every STRIDE-th speed,
    # polished on the continued fraction's values; where the iteration does not settle (a
    # double root at a touching speed converges slowly) the companion roots are kept
    s = ms.roots(ms.degree(), strict=False)
    # A real polynomial: roots are real or come in conjugate pairs; a double root at the
    # touching speed splits by ~sqrt(eps), hence the loose tolerance.
    return np.sum(np.abs(s.imag) <= 1e-6 * np.abs(s), axis=-1)


def local_resonances(module: ModuleType, params: Mapping[str, float]) -> dict[str, float]:
    """Frequencies (Hz) ``sqrt((k_above + k_below) / m) / (2 pi)`` of the ``mass`` layers.

    The undamped local resonance of each mass layer with the layers next to it held.
    """
    out = {}
    supports = module.SUPPORTS
    for j, (name, kind) in enumerate(zip(module.LAYERS, module.LAYER_KINDS, strict=True)):
        if kind != "mass":
            continue
        springs = [f"k_{supports[i]}" for i in (j - 1, j) if 0 <= i]
        k = sum(float(params.get(s, 0.0)) for s in springs)
        out[name] = float(np.sqrt(k / float(params[f"rhoA_{name}"])) / (2 * np.pi))
    return out


def critical_speeds_seconds(degree: int, n_grid: int = 4001) -> float:
    """Rough time (s) of :func:`critical_speeds` on the reference 2-core machine for a
    kernel of ``degree`` in ``k`` (4 a Timoshenko layer) scanned at ``n_grid`` speeds:
    ``0.25 + 9 (degree / 64)^4`` s for 4001 speeds.  Measured: 0.34, 0.83, 2.9-9.1 and 153 s
    for degrees 16, 32, 64 and 128 (declared stacks of Timoshenko layers; the conditioning
    of the stack, not only its depth, sets how often the roots need a companion solve)."""
    return (0.25 + 9.0 * (degree / 64.0) ** 4) * n_grid / 4001


#: The scan's speed step (m/s): the default 4001 speeds up to 2000 m/s.
CRITICAL_GRID_STEP = 2000.0 / 4001


def critical_speeds(module: ModuleType, params: Mapping[str, float], v_max: float = 2000.0,
                    n_grid: int | None = None) -> np.ndarray:
    """Speeds (m/s) at which the undamped track's moving-load problem becomes resonant.

    Scans ``0 < v <= v_max`` (``n_grid`` speeds; default :data:`CRITICAL_GRID_STEP` apart,
    4001 up to 2000 m/s) and refines every speed at which the number of real roots of
    ``D1(k, -v k)`` increases by bisection to 1e-9 relative.  Real roots present already at the
    lowest speed (the mass layers' local resonances) are not counted.  Ascending; empty if
    none.
    """
    p = _undamped(module, params)
    n_grid = max(8, round(v_max / CRITICAL_GRID_STEP)) if n_grid is None else n_grid
    degree = stack.degrees(module)[1]
    resources.check_time(
        "the undamped track's critical-speed scan", critical_speeds_seconds(degree, n_grid),
        {"layers": str(len(module.LAYERS)), "degree in k": str(degree),
         "speeds": f"{n_grid} up to {v_max:g} m/s"},
        "Give fewer layers (merge similar ones), or scan fewer speeds (critical-speed "
        "--speed-range).")
    v = np.linspace(v_max / n_grid, v_max, n_grid)
    count = _n_real_roots(module, p, v)
    jumps = np.nonzero(np.diff(count) > 0)[0]
    lo, hi = v[jumps], v[jumps + 1]
    target = count[jumps]
    for _ in range(60):
        if lo.size == 0:
            break
        mid = 0.5 * (lo + hi)
        above = _n_real_roots(module, p, mid) > target
        hi = np.where(above, mid, hi)
        lo = np.where(above, lo, mid)
        if np.all(hi - lo <= 1e-9 * hi):
            break
    return hi


#: Positions (m, from the load; negative behind it) over which the amplification takes the
#: largest deflection: at speed the deepest point falls behind the load.
AMPLIFICATION_XI = np.linspace(-40.0, 40.0, 321)


def amplification(track, speeds, xi: np.ndarray = AMPLIFICATION_XI, layer: int = 0
                  ) -> np.ndarray:
    """Dynamic amplification of a constant load moving at each speed (m/s) on a track with a
    Kelvin–Voigt foundation: the largest deflection of ``layer`` over ``xi`` over the static
    deflection under the load.  Exact (residues at ``Omega = 0``)."""
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    static = np.real(track.poles(np.zeros(1), 0.0).greens(np.zeros(1), layer)[0, 0])
    out = np.empty(speeds.size)
    for i, v in enumerate(speeds):      # one pole expansion per speed
        out[i] = np.max(np.abs(np.real(track.poles(np.zeros(1), v).greens(xi, layer)[0])))
    return out / static


def amplification_peaks(curve, v_lo: float, v_hi: float, n_scan: int = 48,
                        rtol: float = 1e-3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Speeds of the local maxima of ``curve(speeds) -> amplification`` in ``[v_lo, v_hi]``.

    ``n_scan`` geometric speeds, then every interior maximum refined by golden-section search
    between its neighbours to ``rtol`` of the speed.  Returns the peak speeds (ascending) and
    the scanned speeds and amplifications."""
    v = np.geomspace(v_lo, v_hi, n_scan)
    a = curve(v)
    peaks = [i for i in range(1, n_scan - 1) if a[i] > a[i - 1] and a[i] >= a[i + 1]]
    golden = (np.sqrt(5) - 1) / 2
    found = []
    for i in peaks:        # a few peaks, a dozen evaluations each
        lo, hi = v[i - 1], v[i + 1]
        x1, x2 = hi - golden * (hi - lo), lo + golden * (hi - lo)
        f1, f2 = curve(np.array([x1, x2]))
        while hi - lo > rtol * hi:
            if f1 >= f2:
                hi, x2, f2 = x2, x1, f1
                x1 = hi - golden * (hi - lo)
                f1 = curve(np.array([x1]))[0]
            else:
                lo, x1, f1 = x1, x2, f2
                x2 = lo + golden * (hi - lo)
                f2 = curve(np.array([x2]))[0]
        found.append(0.5 * (lo + hi))
    return np.array(sorted(found)), v, a
