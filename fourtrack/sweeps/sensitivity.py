"""Sensitivity indices of a random design: Morris elementary effects, Sobol indices.

Both work on the values of one metric at the points of a design made by
:meth:`~fourtrack.sweeps.design.RandomDesign.unit_points`, in its row order:

``morris`` (``r`` trajectories of ``d + 1`` points)
    The elementary effect of factor ``i`` in a trajectory is the change of the metric when
    that factor alone moves by ``MORRIS_DELTA`` of its range, divided by ``MORRIS_DELTA``: the
    change per whole range.  ``mu_star`` is the mean of its absolute value over the
    trajectories (how much the factor matters), ``sigma`` its standard deviation
    (interactions and non-linearity), both in the metric's unit (Morris 1991; Campolongo,
    Cariboni and Saltelli 2007 for ``mu_star``).  For a linear function they are exact:
    ``mu_star_i = |a_i| (hi_i - lo_i)``, ``sigma_i = 0``.
``saltelli`` (``N`` base points; ``N (d + 2)`` rows ``A, B, AB_1 .. AB_d``)
    First-order ``S1_i = mean(f_B (f_AB_i - f_A)) / V`` (Saltelli et al. 2010, eq. b) and
    total ``ST_i = mean((f_A - f_AB_i)^2) / (2 V)`` (Jansen 1999), ``V`` the variance of
    ``f_A`` and ``f_B`` together.  Monte-Carlo estimates: their error falls like
    ``N^-1/2`` (the tests check the Ishigami function's known indices).
"""

from __future__ import annotations

import numpy as np

from fourtrack.sweeps.design import RandomDesign


def morris(design: RandomDesign, f: np.ndarray) -> dict[str, np.ndarray]:
    """``{"mu_star", "mu", "sigma"}``, each ``(d, *f.shape[1:])``; NaN points are skipped."""
    d, r = len(design.parameters), design.samples
    u = design.unit_points().reshape(r, d + 1, d)
    f = np.asarray(f, dtype=float).reshape(r, d + 1, *np.shape(f)[1:])
    step = np.diff(u, axis=1)                       # (r, d, d): one factor moves per step
    moved = np.argmax(np.abs(step), axis=2)         # (r, d): which factor each step moves
    effects = np.empty((r, d) + f.shape[2:])
    for t in range(r):
        for j in range(d):
            i = moved[t, j]
            effects[t, i] = (f[t, j + 1] - f[t, j]) / step[t, j, i]
    return {"mu_star": np.nanmean(np.abs(effects), axis=0), "mu": np.nanmean(effects, axis=0),
            "sigma": np.nanstd(effects, axis=0, ddof=1)}


def sobol(design: RandomDesign, f: np.ndarray) -> dict[str, np.ndarray]:
    """``{"S1", "ST"}``, each ``(d, *f.shape[1:])``; a NaN point makes its indices NaN."""
    d, n = len(design.parameters), design.samples
    f = np.asarray(f, dtype=float).reshape(d + 2, n, *np.shape(f)[1:])
    fA, fB, fAB = f[0], f[1], f[2:]
    V = np.var(np.concatenate([fA, fB]), axis=0)
    S1 = np.mean(fB * (fAB - fA), axis=1) / V
    ST = 0.5 * np.mean((fA - fAB) ** 2, axis=1) / V
    return {"S1": S1, "ST": ST}


def indices(design: RandomDesign, f: np.ndarray) -> dict[str, np.ndarray] | None:
    """The design's indices (``None`` for a plain ``lhs``/``sobol``/``random`` design)."""
    if design.method == "morris":
        return morris(design, f)
    if design.method == "saltelli":
        return sobol(design, f)
    return None
