"""A bogie over a rail dip on the sleepers, in time: each number against an independent source.

- the contact forces against the time-domain finite-element rail of ``tests/fe_rail.py``
  (sleepers as masses, the bogie written out by hand, Newmark), run from its static state
  far enough ahead of the dip that its start transient has died out;
- Hertz's law against the linear springs: for a shallow dip the two differ like the square
  of the dynamic force (the law's curvature); over a deep dip, against the finite-element
  rail with Hertz's law (loss of contact included), and never pulling on the rail;
- the rail at fixed points against the finite-element rail, and its dead load against the
  moving-frame integral of a constant moving load;
- the refusals name the value.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fe_rail import BogieOnFiniteRail

from fourtrack.runtime.contact.hertz import hertz_coefficient, linearised_stiffness
from fourtrack.runtime.contact.passage import ContactPassageError
from fourtrack.runtime.contact.sleepers import sleeper_track_passage
from fourtrack.runtime.excitation.irregularity import CosineDip
from fourtrack.runtime.sleepers.track import SleeperTrack
from fourtrack.runtime.vehicle.train import Train, Vehicle

TRACK = SleeperTrack.from_catalog("rail_on_sleepers", "rail_on_sleepers_uic60")
D = TRACK.spacing
BOGIE = Vehicle.from_catalog("bogie_5dof_hertz", "bogie_5dof_hertz_paper")
V = 80.0
POINTS = (5 * D, 5.5 * D)           # over the sixth sleeper and mid-span after it, in the dip


def _low_pass(x: np.ndarray, dt: float, f_cut: float) -> np.ndarray:
    X = np.fft.rfft(x - x.mean(axis=0), axis=0)
    X[np.fft.rfftfreq(x.shape[0], dt) > f_cut] = 0
    return np.fft.irfft(X, n=x.shape[0], axis=0) + x.mean(axis=0)


@pytest.fixture(scope="module")
def dip_passage():
    dip = CosineDip(start=2.0, length=2.0, depth=3e-4)
    fe = BogieOnFiniteRail(dict(TRACK.params), n_bays=90, per_bay=24)
    t_fe, N_fe, W_fe = fe.passage(dict(BOGIE.params), V, -18 * D, 44, sub=8,
                                  irregularity=dip.profile, points=POINTS)
    ours = sleeper_track_passage(TRACK, Train([BOGIE]), V, dip, t_end=t_fe[-1], points=POINTS)
    return dip, t_fe, N_fe, ours, W_fe


def test_dip_on_sleepers_against_the_time_domain_finite_element_rail(dip_passage):
    dip, t_fe, N_fe, p, _ = dip_passage
    t = p.time
    sel = t > 0.0                       # the FE model has long left its static start
    ref = np.stack([np.interp(t[sel], t_fe, N_fe[:, j]) for j in range(2)], axis=-1)
    ours = p.total_contact_force[sel]
    # both below 1.6 kHz: the FE model's elements, crossed at v / h = 3.2 kHz, excite their
    # own harmonics, which the continuous rail does not have
    a, b = (_low_pass(x, p.time_step, 1600.0)[200:-200] for x in (ours, ref))
    swing = np.abs(a - a.mean(axis=0)).max(axis=0)
    # measured 1.8 % and 1.5 % of the dynamic swing (the FE model itself is within about
    # 1 % of the Floquet solution at 24 elements a bay: tests/test_sleeper_passing.py)
    assert np.all(np.abs(a - b).max(axis=0) < 3e-2 * swing)
    # the dip matters: its forces are several times the sleeper-passing ones
    assert np.all(swing > 8e3)
    np.testing.assert_allclose(ours.mean(axis=0), p.static_load, rtol=2e-2)


def test_fixed_points_over_a_sleeper_and_at_mid_span_against_the_finite_element_rail(
        dip_passage):
    dip, t_fe, N_fe, p, W_fe = dip_passage
    t = p.time
    total = p.point_displacement + p.point_dead_load
    # computed while the train is within 10 m of the points: here from the start to 0.19 s
    near = np.all(np.isfinite(total), axis=1)
    assert near[:1900].all() and not near.all()
    ref = np.stack([np.interp(t, t_fe, W_fe[:, j]) for j in range(2)], axis=-1)
    a, b = (_low_pass(x[near], p.time_step, 1600.0)[200:-200] for x in (total, ref))
    peak = np.abs(b).max(axis=0)
    # measured 2.3e-4 over the sleeper and 9.4e-4 at mid-span (1.2-1.3 mm peaks, the dead
    # load included)
    assert np.all(np.abs(a - b).max(axis=0) < 3e-3 * peak)
    # mid-span bends more than over the sleeper under the passing wheels
    assert b[:, 1].max() > b[:, 0].max()


def test_the_dead_load_at_a_fixed_point_is_the_moving_load_profile(dip_passage):
    # a second method: the deflection around a constant load moving over the sleepers, by
    # the moving-frame integral (runtime/sleepers/moving.py), summed over the two wheels
    from fourtrack.runtime.sleepers.moving import moving_response

    p = dip_passage[3]
    for s in (400, 700, 1000, 1300):
        t = p.time[s]
        expect = 0.0
        for li, P in zip(p.positions, p.static_load, strict=True):
            x_load = V * t - li
            x0 = x_load % D
            out = moving_response(TRACK.module, TRACK.params, [0.0], V, x0s=(x0,),
                                  xis=tuple(xp - x_load for xp in POINTS), epsrel=1e-8)
            expect = expect + P * out.values[0].real
        # measured within 1.2e-4 of the peak (the passage's hat and memory)
        np.testing.assert_allclose(p.point_dead_load[s], expect, rtol=0,
                                   atol=1e-3 * np.nanmax(np.abs(p.point_dead_load)))


def test_the_reported_approximations_are_small(dip_passage):
    p = dip_passage[3]
    assert p.truncation < 2e-3 and p.harmonics == 4
    assert 0 < p.memory_cut < 0.1
    assert "Floquet harmonics" in p.accuracy


def _bogie_on_hertz_springs(C_H: float) -> Vehicle:
    """The bogie with its contact springs linearised from Hertz's law at the static loads."""
    P0 = Train([BOGIE]).static_wheel_loads()
    return Vehicle(BOGIE.module, BOGIE.parameters.with_overrides(
        {f"k_H_{w}": float(k) for w, k in zip(BOGIE.module.WHEELS,
                                              linearised_stiffness(P0, C_H), strict=True)}))


