"""Batched polynomials in ``k`` (coefficients highest power first, along the last axis): the
products, differences and Horner evaluations that the stack's moving-frame recurrence takes."""

from __future__ import annotations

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
