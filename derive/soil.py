"""The soil layer's P-SV waves, derived with sympy from Navier's equations.

In a homogeneous layer (Lame constants ``lambda, mu``, density ``rho``; ``z`` positive
downward, fields ``exp(i kappa x + i omega t)``) the displacement ``u = grad phi + curl(psi
e_y)`` of the potentials ``phi = exp(i kappa x + s nu_p z)`` (the P wave) and ``psi =
exp(i kappa x + s nu_s z)`` (the SV wave), ``s = -1`` decaying and ``s = +1`` growing with
depth, satisfies Navier's equations ``(lambda + mu) grad div u + mu laplacian u + rho
omega^2 u = 0`` exactly when ``nu^2`` is the root :func:`derive_waves` solves for; Hooke's law
gives the tractions ``tau_xz = mu (du_x/dz + du_z/dx)``, ``sigma_zz = lambda div u + 2 mu
du_z/dz`` on a horizontal plane.  Each wave's ``(u_x, u_z, tau_xz, sigma_zz)`` over its
exponential is what the runtime assembles into a layer's (and the half-space's) dynamic
stiffness (``runtime/ground/stiffness.py``).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from . import codegen

x, z = sp.symbols("x z", real=True)
kappa, omega, lam, mu, rho = sp.symbols("kappa omega lam mu rho")
nu, sign = sp.symbols("nu sign")


@dataclass(frozen=True)
class Wave:
    """One wave's vertical wavenumber squared and its fields over its exponential."""

    name: str
    nu_squared: sp.Expr
    fields: tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]     # u_x, u_z, tau_xz, sigma_zz


def _unit_sign(expr: sp.Expr) -> sp.Expr:
    """``expr`` expanded with ``sign^2 = 1``."""
    expr = sp.expand(sp.simplify(expr))
    return expr.replace(lambda e: e.is_Pow and e.base == sign and e.exp.is_Integer,
                        lambda e: sign ** (int(e.exp) % 2))


def derive_waves() -> tuple[Wave, Wave]:
    """The P and SV waves (the only potentials a vertical load in the x-z plane excites)."""
    E = sp.exp(sp.I * kappa * x + sign * nu * z)
    out = []
    for name, phi, psi in (("p", E, 0), ("s", 0, E)):
        ux = sp.diff(phi, x) - sp.diff(psi, z)
        uz = sp.diff(phi, z) + sp.diff(psi, x)
        div = sp.diff(ux, x) + sp.diff(uz, z)
        lap = [sp.diff(c, x, 2) + sp.diff(c, z, 2) for c in (ux, uz)]
        navier = [(lam + mu) * sp.diff(div, v) + mu * lp + rho * omega ** 2 * c
                  for v, lp, c in ((x, lap[0], ux), (z, lap[1], uz))]
        # the equations reduced by the exponential (sign^2 = 1), in n2 = nu^2: one nonzero
        # root, at which every component holds
        reduced = [_unit_sign(eq / E) for eq in navier]
        n2 = sp.Symbol("n2", positive=True)
        roots = {r for eq in reduced if eq != 0
                 for r in sp.solve(eq.subs(nu, sp.sqrt(n2)), n2) if r != 0}
        (nu_sq,) = roots
        for eq in reduced:
            assert sp.simplify(eq.subs(nu, sp.sqrt(nu_sq))) == 0
        tau = mu * (sp.diff(ux, z) + sp.diff(uz, x))
        sig = lam * div + 2 * mu * sp.diff(uz, z)
        fields = tuple(_unit_sign(f / E) for f in (ux, uz, tau, sig))
        # written kappa^2 - omega^2 / c^2
        out.append(Wave(name, kappa ** 2 + sp.simplify(nu_sq - kappa ** 2), fields))
    return out[0], out[1]


def soil_source() -> str:
    """Source text of ``generated/soil/psv_layer.py``."""
    waves = derive_waves()
    return codegen.render(
        "soil_module",
        waves=[{"name": w.name, "nu_squared": codegen.pycode(w.nu_squared),
                "block": codegen.code_block(list(w.fields), prefix=f"_{w.name}")}
               for w in waves])