def test_hertz_law_differs_from_the_springs_like_the_square_of_the_force():
    # Hertz's law about the static load: P - P0 = k_H e + k_H e^2 / (4 delta_0) + ..., so
    # with the same k_H the laws differ by about N^2 / (4 k_H delta_0) = N^2 / (6 P0)
    C_H = hertz_coefficient(0.46, 0.3)
    P0 = Train([BOGIE]).static_wheel_loads()
    bogie = _bogie_on_hertz_springs(C_H)
    kw = dict(t_end=0.08, memory=0.04, harmonics=2)
    ratios = []
    for depth in (2e-4, 4e-4):
        dip = CosineDip(start=1.0, length=2.0, depth=depth)
        lin = sleeper_track_passage(TRACK, Train([bogie]), V, dip, **kw)
        hz = sleeper_track_passage(TRACK, Train([bogie]), V, dip, law="hertz",
                                   coefficient=C_H, **kw)
        diff = np.abs(hz.contact_force - lin.contact_force).max()
        second = (lin.contact_force**2 / (6 * P0)).max()
        ratios.append(diff / second)
        # Hertz's law holds at every step after the first (the first is the linear steady
        # state the passage starts from)
        P = hz.total_contact_force[1:]
        on = hz.compression[1:] > 0
        assert np.abs(hz.compression[1:] - (P / C_H) ** (2 / 3))[on].max() < 1e-10
    # the difference scales like the square of the force: the same fraction of N^2 / (6 P0)
    # at both depths (measured 0.23 and 0.21: the wheel and rail, as compliant as the contact,
    # take part of the law's extra force; the sleeper-passing forces, the same at both
    # depths, make the fraction drift a little)
    assert all(0.1 < r < 1.0 for r in ratios), ratios
    assert abs(ratios[1] / ratios[0] - 1) < 0.2, ratios


