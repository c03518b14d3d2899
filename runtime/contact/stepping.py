"""The time loop of a nonlinear passage: vehicles, track convolution and Hertz contact.

At step ``n`` the rail under the wheels is ``u[n] = h[0] N[n] + (what the earlier forces
left)``; the earlier forces' part is kept as a uniformly partitioned convolution: the
forces of each finished block of ``B`` steps are convolved with the whole impulse response
by one FFT of size ``F >= L + B`` and added to a buffer of the rail's future displacements,
and the forces of the current block act through ``h[1:B]`` directly.  A step therefore
costs ``O(m^2 (B + F log F / B))`` operations for ``m`` wheels, whatever the passage's
length (no growing convolution), and the result equals the direct convolution to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import resources
from fourtrack.runtime.contact.hertz import solve_forces
from fourtrack.runtime.contact.impulse import ContactImpulses
from fourtrack.runtime.contact.vehicles import Newmark


@dataclass(frozen=True)
class Histories:
    """Per step ``(n_t, m)``: dynamic contact forces (N), wheel displacements (m), rail
    under the wheels (m), compressions (m); vehicle DOFs ``(n_t, n_dofs)``."""

    force: np.ndarray
    wheel: np.ndarray
    rail: np.ndarray
    compression: np.ndarray
    dofs: np.ndarray


def block_size(L: int) -> int:
    """``B ~ 2 sqrt(L)`` balances the direct part (``m^2 B`` real products a step) against
    the FFTs' complex products (``m^2 F / B`` a step), 16 to 1024."""
    return int(np.clip(2 ** np.round(np.log2(2 * np.sqrt(max(L, 1)))), 16, 1024))


def fft_length(L: int, B: int, real: bool = True) -> int:
    """The FFT length of the block convolution: at least ``L + B`` (a block's forces through
    the ``L``-step responses never wrap around), the next length the FFT does fast (2, 3,
    5-smooth: ``L = 1000, B = 64`` gives 1080, not 2048, halving the products in the
    frequency domain)."""
    from scipy.fft import next_fast_len

    return int(next_fast_len(L + B, real=real))


class BlockConvolution:
    """The earlier forces' part of the rail's response, step by step (the scheme of the
    module docstring): ``y[n] = sum_{1 <= j < L} H[j] N[n - j]`` for a kernel of ``p``
    outputs per ``m`` forces (real forces).  ``near`` ``(B, p, m)`` is the kernel's first
    ``B`` steps, ``Hf`` its FFT of length ``F`` (``rfft`` of a real kernel, ``(F/2 + 1, p,
    m)``; ``fft`` of a complex one, ``(F, p, m)``); ``forces`` ``(n_t, m)`` is the history
    the caller fills, read here up to the current step."""

    def __init__(self, near: np.ndarray, Hf: np.ndarray, forces: np.ndarray, F: int):
        B, p, m = near.shape
        self.B, self.F, self.p, self.m = B, F, p, m
        self.real = np.isrealobj(near)
        # the block's own forces act through h[1:B]; laid out as one (p, (B-1) m) matrix
        # whose last s column blocks are h[s], ..., h[1]: local step s multiplies them by
        # the block's first s forces in their stored order
        toeplitz = near[:0:-1].transpose(1, 0, 2).reshape(p, (B - 1) * m)
        # a complex kernel on real forces: its real and imaginary parts stacked make one
        # real product
        self.toeplitz = toeplitz if self.real else np.concatenate([toeplitz.real,
                                                                   toeplitz.imag])
        self.Hf = Hf
        self.forces, self.flat = forces, forces.reshape(-1)
        self.future = np.zeros((forces.shape[0] + F, p), dtype=near.dtype)

    def earlier(self, n: int, b0: int) -> np.ndarray:
        """``y[n]`` ``(p,)`` at step ``n`` of the block starting at ``b0``."""
        s = n - b0
        if not s:
            return self.future[n]
        y = self.toeplitz[:, (self.B - 1 - s) * self.m:] @ self.flat[b0 * self.m:n * self.m]
        if not self.real:
            y = y[:self.p] + 1j * y[self.p:]
        return self.future[n] + y

    def close(self, b0: int, b1: int) -> None:
        """The finished block's forces (steps ``b0 .. b1 - 1``) into the future."""
        F, block = self.F, self.forces[b0:b1]
        if self.real:
            X = np.fft.rfft(block, n=F, axis=0)                      # (F/2+1, m)
            y = np.fft.irfft((self.Hf @ X[:, :, None])[..., 0], n=F, axis=0)
        else:
            X = np.fft.fft(block, n=F, axis=0)                       # (F, m)
            y = np.fft.ifft((self.Hf @ X[:, :, None])[..., 0], axis=0)
        self.future[b1:b0 + F] += y[b1 - b0:]


