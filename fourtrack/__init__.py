"""fourtrack: railway vehicle-track dynamic interaction in the wavenumber-frequency domain.

Public API (imported lazily, so that ``import fourtrack`` stays cheap)
---------------------------------------------------------------------
Track, Vehicle, Train          the structure and the vehicles (runtime.track / runtime.train)
SleeperTrack                   a rail on discrete sleepers: receptances at rest, moving
                               loads and their Floquet harmonics (runtime.sleepers)
sleeper_passing                a train's steady contact forces on a smooth rail over the
                               sleepers: the sleeper-passing harmonics (runtime.sleepers)
sleeper_track_passage          a train over a dip or profile on the sleepers, in time, with
                               linear or Hertz contact (runtime.contact.sleepers)
sleeper_stationary_response    PSD/RMS over a random profile on the sleepers, averaged over a
                               bay (runtime.sleepers)
load_train, list_trains        a train by name or from a train file: a Formation, its
                               ``train`` placed coupler to coupler (runtime.vehicle.formation)
CosineDip, Harmonic, SampledProfile
                               rail irregularities (runtime.irregularity)
simulate, steady_state, dead_load
                               time histories of a passage (runtime.simulation)
load_scenario, run_scenario    a scenario file in, an xarray Dataset out (scenario, results)
sweep                          a sweep file in, one Dataset over its dimensions (sweep_run)
receptance_dataset             moving-contact receptance as a Dataset (results)
spectrum, stationary_response  profile PSDs by name; PSD/RMS of the response (runtime)
WheelFlat, PolygonalWheel      wheel out-of-roundness (runtime.wheel_irregularity)
hertz_stiffness                linearised Hertz contact stiffness (runtime.vehicle.contact)
hertz_passage, hertz_coefficient
                               a passage with Hertz's law and loss of contact, in time from
                               the static state; C_H from the radii (runtime.contact)
contact_force_gradient         a passage's contact forces and their exact derivatives with
                               respect to the track's parameters (runtime.derivatives)

Conventions (the README's "Conventions"): SI units, half track, displacements positive
downward, ``dw > 0`` a depression, wheel ``i`` at ``x = v t - l_i``, kernel
``exp(-i k x - i omega t)``.
"""

from __future__ import annotations

import importlib

from fourtrack._version import __version__

_API = {
    "Track": "fourtrack.runtime.track.track",
    "SleeperTrack": "fourtrack.runtime.sleepers.track",
    "sleeper_passing": "fourtrack.runtime.sleepers.passage",
    "sleeper_stationary_response": "fourtrack.runtime.sleepers.stationary",
    "Vehicle": "fourtrack.runtime.vehicle.train",
    "Train": "fourtrack.runtime.vehicle.train",
    "load_train": "fourtrack.runtime.vehicle.formation",
    "list_trains": "fourtrack.runtime.vehicle.formation",
    "CosineDip": "fourtrack.runtime.excitation.irregularity",
    "Harmonic": "fourtrack.runtime.excitation.irregularity",
    "SampledProfile": "fourtrack.runtime.excitation.irregularity",
    "simulate": "fourtrack.runtime.passage.simulation",
    "steady_state": "fourtrack.runtime.passage.simulation",
    "dead_load": "fourtrack.runtime.passage.dead_load",
    "load_scenario": "fourtrack.study.scenario",
    "stationary_response": "fourtrack.runtime.passage.stationary",
    "WheelFlat": "fourtrack.runtime.excitation.wheel",
    "PolygonalWheel": "fourtrack.runtime.excitation.wheel",
    "hertz_stiffness": "fourtrack.runtime.vehicle.contact",
    "hertz_passage": "fourtrack.runtime.contact.passage",
    "sleeper_track_passage": "fourtrack.runtime.contact.sleepers",
    "hertz_coefficient": "fourtrack.runtime.contact.hertz",
    "receptance_dataset": "fourtrack.study.results",
    "contact_force_gradient": "fourtrack.runtime.passage.sensitivities",
}

__all__ = [*_API, "__version__", "run_scenario", "spectrum", "sweep"]


def spectrum(name: str):
    """A built-in rail profile spectrum: ``"fra_class_1"`` .. ``"german_high"``."""
    from fourtrack.runtime.excitation.spectra import builtin

    return builtin(name)


def run_scenario(path_or_scenario):
    """Run a scenario file (or a loaded :class:`~fourtrack.study.scenario.Scenario`): a Dataset."""
    from fourtrack.study import results, scenario

    sc = (path_or_scenario if isinstance(path_or_scenario, scenario.Scenario)
          else scenario.load_scenario(path_or_scenario))
    return results.run(sc)


def sweep(path_or_sweep, out=None, workers=None, scheduler=None, resume=False, lazy=False):
    """Run a sweep file (:mod:`fourtrack.sweeps.file`): one Dataset over its dimensions.

    See :func:`fourtrack.sweeps.run.run_sweep` for the arguments."""
    from fourtrack.sweeps.run import run_sweep

    return run_sweep(path_or_sweep, out, workers, scheduler, resume, lazy)


def __getattr__(name: str):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'fourtrack' has no attribute {name!r}")
