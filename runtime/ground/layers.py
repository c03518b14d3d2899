"""A horizontally layered viscoelastic half-space: the ground's surface flexibility.

The stiffness-matrix method (Kausel & Roesset 1981): each soil layer's exact dynamic
stiffness relates the displacements ``(u_x, u_z)`` of its top and bottom faces to the forces
applied there, in the wavenumber-frequency domain (horizontal wavenumber ``kappa`` rad/m,
frequency ``omega`` rad/s; fields ``exp(i kappa x)``, transform kernel ``exp(-i k x -
i omega t)`` as everywhere in fourtrack, ``z`` positive downward).  A vertical load excites
only the P-SV waves, and in three dimensions a load with wavenumbers ``(k_x, k_y)`` sees the
same P-SV problem with ``kappa = sqrt(k_x^2 + k_y^2)`` (rotate the horizontal axes), so the
vertical surface flexibility ``H_zz(kappa, omega)`` (m per N/m^2 of load density) gives the
ground's response to any surface load.

In a layer with Lame constants ``lambda, mu`` and density ``rho``, the potentials of the
displacement ``u = grad phi + curl(psi e_y)`` are ``phi = A exp(-nu_p z) + B exp(nu_p z)``,
``psi = C exp(-nu_s z) + D exp(nu_s z)`` with ``nu^2 = kappa^2 - omega^2 / c^2``
(``Re nu > 0``); ``u_x = i kappa phi - psi'``, ``u_z = phi' + i kappa psi``,
``tau_xz = mu (2 i kappa phi' - psi'' - kappa^2 psi)``, ``sigma_zz = lambda (phi'' -
kappa^2 phi) + 2 mu (phi'' + i kappa psi')``: derived with sympy from Navier's equations and
Hooke's law in ``derive/soil.py`` and emitted as ``generated/soil/psv_layer.py`` (which
``tests/test_ground.py`` checks against a derivation of its own).  With ``U(z) = Dz a``,
``T(z) = Tz a`` for the amplitudes ``a``, the forces applied on the faces are ``-T(0)`` (top, outward normal ``-z``) and
``T(h)`` (bottom): ``K_layer = [-T(0); T(h)] [U(0); U(h)]^-1``; the half-space keeps the
decaying waves only, ``K_half = -T(0) U(0)^-1``.  The layers' matrices are summed at their
shared interfaces and the system solved for a unit vertical load at the surface.

Material damping is hysteretic: ``mu (1 + 2 i xi sign(omega))`` and likewise ``lambda``,
``xi`` the damping ratio.  ``omega = 0`` exactly is degenerate for the potentials (``nu_p =
nu_s``); the static limit is reached continuously (tested against Boussinesq's solution,
``H_zz = (1 - nu) / (mu kappa)``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fourtrack.generated.soil import psv_layer
from fourtrack.runtime import checks, resources

#: What a soil layer's numbers may be (SI), and why: far outside, a number is a typing
#: error (a modulus of 1e300 Pa), not a soil, and the solvers' scaling would fail on it.
RANGES = (("youngs_modulus", (1e5, 1e12), "Pa", "peat is about 1e5 Pa, rock 1e11 Pa"),
          ("density", (100.0, 2e4), "kg/m^3", "soils and rocks are 1000 to 3000 kg/m^3"))
THICKNESS_RANGE = (1e-4, 1e5)


@dataclass(frozen=True)
class SoilLayer:
    """One soil layer (the last of a profile: the half-space, ``thickness = inf``).

    SI units: ``thickness`` m, ``youngs_modulus`` Pa, ``density`` kg/m^3; ``damping_ratio``
    hysteretic, of both moduli."""

    thickness: float
    youngs_modulus: float
    poisson_ratio: float
    density: float
    damping_ratio: float = 0.0

    def __post_init__(self):
        where = "SoilLayer"
        for name, (lo, hi), unit, why in RANGES:
            value = checks.real(where, name, getattr(self, name))
            if not (np.isfinite(value) and value > 0):
                raise checks.InputValueError(f"{where}: {name} = {value!r} must be > 0")
            if not lo <= value <= hi:
                raise checks.InputValueError(
                    f"{where}: {name} = {value:g} {unit} is outside {lo:g} to {hi:g} {unit} "
                    f"({why})")
        nu = checks.real(where, "poisson_ratio", self.poisson_ratio)
        if not -1.0 < nu < 0.5:
            raise checks.InputValueError(f"{where}: poisson_ratio = {nu!r} must lie in "
                                         "(-1, 0.5)")
        xi = checks.real(where, "damping_ratio", self.damping_ratio)
        if not 0.0 <= xi < 0.5:
            raise checks.InputValueError(f"{where}: damping_ratio = {xi!r} must lie in "
                                         "[0, 0.5)")
        h = checks.real(where, "thickness", self.thickness, "m")
        if not h > 0:
            raise checks.InputValueError(f"{where}: thickness = {h!r} m must be > 0 (inf for "
                                         "the half-space)")
        lo, hi = THICKNESS_RANGE
        if np.isfinite(h) and not lo <= h <= hi:
            raise checks.InputValueError(
                f"{where}: thickness = {h:g} m is outside {lo:g} to {hi:g} m (thinner than "
                "0.1 mm is not a soil layer: leave it out; deeper than 100 km, give it as the "
                "half-space)")

    @property
    def shear_modulus(self) -> float:
        return self.youngs_modulus / (2 * (1 + self.poisson_ratio))

    @property
    def lame_lambda(self) -> float:
        nu = self.poisson_ratio
        return self.youngs_modulus * nu / ((1 + nu) * (1 - 2 * nu))

    @property
    def shear_wave_speed(self) -> float:
        return float(np.sqrt(self.shear_modulus / self.density))

    @property
    def pressure_wave_speed(self) -> float:
        return float(np.sqrt((self.lame_lambda + 2 * self.shear_modulus) / self.density))

    def rayleigh_wave_speed(self) -> float:
        """The undamped Rayleigh wave speed (m/s): the root of ``(2 - s)^2 = 4 sqrt(1 - s
        c_s^2 / c_p^2) sqrt(1 - s)`` in ``0 < s = c^2 / c_s^2 < 1``."""
        from scipy.optimize import brentq

        r = (self.shear_wave_speed / self.pressure_wave_speed) ** 2

        def f(s):
            return (2 - s) ** 2 - 4 * np.sqrt(1 - r * s) * np.sqrt(1 - s)

        return float(self.shear_wave_speed * np.sqrt(brentq(f, 1e-6, 1 - 1e-12, xtol=1e-15)))


def _moduli(layer: SoilLayer, sign: np.ndarray):
    damp = 1 + 2j * layer.damping_ratio * sign
    return layer.lame_lambda * damp, layer.shear_modulus * damp


def _fields(layer: SoilLayer, kappa: np.ndarray, omega: np.ndarray, z: float, decaying_only=False,
            sign: np.ndarray | None = None):
    """``U(z)`` (..., 2, n) and ``T(z)`` (..., 2, n): displacements ``(u_x, u_z)`` and
    tractions ``(tau_xz, sigma_zz)`` per amplitude ``(A, C[, B, D])`` at depth ``z`` below the
    layer's top; the growing waves are written ``exp(nu (z - h))`` so that nothing
    overflows in a thick layer."""
    lam, mu = _moduli(layer, np.sign(omega) if sign is None else sign)
    nup2, nus2 = psv_layer.vertical_wavenumbers_squared(kappa, omega, lam, mu, layer.density)
    # the root with a positive real part: exp(-nu z) decays downward
    nup, nus = np.sqrt(nup2), np.sqrt(nus2)
    nup = np.where(nup.real < 0, -nup, nup)
    nus = np.where(nus.real < 0, -nus, nus)
    cols_u, cols_t = [], []
    waves = [(-1.0, "p", 0.0), (-1.0, "s", 0.0)]
    if not decaying_only:
        waves += [(1.0, "p", layer.thickness), (1.0, "s", layer.thickness)]
    for sign, kind, shift in waves:
        nu = nup if kind == "p" else nus
        e = np.exp(sign * nu * (z - shift))
        wave = psv_layer.p_wave if kind == "p" else psv_layer.s_wave
        ux, uz, tau, sig = (c * e for c in wave(kappa, nu, sign, lam, mu))
        cols_u.append(np.stack([ux, uz], axis=-1))
        cols_t.append(np.stack([tau, sig], axis=-1))
    return np.stack(cols_u, axis=-1), np.stack(cols_t, axis=-1)


def thin_layer_stiffness(layer: SoilLayer, kappa, omega, sign) -> np.ndarray:
    """The stiffness (..., 4, 4) of a layer thin against the waves (``kappa h`` and ``omega h
    / c_s`` small), from displacements linear through it: the weak form of Navier's
    equations with fields ``exp(i kappa x)`` on linear shape functions (the thin-layer
    element of Kausel; ``tests/test_ground.py`` derives it again with sympy)::

        K = G / h + i kappa B / 2 + h (kappa^2 A - omega^2 rho M),

    within ``0.2 (kappa h)^2`` of the exact stiffness's largest entry (measured; 2e-7 at
    ``kappa h = 1e-3``, tested).  There the exact stiffness cannot be computed in double
    precision: the waves' fields at the two faces become equal (``nu h -> 0``), and P and
    SV become one wave (``nu_p -> nu_s``, the static limit), so the faces' matrix is
    singular to rounding (a 0.1 mm layer at ``kappa = 1e-6`` rad/m: condition 1e26)."""
    lam, mu = _moduli(layer, sign)
    kappa = np.asarray(kappa)
    h, rho = layer.thickness, layer.density
    L = lam + 2 * mu
    K = np.zeros(np.broadcast_shapes(kappa.shape, np.shape(omega), np.shape(lam))
                 + (4, 4), complex)
    ik = 0.5j * kappa
    axial = h * (kappa ** 2 * L - omega ** 2 * rho)      # the x motion: in-plane stretch
    shear = h * (kappa ** 2 * mu - omega ** 2 * rho)     # the z motion: shear across
    for a, b in ((0, 2), (2, 0)):                        # top, bottom
        K[..., a, a] = mu / h + axial / 3
        K[..., a, b] = -mu / h + axial / 6
        K[..., a + 1, a + 1] = L / h + shear / 3
        K[..., a + 1, b + 1] = -L / h + shear / 6
    K[..., 0, 1], K[..., 0, 3] = ik * (lam - mu), -ik * (lam + mu)
    K[..., 1, 0], K[..., 1, 2] = -ik * (lam - mu), -ik * (lam + mu)
    K[..., 2, 1], K[..., 2, 3] = ik * (lam + mu), -ik * (lam - mu)
    K[..., 3, 0], K[..., 3, 2] = ik * (lam + mu), ik * (lam - mu)
    return K


#: Below this ``(kappa + |omega| / c_s) h`` a layer's stiffness is the thin layer's
#: (:func:`thin_layer_stiffness`, relative error about ``0.2 THIN^2``).
THIN = 1e-3


def layer_stiffness(layer: SoilLayer, kappa, omega, sign=None) -> np.ndarray:
    """The layer's dynamic stiffness (..., 4, 4): forces on (top x, top z, bottom x, bottom
    z) per displacements there (N/m^2 per m): ``K = F D^-1`` of the faces' forces and
    displacements per wave amplitude, or where the layer is thin against the waves
    (``(kappa + |omega| / c_s) h < THIN``) the thin layer's, which is then exact to
    rounding and the former singular (:func:`thin_layer_stiffness`)."""
    kappa, omega = np.broadcast_arrays(np.asarray(kappa, complex), np.asarray(omega, complex))
    sign = np.sign(omega.real) if sign is None else np.broadcast_to(sign, kappa.shape)
    thin = (np.abs(kappa) + np.abs(omega) / layer.shear_wave_speed) * layer.thickness < THIN
    if not thin.any():
        return _exponential_stiffness(layer, kappa, omega.real, sign)
    K = np.empty(kappa.shape + (4, 4), complex)
    K[thin] = thin_layer_stiffness(layer, kappa[thin], omega.real[thin], sign[thin])
    if (~thin).any():
        K[~thin] = _exponential_stiffness(layer, kappa[~thin], omega.real[~thin], sign[~thin])
    return K


def _exponential_stiffness(layer, kappa, omega, sign):
    U0, T0 = _fields(layer, kappa, omega, 0.0, sign=sign)
    Uh, Th = _fields(layer, kappa, omega, layer.thickness, sign=sign)
    disp = np.concatenate([U0, Uh], axis=-2)
    force = np.concatenate([-T0, Th], axis=-2)
    return np.linalg.solve(disp.swapaxes(-1, -2), force.swapaxes(-1, -2)).swapaxes(-1, -2)


def half_space_stiffness(layer: SoilLayer, kappa, omega, sign=None) -> np.ndarray:
    """The half-space's dynamic stiffness (..., 2, 2) at its surface."""
    kappa, omega = np.broadcast_arrays(np.asarray(kappa, complex), np.asarray(omega, complex))
    U0, T0 = _fields(layer, kappa, omega.real, 0.0, decaying_only=True, sign=sign)
    return np.linalg.solve(U0.swapaxes(-1, -2), (-T0).swapaxes(-1, -2)).swapaxes(-1, -2)


