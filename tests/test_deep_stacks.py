"""Stacks of any depth: the assembly of the tridiagonal stack, its roots and residues.

Independent sources: the stack matrix typed in by hand from the paper's eqs. 7-9 (generalised
to n layers) and its exact sympy determinant and cofactors at rational points (Schwartz-Zippel);
the hand continued fraction integrated by 30-digit mpmath quadrature; companion eigenvalues
of single frequencies against the continued roots of a long frequency axis.
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest
import sympy as sp
from sympy import QQ_I

from fourtrack.cli import main
from fourtrack.derive.declarations import Layer, Support, TrackDeclaration
from fourtrack.derive.symbols import Omega, v
from fourtrack.derive.track import derive_track
from fourtrack.runtime.catalog.models import load_track
from fourtrack.runtime.track import stack
from fourtrack.runtime.track.receptance import pole_expansion

P = lambda name: sp.Symbol(name, positive=True)  # noqa: E731 - parameter symbols as in derive

MIXED = {
    4: ("timoshenko", "euler_bernoulli", "mass", "timoshenko"),
    6: ("timoshenko", "mass", "timoshenko", "euler_bernoulli", "mass", "timoshenko"),
    8: ("timoshenko", "timoshenko", "mass", "euler_bernoulli", "timoshenko", "mass",
        "timoshenko", "euler_bernoulli"),
}


def declaration(kinds, name="deep", rotary_off=(1,)):
    layers = tuple(Layer(f"l{i}", kind, rotary_inertia=not (kind == "timoshenko" and i in rotary_off))
                   for i, kind in enumerate(kinds))
    return TrackDeclaration(name, layers, tuple(Support(f"s{i}") for i in range(len(kinds))))


def hand_matrix(decl, values, kk):
    """K'(k, Omega - v k) typed in from eqs. 7-9 at one exact rational point: row j is
    ((EI k^4 - kappa_R) - omega^2 rhoA d_j + (z_{j-1} + z_j) d_j) on the diagonal and
    -z d_j beside it, d_j = 1 + kappa_Q + kappa_QR (1 for Euler-Bernoulli and mass layers)."""
    w = values[Omega] - values[v] * kk
    n = len(decl.layers)
    z = [values[P(f"k_s{i}")] + sp.I * w * values[P(f"c_s{i}")] for i in range(n)]
    own, d = [], []
    for layer in decl.layers:
        pv = {name: values[P(f"{name}_{layer.name}")] for name in ("EI", "GA", "rhoA", "rhoI")
              if P(f"{name}_{layer.name}") in values}
        if layer.kind == "mass":
            own.append(-w**2 * pv["rhoA"])
            d.append(sp.Integer(1))
        elif layer.kind == "euler_bernoulli":
            own.append(pv["EI"] * kk**4 - w**2 * pv["rhoA"])
            d.append(sp.Integer(1))
        else:
            kR = kk**2 * w**2 * pv["rhoI"] if layer.rotary_inertia else 0
            dj = 1 + kk**2 * pv["EI"] / pv["GA"] - w**2 * pv["rhoI"] / pv["GA"]
            own.append(kk**4 * pv["EI"] - kR - w**2 * pv["rhoA"] * dj)
            d.append(dj)
    K = sp.zeros(n, n)
    for j in range(n):
        K[j, j] = sp.expand(own[j] + (z[j] + (z[j - 1] if j else 0)) * d[j])
        if j:
            K[j, j - 1] = sp.expand(-z[j - 1] * d[j])
        if j < n - 1:
            K[j, j + 1] = sp.expand(-z[j] * d[j])
    return K, d[0]


def rational(rng):
    return sp.Rational(int(rng.integers(1, 500)), int(rng.integers(1, 500)))


@pytest.mark.parametrize("n", sorted(MIXED))
def test_assembly_equals_the_exact_determinant_and_cofactors(n, rng):
    """runtime.stack.assemble on exact rationals: its polynomials in k, evaluated exactly at
    random rational points of every variable (parameters, Omega, v, k), equal det K' and
    d_1 cof_1j(K') of the hand matrix there (Schwartz-Zippel); degrees as counted by hand."""
    decl = declaration(MIXED[n])
    groups = derive_track(decl).moving_entries()
    beams = sum(kind != "mass" for kind in MIXED[n])
    for _ in range(3):
        values = {P(name): rational(rng) for name in decl.parameters}
        values.update({Omega: rational(rng), v: rational(rng)})
        # Gaussian rationals: exact complex arithmetic that stays expanded
        entries = [[np.array([[QQ_I.from_sympy(sp.expand(sp.sympify(c).xreplace(values)))
                               for c in p.all_coeffs()]], dtype=object) for p in group]
                   for group in groups]
        num, den = stack.assemble(*entries)
        exact = np.vectorize(lambda c: QQ_I.to_sympy(c) if isinstance(c, QQ_I.dtype)
                             else sp.Integer(int(c)), otypes=[object])
        num, den = exact(num), exact(den)
        assert len(np.trim_zeros(den[0], "f")) == 4 * beams + 2 * (n - beams) + 1
        kk = rational(rng)
        K, d0 = hand_matrix(decl, values, kk)

        def at_k(coeffs, kk=kk):
            out = sp.Integer(0)
            for c in coeffs:
                out = out * kk + c
            return sp.expand(out)
        assert sp.expand(at_k(den[0]) - K.det(method="bareiss")) == 0
        for j in range(n):
            want = d0 * K.cofactor(0, j, method="bareiss")
            assert sp.expand(at_k(num[j, 0]) - want) == 0, j


@pytest.fixture(scope="module")
def deep_modules(tmp_path_factory):
    """N = 4 and 8 Timoshenko layers on N supports, generated into a user folder."""
    out = tmp_path_factory.mktemp("deep")
    modules = {}
    for n in (4, 8):
        decl = out / f"t{n}.toml"
        decl.write_text(f'name = "t{n}"\nlayers = [\n' + ",\n".join(
            f'  {{ name = "l{i}", kind = "timoshenko" }}' for i in range(n)) + "\n]\n"
            "supports = [\n" + ",\n".join(f'  {{ name = "s{i}" }}' for i in range(n)) + "\n]\n")
        assert main(["generate", str(decl), "--out", str(out)]) == 0
        modules[n] = load_track(out / f"t{n}.py", trusted=True)
    return modules


def deep_params(n):
    """The Table 1 rail and slab, then layers of decreasing stiffness and mass (test values)."""
    rail = dict(EI=6.405e6, GA=2.62e8, rhoA=59.982, rhoI=0.2379)
    slab = dict(EI=2.799e8, GA=7.29e9, rhoA=1680.0, rhoI=22.392)
    p = {}
    for i in range(n):
        base, f = (rail, 1.0) if i == 0 else (slab, 0.6 ** max(0, i - 1))
        p.update({f"{name}_l{i}": val * f for name, val in base.items()})
        p[f"k_s{i}"] = 3.3e7 if i == 0 else 6.6e7 * (1 + i)
        p[f"c_s{i}"] = 5.0e3 if i == 0 else 3.0e4
    return p


def mp_receptance(p, n, Om, vel, hints):
    """(1/2 pi) ∫ dk / D1 by 30-digit tanh-sinh quadrature of the hand continued fraction
    E_N = B_N + z_N, E_j = B_j + z_j E_{j+1} / (E_{j+1} + z_j) (eqs. 9 and 13 typed in)."""
    def D1(kk):
        w = mp.mpf(Om) - vel * kk
        def B(i):
            EI, GA, rA, rI = (p[f"{q}_l{i}"] for q in ("EI", "GA", "rhoA", "rhoI"))
            return (kk**4 * EI - kk**2 * w**2 * rI) / (1 + kk**2 * EI / GA - w**2 * rI / GA) \
                - w**2 * rA
        z = [p[f"k_s{i}"] + 1j * w * p[f"c_s{i}"] for i in range(n)]
        E = B(n - 1) + z[n - 1]
        for j in range(n - 2, -1, -1):
            E = B(j) + z[j] * E / (E + z[j])
        return E
    with mp.workdps(30):
        pts = [-mp.inf, *sorted(set(hints) | {0.0}), mp.inf]
        return complex(mp.quad(lambda kk: 1 / D1(kk), pts, maxdegree=10) / (2 * mp.pi))


@pytest.mark.parametrize("n", [4, 8])
@pytest.mark.parametrize("vel", [0.0, 80.0])
def test_deep_receptance_equals_mpmath_continued_fraction(deep_modules, n, vel):
    """Residues on the continued path (4096 frequencies) against 30-digit quadrature, 1e-10
    asserted (1e-13 seen)."""
    mod, p = deep_modules[n], deep_params(n)
    Om = 2 * np.pi * np.linspace(0, 2000, 4096)
    poles = pole_expansion(mod, p, Om, vel)
    alpha = poles.greens(np.zeros(1))[:, 0]
    for i in (0, 400, 2047, 4095):
        hints = [float(r.real) for r in poles.roots[i] if abs(r) < 1e4]
        ref = mp_receptance(p, n, float(Om[i]), vel, hints)
        assert abs(alpha[i] - ref) <= 1e-10 * abs(ref), (i, alpha[i], ref)


@pytest.mark.parametrize("n", [4, 8])
def test_continued_roots_equal_single_frequency_solves(deep_modules, n):
    """Every root of the continued path (4096 frequencies, real and complex Omega) equals the
    one-frequency companion-plus-polish route to 1e-12 of the largest; every layer's Green's
    function on and off the load to 1e-10 of that layer's largest value plus 1e-12 of the
    rail's (a deep layer that moves 1e-6 of the rail at 2 kHz is a sum of residues that
    cancel, and keeps only the rail's absolute accuracy)."""
    mod, p = deep_modules[n], deep_params(n)
    for shift in (0.0, -2.5j):
        Om = 2 * np.pi * np.linspace(0, 2000, 4096) + shift
        long = pole_expansion(mod, p, Om, 80.0)
        for i in (0, 1, 17, 1000, 2049, 4095):
            one = pole_expansion(mod, p, Om[i:i + 1], 80.0)
            order_a, order_b = np.argsort(long.roots[i]), np.argsort(one.roots[0])
            scale = np.abs(one.roots[0]).max()
            np.testing.assert_allclose(long.roots[i][order_a], one.roots[0][order_b],
                                       rtol=0, atol=1e-12 * scale)
        xi = np.array([0.0, 1.3, -2.5])
        for i in (0, 1, 17, 1000, 2049, 4095):
            g_long = long.greens(xi, slice(None))[:, i]
            g_one = pole_expansion(mod, p, Om[i:i + 1], 80.0).greens(xi, slice(None))[:, 0]
            scale = np.abs(g_one).max(axis=-1, keepdims=True)
            assert np.all(np.abs(g_long - g_one) <= 1e-10 * scale + 1e-12 * scale[0])


def test_condensed_values_equal_hand_continued_fraction(deep_modules, rng):
    mod, p = deep_modules[8], deep_params(8)
    kk, ww = rng.uniform(-8, 8, 30), rng.uniform(-1e4, 1e4, 30)
    d1, ratios, forces = stack.condensed(mod, kk, ww, p)
    z = [p[f"k_s{i}"] + 1j * ww * p[f"c_s{i}"] for i in range(8)]

    def B(i):
        EI, GA, rA, rI = (p[f"{q}_l{i}"] for q in ("EI", "GA", "rhoA", "rhoI"))
        return (kk**4 * EI - kk**2 * ww**2 * rI) / (1 + kk**2 * EI / GA - ww**2 * rI / GA) \
            - ww**2 * rA
    E, steps = B(7) + z[7], []
    for j in range(6, -1, -1):
        steps.insert(0, z[j] / (E + z[j]))       # w_{j+1} / w_j
        E = B(j) + z[j] * E / (E + z[j])
    np.testing.assert_allclose(d1, E, rtol=1e-12)
    np.testing.assert_allclose(ratios[1:], np.cumprod(steps, axis=0), rtol=1e-11)
    below = np.append(ratios[1:], np.zeros((1, 30)), axis=0)
    np.testing.assert_allclose(forces, np.array(z) * (ratios - below), rtol=1e-12)


def test_degrees_add_up(deep_modules):
    """By hand: det has 4 per Timoshenko layer; the rail's numerator d_0 phi_1 has 2 + 28, and
    each layer further down trades a diagonal entry (4) for z_{j-1} d_j (1 + 2)."""
    assert stack.degrees(deep_modules[8]) == (tuple(30 - j for j in range(8)), 32)


def test_too_deep_a_stack_is_refused(tmp_path, capsys):
    decl = tmp_path / "deep.toml"
    decl.write_text('name = "deep"\nlayers = [' + ", ".join(
        f'{{ name = "l{i}", kind = "euler_bernoulli" }}' for i in range(65)) + "]\nsupports = [" + ", ".join(
        f'{{ name = "s{i}" }}' for i in range(65)) + "]\n")
    out = tmp_path / "out"
    assert main(["generate", str(decl), "--out", str(out)]) == 2
    assert not out.exists()
    assert "at most 64" in capsys.readouterr().err


def test_mass_layers_run_and_warn_once_with_their_resonances():
    """A track with mass layers: the dead load and a passage run (they used to end in a
    traceback), one LocalResonanceWarning names each layer's sqrt((k_above + k_below) / m)."""
    import warnings

    from fourtrack.runtime.excitation.irregularity import CosineDip
    from fourtrack.runtime.passage.simulation import simulate
    from fourtrack.runtime.track.track import LocalResonanceWarning, Track
    from fourtrack.runtime.vehicle.train import Train, Vehicle

    p = {"EI_rail": 6.42e6, "GA_rail": 2.5e8, "rhoA_rail": 60.0, "rhoI_rail": 0.24,
         "k_pad": 5.8e8, "c_pad": 4.0e4, "rhoA_sleeper": 233.0,
         "k_ballast_bed": 2.0e8, "c_ballast_bed": 8.0e4, "rhoA_ballast": 500.0,
         "k_subgrade": 1.3e8, "c_subgrade": 6.0e4}
    track = Track.from_catalog("ballasted_track", p)
    train = Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sim = simulate(track, train, 80.0, CosineDip(-1.0, 2.0, 1e-3), tol=1e-4)
        simulate(track, train, 40.0, CosineDip(-1.0, 2.0, 1e-3), tol=1e-4)
    notes = [w for w in caught if issubclass(w.category, LocalResonanceWarning)]
    assert len(notes) == 1
    sleeper = np.sqrt((5.8e8 + 2.0e8) / 233.0) / (2 * np.pi)
    ballast = np.sqrt((2.0e8 + 1.3e8) / 500.0) / (2 * np.pi)
    assert f"sleeper {sleeper:.4g} Hz" in str(notes[0].message)
    assert f"ballast {ballast:.4g} Hz" in str(notes[0].message)
    assert sim.contact_residual < 1e-4 * 1e-3 and np.all(np.isfinite(sim.contact_force))
    assert np.all(track.critical_speeds() > 80.0)


def test_normalised_assembly_of_a_stack_too_deep_for_plain_coefficients(rng):
    """48 layers whose entries are ~1e10: the plain coefficients of det K' overflow; the
    normalised ones give every ``w_j / p = d_0 (K'^-1)_j0`` at a point ``k``, against a dense
    solve of the tridiagonal K' typed in from its entries."""
    from fourtrack.runtime.track.polynomials import horner

    n = 48
    def poly(deg, size):
        return (size * (1 + rng.random(deg + 1)) * np.exp(2j * np.pi * rng.random(deg + 1)))[None]

    diagonal = [poly(4, 1e10) for _ in range(n)]
    scales = [poly(2, 1.0) for _ in range(n)]
    supports = [poly(1, 1e8) for _ in range(n)]
    with np.errstate(all="ignore"):
        plain = stack.assemble(diagonal, scales, supports)[1]
    assert not np.all(np.isfinite(plain))            # the failure the normalisation mends
    num, den = stack.assemble(diagonal, scales, supports, normalise=True)
    assert np.all(np.isfinite(num)) and np.all(np.isfinite(den))
    kk = np.array([[0.7 + 0.3j]])
    val = lambda p: horner(p, kk)[0][0, 0]  # noqa: E731
    a, d, z = ([val(p) for p in group] for group in (diagonal, scales, supports))
    K = np.diag(a).astype(complex)
    for j in range(n - 1):
        K[j, j + 1], K[j + 1, j] = -z[j] * d[j], -z[j] * d[j + 1]
    expect = d[0] * np.linalg.solve(K, np.eye(n)[:, 0])
    got = np.array([val(num[j]) for j in range(n)]) / val(den)
    np.testing.assert_allclose(got, expect, rtol=1e-9, atol=1e-12 * np.abs(expect).max())
    # four layers, where the plain coefficients do not overflow: the same ratios
    (pn, pd), (nn, nd) = (stack.assemble(diagonal[:4], scales[:4], supports[:4], normalise=b)
                          for b in (False, True))
    np.testing.assert_allclose([val(nn[j]) / val(nd) for j in range(4)],
                               [val(pn[j]) / val(pd) for j in range(4)], rtol=1e-12)


def test_sixteen_nearly_identical_layers_against_mpmath(tmp_path):
    """A rail and a slab on 14 identical soil-like layers: their roots come in tight clusters,
    whose companion estimates are 1e-2 off and need ~45 Aberth steps (the root finder gave up
    at 30 and raised); the receptance at two frequencies against 30-digit quadrature of the
    hand continued fraction, 1e-10 (3e-16 seen)."""
    n = 16
    decl = tmp_path / f"q{n}.toml"
    decl.write_text(f'name = "q{n}"\nlayers = [' + ", ".join(
        f'{{ name = "l{i}", kind = "timoshenko" }}' for i in range(n)) + "]\nsupports = ["
        + ", ".join(f'{{ name = "s{i}" }}' for i in range(n)) + "]\n")
    assert main(["generate", str(decl), "--out", str(tmp_path)]) == 0
    mod = load_track(tmp_path / f"q{n}.py", trusted=True)
    rail = dict(EI=6.405e6, GA=2.62e8, rhoA=59.982, rhoI=0.2379)
    slab = dict(EI=2.799e8, GA=7.29e9, rhoA=1680.0, rhoI=22.392)
    soil = dict(EI=5.0e7, GA=1.0e9, rhoA=1500.0, rhoI=4.0)
    p = {}
    for i in range(n):
        p.update({f"{q}_l{i}": x for q, x in (rail if i == 0 else slab if i == 1 else soil).items()})
        p[f"k_s{i}"], p[f"c_s{i}"] = (3.3e7, 5.0e3) if i == 0 else (3.0e8, 6.0e4)
    Om = 2 * np.pi * np.array([800.0, 1500.0])
    poles = pole_expansion(mod, p, Om, 80.0)
    alpha = poles.greens(np.zeros(1))[:, 0]
    for i in range(Om.size):
        hints = [float(r.real) for r in poles.roots[i] if abs(r) < 1e4]
        ref = mp_receptance(p, n, float(Om[i]), 80.0, hints)
        assert abs(alpha[i] - ref) <= 1e-10 * abs(ref), (i, alpha[i], ref)
