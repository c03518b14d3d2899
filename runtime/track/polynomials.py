"""Batched polynomials in ``k`` (coefficients highest power first, along the last axis): the
products, differences and Horner evaluations that the stack's moving-frame recurrence takes,
and the stack's determinant and cofactors expanded from its entries (:func:`assemble`)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def polymul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Product of polynomials ``a`` (..., p+1) and ``b`` (..., q+1), highest power first."""
    if a.shape[-1] < b.shape[-1]:
        a, b = b, a
    p, q = a.shape[-1] - 1, b.shape[-1] - 1
    shape = np.broadcast_shapes(a.shape[:-1], b.shape[:-1]) + (p + q + 1,)
    out = np.zeros(shape, dtype=np.result_type(a, b))
    for i in range(q + 1):  # the loop runs over the shorter factor (a few coefficients)
        out[..., i:i + p + 1] += a * b[..., i:i + 1]
    return out


def polysub(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a - b`` for polynomials of possibly different lengths, highest power first."""
    n = max(a.shape[-1], b.shape[-1])
    pad = [(0, 0)] * (a.ndim - 1)
    a = np.pad(a, pad + [(n - a.shape[-1], 0)]) if a.shape[-1] < n else a
    pad = [(0, 0)] * (b.ndim - 1)
    b = np.pad(b, pad + [(n - b.shape[-1], 0)]) if b.shape[-1] < n else b
    return a - b


def pad_front(p: np.ndarray, width: int) -> np.ndarray:
    return np.pad(p, [(0, 0)] * (p.ndim - 1) + [(width - p.shape[-1], 0)])


def horner(c: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Values and derivatives of polynomials ``c`` (..., B, d+1) at points ``z`` (B, m)."""
    p = np.broadcast_to(c[..., :1], c.shape[:-2] + z.shape).astype(complex)
    dp = np.zeros_like(p)
    for i in range(1, c.shape[-1]):      # in place: no temporaries on the hot path
        dp *= z
        dp += p
        p *= z
        p += c[..., i:i + 1]
    return p, dp


def padded(ps) -> np.ndarray:
    """Polynomials (B, d_i + 1) of different degrees stacked as (len, B, max d + 1)."""
    width = max(p.shape[-1] for p in ps)
    return np.stack([pad_front(p, width) for p in ps])


def assemble(diagonal: Sequence[np.ndarray], scales: Sequence[np.ndarray],
             supports: Sequence[np.ndarray], normalise: bool = False
             ) -> tuple[np.ndarray, np.ndarray]:
    """Numerators of ``w_j / p`` and their common denominator from the stack's entries.

    Parameters
    ----------
    diagonal, scales : sequences of n arrays (..., degree + 1)
        ``K'_jj`` and ``d_j`` as polynomials in ``k``, highest power first.
    supports : sequence of at least n - 1 arrays
        ``z_j`` between layer ``j`` and ``j + 1`` (a last, foundation entry is ignored).
    normalise : bool
        Divide numerators and denominator by a common factor per batch row, kept as a
        logarithm while they are built: each layer multiplies the coefficients by some
        ``1e8 - 1e17``, so that a stack of 32 layers overflows without it.  The ratios
        ``w_j / p`` and the roots are unchanged.

    Returns
    -------
    num : ndarray (n, ..., W)
        ``d_0 cof_0j``, left-padded with zeros to the widest numerator.
    den : ndarray (..., D + 1)
        ``det K' = phi_0``.
    """
    n = len(diagonal)
    batch = diagonal[-1].shape[:-1]

    def normalised(poly, log):
        if not normalise:
            return poly, log
        size = np.abs(poly).max(axis=-1)
        size = np.where(size > 0, size, 1.0)
        return poly / size[..., None], log + np.log(size)

    # phi_{j+1} for j = n-1 .. 0, built from the bottom; the pair (phi_next, phi_after) shares
    # one factor exp(-log_f); trailing[i] = phi_{n-i} exp(-logs[i])
    phi_next, phi_after = np.ones(batch + (1,), diagonal[-1].dtype), None
    log_f = np.zeros(batch)
    trailing, logs = [phi_next], [log_f]
    for j in range(n - 1, -1, -1):
        phi = polymul(diagonal[j], phi_next)
        if phi_after is not None:
            q = polymul(polymul(supports[j], supports[j]), polymul(scales[j], scales[j + 1]))
            phi = polysub(phi, polymul(q, phi_after))
        trailing.append(phi)
        logs.append(log_f)
        if normalise:
            scaled, log_new = normalised(phi, log_f)
            phi_next, phi_after = scaled, phi_next * np.exp(log_f - log_new)[..., None]
            log_f = log_new
        else:
            phi_next, phi_after = phi, phi_next
    trailing, logs = trailing[::-1], logs[::-1]  # trailing[j] = phi_j exp(-logs[j]), j = 0 .. n
    nums, (lower, log_lower) = [], normalised(scales[0], np.zeros(batch))
    for j in range(n):
        if j:
            lower, log_lower = normalised(polymul(lower, polymul(supports[j - 1], scales[j])),
                                          log_lower)
        nums.append(polymul(lower, trailing[j + 1]))
        if normalise:
            nums[-1] = nums[-1] * np.exp(log_lower + logs[j + 1] - logs[0])[..., None]
    width = max(p.shape[-1] for p in nums)
    num = np.stack(np.broadcast_arrays(*[pad_front(p, width) for p in nums]))
    return num, trailing[0]