def surface_flexibility(profile: Sequence[SoilLayer], kappa, omega) -> np.ndarray:
    """``H_zz(kappa, omega)``: the surface's vertical displacement per unit vertical load
    density (m per N/m^2), for a profile of layers over a half-space (the last entry)."""
    if not profile or np.isfinite(profile[-1].thickness):
        raise checks.InputValueError("surface_flexibility: the profile must end with the "
                                     "half-space (thickness = inf)")
    kappa, omega = np.broadcast_arrays(np.asarray(kappa, float), np.asarray(omega, float))
    # omega = 0 is degenerate for the potentials (nu_p = nu_s): a frequency of 1e-4 of the
    # slowest shear wave's at kappa changes H by ~1e-8 of itself (the static limit is reached
    # like (omega / (kappa c_s))^2, tested)
    # (the hysteretic damping keeps the sign of the true frequency: none at omega = 0)
    sign = np.sign(omega)
    floor = 1e-4 * kappa * min(layer.shear_wave_speed for layer in profile)
    omega = np.where(np.abs(omega) < floor, np.where(omega < 0, -floor, floor), omega)
    n = len(profile) - 1
    K = np.zeros(kappa.shape + (2 * n + 2, 2 * n + 2), complex)
    for i, layer in enumerate(profile[:-1]):
        K[..., 2 * i:2 * i + 4, 2 * i:2 * i + 4] += layer_stiffness(layer, kappa, omega, sign)
    K[..., 2 * n:, 2 * n:] += half_space_stiffness(profile[-1], kappa, omega, sign)
    load = np.zeros(kappa.shape + (2 * n + 2,), complex)
    load[..., 1] = 1.0
    try:
        return np.linalg.solve(K, load[..., None])[..., 1, 0]
    except np.linalg.LinAlgError:
        # an undamped soil's free wave hit exactly: the stiffness is singular there (LU
        # finds a zero pivot) and the flexibility infinite; solve the others
        singular = np.linalg.det(K) == 0
        K[singular] = np.eye(2 * n + 2)
        H = np.linalg.solve(K, load[..., None])[..., 1, 0]
        return np.where(singular, np.inf + 0j, H)


