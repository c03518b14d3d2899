"""Contact solve and time histories: the paper's Figs. 6 and 7, limits and conservation."""

from __future__ import annotations

import re

import numpy as np
import pytest

from fourtrack.runtime.excitation.irregularity import CosineDip
from fourtrack.runtime.passage.interaction import InteractionError, contact_response
from fourtrack.runtime.passage.simulation import (
    DEFAULT_TOL,
    WindowError,
    choose_grid,
    dead_load,
    simulate,
)
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train, Vehicle

V = 80.0


@pytest.fixture(scope="module")
def slab():
    return Track.from_catalog("slab_track", "slab_track_paper")


def one(model, preset, position=0.0):
    return Vehicle.from_catalog(model, preset, position)


@pytest.fixture(scope="module")
def fig6(slab):
    train = Train((one("quarter_car_3dof", "quarter_car_3dof_paper"),))
    return simulate(slab, train, V, CosineDip(-10.0, 20.0, 1e-3), points=[0.0],
                    snapshot_times=[0.0], snapshot_x=np.linspace(-5.0, 5.0, 11))


@pytest.fixture(scope="module")
def fig7(slab):
    train = Train((one("bogie_5dof", "bogie_5dof_paper"),))
    return simulate(slab, train, V, CosineDip(-1.0, 2.0, 1e-3))


def test_fig6_contact_restriction_and_fixed_point(fig6):
    sim = fig6
    assert sim.contact_residual < DEFAULT_TOL * 1e-3     # eq. 23 at every time step
    i0 = int(np.argmin(np.abs(sim.time)))
    assert sim.time[i0] == pytest.approx(0.0, abs=1e-12)
    # the rail at x = 0 equals the contact-point trace when the wheel passes x = 0, within
    # the truncation bound of the field sums (terms worth 0.1 tol of the layer's peak)
    bound = 0.1 * DEFAULT_TOL * np.abs(sim.layer_displacement).max(axis=(0, 2))
    assert abs(sim.point_displacement[i0, 0] - sim.rail_displacement[i0, 0]) <= bound[0]
    # the snapshot at t = 0 passes through the rail under the wheel at x = 0, and the slab
    # snapshot (layer 2) is below the rail's there
    k0 = 5
    assert abs(sim.snapshots[0, 0, k0] - sim.rail_displacement[i0, 0]) <= bound[0]
    assert sim.snapshots.shape == (1, 2, 11)
    assert abs(sim.snapshots[0, 1, k0]) < abs(sim.snapshots[0, 0, k0])
    assert sim.snapshot_dead_load[0, 0, k0] == pytest.approx(sim.rail_dead_load[0], rel=1e-12)
    # every layer under the contact: the rail's is wheel - dw (the solve's rail = A N), the
    # slab's is the slab snapshot at the wheel
    rail = sim.wheel_displacement - sim.irregularity
    assert np.abs(sim.layer_displacement[:, 0, :] - rail).max() < DEFAULT_TOL * 1e-3
    assert abs(sim.layer_displacement[i0, 1, 0] - sim.snapshots[0, 1, k0]) <= bound[1]
    # far from the passage the fixed point is not evaluated; near it, it is
    assert np.isnan(sim.point_displacement[0, 0]) and np.isfinite(sim.point_displacement[i0, 0])
    # the vehicle moves down into the dip: the wheel follows within 5 % at the dip bottom
    j = int(np.argmin(np.abs(sim.time - 0.0)))
    assert sim.wheel_displacement[j, 0] == pytest.approx(1e-3, rel=0.05)
    # totals: dead load under the wheel from the Table 2 masses, G = 9.81 (m_c + m_b + m_w)
    assert sim.static_load[0] == pytest.approx(9.81 * (5075 + 745 + 880))
    assert sim.rail_dead_load[0] > 0


def test_fig7_interaction_through_track_and_bogie(fig7):
    sim = fig7
    assert sim.contact_residual < DEFAULT_TOL * 1e-3
    l2 = sim.positions[1]
    assert l2 == pytest.approx(2.5)
    # wheel 2 reaches the dip at t = (start + l2) / v = 0.01875 s; before that its dynamic
    # force is not zero: the first wheelset acts on it through the bogie and the track
    before = sim.time < (-1.0 + l2) / V - 1e-3
    n2 = np.abs(sim.contact_force[:, 1])
    assert n2[before].max() > 0.01 * n2.max()
    # the dynamic forces stay far below the dead load: no take-off (paper, section 8)
    assert np.abs(sim.contact_force).max() < sim.static_load.min()


