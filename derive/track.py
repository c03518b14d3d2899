"""Symbolic derivation of the transformed track operators from the beam equations.

For each layer the equilibrium, kinematic and material equations (the paper's eqs. 1–5) are
written in the original domain ``(x, t)`` with the forces of the neighbouring Kelvin–Voigt
layers as load, transformed with the kernel ``exp(-i k x - i omega t)`` (so ``d/dx -> i k``,
``d/dt -> i omega``), and the internal variables (bending and shear parts of the deflection,
bending moment, shear force) are eliminated.  Each layer then gives one row of the transformed
stack equations (eqs. 7–8, generalised), multiplied through by that layer's Timoshenko
denominator ``1 + kappa_Q + kappa_QR`` so that every entry is a polynomial in ``k`` and
``omega``::

    K'(k, omega) w(k, omega) = (1 + kappa_Q1 + kappa_QR1) p(k, omega) e_1 .

Condensing onto the top layer gives

    1 / D1 = w_1 / p = d_1 cof_11(K') / det K',     w_j / w_1 = cof_1j(K') / cof_11(K'),

the paper's eqs. 10–14 for any number of layers.  ``K'`` is tridiagonal, so its determinant
and first-row cofactors are continuants (a three-term recurrence) of its entries: sympy
derives each layer's row once per kind of layer and never expands the stack; after
``omega = Omega - v k`` every entry is a small polynomial in ``k`` whose coefficients
(expressions in ``Omega``, ``v`` and the parameters) the generated modules evaluate, and the
runtime assembles the numerators and the common denominator numerically.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from .declarations import Layer, TrackDeclaration
from .symbols import Omega, k, omega, parameter_symbol, t, v, x

#: Symbol standing for the run-time foundation impedance (N/m^2) of an ``impedance`` support.
foundation = sp.Symbol("foundation")

BASE_UNITS = {"EI": "N m^2", "GA": "N", "rhoA": "kg/m", "rhoI": "kg m", "k": "N/m^2", "c": "N s/m^2"}
BASE_MEANINGS = {
    "EI": "bending stiffness E I",
    "GA": "shear stiffness G A_Q",
    "rhoA": "mass per unit length rho A",
    "rhoI": "rotary inertia per unit length rho I",
    "k": "stiffness per unit length of the Kelvin-Voigt layer",
    "c": "viscous damping per unit length of the Kelvin-Voigt layer",
}


def transform(expr: sp.Expr, functions: dict[sp.Function, sp.Symbol]) -> sp.Expr:
    """Fourier-transform a linear PDE expression with constant coefficients.

    Every ``f(x, t)`` in ``functions`` becomes ``F exp(i k x + i omega t)``: with the forward
    kernel ``exp(-i k x - i omega t)`` this is exactly the rule ``d/dx -> i k``,
    ``d/dt -> i omega`` for the transformed amplitude ``F``.
    """
    phase = sp.exp(sp.I * (k * x + omega * t))
    out = expr.subs({f: F * phase for f, F in functions.items()}).doit()
    return sp.expand(sp.simplify(out / phase))


@dataclass(frozen=True)
class LayerRow:
    """One layer's transformed equation: ``own * w_j + coupling terms = scale * p_j``.

    ``impedance`` is the layer's own dynamic stiffness ``B_j(k, omega)`` (N/m^2) as a rational
    function; ``denominator`` is ``1 + kappa_Q + kappa_QR`` (1 for Euler–Bernoulli and mass).
    """

    impedance: sp.Expr
    denominator: sp.Expr


def kappa_terms(layer: Layer) -> dict[str, sp.Expr]:
    """The paper's eq. 9 for a Timoshenko layer, written out by hand (used for switching)."""
    EI, GA, rhoI = (parameter_symbol(f"{p}_{layer.name}") for p in ("EI", "GA", "rhoI"))
    return {
        "Q": k**2 * EI / GA,
        "R": k**2 * omega**2 * rhoI,
        "QR": -(omega**2) * rhoI / GA,
    }