def _undamped(profile: Sequence[SoilLayer]) -> list[SoilLayer]:
    from dataclasses import replace

    return [replace(layer, damping_ratio=0.0) for layer in profile]


def fundamental_mode(profile: Sequence[SoilLayer], omega) -> np.ndarray:
    """Phase velocity (m/s) of the ground's fundamental surface wave (the generalised Rayleigh
    wave of the undamped profile) at the frequencies ``omega`` (rad/s, > 0); NaN where the
    profile has no such wave.

    The waves trapped at the surface are the real wavenumbers ``kappa > omega / c_s`` (of the
    half-space, so that nothing radiates into it) where ``1 / H_zz(kappa, omega)``, real there,
    vanishes; the fundamental is the largest (the slowest wave).  The search runs up to
    ``omega / (0.4 c_s)`` of the slowest layer on 600 geometric points, every sign change
    refined by bisection to 1e-12; a sign change where ``1 / H_zz`` grows instead (a zero of
    ``H_zz``) is discarded.  For a homogeneous half-space it is the Rayleigh wave speed.
    """
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    if w.ndim != 1 or not np.all(np.isfinite(w) & (w > 0)):
        raise checks.InputValueError("fundamental_mode: omega must be a 1-D array of "
                                     "frequencies > 0 (rad/s)")
    from fourtrack.runtime.track.roots import largest_real_root

    prof = _undamped(profile)
    resources.check_time("the soil's fundamental mode", fundamental_mode_seconds(
        w.size, len(prof) - 1), {"frequencies": str(w.size), "soil layers": str(len(prof) - 1)},
        "Use fewer soil layers (merge layers of like stiffness) or fewer frequencies.")
    c_half = prof[-1].shear_wave_speed
    c_slow = min(layer.shear_wave_speed for layer in prof)
    lo, hi = w / c_half * (1 + 1e-9), w / (0.4 * c_slow)
    kap = lo[:, None] * (hi / lo)[:, None] ** np.linspace(0.0, 1.0, 600)   # (n_omega, 600)

    def g(kappa, freq):
        return np.real(1.0 / flexibility_in_chunks(prof, kappa, freq))

    return w / largest_real_root(g, kap, w)


