"""The ground's dynamic stiffness under a track, ``K_g(k, omega)``: the layered ground's
surface flexibility (:mod:`fourtrack.runtime.ground.layers`) integrated across the track's
contact strip, and the surface's response beside it.

``1 / K_g(k, omega) = 1/pi int_0^inf H_zz(sqrt(k^2 + k_y^2), omega) sinc^2(k_y b) dk_y``
(Sheng, Jones & Thompson 1999) for a load spread evenly over the contact width ``2 b``:
:func:`equivalent_stiffness` from a table of ``kappa H_zz`` over ``(log omega, log kappa)``
(:class:`FlexibilityTable`), :func:`equivalent_stiffness_quad` by adaptive quadrature (the
independent check).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks, resources
from fourtrack.runtime.ground.layers import SoilLayer, surface_flexibility


def equivalent_stiffness_quad(profile: Sequence[SoilLayer], k, omega, width: float,
                              epsrel: float = 1e-6) -> np.ndarray:
    """The ground's dynamic stiffness under a track (N/m^2: force per unit length of track
    per metre of its mean deflection), at track wavenumbers ``k`` and frequencies ``omega``
    (broadcast against each other).

    A load ``q(x)`` spread evenly over the contact width ``width = 2 b`` (m) deflects the strip
    on average by ``q / K_g`` with (Sheng, Jones & Thompson 1999)

        1 / K_g(k, omega) = 1/pi int_0^inf H_zz(sqrt(k^2 + k_y^2), omega) sinc^2(k_y b) dk_y,

    ``sinc(u) = sin(u) / u`` (the load's transform across the strip, and the average over it).
    This is the stiffness of the whole strip; a half-track model (one rail) rests on half of
    it.  The independent second method beside :func:`equivalent_stiffness` (which it checks).
    Accuracy: ``scipy.integrate.quad_vec`` on ``0 <= k_y <= 200 / b`` to ``epsrel`` of
    the largest value (the Rayleigh wavenumbers breakpoints), beyond it the static asymptote
    ``H ~ (1 - nu) / (mu k_y)`` of the top layer in closed form; the whole agrees with a
    brute-force quadrature out to ``2000 / b`` to 1e-6 (``tests/test_ground.py``).  Slow for
    many points (one adaptive rule for all of them: 512 frequencies x 16 wavenumbers took
    193 s once); the memory plan refuses sizes above the budget.
    """
    from scipy import integrate

    b = 0.5 * checks.real("equivalent_stiffness_quad", "width", width, "m")
    if not b > 0:
        raise checks.InputValueError(f"equivalent_stiffness_quad: width = {width!r} m must "
                                     "be > 0")
    k, omega = np.broadcast_arrays(np.asarray(k, float), np.asarray(omega, float))
    # every integrand evaluation holds the assembled (2 n + 2)^2 system of every point, a few
    # times over; quad_vec keeps up to ~50 such evaluations of its intervals
    dofs = 2 * len(profile)
    resources.check("equivalent_stiffness_quad", resources.BASELINE + 16.0 * k.size * (4 * dofs ** 2
                                                                                 + 100),
                    {"points": f"{k.size} (k x omega)", "soil layers": f"{len(profile)}"},
                    "Use fewer wavenumbers or frequencies per call.")
    shape = k.shape
    kf, wf = k.reshape(-1), omega.reshape(-1)
    top = profile[0]
    K = 200.0 / b

    def integrand(ky):
        kappa = np.sqrt(kf ** 2 + ky ** 2)
        H = surface_flexibility(profile, np.maximum(kappa, 1e-12), wf)
        val = H * np.sinc(ky * b / np.pi) ** 2
        return np.concatenate([val.real, val.imag])

    # breakpoints: the waves' wavenumbers where the integrand may peak, and the sinc's scale
    speeds = [layer.rayleigh_wave_speed() for layer in profile]
    w_max = float(np.max(np.abs(wf))) if wf.size else 0.0
    points = sorted({p for p in [1.0 / b, 10.0 / b] + [w_max / c for c in speeds]
                     if 0 < p < K})
    total, _ = integrate.quad_vec(integrand, 0.0, K, epsrel=epsrel, epsabs=0.0, norm="max",
                                  points=points or None, limit=2000)
    n = kf.size
    inner = total[:n] + 1j * total[n:]
    tail = (1 - top.poisson_ratio) / (top.shear_modulus * (1 + 2j * top.damping_ratio
                                                           * np.sign(wf))) / (4 * b ** 2 * K ** 2)
    return (np.pi / (inner + tail)).reshape(shape)


#: Gauss–Legendre nodes on each panel of the strip integral.
STRIP_ORDER = 3
#: The table's lowest wavenumber (rad/m): a wavelength of 6000 km.
KAPPA_MIN = 1e-6
#: The frequency (rad/s) that stands for ``omega -> 0+``: hysteretic damping acting, no
#: inertia (the quasi-static limit of a moving load).
QUASI_STATIC = 1e-12
#: The least damping ratio of a soil layer that the integrals over the ground accept.
MIN_DAMPING = 5e-3
#: Table points per unit of ``log kappa`` everywhere, and per unit of ``log kappa`` times
#: ``xi`` in the band of the ground's free waves (``xi`` the least damping ratio).
BASE_DENSITY, WAVE_DENSITY = 12.0, 7.0
#: The fraction of that density in the waves' near field, beyond the slowest Rayleigh wave.
NEAR_FIELD = 0.3
#: ``sinc^2(k_y b)`` is integrated on panels ``0.5 / b`` wide out to ``STRIP_EXTENT / b``;
#: beyond, its mean ``1 / (2 b^2 k_y^2)`` is used (the rest oscillates to ~(b k_y)^-3).
STRIP_EXTENT = 80.0
_CHUNK = 65536          # values per batched evaluation (bounded temporaries)


def _wave_band(profile: Sequence[SoilLayer], omega_abs: np.ndarray) -> tuple[np.ndarray, ...]:
    """Wavenumbers between which the ground's free waves (poles and branch points of
    ``H_zz``) lie: from the fastest P wave's to the slowest shear wave's over 0.8 (a Rayleigh
    wave is slower than its shear wave, by 0.87 .. 0.96 for Poisson ratios 0 .. 0.5); and
    the end of their near field, at the slowest shear wave's over 0.4."""
    c_fast = max(layer.pressure_wave_speed for layer in profile)
    c_slow = min(layer.shear_wave_speed for layer in profile)
    return (omega_abs / (1.25 * c_fast), omega_abs / (0.8 * c_slow),
            omega_abs / (0.4 * c_slow))