def test_fig7_fixed_points_on_both_wheels(slab):
    train = Train((one("bogie_5dof", "bogie_5dof_paper"),))
    sim = simulate(slab, train, V, CosineDip(-1.0, 2.0, 1e-3), tol=1e-4, points=[0.0])
    # a point that wheel 2 passes exactly at a grid time
    m = int(np.argmin(np.abs(sim.time - 2.5 / V)))
    xp = V * sim.time[m] - 2.5
    sim2 = simulate(slab, train, V, CosineDip(-1.0, 2.0, 1e-3), tol=1e-4, points=[xp])
    bound = 0.1 * 1e-4 * np.abs(sim.rail_displacement).max()   # the field sums' truncation
    assert abs(sim2.point_displacement[m, 0] - sim2.rail_displacement[m, 1]) <= bound
    i0 = int(np.argmin(np.abs(sim.time)))
    assert abs(sim.point_displacement[i0, 0] - sim.rail_displacement[i0, 0]) <= bound


def test_rigid_track_limit(slab):
    """A very stiff track: the wheel follows the irregularity, N -> -K* b dw."""
    stiff = Track.from_catalog("rail_euler", {"EI_rail": 6.4e12, "rhoA_rail": 60.0,
                                              "k_support": 3.3e13, "c_support": 5e6})
    train = Train((one("bogie_5dof", "bogie_5dof_paper"),))
    Om = 2 * np.pi * np.linspace(0.5, 300, 200)
    dw = CosineDip(-1, 2, 1e-3).spectrum(Om / V) / V
    resp = contact_response(stiff, train, V, Om, dw)
    rigid = -(train.wheel_impedance(Om) @ resp.excitation[..., None])[..., 0]
    assert np.abs(resp.force - rigid).max() < 1e-4 * np.abs(rigid).max()
    assert np.abs(resp.wheel - resp.excitation).max() < 1e-4 * np.abs(resp.excitation).max()


def test_convergence_with_the_grid(slab):
    train = Train((one("quarter_car_3dof", "quarter_car_3dof_paper"),))
    dip = CosineDip(-10.0, 20.0, 1e-3)
    a = simulate(slab, train, V, dip, tol=1e-5, window="plain")
    b = simulate(slab, train, V, dip, tol=1e-5, f_max=2 * a.grid.n / a.grid.duration / 2,
                 duration=1.5 * a.grid.duration, t_start=a.grid.t0, window="plain")
    # b samples twice as fast over a longer window; compare on a's times.  The curvature of
    # the dip jumps at its ends, so the wheel's acceleration and the contact force jump
    # there: the truncated Fourier series rings (Gibbs) within a few samples of those
    # instants and converges everywhere else.
    fb = np.interp(a.time, b.time, b.contact_force[:, 0])
    diff = np.abs(fb - a.contact_force[:, 0])
    ends = np.array([-10.0, 10.0]) / V
    away = np.min(np.abs(a.time[:, None] - ends[None, :]), axis=1) > 50 * a.grid.dt
    assert diff[away].max() < 1e-3 * np.abs(a.contact_force).max()
    assert np.sqrt(np.mean(diff**2)) < 1e-4 * np.abs(a.contact_force).max()


def test_dead_load_at_rest_is_hetenyis_beam_on_elastic_foundation():
    """At v = 0 the moving dead load is static: on the Euler-Bernoulli rail on a Winkler
    support it is Hetényi's closed form summed over the wheels,
    w(x) = sum_i G_i beta / (2 k) exp(-beta |x_i|) (cos beta |x_i| + sin beta |x_i|),
    beta = (k / 4 EI)^(1/4), written out here."""
    track = Track.from_catalog("rail_euler", "rail_euler_paper")
    train = Train((one("bogie_5dof", "bogie_5dof_paper"),))
    x = np.linspace(-20, 20, 81)
    w = dead_load(track, train, 0.0, x, 0.0)
    EI, k = track.params["EI_rail"], track.params["k_support"]
    beta = (k / (4 * EI)) ** 0.25
    G = 9.81 * (880 + 1490 / 2 + 10150 / 2)          # Table 3: per wheel of the bogie
    by_hand = sum(G * beta / (2 * k) * np.exp(-beta * np.abs(x + l))
                  * (np.cos(beta * np.abs(x + l)) + np.sin(beta * np.abs(x + l)))
                  for l in (0.0, 2.5))
    np.testing.assert_allclose(w, by_hand, rtol=0, atol=1e-10 * by_hand.max())


