"""The track's moving-frame Green's function by adaptive quadrature over real wavenumbers.

The independent second method beside the residues of ``runtime/track/receptance.py``: it needs no
roots, so it also integrates kernels that are not rational in ``k`` (a foundation impedance
supplied as a function), and it checks the residues.  Accuracy: the requested ``epsrel`` on
the whole vector (default ``1e-10``) relative to the largest value of each part; against the
residues it agrees to 1e-8 for every catalog track, on and off the load (``tests/test_receptance.py``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import ModuleType

import numpy as np

from fourtrack.runtime.track import stack


def greens_function_quad(
    module: ModuleType, params: Mapping[str, float], xi: float, Omega: np.ndarray, v: float,
    layer: int = 0, foundation: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
    epsrel: float = 1e-10, k_max: float | None = None,
) -> np.ndarray:
    """``G_layer(xi, Omega, v)`` (m/N) by adaptive quadrature over real ``k``.

    ``foundation(k, omega)`` gives the dynamic stiffness (N/m^2) of a track whose last support
    is a run-time ``impedance``.  On ``|k| <= k_max`` (rad/m; it must exceed the wavenumbers
    where the kernel peaks; default ``max(50, 2 max(Omega) / v)``, beyond the quasi-static
    point ``k = Omega / v`` of the moving frame) ``quad_vec`` integrates all ``Omega`` at once with a max-norm
    error below ``epsrel`` of the largest value of each part; the tails ``|k| > k_max`` are
    smooth: for ``xi = 0`` ``quad_vec`` again, for ``xi != 0`` QUADPACK's Fourier-integral
    rule (QAWF) per frequency, which handles the ``exp(i k xi)`` oscillation exactly.
    """
    from scipy import integrate  # here, not at import: it costs 0.1 s to import
    Omega = np.atleast_1d(np.asarray(Omega, dtype=float))
    extra = () if foundation is None else (foundation,)

    def kernel(k, with_phase=True):
        w = Omega - v * k
        args = (module, k, w, params) + tuple(f(k, w) for f in extra)
        d1, ratios, _ = stack.condensed(*args)
        val = ratios[layer] / d1
        return val * np.exp(1j * k * xi) if with_phase else val

    def stacked(k):
        val = kernel(k)
        return np.concatenate([val.real, val.imag])

    n = Omega.size
    total = np.zeros(n, dtype=complex)
    if k_max is None:
        k_max = max(50.0, 2 * float(np.max(np.abs(Omega))) / abs(v)) if v else 50.0
    # The kernel peaks at the track's characteristic wavenumbers (0.1 to 10 rad/m, and near
    # Omega / v): breakpoints on a geometric ladder let the adaptive rule find them.
    ladder = [x for x in (1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0) if x < k_max]
    edges = [-k_max, *[-x for x in reversed(ladder)], 0.0, *ladder, k_max]
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        val, _ = integrate.quad_vec(stacked, a, b, epsabs=1e-300, epsrel=epsrel, norm="max",
                                    limit=20000)
        total += val[:n] + 1j * val[n:]
    if xi == 0:
        for a, b in ((k_max, np.inf), (-np.inf, -k_max)):
            val, _ = integrate.quad_vec(stacked, a, b, epsabs=1e-300, epsrel=epsrel,
                                        norm="max", limit=20000)
            total += val[:n] + 1j * val[n:]
    else:
        w_abs, sgn = abs(xi), np.sign(xi)
        for i in range(n):
            for side in (1.0, -1.0):
                # ∫_{k_max}^inf f(side u) exp(i side xi u) du with f = fr + i fi; QAWF needs
                # an absolute tolerance, so the integrand is scaled to O(1) by its size at
                # k_max times k_max (the tail's order of magnitude).
                scale = abs(kernel(side * k_max, with_phase=False)[i]) * k_max or 1.0

                def f_re(u, i=i, side=side, scale=scale):
                    return kernel(side * u, with_phase=False)[i].real / scale

                def f_im(u, i=i, side=side, scale=scale):
                    return kernel(side * u, with_phase=False)[i].imag / scale

                def fourier(f, weight, scale=scale):
                    return integrate.quad(f, k_max, np.inf, weight=weight, wvar=w_abs,
                                          epsabs=epsrel * 1e-2, limlst=100)[0] * scale

                c_r, s_r = fourier(f_re, "cos"), fourier(f_re, "sin")
                c_i, s_i = fourier(f_im, "cos"), fourier(f_im, "sin")
                s_sign = side * sgn  # sin(side * xi * u) = side * sgn(xi) * sin(|xi| u)
                total[i] += (c_r - s_sign * s_i) + 1j * (s_sign * s_r + c_i)
    return total / (2 * np.pi)