def stepping_bytes(n_steps: int, m: int, L: int, n_dofs: int) -> float:
    """Peak memory of :func:`step_passage` (bytes)."""
    B = block_size(L)
    F = fft_length(L, B)
    return (16.0 * (F // 2 + 1) * m * m + 8.0 * B * m * m + 8.0 * (n_steps + F) * m
            + 8.0 * n_steps * (4 * m + n_dofs))


def stepping_seconds(n_steps: int, m: int, L: int) -> float:
    """Rough time (s) of :func:`step_passage` on the reference 2-core machine: 60 us a step
    (the Newton solve and the vehicle's step in Python) plus ``1.3e-10 m^2 (B + F log2 F /
    B)`` (measured: the paper's bogie 72 us a step, the ICE 3's 32 wheels 280 us)."""
    B = block_size(L)
    F = fft_length(L, B)
    return n_steps * (60e-6 + 1.3e-10 * m * m * (B + F * np.log2(F) / B))


def step_passage(imp: ContactImpulses, vehicle: Newmark, excitation: np.ndarray,
                 P0: np.ndarray, C_H: np.ndarray, d0: np.ndarray) -> Histories:
    """Run the passage: ``excitation (n_t, m)`` is ``dw + dr`` at each wheel and step (m),
    zero at step 0 (the static state)."""
    n_t, m = excitation.shape
    L = imp.memory
    B = block_size(L)
    F = fft_length(L, B)
    n_dofs = vehicle.mats.M.shape[0]
    resources.check("the nonlinear passage", resources.BASELINE
                    + stepping_bytes(n_t, m, L, n_dofs),
                    {"time steps": str(n_t), "wheels": str(m),
                     "track memory": f"{L} steps ({L * imp.dt:.3g} s)"},
                    "Shorten the passage, use a longer time step or fewer vehicles.")
    resources.check_time("the nonlinear passage's time steps", stepping_seconds(n_t, m, L),
                         {"time steps": str(n_t), "wheels": str(m),
                          "track memory": f"{L} steps ({L * imp.dt:.3g} s)"},
                         "Shorten the passage, use a longer time step or fewer vehicles.")
    h = np.zeros((F, imp.h.shape[2]))
    h[:L] = imp.h[0]
    # (F/2+1, m, m), contiguous: the batched product below is 5x slower on a strided copy
    Hf = np.ascontiguousarray(np.fft.rfft(h, axis=0)[:, imp.pairs])
    near = np.zeros((B, m, m))
    near[:min(B, L)] = imp.matrix(slice(0, min(B, L)))
    h0 = near[0].copy()
    S = vehicle.S + h0
    S_wheel = vehicle.S
    force = np.zeros((n_t, m))
    conv = BlockConvolution(near, Hf, force, F)
    wheel = np.zeros((n_t, m))
    rail = np.zeros((n_t, m))
    comp = np.zeros((n_t, m))
    dofs = np.zeros((n_t, n_dofs))
    N = np.zeros(m)
    for b0 in range(1, n_t, B):          # step 0 is the static state
        b1 = min(b0 + B, n_t)
        for n in range(b0, b1):
            w_star = vehicle.predict()
            u_star = conv.earlier(n, b0)
            c = w_star - u_star - excitation[n]
            N = solve_forces(c, S, P0, C_H, d0, N)
            vehicle.advance(N)
            force[n] = N
            wheel[n] = w_star          # the parts with N added after the loop
            rail[n] = u_star
            comp[n] = c
            dofs[n] = vehicle.x
        conv.close(b0, b1)
    wheel -= force @ S_wheel.T
    rail += force @ h0.T
    comp -= force @ S.T
    return Histories(force, wheel, rail, d0 + comp, dofs)