def test_bad_inputs(slab):
    train = Train((one("quarter_car_3dof", "quarter_car_3dof_paper"),))
    with pytest.raises(InteractionError, match="v = 0.0 m/s"):
        contact_response(slab, train, 0.0, np.ones(3), np.ones(3))
    dip = CosineDip(-10.0, 20.0, 1e-3)
    with pytest.raises(WindowError, match=r"time window of 1 s is too short.* needs"):
        choose_grid(train, V, dip, duration=1.0, window="plain")
    for window in ("plain", "exponential"):
        with pytest.raises(WindowError, match=r"f_max = 10 Hz is too coarse"):
            choose_grid(train, V, dip, f_max=10.0, window=window)
        with pytest.raises(WindowError, match=r"t_start = 0 s is after the leading wheel"):
            choose_grid(train, V, dip, t_start=0.0, window=window)
    with pytest.raises(WindowError, match="window = 'fast'; allowed"):
        choose_grid(train, V, dip, window="fast")
    undamped = Train((Vehicle.from_catalog("quarter_car_3dof", "quarter_car_3dof_paper",
                                           overrides={"c1": 0.0, "c2": 0.0}),))
    with pytest.raises(WindowError, match="undamped"):
        choose_grid(undamped, V, dip, window="plain")


def test_critical_speed_warning(slab):
    from fourtrack.runtime.track.track import CriticalSpeedWarning

    train = Train((one("quarter_car_3dof", "quarter_car_3dof_paper"),))
    vc = slab.critical_speeds()[0]
    with pytest.warns(CriticalSpeedWarning, match=rf"lowest critical speed {vc:.6g} m/s"):
        dead_load(slab, train, 1.01 * vc, np.zeros(1), 0.0)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        dead_load(slab, train, 0.9 * vc, np.zeros(1), 0.0)


def test_critical_speed_warning_scans_only_up_to_the_speed():
    """A passage's check scans the speeds up to its own (0.5 m/s grid), not to 2000 m/s: the
    critical speeds it names are the whole scan's below that speed (to the digits printed)."""
    from fourtrack.runtime.track.track import CriticalSpeedWarning, Track

    full = Track.from_catalog("slab_track_hbl", "slab_track_hbl_german").critical_speeds()
    fresh = Track.from_catalog("slab_track_hbl", "slab_track_hbl_german")
    v = 0.5 * (full[2] + full[3])
    with pytest.warns(CriticalSpeedWarning) as caught:
        fresh.check_speed(v)
    assert "_critical_speeds" not in fresh.__dict__          # the whole scan was not made
    named = re.search(r"those up to v: \[([^\]]*)\]", str(caught[0].message)).group(1)
    np.testing.assert_allclose([float(x) for x in named.split(",")], full[:3], rtol=0, atol=6e-4)
    assert f"lowest critical speed {full[0]:.6g} m/s" in str(caught[0].message)


def test_contact_spring_user_vehicle(slab, tmp_path):
    """A user-declared quarter car with a linear contact spring, generated into its own
    folder: as k_H grows its contact forces tend to those of the catalog quarter car, and
    with a soft k_H the contact force at high frequency drops (the spring isolates)."""
    from fourtrack.declared import module_path
    from fourtrack.derive.generate import CATALOG

    text = (CATALOG / "vehicles" / "quarter_car_3dof.toml").read_text()
    text = text.replace('name = "quarter_car_3dof"', 'name = "quarter_car_hertz"')
    text = text.replace('mass = "m_w"', 'mass = "m_w"\ncontact_spring = true')
    decl = tmp_path / "quarter_car_hertz.toml"
    decl.write_text(text)
    path = module_path(decl)  # derived into the cache; a second call derives nothing
    assert module_path(decl) == path and path.stat().st_size > 0
    base = dict(Vehicle.from_catalog("quarter_car_3dof", "quarter_car_3dof_paper").params)
    Om = 2 * np.pi * np.linspace(1.0, 1500.0, 300)
    dw = CosineDip(-1, 2, 1e-3).spectrum(Om / V) / V
    ref = contact_response(slab, Train((one("quarter_car_3dof", "quarter_car_3dof_paper"),)),
                           V, Om, dw).force
    forces = {}
    for kH in (1e13, 1e8):
        veh = Vehicle.from_catalog(path, {**base, "k_H_wheel": kH})
        assert veh.module.DOFS[-1] == "wheel.contact"
        forces[kH] = contact_response(slab, Train((veh,)), V, Om, dw).force
    assert np.abs(forces[1e13] - ref).max() < 1e-3 * np.abs(ref).max()
    high = Om > 2 * np.pi * 800
    assert np.abs(forces[1e8][high]).max() < np.abs(ref[high]).max()