def derive_layer(layer: Layer) -> LayerRow:
    """Derive a layer's transformed dynamic stiffness from eqs. 1–5 (or Newton for a mass).

    The load ``p(x, t)`` is the net distributed force on the layer (applied load plus the
    forces of the Kelvin–Voigt layers above and below); it is transformed with the rest.
    """
    w, wB, wQ, Q, M, p = (sp.Function(n) for n in ("w", "w_B", "w_Q", "Q", "M", "p"))
    W, WB, WQ, QQ, MM, P = sp.symbols("W W_B W_Q Q_hat M_hat P")
    rhoA = parameter_symbol(f"rhoA_{layer.name}")
    wxt = {f: f(x, t) for f in (w, wB, wQ, Q, M, p)}
    fmap = {wxt[w]: W, wxt[wB]: WB, wxt[wQ]: WQ, wxt[Q]: QQ, wxt[M]: MM, wxt[p]: P}

    if layer.kind == "mass":
        eqs = [rhoA * sp.diff(wxt[w], t, 2) - wxt[p]]
        unknowns: list[sp.Symbol] = []
    else:
        EI = parameter_symbol(f"EI_{layer.name}")
        if layer.kind == "timoshenko":
            GA = parameter_symbol(f"GA_{layer.name}")
            rhoI = parameter_symbol(f"rhoI_{layer.name}")
        eqs = [
            # (1) vertical equilibrium; the supports' forces are part of p
            -sp.diff(wxt[Q], x) + rhoA * sp.diff(wxt[w], t, 2) - wxt[p],
            # (4) material law, bending
            wxt[M] + EI * sp.diff(wxt[wB], x, 2),
        ]
        if layer.kind == "timoshenko":
            eqs += [
                # (2) moment equilibrium; rotary inertia acts on the bending rotation w_B'
                wxt[Q] - sp.diff(wxt[M], x) - rhoI * sp.diff(wxt[wB], x, t, t),
                # (3) kinematics: bending plus shear deflection
                wxt[w] - wxt[wB] - wxt[wQ],
                # (5) material law, shear
                wxt[Q] - GA * sp.diff(wxt[wQ], x),
            ]
            unknowns = [WB, WQ, QQ, MM]
        else:
            eqs += [
                wxt[Q] - sp.diff(wxt[M], x),  # (2) without rotary inertia
                wxt[w] - wxt[wB],             # (3) without shear deflection
            ]
            unknowns = [WB, QQ, MM]

    transformed = [transform(e, fmap) for e in eqs]
    if unknowns:
        # eliminate the internal variables from all but the equilibrium equation (1)
        sol = sp.solve(transformed[1:], unknowns, dict=True)
        if len(sol) != 1:
            raise RuntimeError(f"layer {layer.name!r}: internal variables not uniquely solvable")
        equilibrium = sp.together(transformed[0].subs(sol[0]))
    else:
        equilibrium = transformed[0]
    # equilibrium == B(k, omega) * W - P;  read B off as the coefficient of W
    impedance = sp.cancel(sp.diff(equilibrium, W))
    if sp.simplify(equilibrium - (impedance * W - P)) != 0:
        raise RuntimeError(f"layer {layer.name!r}: equilibrium is not linear in (W, P)")
    num, den = sp.fraction(sp.together(impedance))
    den_const = den.subs({k: 0, omega: 0})
    num, den = sp.expand(num / den_const), sp.expand(den / den_const)
    if layer.kind == "timoshenko":
        num, den = _apply_switches(layer, num, den)
    return LayerRow(impedance=num / den, denominator=den)