def table_seconds(points: int, layers: int) -> float:
    """Rough time (s) of :meth:`FlexibilityTable.build` on the reference 2-core machine:
    ``H_zz`` costs ``2.2 + 4 n + 0.075 n^2`` microseconds a point on one core for ``n``
    layers (measured, 65536 points: 10 us for 2 layers, 103 us for 20, 286 us for 40: the
    layers' matrices, then the banded solve written densely), on every core."""
    return points * (2.2 + 4.0 * layers + 0.075 * layers ** 2) * 1e-6 / resources.threads()


@dataclass(frozen=True)
class FlexibilityTable:
    """``kappa H_zz(kappa, |omega_r|)`` tabulated on wavenumbers that resolve it, per frequency.

    Each row ``r`` holds the nodes ``kappa`` (rad/m, ascending, from :data:`KAPPA_MIN` to
    beyond the free waves, the layers' scale and the strip's ``STRIP_EXTENT / b``) and, on
    every interval between them, the cubic through the four nearest nodes in ``log kappa``
    (powers of ``log kappa - origin``, highest first).  The nodes follow a density (points
    per unit ``log kappa``): :data:`BASE_DENSITY` everywhere plus ``WAVE_DENSITY / xi`` in the
    band of the free waves, whose peaks are ``~ xi kappa`` wide.  Every row has as many nodes
    as the densest needs.
    """

    omega: np.ndarray        # (R,) |omega| rad/s, ascending
    kappa: np.ndarray        # (R, N)
    origin: np.ndarray       # (R, N-1)
    coef: np.ndarray         # (R, N-1, 4)

    @classmethod
    def build(cls, profile: Sequence[SoilLayer], width: float, omega: np.ndarray,
              k_max: float = 0.0) -> FlexibilityTable:
        """The table at the frequencies ``|omega|`` (rad/s; ascending, distinct) for a
        contact ``width`` (m), serving track wavenumbers up to ``k_max`` (rad/m)."""
        b = 0.5 * width
        w = np.abs(np.asarray(omega, float).reshape(-1))
        if w.size > 1 and not np.all(np.diff(w) > 0):
            raise ValueError("FlexibilityTable.build: |omega| must be ascending and distinct")
        for i, layer in enumerate(profile):
            if layer.damping_ratio < MIN_DAMPING:
                name = "the half-space" if i == len(profile) - 1 else f"layer {i + 1}"
                raise checks.InputValueError(
                    f"soil: damping_ratio = {layer.damping_ratio:g} of {name} is below "
                    f"{MIN_DAMPING:g}: the ground's free waves would be poles on the real "
                    "wavenumber axis, which the integrals over the ground cannot resolve "
                    "(their cost grows as 1 / damping); give the soil's damping (soils: "
                    "0.01 to 0.05)")
        xi = min(layer.damping_ratio for layer in profile)
        lo, hi, near = _wave_band(profile, w)
        top = profile[0]
        reach = max(1.5 * STRIP_EXTENT / b, 4.0 * float(k_max),
                    20.0 / top.thickness if np.isfinite(top.thickness) else 0.0)
        k_max = np.maximum(reach, 4.0 * near)
        u = np.linspace(0.0, 1.0, 4001)
        x0 = np.log(KAPPA_MIN)
        span = np.log(k_max)[:, None] - x0                            # (R, 1)
        kap = np.exp(x0 + span * u)                                   # (R, U)
        band = (kap >= lo[:, None]) & (kap <= hi[:, None])
        skirt = (kap > hi[:, None]) & (kap <= near[:, None])
        density = (BASE_DENSITY + WAVE_DENSITY / xi * (band + NEAR_FIELD * skirt)) * span
        S = np.concatenate([np.zeros((w.size, 1)), np.cumsum(
            0.5 * (density[:, 1:] + density[:, :-1]) * np.diff(u), axis=1)], axis=1)
        n = max(int(np.ceil(S[:, -1].max())) + 1, 4) if w.size else 4
        dofs = 2 * len(profile)
        resources.check("the ground's flexibility table", resources.BASELINE + 16.0 * min(
            w.size * n, _CHUNK) * (4 * dofs ** 2 + 60) + 16.0 * w.size * n * 8,
            {"frequencies": f"{w.size}", "wavenumbers per frequency": f"{n}"},
            "Use fewer frequencies, or a soil damping ratio that is not tiny.")
        resources.check_time("the ground's flexibility table", table_seconds(
            w.size * n, len(profile) - 1), {"frequencies": f"{w.size}",
                                            "wavenumbers per frequency": f"{n}",
                                            "soil layers": f"{len(profile) - 1}"},
            "Use fewer soil layers (merge layers of like stiffness) or fewer frequencies.")
        # invert every row's cumulative density at once: rows offset by 2 keep the
        # concatenated abscissae ascending
        rows = 2.0 * np.arange(w.size)[:, None]
        target = (np.linspace(0.0, 1.0, n)[None, :] + rows).ravel()
        u_nodes = np.interp(target, (S / S[:, -1:] + rows).ravel(),
                            np.broadcast_to(u, S.shape).ravel()).reshape(w.size, n)
        xn = x0 + span * u_nodes
        kappa = np.exp(xn)
        values = np.empty_like(kappa, dtype=complex)
        flat_k, flat_w, flat_v = kappa.reshape(-1), np.repeat(w, n), values.reshape(-1)
        def chunk(s: int) -> None:
            sl = slice(s, s + _CHUNK)
            flat_v[sl] = flat_k[sl] * surface_flexibility(profile, flat_k[sl], flat_w[sl])

        resources.in_threads(chunk, range(0, flat_k.size, _CHUNK))
        # the cubic through nodes j0 .. j0 + 3 on interval i (j0 = i - 1, kept inside), in
        # Newton's divided differences, then as powers of y = log kappa - x_j0
        j0 = np.clip(np.arange(n - 1) - 1, 0, n - 4)
        X = np.stack([xn[:, j0 + m] for m in range(4)], axis=-1)      # (R, N-1, 4)
        F = np.stack([values[:, j0 + m] for m in range(4)], axis=-1)
        d1 = (F[..., 1:] - F[..., :-1]) / (X[..., 1:] - X[..., :-1])
        d2 = (d1[..., 1:] - d1[..., :-1]) / (X[..., 2:] - X[..., :-2])
        d3 = (d2[..., 1:] - d2[..., :-1]) / (X[..., 3:] - X[..., :-3])
        a, c = X[..., 1] - X[..., 0], X[..., 2] - X[..., 0]
        f0, f1, f2, f3 = F[..., 0], d1[..., 0], d2[..., 0], d3[..., 0]
        coef = np.stack([f3, f2 - (a + c) * f3, f1 - a * f2 + a * c * f3, f0], axis=-1)
        return cls(w, kappa, X[..., 0], coef)


