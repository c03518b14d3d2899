"""The contact solve in the moving frame (eqs. 32–42), batched over frequencies.

Conventions (the README's "Conventions"): contact forces ``N_i`` positive downward on the rail;
the vehicle obeys ``K*(Omega) w = -N`` on its contact DOFs; the rail under wheel ``i`` moves
``sum_j A_ij N_j`` (eq. 40); the contact restriction is ``w_i = w_rail,i + dw_i`` (eq. 23)
with ``dw_i(Omega) = b_i dw(Omega)``, ``b_i = exp(-i Omega l_i / v)`` (eq. 41).  Together:

    [I + A(Omega) K*(Omega)] w(Omega) = b(Omega) dw(Omega)                        (eq. 42)

which, unlike eq. 39, never inverts ``K*`` (singular at ``Omega = 0``: the vehicle's rigid
motion on its wheels).  Two solvers, equal to rounding (tested):

``sweep`` (default; :mod:`~fourtrack.runtime.passage.coupling`)
    the rail waves between vehicles carried along the train front to back and back to front:
    ``O(m)`` per frequency, memory bounded by a chunk of frequencies;
``dense``
    the ``m x m`` matrix ``A`` formed and one batched ``numpy.linalg.solve`` for every
    frequency: ``O(m^3)`` per frequency and ``m^2`` memory, the check of the sweep.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fourtrack.runtime import checks
from fourtrack.runtime.passage import coupling
from fourtrack.runtime.track.receptance import PoleExpansion
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train


class InteractionError(ValueError):
    """The interaction problem is not posed (e.g. a vehicle at rest over an irregularity)."""


@dataclass(frozen=True)
class ContactResponse:
    """Moving-frame amplitudes at every frequency ``Omega`` (rad/s), wheels front to back.

    Attributes
    ----------
    wheel : ndarray (n_Omega, m)
        Contact-DOF (wheel) displacement (m per unit of ``dw``'s transform unit).
    force : ndarray (n_Omega, m)
        Contact forces, positive downward on the rail (N per unit).
    layers : ndarray (n_Omega, n_layers, m)
        Every layer under the contacts (m per unit); ``layers[:, 0]`` is :attr:`rail`.
        (``wheel`` and ``layers`` are None in a :class:`~fourtrack.runtime.passage.simulation.
        Simulation`'s copy, which keeps only what the field sums need.)
    dw, wheel_excitation
        The inputs: the rail irregularity's transform under the leading wheel ``(n_Omega,)``
        and the irregularities carried by the wheels ``(n_Omega, m)`` (either may be None).
    """

    Omega: np.ndarray
    speed: float
    positions: np.ndarray
    wheel: np.ndarray | None
    force: np.ndarray
    layers: np.ndarray | None
    poles: PoleExpansion
    dw: np.ndarray | None = None
    wheel_excitation: np.ndarray | None = None

    @property
    def rail(self) -> np.ndarray:
        """Rail displacement at the contacts, ``(n_Omega, m)``."""
        if self.layers is None:
            raise AttributeError("this response keeps only the contact forces' spectra (a "
                                 "Simulation's copy); call contact_response() for the rest")
        return self.layers[:, 0]

    @property
    def excitation(self) -> np.ndarray:
        """The irregularity under each wheel, ``b_i dw(Omega)`` plus the wheels' own."""
        return excitation(self.Omega, self.positions, self.speed, self.dw,
                          self.wheel_excitation)


def times_blocks(A: np.ndarray, blocks: list[tuple[slice, np.ndarray]]) -> np.ndarray:
    """``A K*`` for a block-diagonal ``K*`` given by its ``(slice, K)`` blocks, (n, m, m).

    Vehicles couple only through the track, so ``K*`` is never formed: with equal blocks
    (a train of identical vehicles) one batched product of ``(m x b) @ (b x b)`` matrices,
    otherwise one product per block.
    """
    n, m = A.shape[0], A.shape[-1]
    sizes = {K.shape[-1] for _, K in blocks}
    if len(sizes) == 1 and len(blocks) > 1:
        b = sizes.pop()
        Ks = np.stack([K for _, K in blocks], axis=1)                   # (n, blocks, b, b)
        Ab = A.reshape(n, m, len(blocks), b).transpose(0, 2, 1, 3)        # (n, blocks, m, b)
        return (Ab @ Ks).transpose(0, 2, 1, 3).reshape(n, m, m)
    out = np.empty_like(A)
    for s, K in blocks:
        out[..., :, s] = A[..., :, s] @ K
    return out


def vehicle_forces(blocks: list[tuple[slice, np.ndarray]], wheel: np.ndarray) -> np.ndarray:
    """``N = -K* w`` block by block, (n, m)."""
    force = np.empty_like(wheel)
    for s, K in blocks:
        force[..., s] = -(K @ wheel[..., s, None])[..., 0]
    return force


def delays(Omega: np.ndarray, positions: np.ndarray, v: float) -> np.ndarray:
    """``b_i(Omega) = exp(-i Omega l_i / v)`` (eq. 41), shape ``(n_Omega, m)``."""
    return np.exp(-1j * np.asarray(Omega)[:, None] * np.asarray(positions)[None, :] / v)


def excitation(Omega: np.ndarray, positions: np.ndarray, v: float, dw: np.ndarray | None,
               wheel_excitation: np.ndarray | None = None) -> np.ndarray:
    """``w_wheel - w_rail`` at each contact: ``b_i dw`` (eq. 41) plus the wheels' own
    irregularities, shape ``(n_Omega, m)``."""
    out = np.zeros((np.size(Omega), np.size(positions)), dtype=complex)
    if dw is not None:
        out += delays(Omega, positions, v) * np.asarray(dw)[:, None]
    if wheel_excitation is not None:
        out += wheel_excitation
    return out


def contact_response(track: Track, train: Train, v: float, Omega: np.ndarray,
                     dw: np.ndarray | None, wheel_excitation: np.ndarray | None = None,
                     method: str = "sweep") -> ContactResponse:
    """Solve eq. 42 for all ``Omega`` at once.

    Parameters
    ----------
    track, train
        The structure and the vehicles.
    v : float
        Speed (m/s), > 0: the vehicles roll over irregularities fixed on the rail.
    Omega : ndarray (n_Omega,)
        Moving-frame angular frequencies (rad/s).
    dw : ndarray (n_Omega,) or None
        Time transform of the rail irregularity under the leading wheel,
        ``DW(Omega/v) / v``; the other wheels see it delayed (eq. 41).
    wheel_excitation : ndarray (n_Omega, m), optional
        Irregularities carried by the wheels (out-of-roundness, positive = loss of radius,
        which acts like a rail depression), already as seen at each contact: added to the
        rail term without delays.
    method : {"sweep", "dense"}
        The solver (module docstring); equal to rounding.
    """
    if not v > 0:
        raise InteractionError(
            f"speed v = {v!r} m/s: the vehicles must move (v > 0) to roll over an irregularity")
    track.check_speed(v)
    Omega = checks.real_or_complex(Omega)
    positions = train.wheel_positions
    poles = track.poles(Omega, v)
    dw = None if dw is None else np.asarray(dw)

    def excitation_at(idx):
        return excitation(Omega[idx], positions, v, None if dw is None else dw[idx],
                          None if wheel_excitation is None else wheel_excitation[idx])

    done = dict(Omega=Omega, speed=float(v), positions=positions, poles=poles, dw=dw,
                wheel_excitation=wheel_excitation)
    if method == "sweep":
        wheel, force, layers = coupling.solve(
            poles.roots, poles.residues, positions, train.vehicle_kinds(),
            lambda kind, idx: train.kind_impedance(kind, Omega[idx]), excitation_at)
        return ContactResponse(wheel=wheel, force=force, layers=layers, **done)
    if method != "dense":
        raise InteractionError(f"method = {method!r}; allowed: 'sweep', 'dense'")
    # K* is block diagonal (vehicles couple only through the track): A K* and K* w by blocks
    A = poles.matrix(positions)
    blocks = train.wheel_impedance_blocks(Omega)
    system = times_blocks(A, blocks)
    system += np.eye(len(positions))
    wheel = np.linalg.solve(system, excitation_at(slice(None))[..., None])[..., 0]
    force = vehicle_forces(blocks, wheel)
    layers = np.stack([(poles.matrix(positions, layer) @ force[..., None])[..., 0]
                       for layer in range(poles.residues.shape[0])], axis=1)
    return ContactResponse(wheel=wheel, force=force, layers=layers, **done)
