"""A study planned and computed: every speed's time grid chosen once, the passages, the
stationary response and the receptance, one Dataset out (:mod:`fourtrack.study.datasets`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fourtrack._version import __version__
from fourtrack.runtime import resources
from fourtrack.runtime.excitation.irregularity import Harmonic
from fourtrack.runtime.passage.simulation import (
    Grid,
    Simulation,
    check_passage,
    choose_grid,
    simulate,
    steady_state,
)
from fourtrack.runtime.sleepers.track import SleeperTrack
from fourtrack.study.scenario import Scenario

if TYPE_CHECKING:
    import xarray as xr

    from fourtrack.study.datasets import Step


@dataclass(frozen=True)
class StudyPlan:
    """What a study computes on, decided once before any solve (:func:`plan_passages`).

    Attributes
    ----------
    window : tuple of float
        The output times kept (s), :func:`output_window`.
    grids : dict
        Speed (m/s) -> the :class:`~fourtrack.runtime.passage.window.Grid` of its passage (empty for
        a harmonic irregularity, which has a steady state instead).
    time_args : dict
        The common time grid as keyword arguments: ``t_start``, ``duration``, ``f_max``,
        ``period`` of :func:`~fourtrack.runtime.passage.simulation.simulate`, or the ``time`` axis of
        :func:`~fourtrack.runtime.passage.simulation.steady_state`.
    """

    window: tuple[float, float]
    grids: dict[float, Grid]
    time_args: dict

    def __getitem__(self, v: float) -> Grid:
        return self.grids[v]

    def __iter__(self):
        return iter(self.grids)

    def __len__(self) -> int:
        return len(self.grids)


def common_time(scenario: Scenario) -> dict:
    """One time grid for all speeds, as keyword arguments (see :class:`StudyPlan`)."""
    return plan_passages(scenario).time_args


def _check_soil_study(scenario: Scenario) -> None:
    """On a soil a study computes passages over a rail irregularity (contact forces, wheels,
    the layers under the contacts); refuse what it does not compute there, naming it."""
    if scenario.soil is None:
        return
    from fourtrack.runtime.ground.track_on_ground import GroundError

    o = scenario.output
    missing = [what for what, asked in (
        ("fixed points (output.points) of a harmonic steady state",
         o.points and isinstance(scenario.irregularity, Harmonic)),
        ("snapshots (output.snapshot_times) of a harmonic steady state",
         o.snapshot_times and isinstance(scenario.irregularity, Harmonic)),
        ("wheel irregularities", scenario.wheel_irregularities),
        ("a stationary random response ([spectrum])", scenario.spectrum is not None),
        ("the receptance (output.receptance)", o.receptance_hz),
        ("ground points (output.ground_points; `fourtrack ground-vibration` computes the "
         "ground's vibration, the passage's included)", o.ground_points and scenario.passage))
        if asked]
    if missing:
        raise GroundError(
            f"{scenario.source}: on a soil a study computes passages over a rail "
            f"irregularity; not computed there: {', '.join(missing)}. "
            "`fourtrack ground-vibration` gives the ground's surface beside the track, "
            "`fourtrack critical-speed` the critical speed")
    if not scenario.passage:
        raise GroundError(
            f"{scenario.source}: nothing to run over: give an [irregularity] for a passage on "
            "the soil, or use `fourtrack ground-vibration` for the ground beside the track")


def _track_on_ground(scenario: Scenario):
    from fourtrack.runtime.ground.track_on_ground import TrackOnGround

    return TrackOnGround(scenario.track, scenario.soil, scenario.contact_width)


def _plan_on_ground(scenario: Scenario) -> StudyPlan:
    """The plain window (real frequencies: the soil's hysteretic damping has no continuation
    to the exponential window's complex ones), one time axis for every speed."""
    from fourtrack.runtime.ground import passage as ground_passage

    o, irr, train = scenario.output, scenario.irregularity, scenario.train
    lo, hi = output_window(scenario)
    grids = [ground_passage.passage_grid(train, v, irr, o.tolerance, o.f_max, None, lo)
             for v in scenario.speeds]
    f_top = max(g.n / (2 * g.duration) for g in grids)
    period = max(max(g.duration for g in grids), hi - lo)
    tg = _track_on_ground(scenario)
    plan = {}
    for v in scenario.speeds:
        grid = ground_passage.passage_grid(train, v, irr, o.tolerance, f_top, period, lo)
        ground_passage.check_passage(
            tg, train, grid, f"{scenario.source}: the passage at v = {v:g} m/s on the ground",
            len(o.points), len(o.snapshot_times) * len(o.snapshot_x))
        plan[v] = grid
    return StudyPlan((lo, hi), plan, {"t_start": lo, "duration": period, "f_max": f_top})


def plan_passages(scenario: Scenario) -> StudyPlan:
    """The study's plan: one time axis for every speed, each passage's grid chosen once and
    checked against the memory budget; raises before any solve.

    Pass it to :func:`run` (``plan=``) so that nothing chooses a grid again.  Raises
    :class:`~fourtrack.runtime.passage.simulation.WindowError` if the window starts after a wheel
    reaches the irregularity or a given ``f_max`` is insufficient, and
    :class:`~fourtrack.runtime.resources.ResourceError` over the memory budget.
    """
    _check_soil_study(scenario)
    if isinstance(scenario.track, SleeperTrack) or scenario.contact is not None:
        return _plan_hertz(scenario)
    if scenario.soil is not None and not isinstance(scenario.irregularity, Harmonic):
        return _plan_on_ground(scenario)    # a harmonic steady state's axis is the same
    o, irr, train = scenario.output, scenario.irregularity, scenario.train
    if isinstance(irr, Harmonic):
        pts = np.array(o.points) if o.points else np.zeros(1)
        lo = min((pts.min() - o.point_margin) / v for v in scenario.speeds)
        hi = max((pts.max() + train.wheel_positions[-1] + o.point_margin) / v
                 for v in scenario.speeds)
        dt = min(irr.wavelength / v for v in scenario.speeds) / 32
        n_t = (hi - lo) / dt
        n_values = (len(scenario.speeds) * n_t
                    * (train.n_wheels * (3 + len(scenario.track.layers)) + len(o.points)
                       + sum(len(veh.module.DOFS) for veh in train.vehicles)))
        resources.check(
            f"{scenario.source}: the steady state", resources.BASELINE + 8.0 * n_values,
            {"time samples": f"{n_t:.4g} per speed (32 per period of the shortest, "
                             f"{min(irr.wavelength / v for v in scenario.speeds):.3g} s, "
                             f"from {lo:.4g} to {hi:.4g} s, set by the fixed points)"},
            "Use fewer or nearer fixed points.")
        time = np.arange(np.floor(lo / dt), np.ceil(hi / dt) + 1) * dt
        return StudyPlan(output_window(scenario), {}, {"time": time})
    lo, hi = output_window(scenario)
    # the finest frequency resolution any speed needs (exponential window over [lo, hi])
    grids = [choose_grid(train, v, irr, o.tolerance, o.f_max, hi - lo, lo)
             for v in scenario.speeds]
    f_top = max(g.n / (2 * g.duration) for g in grids)
    period = max(g.duration for g in grids)
    if o.time_range is not None:
        source = f"(time_range = [{lo:g}, {hi:g}] s)"
    elif o.points and (max(o.points) > irr.extent[1] or min(o.points) < irr.extent[0]):
        source = (f"(from {lo:.4g} to {hi:.4g} s, to cover the fixed points at x = "
                  f"{min(o.points):g} .. {max(o.points):g} m)")
    else:
        source = f"(from {lo:.4g} to {hi:.4g} s: the passage over the irregularity)"
    n_snap = len(o.snapshot_times) * len(o.snapshot_x)
    plan = {}
    for v in scenario.speeds:
        # the grid of this speed's passage: the common f_max and period over the window
        grid = choose_grid(train, v, irr, o.tolerance, f_top, hi - lo, lo, period=period)
        check_passage(scenario.track, train, grid, o.tolerance, len(o.points), n_snap, source,
                      f"{scenario.source}: the passage at v = {v:g} m/s")
        plan[v] = grid
    return StudyPlan((lo, hi), plan,
                     {"t_start": lo, "duration": hi - lo, "f_max": f_top, "period": period})


def _plan_hertz(scenario: Scenario) -> StudyPlan:
    """A nonlinear study's common time axis: from rest (before any wheel meets an
    irregularity) to the end of the passage window or of ``revolutions`` turns of the wheels
    that carry irregularities, at one time step for every speed."""
    from fourtrack.runtime.contact.passage import default_time_step
    from fourtrack.runtime.contact.stepping import stepping_bytes

    o, c, train = scenario.output, scenario.contact, scenario.train
    rail = scenario.irregularity if c is None or c.rail else None
    wheels = scenario.wheel_irregularities
    speeds = scenario.speeds
    if isinstance(scenario.track, SleeperTrack):
        from fourtrack.runtime.contact.sleepers import TIME_STEP

        dt = c.time_step if c is not None and c.time_step else TIME_STEP
    else:
        dt = c.time_step or min(default_time_step(v, rail, wheels) for v in speeds)
    start = min(0.0, *((np.floor(rail.extent[0] / v / dt) - 1) * dt for v in speeds)) \
        if rail is not None else 0.0
    ends = [output_window(scenario)[1]] if rail is not None or o.points else []
    ends += [o.revolutions * max(w.circumference for w in wheels.values()) / min(speeds)] \
        if wheels else []
    lo, hi = o.time_range if o.time_range is not None else (start, max(ends))
    t0 = min(start, lo)
    n_t = (hi - t0) / dt + 1
    n_dofs = sum(len(veh.module.DOFS) for veh in train.vehicles)
    # the track's memory is not known before its impulse responses: 1 s, checked again then
    resources.check(
        f"{scenario.source}: the nonlinear passage", resources.BASELINE + len(speeds)
        * stepping_bytes(int(n_t), train.n_wheels, int(1.0 / dt), n_dofs),
        {"time steps": f"{n_t:.4g} per speed, from {t0:.4g} to {hi:.4g} s at dt = {dt:.3g} s",
         "wheels": str(train.n_wheels)},
        "Shorten the output (time_range, revolutions), use a longer time_step or fewer "
        "vehicles.")
    return StudyPlan((lo, hi), {}, {"t_start": t0, "t_end": hi, "time_step": dt})


def output_window(scenario: Scenario) -> tuple[float, float]:
    """Output times (s): ``output.time_range``, by default the passage window.

    The passage window holds every ``t`` at which, at some speed, a wheel is within
    ``point_margin`` of the irregularity's extent or of a fixed point (the FFT window of the
    exponential method is several times longer; only this part is accurate and returned).
    """
    o = scenario.output
    if o.time_range is not None:
        return o.time_range
    irr = scenario.irregularity
    xs = list(o.points) + (list(irr.extent) if hasattr(irr, "extent") else [])
    if not xs:
        return (-math.inf, math.inf)
    last = scenario.train.wheel_positions[-1]
    lo = min((min(xs) - o.point_margin) / v for v in scenario.speeds)
    hi = max((max(xs) + last + o.point_margin) / v for v in scenario.speeds)
    return (lo, hi)


def run(scenario: Scenario, step: Step | None = None,
        plan: StudyPlan | None = None) -> xr.Dataset:
    """Compute the study: one passage per speed on a common time grid, plus the receptance.

    ``step`` is called after each speed with a short text (progress reporting); ``plan``
    the :func:`plan_passages` of this scenario, if the caller has it already.
    """
    # xarray (and the dask it imports) only where a Dataset is made: the command line's
    # summary of a passage reads `simulations` without it
    from fourtrack.study.datasets import CONVENTIONS, receptance_dataset, stationary_dataset

    _check_soil_study(scenario)
    o = scenario.output
    parts = [_passage(scenario, step, plan)] if scenario.passage else []
    if scenario.spectrum is not None:
        parts.append(stationary_dataset(scenario))
    if o.receptance_hz:
        parts.append(receptance_dataset(scenario.track, scenario.speeds, o.receptance_hz))
    ds = parts[0]
    for part in parts[1:]:
        ds = ds.merge(part)   # the first part's attributes describe the study
    ds.attrs.update(scenario=scenario.text, scenario_file=scenario.source,
                    conventions=CONVENTIONS, fourtrack_version=__version__)
    return ds


def _passage(scenario: Scenario, step: Step | None,
             plan: StudyPlan | None = None) -> xr.Dataset:
    """One passage per speed on the common time grid, cut to the output window."""
    from fourtrack.study.datasets import passage_dataset

    plan = plan or plan_passages(scenario)
    return passage_dataset(scenario, simulations(scenario, step, plan), plan.window)


def simulations(scenario: Scenario, step: Step | None, plan: StudyPlan) -> list[Simulation]:
    """One passage per speed of the scenario on the ``plan``'s common time grid (whole, not
    yet cut to the output window)."""
    _check_soil_study(scenario)
    o = scenario.output
    sims: list[Simulation] = []
    if scenario.soil is not None:
        from fourtrack.runtime.ground import moving_green
        from fourtrack.runtime.ground import passage as ground_passage

        tg = _track_on_ground(scenario)
        table = moving_green.stiffness_table(tg)      # the same for every speed
    for v in scenario.speeds:
        if isinstance(scenario.track, SleeperTrack):
            from fourtrack.runtime.contact.sleepers import sleeper_track_passage

            c = scenario.contact
            sims.append(sleeper_track_passage(
                scenario.track, scenario.train, v, scenario.irregularity,
                law="linear" if c is None else "hertz",
                coefficient=None if c is None else c.coefficient, g=o.gravity,
                points=o.points, point_margin=o.point_margin, **plan.time_args))
        elif scenario.contact is not None:
            from fourtrack.runtime.contact.passage import hertz_passage

            c = scenario.contact
            sims.append(hertz_passage(
                scenario.track, scenario.train, v, c.coefficient,
                irregularity=scenario.irregularity if c.rail else None,
                wheel_irregularities=scenario.wheel_irregularities, g=o.gravity,
                tol=o.tolerance, points=o.points, point_margin=o.point_margin,
                **plan.time_args))
        elif scenario.soil is not None and isinstance(scenario.irregularity, Harmonic):
            sims.append(ground_passage.steady_state(
                tg, scenario.train, v, scenario.irregularity, g=o.gravity, table=table,
                **plan.time_args))
        elif scenario.soil is not None:
            sims.append(ground_passage.simulate(tg, scenario.train, v, scenario.irregularity,
                                                tol=o.tolerance, g=o.gravity, grid=plan[v],
                                                table=table, points=o.points,
                                                snapshot_times=o.snapshot_times,
                                                snapshot_x=o.snapshot_x))
        elif isinstance(scenario.irregularity, Harmonic):
            sims.append(steady_state(
                scenario.track, scenario.train, v, scenario.irregularity, points=o.points,
                g=o.gravity, point_margin=o.point_margin, snapshot_times=o.snapshot_times,
                snapshot_x=o.snapshot_x, **plan.time_args))
        else:
            sims.append(simulate(
                scenario.track, scenario.train, v, scenario.irregularity, points=o.points,
                tol=o.tolerance, g=o.gravity, point_margin=o.point_margin,
                snapshot_times=o.snapshot_times, snapshot_x=o.snapshot_x,
                wheel_irregularities=scenario.wheel_irregularities, grid=plan[v]))
        if step:
            step(f"v = {v:g} m/s")
    return sims