#: The lateral response (:func:`surface_response`) is integrated out to ``CROSS_EXTENT / b``.
CROSS_EXTENT = 40.0


def _strip_integral(table: FlexibilityTable, rows: np.ndarray, k: np.ndarray, b: float,
                    distances: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``int_0^Y H(sqrt(k^2 + k_y^2)) s(k_y) dk_y`` and ``Y`` for the points ``(k, row)``.

    Without ``distances``: ``s = sinc^2(k_y b)`` out to ``STRIP_EXTENT / b``, its mean beyond,
    ``Y`` the table's end.  With them (m, lateral offsets from the strip's centre line): ``s =
    sinc(k_y b) cos(k_y y)`` for each (a last axis), ``Y = CROSS_EXTENT / b``.

    Panels: the images in ``k_y`` of the table's intervals above ``|k|`` (on each, ``H`` is
    that interval's cubic), split by a uniform ``k_y`` grid ``0.5 / b`` apart (and ``0.5 /
    y`` for the farthest distance); ``STRIP_ORDER`` Gauss–Legendre nodes on each.  Points go
    in chunks sorted by ``|k|``, so that intervals below all of a chunk's ``|k|`` (whose
    images are empty) are skipped.
    """
    t, wg = np.polynomial.legendre.leggauss(STRIP_ORDER)
    n = table.kappa.shape[1]
    if distances is None:
        y_end, spacing = STRIP_EXTENT / b, 0.5 / b
    else:
        distances = np.asarray(distances, float)
        y_end = CROSS_EXTENT / b
        spacing = 0.5 / max(b, float(np.max(np.abs(distances))))
    m = int(np.ceil(y_end / spacing))
    uniform = y_end * np.arange(1, m + 1) / m
    n_y = 1 if distances is None else distances.size
    kabs = np.abs(k)
    out = np.empty((k.size, n_y), complex)
    top = np.empty(k.size)
    order = np.argsort(kabs, kind="stable")
    step = max(1, _CHUNK // ((n + m) * STRIP_ORDER * n_y))

    def chunk(s: int) -> None:
        idx = order[s:s + step]
        kk, rr = kabs[idx][:, None], rows[idx]
        nodes = table.kappa[rr]
        first = max(int(np.min(np.sum(nodes <= kk, axis=1))) - 1, 0)
        image = np.sqrt(np.maximum(nodes[:, first:], kk) ** 2 - kk ** 2)    # (P, N')
        if distances is not None:
            image = np.minimum(image, y_end)
        # the uniform edges inside each point's range only (else they would pile up at Y)
        extra = np.minimum(np.broadcast_to(uniform, (kk.shape[0], m)), image[:, -1:])
        edges = np.concatenate([image, extra], axis=1)
        flag = np.concatenate([np.ones(image.shape, np.int64), np.zeros(extra.shape, np.int64)],
                              axis=1)
        sort = np.argsort(edges, axis=1, kind="stable")
        edges = np.take_along_axis(edges, sort, axis=1)
        # the table interval of each panel: the image edges at or below its start, less one
        interval = first + np.clip(np.cumsum(np.take_along_axis(flag, sort, axis=1),
                                             axis=1)[:, :-1] - 1, 0, n - 2 - first)
        half = 0.5 * (edges[:, 1:] - edges[:, :-1])
        mid = 0.5 * (edges[:, 1:] + edges[:, :-1])
        ky = mid[..., None] + half[..., None] * t
        kap = np.maximum(np.sqrt(kk[..., None] ** 2 + ky ** 2), KAPPA_MIN)
        y = np.log(kap) - table.origin[rr[:, None], interval][..., None]
        c = table.coef[rr[:, None], interval]                        # (P, panels, 4)
        p = c[..., 0:1] * y + c[..., 1:2]
        p = p * y + c[..., 2:3]
        p = p * y + c[..., 3:4]
        u = b * ky + 1e-150        # > 0: the nodes of an empty panel at k_y = 0 weigh 0
        base = p * (half[..., None] * wg / kap)
        if distances is None:
            s2 = np.where((mid < y_end)[..., None], (np.sin(u) / u) ** 2, 0.5 / (u * u))
            out[idx, 0] = np.einsum("pig,pig->p", base, s2)
        else:
            weight = (np.sin(u) / u)[..., None] * np.cos(ky[..., None] * distances)
            out[idx] = np.einsum("pig,pigy->py", base, weight)
        top[idx] = edges[:, -1]

    resources.in_threads(chunk, range(0, k.size, step))
    return (out[:, 0] if distances is None else out), top


def surface_response(profile: Sequence[SoilLayer], k, omega, width: float, distances,
                     table: FlexibilityTable | None = None) -> np.ndarray:
    """Vertical displacement of the ground's surface (m per N/m of line load) at lateral
    ``distances`` (m from the centre line of a strip ``width`` m wide carrying the load
    evenly), for a load ``exp(i k x)`` at frequency ``omega``; shape ``k.shape + (n_y,)``.

        u(k, y, omega) = 1/pi int_0^inf H_zz(sqrt(k^2 + k_y^2), omega) sinc(k_y b) cos(k_y y) dk_y

    (the strip's average of it, with a second ``sinc``, is ``1 / K_g``).  Integrated out to
    ``Y = CROSS_EXTENT / b`` on panels at most ``0.5 / max(b, y)`` wide, beyond in closed form
    with the top layer's static asymptote ``H = (1 - nu) / (mu k_y)``.  Accuracy: within
    1e-6 of the response at the centre line against Boussinesq (static, 0.3 .. 30 m) and within 1 % of the largest response against Lamb's closed form for a moving strip
    load (``tests/test_ground.py``).
    """
    b = 0.5 * checks.real("surface_response", "width", width, "m")
    if not (np.isfinite(b) and b > 0):
        raise checks.InputValueError(f"surface_response: width = {width!r} m must be a finite "
                                     "number > 0")
    y = np.atleast_1d(np.asarray(distances, dtype=float))
    if y.ndim != 1 or not np.all(np.isfinite(y)):
        raise checks.InputValueError("surface_response: distances must be a finite 1-D array "
                                     "(m)")
    k, omega = np.broadcast_arrays(np.asarray(k, float), np.asarray(omega, float))
    w_abs = np.abs(omega).reshape(-1)
    k_abs = float(np.max(np.abs(k))) if k.size else 0.0
    if table is None:
        table = FlexibilityTable.build(profile, 2 * b, np.unique(w_abs),
                                       max(k_abs, CROSS_EXTENT / b))
    rows = np.clip(np.searchsorted(table.omega, w_abs), 0, table.omega.size - 1)
    if not np.array_equal(table.omega[rows], w_abs):
        raise ValueError("surface_response: the table was not built for these frequencies")
    if max(k_abs, CROSS_EXTENT / b) > 0.5 * float(table.kappa[:, -1].min()):
        raise ValueError("surface_response: the table does not reach these wavenumbers")
    u, _ = _strip_integral(table, rows, k.reshape(-1), b, y)
    # beyond Y the static asymptote of the top layer, H = C / k_y, in closed form:
    # int_Y^inf sin(a t) / t^2 dt = a (sin(a Y) / (a Y) - Ci(a Y)), a = b + y and b - y
    from scipy.special import sici

    top, Y = profile[0], CROSS_EXTENT / b
    C = (1 - top.poisson_ratio) / (top.shear_modulus * (1 + 2j * top.damping_ratio
                                                        * np.sign(w_abs)))
    tail = 0.0
    for a in (b + y, b - y):
        x = np.maximum(np.abs(a) * Y, 1e-300)
        tail = tail + np.sign(a) * np.abs(a) * (np.sin(x) / x - sici(x)[1])
    u = u + C[:, None] * tail / (2 * b)
    u = np.where((omega.reshape(-1) < 0)[:, None], np.conj(u), u) / np.pi
    return u.reshape(k.shape + (y.size,))


def equivalent_stiffness(profile: Sequence[SoilLayer], k, omega, width: float,
                         table: FlexibilityTable | None = None) -> np.ndarray:
    """The ground's dynamic stiffness under a track (N/m^2: force per unit length of track
    per metre of its mean deflection), at track wavenumbers ``k`` (rad/m) and frequencies
    ``omega`` (rad/s), broadcast against each other.

    A load ``q(x)`` spread evenly over the contact width ``width = 2 b`` (m) deflects the strip
    on average by ``q / K_g`` with (Sheng, Jones & Thompson 1999)

        1 / K_g(k, omega) = 1/pi int_0^inf H_zz(sqrt(k^2 + k_y^2), omega) sinc^2(k_y b) dk_y,

    ``sinc(u) = sin(u) / u``.  This is the stiffness of the whole strip; a half-track model (one
    rail) rests on half of it.  ``K_g(-k, omega) = K_g(k, omega)`` and ``K_g(k, -omega) =
    conj K_g(k, omega)``; as ``k, omega -> 0`` it vanishes like ``1 / log(1 / k)`` (a line
    load on a half-space has no finite static deflection).

    ``H_zz`` is evaluated once per distinct ``|omega|`` on a :class:`FlexibilityTable` (pass
    one built for these frequencies to reuse it) and the integral taken over the images of its
    intervals; beyond the table the static asymptote of the top layer in closed form.
    Accuracy: within 1e-5 of QUADPACK (to 1e-10) at (0.05 rad/m, 2 Hz), (2, 30) and (12, 150)
    on soil profile 3 with 5 % damping, seen 1e-7 .. 2.5e-6 (``tests/test_ground.py``); spot
    checks from 0.01 to 30 rad/m and 0.5 to 200 Hz at 2 % damping against the adaptive
    :func:`equivalent_stiffness_quad` gave at most 3.4e-6 (not a test).  The table resolves
    the peaks of the ground's free waves in proportion to the soil's least damping ratio;
    below :data:`MIN_DAMPING` it is refused (the waves' poles would sit on the real axis).
    """
    b = 0.5 * checks.real("equivalent_stiffness", "width", width, "m")
    if not (np.isfinite(b) and b > 0):
        raise checks.InputValueError(f"equivalent_stiffness: width = {width!r} m must be a "
                                     "finite number > 0")
    k, omega = np.broadcast_arrays(np.asarray(k, float), np.asarray(omega, float))
    w_abs = np.abs(omega).reshape(-1)
    k_abs = float(np.max(np.abs(k))) if k.size else 0.0
    if table is None:
        table = FlexibilityTable.build(profile, 2 * b, np.unique(w_abs), k_abs)
    if k_abs > 0.5 * float(table.kappa[:, -1].min()):
        raise ValueError(f"equivalent_stiffness: |k| = {k_abs:g} rad/m is beyond the table's "
                         "reach: build it with k_max >= the largest |k|")
    rows = np.searchsorted(table.omega, w_abs)
    rows = np.clip(rows, 0, table.omega.size - 1)
    if not np.array_equal(table.omega[rows], w_abs):
        raise ValueError("equivalent_stiffness: the table was not built for these frequencies")
    K = strip_stiffness(profile, table, rows, k.reshape(-1), b)
    K = np.where(omega.reshape(-1) < 0, np.conj(K), K)
    return K.reshape(k.shape)


def strip_stiffness(profile: Sequence[SoilLayer], table: FlexibilityTable, rows: np.ndarray,
                    k: np.ndarray, b: float) -> np.ndarray:
    """``K_g`` (N/m^2) at the wavenumbers ``k`` (1-D) and the frequencies ``table.omega[rows]``
    (>= 0) of a strip ``2 b`` wide: the strip integral and, beyond the table, the top layer's
    static asymptote in closed form (:func:`equivalent_stiffness`)."""
    inner, Y = _strip_integral(table, rows, k, b)
    top = profile[0]
    tail = (1 - top.poisson_ratio) / (top.shear_modulus * (
        1 + 2j * top.damping_ratio * np.sign(table.omega[rows]))) / (4 * b ** 2 * Y ** 2)
    return np.pi / (inner + tail)
