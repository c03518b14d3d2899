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

import numpy as np

from fourtrack.runtime import checks, resources
from fourtrack.runtime.ground.flexibility import (
    _CHUNK,
    KAPPA_MIN,
    STRIP_EXTENT,
    FlexibilityTable,
)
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
#: The frequency (rad/s) that stands for ``omega -> 0+``: hysteretic damping acting, no
#: inertia (the quasi-static limit of a moving load).
QUASI_STATIC = 1e-12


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
    below :data:`~fourtrack.runtime.ground.flexibility.MIN_DAMPING` it is refused (the waves' poles would sit on the real axis).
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