def test_a_sampled_profile_of_the_dip_gives_the_dip_passage():
    # the same dip as samples 1 cm apart, linear between them: its curvature sits at the
    # samples (passed at v / dx = 8 kHz, above the band), the rest of the profile is the dip's
    # to 6e-5 of its depth; measured 1.5e-3 of the force swing
    from fourtrack.runtime.excitation.irregularity import SampledProfile

    dip = CosineDip(start=1.0, length=2.0, depth=3e-4)
    x = 1.0 + 0.01 * np.arange(201)
    samples = SampledProfile(x0=1.0, dx=0.01, values=dip.profile(x))
    kw = dict(t_end=0.08, memory=0.04, harmonics=2)
    a = sleeper_track_passage(TRACK, Train([BOGIE]), V, dip, **kw)
    b = sleeper_track_passage(TRACK, Train([BOGIE]), V, samples, **kw)
    swing = np.abs(a.contact_force).max()
    assert swing > 8e3
    assert np.abs(b.contact_force - a.contact_force).max() < 5e-3 * swing


def test_hertz_law_with_loss_of_contact_against_the_finite_element_rail():
    # the finite-element rail of the first test with Hertz's law at its contacts (Newton's
    # method at each step, its own static compression), over a dip deep enough to lift both
    # wheels off for about 2 ms
    C_H = hertz_coefficient(0.46, 0.3)
    bogie = _bogie_on_hertz_springs(C_H)
    dip = CosineDip(start=2.0, length=1.0, depth=1.5e-3)
    fe = BogieOnFiniteRail(dict(TRACK.params), n_bays=90, per_bay=24)
    t_fe, N_fe = fe.passage(dict(bogie.params), V, -18 * D, 40, sub=8,
                            irregularity=dip.profile, hertz=C_H)
    p = sleeper_track_passage(TRACK, Train([bogie]), V, dip, law="hertz", coefficient=C_H,
                              t_end=t_fe[-1])
    sel = p.time > 0.0
    ref = np.stack([np.interp(p.time[sel], t_fe, N_fe[:, j]) for j in range(2)], axis=-1)
    a, b = (_low_pass(x, p.time_step, 1600.0)[200:-200]
            for x in (p.total_contact_force[sel], ref))
    swing = np.abs(a - a.mean(axis=0)).max(axis=0)
    # measured 1.05 % and 0.76 % of the swing
    assert np.all(np.abs(a - b).max(axis=0) < 2.5e-2 * swing)
    # the time without contact: measured 2.04 and 2.19 ms against the FE model's 2.0 and 2.2
    ours = np.array([sum(b_ - a_ for a_, b_ in iv) for iv in p.contact_losses()])
    theirs = (N_fe <= 0).sum(axis=0) * (t_fe[1] - t_fe[0])
    assert np.all(theirs > 1e-3)
    np.testing.assert_allclose(ours, theirs, atol=2e-4)


def test_a_deep_dip_lifts_the_wheels_and_never_pulls():
    C_H = hertz_coefficient(0.46, 0.3)
    dip = CosineDip(start=1.0, length=1.0, depth=3e-3)
    p = sleeper_track_passage(TRACK, Train([BOGIE]), V, dip, law="hertz", coefficient=C_H,
                              t_end=0.06, memory=0.04, harmonics=2)
    total = p.total_contact_force
    assert total.min() >= 0.0
    lost = p.contact_losses()
    assert any(lost), "a 3 mm dip over 1 m at 80 m/s lifts the wheels"
    assert np.all(p.compression[total == 0] <= 0)


@pytest.mark.parametrize("kwargs, words", [
    (dict(v=0.0), "must be > 0"),
    (dict(law="elastic"), "allowed: 'linear', 'hertz'"),
    (dict(law="hertz"), "needs the coefficient"),
    (dict(time_step=1e-2), "time_step = 0.01"),
    (dict(harmonics=-1), "harmonics = -1"),
    (dict(memory=1e-4), "memory = 0.0001"),
    (dict(t_end=float("inf")), "t_end = inf"),
    (dict(points=[0.0, float("nan")]), "points"),
    (dict(irregularity="dip"), "irregularity = str"),
])
def test_refusals_name_the_value(kwargs, words):
    args = dict(v=V, irregularity=None, t_end=0.01) | kwargs
    v = args.pop("v")
    with pytest.raises((ContactPassageError, ValueError), match=words.replace("(", r"\(")):
        sleeper_track_passage(TRACK, Train([BOGIE]), v, **args)