def _apply_switches(layer: Layer, num: sp.Expr, den: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """Drop the kappa_Q / kappa_R / kappa_QR terms that the declaration switches off.

    The derived ``B = (EI k^4 - kappa_R) / (1 + kappa_Q + kappa_QR) - omega^2 rhoA`` is brought
    over the common denominator ``den = 1 + kappa_Q + kappa_QR``; each kappa term is then
    identified by the parameters it contains (``GA`` only: Q; ``rhoI`` only: R; both: QR).
    """
    kap = kappa_terms(layer)
    rhoA = parameter_symbol(f"rhoA_{layer.name}")
    EI = parameter_symbol(f"EI_{layer.name}")
    # Undo the common denominator of the rhoA term, leaving the bending part num_b / den.
    num_b = sp.expand(num + omega**2 * rhoA * den)
    expected_den = 1 + kap["Q"] + kap["QR"]
    expected_num = EI * k**4 - kap["R"]
    if sp.expand(den - expected_den) != 0 or sp.expand(num_b - expected_num) != 0:
        raise RuntimeError(f"layer {layer.name!r}: derived operator does not have eq. 9's form")
    on = {"Q": layer.shear, "R": layer.rotary_inertia, "QR": layer.shear_rotation}
    den = 1 + sum((kap[n] for n in ("Q", "QR") if on[n]), sp.Integer(0))
    num_b = EI * k**4 - (kap["R"] if on["R"] else 0)
    return sp.expand(num_b - omega**2 * rhoA * den), den


def support_impedance(decl: TrackDeclaration, j: int) -> sp.Expr:
    """Dynamic stiffness ``k + i omega c`` (N/m^2) of support ``j``, or the foundation symbol."""
    s = decl.supports[j]
    if s.kind == "impedance":
        return foundation
    return parameter_symbol(f"k_{s.name}") + sp.I * omega * parameter_symbol(f"c_{s.name}")


@cache
def _generic_row(kind: str, shear: bool, rotary_inertia: bool, shear_rotation: bool) -> LayerRow:
    """:func:`derive_layer` for a layer named ``_layer``: one derivation per kind and switches."""
    return derive_layer(Layer("_layer", kind, shear, rotary_inertia, shear_rotation))


def layer_row(layer: Layer) -> LayerRow:
    """``derive_layer(layer)``, derived once per kind and switch setting and renamed."""
    row = _generic_row(layer.kind, layer.shear, layer.rotary_inertia, layer.shear_rotation)
    rename = {s: parameter_symbol(s.name.removesuffix("_layer") + layer.name)
              for s in (row.impedance.free_symbols | row.denominator.free_symbols)
              if s.name.endswith("__layer")}
    return LayerRow(impedance=row.impedance.xreplace(rename),
                    denominator=row.denominator.xreplace(rename))


@dataclass(frozen=True)
class TrackOperators:
    """The derived operators of one track declaration (all sympy expressions).

    The stack matrix ``K'`` is tridiagonal, so nothing here expands a determinant: ``det``,
    the cofactors and ``D1`` are continuant products and continued fractions of the entries,
    small to build for any depth (expanding them is what a caller may do for a shallow
    stack, as the tests do).

    Attributes
    ----------
    stack : sympy.Matrix
        ``K'(k, omega)``: row ``j`` is layer ``j``'s transformed equation times its
        Timoshenko denominator; every entry is a polynomial in ``k`` and ``omega``.
    scale : sympy.Expr
        ``d_1 = 1 + kappa_Q1 + kappa_QR1``: the factor on the load in row 1.
    """

    declaration: TrackDeclaration
    layer_rows: tuple[LayerRow, ...]
    stack: sp.Matrix

    @property
    def n(self) -> int:
        return self.stack.shape[0]

    @property
    def scale(self) -> sp.Expr:
        return self.layer_rows[0].denominator

    @property
    def coupling(self) -> tuple[sp.Expr, ...]:
        """``K'_{j,j+1} K'_{j+1,j} = z_j^2 d_j d_{j+1}``: the products the continuant needs."""
        K = self.stack
        return tuple(K[j, j + 1] * K[j + 1, j] for j in range(self.n - 1))

    @property
    def trailing_minors(self) -> tuple[sp.Expr, ...]:
        """``phi_j = det K'[j:, j:]`` for ``j = 0 .. n`` (``phi_n = 1``), unexpanded.

        The three-term (continuant) recurrence of a tridiagonal matrix:
        ``phi_j = K'_jj phi_{j+1} - K'_{j,j+1} K'_{j+1,j} phi_{j+2}``.
        """
        phi = [sp.Integer(1), sp.Integer(0)]  # phi_n, phi_{n+1}
        q = self.coupling
        for j in range(self.n - 1, -1, -1):
            phi.insert(0, self.stack[j, j] * phi[0] - (q[j] * phi[1] if j < self.n - 1 else 0))
        return tuple(phi[:-1])

    @property
    def det(self) -> sp.Expr:
        return self.trailing_minors[0]

    @property
    def cofactors(self) -> tuple[sp.Expr, ...]:
        """``cof_1j(K') = prod_{l<j} (-K'_{l+1,l}) phi_{j+1}`` for every layer ``j``."""
        phi = self.trailing_minors
        out, lower = [], sp.Integer(1)
        for j in range(self.n):
            if j:
                lower = lower * -self.stack[j, j - 1]
            out.append(lower * phi[j + 1])
        return tuple(out)

    @property
    def D1(self) -> sp.Expr:
        """Condensed top-layer operator ``D1(k, omega) = p / w_1`` (eq. 13 generalised)."""
        return self.det / (self.scale * self.cofactors[0])

    @property
    def ratios(self) -> tuple[sp.Expr, ...]:
        """``w_j / w_1`` for every layer (the first is 1): eqs. 10–11 generalised."""
        return tuple(c / self.cofactors[0] for c in self.cofactors)

    @property
    def support_forces(self) -> tuple[sp.Expr, ...]:
        """Force per unit length in each support per unit ``w_1`` (compression positive)."""
        r = (*self.ratios, sp.Integer(0))
        return tuple(
            support_impedance(self.declaration, j) * (r[j] - r[j + 1])
            for j in range(self.n)
        )

    def moving_entries(self) -> tuple[list[sp.Poly], list[sp.Poly], list[sp.Poly]]:
        """The stack's pieces as polynomials in ``k`` in the moving frame ``omega = Omega - v k``.

        Returns ``(diagonal, scales, supports)``: ``K'_jj`` and ``d_j`` for every layer and the
        impedance ``z_j`` of every support between two layers.  The off-diagonal entries are
        ``K'_{j,j+1} = -z_j d_j`` and ``K'_{j+1,j} = -z_j d_{j+1}``; the runtime assembles the
        determinant and the cofactors from these (``runtime/track/stack.py``).  Raises
        ``ValueError`` for a track with a run-time foundation impedance, whose ``1/D1`` is
        not rational in ``k``.
        """
        if self.declaration.foundation.kind == "impedance":
            raise ValueError(
                f"track {self.declaration.name!r}: its foundation is a run-time impedance, so "
                "1/D1 is not a rational function of k; use adaptive quadrature"
            )
        sub = {omega: Omega - v * k}

        def poly(e: sp.Expr) -> sp.Poly:
            return sp.Poly(sp.expand(sp.sympify(e).subs(sub)), k)

        diagonal = [poly(self.stack[j, j]) for j in range(self.n)]
        scales = [poly(r.denominator) for r in self.layer_rows]
        supports = [poly(support_impedance(self.declaration, j)) for j in range(self.n - 1)]
        return diagonal, scales, supports

    def moving_polynomials(self) -> tuple[list[sp.Poly], sp.Poly]:
        """Numerators of ``w_j / p`` and their common denominator, expanded in ``k``.

        Expands the continuant: cheap for the catalog's shallow stacks, exponential in the
        depth.  The oracle of the tests; the generated modules carry :meth:`moving_entries`.
        """
        self.moving_entries()  # the same refusal for a run-time foundation
        sub = {omega: Omega - v * k}
        den = sp.Poly(sp.expand(self.det.subs(sub)), k)
        nums = [sp.Poly(sp.expand((self.scale * c).subs(sub)), k) for c in self.cofactors]
        return nums, den


def derive_track(decl: TrackDeclaration) -> TrackOperators:
    """Derive the transformed stack of a declared layer stack (per layer, never expanded)."""
    n = len(decl.layers)
    rows = tuple(layer_row(layer) for layer in decl.layers)
    z = [support_impedance(decl, j) for j in range(n)]
    K = sp.zeros(n, n)
    for j, row in enumerate(rows):
        # Row j: B_j w_j + z_{j-1} (w_j - w_{j-1}) + z_j (w_j - w_{j+1}) = p delta_j1,
        # multiplied by the layer's denominator so every entry is polynomial.
        d = row.denominator
        K[j, j] = sp.expand(sp.cancel(row.impedance * d) + (z[j] + (z[j - 1] if j else 0)) * d)
        if j > 0:
            K[j, j - 1] = sp.expand(-z[j - 1] * d)
        if j < n - 1:
            K[j, j + 1] = sp.expand(-z[j] * d)
    return TrackOperators(declaration=decl, layer_rows=rows, stack=K)
