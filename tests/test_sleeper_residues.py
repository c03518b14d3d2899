"""The Floquet harmonics of a moving harmonic load by residues, and the pole count behind them.

Every check compares with a second method: the adaptive wavenumber quadrature of
``runtime/sleepers/moving.py`` at 1e-10 (for the harmonics), a brute-force phase walk around
the box (for the argument principle's count), and the count itself with a pole taken away
(the negative control).
"""

import numpy as np
import pytest

from fourtrack.runtime.sleepers import pole_count
from fourtrack.runtime.sleepers.track import SleeperTrack

TRACK = SleeperTrack.from_catalog("rail_on_sleepers", "rail_on_sleepers_uic60")
D = TRACK.spacing
ZONE = 2 * np.pi / D


@pytest.mark.parametrize("v", [-30.0, 5.0, 30.0, 80.0, 120.0])
def test_residues_against_the_quadrature(v):
    f = np.linspace(0.0, 5000.0, 40)
    Omega, x0 = 2 * np.pi * f, 0.2
    ref = TRACK.moving_receptance(Omega, v, x0, epsrel=1e-10, method="quadrature")
    assert ref.converged.all()
    out = TRACK.moving_receptance(Omega, v, x0)                    # default 1e-6
    assert out.converged.all()
    scale = np.abs(ref.values).max(axis=1)
    true = np.abs(out.values - ref.values).max(axis=1)
    by_residues = out.poles > 0
    # measured: 1e-7 .. 4e-7 of the largest harmonic; the bound about 4x the true error
    assert np.max(true[by_residues] / scale[by_residues]) < 1e-6
    assert np.all(true[by_residues] <= out.error[by_residues] + 1e-9 * scale[by_residues])
    # the residues did the work (measured: 40 of the 40 frequencies at each speed,
    # with h~' from the Floquet quadratic, sequences restarted where they land on a pole
    # already found and a second search afresh over twice the zones; 39, 40, 39, 38 and 34
    # at -30, 5, 30, 80 and 120 m/s with the four-point circle alone; the rest by the
    # quadrature)
    assert np.count_nonzero(by_residues) >= 38


def _brute_winding(Omega, v, a, b, crossings, n=400_001):
    """The phase of ``P`` walked around the box on dense grids (bottom, sides, top)."""
    Y = pole_count.TOP * ZONE
    ys = np.concatenate([[0.0], Y * np.logspace(-10, 0, 20_001)])
    xs = np.linspace(a, b, n)
    total = 0.0
    for path in (xs + 0j, b + 1j * ys, xs[::-1] + 1j * Y, a + 1j * ys[::-1]):
        phase = np.unwrap(np.angle(pole_count._P(TRACK.module, TRACK.params, Omega, v, path,
                                                  D, crossings)))
        assert np.max(np.abs(np.diff(phase))) < 0.5        # the walk resolves every turn
        total += phase[-1] - phase[0]
    return total / (2 * np.pi)


@pytest.mark.parametrize("f, v", [(2857.0, 30.0), (158.73, 120.0)])
def test_pole_count_against_a_brute_force_phase_walk(f, v):
    # at 2857 Hz a root passes near arg r = 0 (a crossing on the bottom is needed); at 159 Hz
    # and 120 m/s the zone-by-zone sequences miss two of the fourteen poles
    Omega = 2 * np.pi * f
    a, b = -3.5 * ZONE + 0.013, 3.5 * ZONE + 0.007
    crossings = pole_count.Crossings(TRACK.module, TRACK.params, Omega - 5 * v * ZONE,
                                     Omega + 5 * v * ZONE, v * ZONE / 64)
    count, sure = pole_count.count_zeros(TRACK.module, TRACK.params, np.array([Omega]), v,
                                         np.array([a]), np.array([b]), crossings)
    assert sure[0]
    assert count[0] == round(_brute_winding(Omega, v, a, b, crossings)) == 14


def test_a_missing_pole_is_caught():
    # the poles found afresh for a few frequencies: complete; one taken away: not
    Omega = 2 * np.pi * np.array([300.0, 1200.0, 4000.0])
    v, zones = 30.0, 6
    line = ZONE * (np.arange(-zones, zones + 1)[:, None] + np.array([-1, 1]) / 4)
    kappa = pole_count.at_rest_roots(TRACK.module, TRACK.params, Omega[:, None, None] - v * line + 0j,
                              Omega, D)
    seeds = np.moveaxis(kappa + np.round((line - kappa.real) / ZONE) * ZONE, 0, -1)
    seeds = seeds.reshape(Omega.size, -1)
    k, settled = pole_count.settle(TRACK.module, TRACK.params,
                                  np.broadcast_to(Omega[:, None], seeds.shape), v, seeds, D)
    assert settled.all()
    rows = []
    for row in k:
        unique = []
        for p in sorted(row, key=lambda z: z.real):
            if not any(abs(p - q) < 1e-7 * ZONE for q in unique):
                unique.append(p)
        rows.append(unique)
    width = max(len(r) for r in rows)
    found = np.array([r + [np.nan] * (width - len(r)) for r in rows], dtype=complex)
    complete = pole_count.all_found(TRACK.module, TRACK.params, Omega, v, found, D)
    assert complete.all()
    # a pole near the middle of each box taken away, and one counted twice
    for j in range(Omega.size):
        middle = np.nanargmin(np.abs(found[j].real))
        less = found.copy()
        less[j, middle] = np.nan
        twice = found.copy()
        twice[j, middle + 1] = found[j, middle]
        for broken in (less, twice):
            out = pole_count.all_found(TRACK.module, TRACK.params, Omega, v, broken, D)
            assert not out[j] and out[np.arange(Omega.size) != j].all()


def test_a_slow_load_uses_the_residues_and_meets_the_receptance_at_rest():
    # v -> 0: W_0 tends to the bay average of the receptance at rest, the harmonic n to its
    # Fourier coefficient along the bay (the at-rest receptance is a separate, exact method)
    f = np.array([40.0, 1000.0])
    x = np.arange(128) / 128 * D
    rest = np.array([TRACK.receptance(2 * np.pi * f, xi) for xi in x])
    out = TRACK.moving_receptance(2 * np.pi * f, 0.01, 0.0, sidebands=(0, 1))
    assert (out.poles > 0).all()
    for j, n in enumerate((0, 1)):
        coef = np.mean(rest * np.exp(-2j * np.pi * n * x / D)[:, None], axis=0)
        assert np.max(np.abs(out.values[:, j] - coef) / np.abs(rest).max(0)) < 2e-3


def test_residues_on_another_track_against_the_quadrature():
    # soft, lightly damped pads on lighter sleepers at 0.65 m: another band structure
    # (measured: all 40 frequencies by residues at 30 and 80 m/s, 2e-7 and 3e-7)
    track = SleeperTrack.from_catalog(
        "rail_on_sleepers", "rail_on_sleepers_uic60",
        {"k_pad": 6e7, "c_pad": 4e3, "k_ballast": 5e7, "c_ballast": 2e4, "m_sleeper": 120.0,
         "sleeper_spacing": 0.65})
    Omega = 2 * np.pi * np.linspace(0.0, 5000.0, 40)
    for v in (30.0, 80.0):
        ref = track.moving_receptance(Omega, v, 0.1, epsrel=1e-10, method="quadrature")
        out = track.moving_receptance(Omega, v, 0.1)
        scale = np.abs(ref.values).max(axis=1)
        true = np.abs(out.values - ref.values).max(axis=1)
        assert np.count_nonzero(out.poles) >= 36
        assert np.max(true / scale) < 1e-6
        assert np.all(true <= out.error + 1e-9 * scale)