@pytest.mark.parametrize("vehicle, dip, widen", [
    ("bogie_5dof", CosineDip(-1.0, 2.0, 1e-3), 1),
    ("quarter_car_3dof", CosineDip(-10.0, 20.0, 1e-3), 4),
])
def test_exponential_window_equals_plain_window(slab, vehicle, dip, widen):
    """Two windows, one answer: the exponential window (short, shifted frequencies) against
    the plain one (real frequencies, long enough for the vehicle to come to rest), on the
    same time samples.

    Both cut the spectrum at the same frequency, but the exponential window cuts that of
    ``x(t) exp(-eps t)`` and multiplies back: the Gibbs ringing of the forces near the
    dip's curvature jumps (what makes forces converge like ``sqrt(tol)``) comes out up to
    ``e^2`` larger, and at the default band its phase at the samples decides whether the
    difference is 0.7 or 1.6 ``tol`` for the quarter car's 20 m dip (the bogie's short dip
    has a wide band already: 5e-7).  So that band is four times the default: what is
    compared is the windows' wrap-around, not the band's truncation (tested in
    ``tests/test_trains.py``)."""
    from fourtrack.runtime.passage.simulation import next_fast_len

    tol = 1e-5
    train = Train((one(vehicle, f"{vehicle}_paper"),))
    default = choose_grid(train, V, dip, tol)
    band = widen * default.n / (2 * default.duration)
    e = simulate(slab, train, V, dip, points=[0.0], tol=tol, f_max=band)
    assert e.grid.decay > 0 and e.grid.n_time < e.grid.n
    need = choose_grid(train, V, dip, tol, window="plain")
    m = next_fast_len(int(np.ceil(need.duration / e.grid.dt)))
    T = m * e.grid.dt
    p = simulate(slab, train, V, dip, points=[0.0], tol=tol, window="plain",
                 t_start=e.grid.t0, duration=T, f_max=(m - 2) / (2 * T))
    n = e.time.size
    np.testing.assert_allclose(p.time[:n], e.time, rtol=0, atol=1e-12)
    for name in ("contact_force", "wheel_displacement", "rail_displacement"):
        ref = getattr(p, name)
        assert np.abs(getattr(e, name) - ref[:n]).max() <= tol * np.abs(ref).max(), name
    ref = p.point_displacement[:n, 0]
    ok = np.isfinite(ref)
    assert ok.sum() > 100
    assert np.abs(e.point_displacement[ok, 0] - ref[ok]).max() <= tol * np.abs(ref[ok]).max()


def test_exponential_window_needs_no_suspension_damping(slab):
    """Smoke test on the slab track (the values are checked against a time integration of
    the undamped quarter car in ``tests/test_time_domain.py``)."""
    # an undamped suspension never comes to rest; the exponential window does not need it to
    undamped = Train((Vehicle.from_catalog("quarter_car_3dof", "quarter_car_3dof_paper",
                                           overrides={"c1": 0.0, "c2": 0.0}),))
    dip = CosineDip(-10.0, 20.0, 1e-3)
    s = simulate(slab, undamped, V, dip, tol=1e-5)
    assert s.contact_residual < 1e-5 * 1e-3
    damped = simulate(slab, Train((one("quarter_car_3dof", "quarter_car_3dof_paper"),)), V,
                      dip, tol=1e-5)
    # the wheel rides the same 1 mm dip either way; the force differs by the damping only
    assert abs(np.abs(s.wheel_displacement).max() - 1e-3) < 5e-5
    assert np.abs(s.contact_force).max() != pytest.approx(np.abs(damped.contact_force).max())


@pytest.mark.parametrize("models", [
    ("car_10dof", "car_10dof"),                      # equal blocks: one batched product
    ("bogie_5dof", "car_10dof", "quarter_car_3dof"),  # unequal blocks: one product each
])
def test_block_products_equal_the_dense_impedance(models):
    from fourtrack.runtime.passage.interaction import times_blocks, vehicle_forces

    presets = {"car_10dof": "car_10dof_paper_table3"}
    vehicles, position = [], 0.0
    for name in models:
        veh = Vehicle.from_catalog(name, presets.get(name, f"{name}_paper"), position)
        vehicles.append(veh)
        position = veh.wheel_positions()[-1] + 3.0
    train = Train(tuple(vehicles))
    rng = np.random.default_rng(3)
    Om = 2 * np.pi * np.linspace(0.0, 500.0, 7)
    m = train.n_wheels
    A = rng.normal(size=(7, m, m)) + 1j * rng.normal(size=(7, m, m))
    w = rng.normal(size=(7, m)) + 1j * rng.normal(size=(7, m))
    K = train.wheel_impedance(Om)
    blocks = train.wheel_impedance_blocks(Om)
    np.testing.assert_allclose(times_blocks(A, blocks), A @ K, rtol=1e-13, atol=0)
    np.testing.assert_allclose(vehicle_forces(blocks, w), -(K @ w[..., None])[..., 0],
                               rtol=1e-13, atol=0)