def test_a_rigid_wheel_needs_hertz_law_on_the_sleepers():
    rigid = Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper")
    with pytest.raises(ContactPassageError, match="no contact springs.*law = 'hertz'"):
        sleeper_track_passage(TRACK, Train([rigid]), V, None, t_end=0.01)


def test_springs_in_series_with_a_rigid_wheel_are_the_declared_contact_springs():
    # two routes to the same model: the bogie declared with contact springs (the generated
    # vehicle graph) and the rigid bogie with the springs added in series at the contacts
    # (K* (I + D K*)^-1), both under Hertz's law: equal to rounding
    C_H = hertz_coefficient(0.46, 0.3)
    dip = CosineDip(start=1.0, length=2.0, depth=3e-4)
    kw = dict(t_end=0.06, memory=0.04, harmonics=2, law="hertz", coefficient=C_H)
    a = sleeper_track_passage(TRACK, Train([BOGIE]), V, dip, **kw)
    rigid = Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper")
    b = sleeper_track_passage(TRACK, Train([rigid]), V, dip, **kw)
    assert np.abs(a.contact_force).max() > 5e3
    np.testing.assert_allclose(b.contact_force, a.contact_force, rtol=0,
                               atol=1e-9 * np.abs(a.contact_force).max())
    np.testing.assert_allclose(b.wheel_displacement, a.wheel_displacement, rtol=0,
                               atol=1e-9 * np.abs(a.wheel_displacement).max())


EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "bogie_dip_sleepers.toml"


def test_the_scenario_runs_the_passage_on_the_sleepers():
    # plumbing: the scenario's study is the function's passage (the physics is checked
    # against the finite-element rail above)
    import fourtrack

    ds = fourtrack.run_scenario(EXAMPLE)
    sc = fourtrack.load_scenario(EXAMPLE)
    p = sleeper_track_passage(sc.track, sc.train, 80.0, sc.irregularity,
                              t_start=float(ds.time[0]), t_end=float(ds.time[-1]))
    np.testing.assert_allclose(ds.contact_force.values[0], p.contact_force, rtol=0,
                               atol=1e-9 * np.abs(p.contact_force).max())
    assert "Floquet harmonics" in ds.attrs["accuracy"]
    assert list(ds.layer.values) == ["rail"]


@pytest.mark.parametrize("change, words", [
    ("[output]\nsnapshot_times = [0.0]\nsnapshot_x = [0.0, 1.0, 11]\n", "snapshots"),
    ("[output]\nreceptance = [1.0, 100.0, 10]\n", "receptance"),
])
def test_the_scenario_refuses_what_the_sleepers_do_not_compute(tmp_path, change, words):
    import fourtrack
    from fourtrack.study.scenario import ScenarioError

    path = tmp_path / "s.toml"
    text = EXAMPLE.read_text()
    # keys of [output] go into the example's own table
    path.write_text(text.replace("[output]\n", change) if change.startswith("[output]")
                    else text + change)
    with pytest.raises(ScenarioError, match=words):
        fourtrack.load_scenario(path)


def test_the_scenario_refuses_a_rigid_wheel_without_hertz_and_a_harmonic_rail(tmp_path):
    import fourtrack
    from fourtrack.study.scenario import ScenarioError

    text = EXAMPLE.read_text()
    path = tmp_path / "s.toml"
    path.write_text(text.replace('"bogie_5dof_hertz"', '"bogie_5dof"')
                    .replace('"bogie_5dof_hertz_paper"', '"bogie_5dof_paper"'))
    with pytest.raises(ScenarioError, match="no contact springs"):
        fourtrack.load_scenario(path)
    path.write_text(text + '[contact]\nmodel = "hertz"\n')
    fourtrack.load_scenario(path)                       # Hertz's law: accepted
    dip = text[text.index("[irregularity]"):]
    path.write_text(text.replace(dip, '[irregularity]\ntype = "harmonic"\nwavelength = 0.1\n'
                                      'amplitude = 1e-5\n'))
    with pytest.raises(ScenarioError, match="sleeper-passing"):
        fourtrack.load_scenario(path)
