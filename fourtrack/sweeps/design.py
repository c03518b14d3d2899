"""Random designs of a sweep: plain designs (Latin hypercube, Sobol', random), Morris
trajectories (elementary effects) and Saltelli's samples (Sobol indices), on the unit cube and
mapped to each parameter's distribution."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

METHODS = ("lhs", "sobol", "random", "morris", "saltelli")


DISTRIBUTIONS = ("uniform", "normal", "lognormal")


#: Levels of the Morris grid and its step (the usual choice p = 4, delta = p / (2 (p - 1))).
MORRIS_LEVELS = 4


MORRIS_DELTA = MORRIS_LEVELS / (2 * (MORRIS_LEVELS - 1))


@dataclass(frozen=True)
class RandomParameter:
    key: str
    distribution: str
    a: float        # uniform: low, normal/lognormal: mean
    b: float        # uniform: high, normal/lognormal: std

    def from_unit(self, u: np.ndarray) -> np.ndarray:
        """Values at the quantiles ``u`` in (0, 1) (``[0, 1]`` for uniform)."""
        if self.distribution == "uniform":
            return self.a + u * (self.b - self.a)
        from scipy.special import ndtri  # the normal quantile

        z = self.a + self.b * ndtri(u)
        return z if self.distribution == "normal" else np.exp(z)


@dataclass(frozen=True)
class RandomDesign:
    """``samples`` draws (or trajectories, or base points) of ``parameters``."""

    samples: int
    method: str
    seed: int | None
    parameters: tuple[RandomParameter, ...]

    @property
    def n_points(self) -> int:
        d = len(self.parameters)
        return {"morris": self.samples * (d + 1),
                "saltelli": self.samples * (d + 2)}.get(self.method, self.samples)

    def unit_points(self) -> np.ndarray:
        """The design in the unit cube, shape ``(n_points, d)``, reproducible from the seed.

        ``morris``: trajectory ``t`` is rows ``t (d+1) .. t (d+1) + d``; each row moves one
        factor (in a random order) by ``+MORRIS_DELTA`` from a start on the grid
        ``{0, 1/3}``.  ``saltelli``: rows ``[A; B; AB_1; ...; AB_d]`` (``N`` rows each), ``AB_i``
        being ``A`` with its column ``i`` from ``B``; ``A | B`` is a scrambled Sobol sequence in
        ``2 d`` dimensions.
        """
        from scipy.stats import qmc

        d, n = len(self.parameters), self.samples
        rng = np.random.default_rng(self.seed)
        if self.method == "lhs":
            return qmc.LatinHypercube(d=d, seed=rng).random(n)
        if self.method == "sobol":
            return qmc.Sobol(d=d, scramble=True, seed=rng).random(n)
        if self.method == "random":
            return rng.random((n, d))
        if self.method == "morris":
            starts = rng.integers(0, MORRIS_LEVELS // 2, size=(n, d)) / (MORRIS_LEVELS - 1)
            out = np.empty((n, d + 1, d))
            for t in range(n):
                x = starts[t].copy()
                out[t, 0] = x
                for j, i in enumerate(rng.permutation(d)):
                    x[i] += MORRIS_DELTA
                    out[t, j + 1] = x
            return out.reshape(n * (d + 1), d)
        ab = qmc.Sobol(d=2 * d, scramble=True, seed=rng).random(n)
        A, B = ab[:, :d], ab[:, d:]
        blocks = [A, B]
        for i in range(d):
            AB = A.copy()
            AB[:, i] = B[:, i]
            blocks.append(AB)
        return np.concatenate(blocks)

    def values(self) -> np.ndarray:
        """The design in the parameters' units, shape ``(n_points, d)``."""
        u = self.unit_points()
        return np.column_stack([p.from_unit(u[:, i]) for i, p in enumerate(self.parameters)])