#: Bytes of the layers' matrices one chunk of :func:`flexibility_in_chunks` holds.
CHUNK_BYTES = 2 ** 26


def flexibility_in_chunks(profile: Sequence[SoilLayer], kappa, omega) -> np.ndarray:
    """:func:`surface_flexibility` at many points, by chunks whose layers' matrices (``(2 n +
    2)^2`` complex numbers a point for ``n`` layers, a few times over in the solve) stay
    within :data:`CHUNK_BYTES`, one chunk per core at a time: its memory is bounded whatever
    the number of points (240,000 points of a 20-layer soil at once held 7 GB)."""
    kappa, omega = np.broadcast_arrays(np.asarray(kappa, float), np.asarray(omega, float))
    dofs = 2 * len(profile)
    size = max(64, int(CHUNK_BYTES // (16.0 * 3 * dofs ** 2)))
    resources.check("the soil's flexibility at many points", resources.BASELINE
                    + resources.threads() * 1.5 * CHUNK_BYTES + 24.0 * kappa.size,
                    {"points": str(kappa.size), "soil layers": str(len(profile) - 1)},
                    "Use fewer soil layers.")
    flat_k, flat_w = kappa.reshape(-1), omega.reshape(-1)
    out = np.empty(flat_k.size, complex)

    def work(start: int) -> None:
        sl = slice(start, start + size)
        out[sl] = surface_flexibility(profile, flat_k[sl], flat_w[sl])

    resources.in_threads(work, range(0, flat_k.size, size))
    return out.reshape(kappa.shape)


def fundamental_mode_seconds(frequencies: int, layers: int) -> float:
    """Rough time (s) of :func:`fundamental_mode` on the reference 2-core machine: 600 points
    a frequency and up to 60 bisections of each sign change (about ``14 + 0.7 n`` of them for
    ``n`` layers), at the flexibility's rate of
    :func:`flexibility_seconds` (400 frequencies measured: 3.1 s for 2 layers, 7.3 s for 6,
    52 s for 20; estimated 3.2, 9.8 and 51 s)."""
    return flexibility_seconds(frequencies * (600 + 60 * (14 + 0.7 * layers)), layers)


def flexibility_seconds(points: int, layers: int) -> float:
    """Rough time (s) of :func:`surface_flexibility` at ``points`` points on the reference
    2-core machine: ``2.2 + 4 n + 0.075 n^2`` microseconds a point on one core for ``n``
    layers (measured, 65536 points: 10 us for 2 layers, 103 us for 20, 286 us for 40: the
    layers' matrices, then the banded solve written densely), on every core."""
    return points * (2.2 + 4.0 * layers + 0.075 * layers ** 2) * 1e-6 / resources.threads()
