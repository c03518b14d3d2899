"""Nonlinear Hertz contact with loss of contact: each number against an independent source.

- small amplitude: the frequency-domain linear model with the Hertz spring linearised at the
  static load (eq. 42, a second method in the package); the difference is the
  nonlinearity, quadratic in the amplitude;
- a rigid track: a wheel on a Hertz spring over a rigid rail, closed form (the energy of
  the contact's first swing) and an ODE integrated by scipy;
- a wheel on a finite-element Timoshenko rail in time with the same law (``fe_contact.py``,
  which does not use the package's contact code): peak force and time without contact;
- the step: the peak force's error falls like ``dt^2``;
- the energy of a passage: the work the irregularity does equals what the vehicle and the
  track took, the track's part by Parseval with the exact receptance;
- the scenario and the command line: the contract, and bad input refused.
"""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from fe_contact import MovingWheelOnRail

from fourtrack.cli.app import main
from fourtrack.runtime.contact.hertz import (
    hertz_coefficient,
    linearised_stiffness,
    solve_forces,
    static_compression,
)
from fourtrack.runtime.contact.impulse import contact_impulses
from fourtrack.runtime.contact.passage import hertz_passage
from fourtrack.runtime.excitation.irregularity import CosineDip
from fourtrack.runtime.excitation.wheel import WheelFlat
from fourtrack.runtime.passage.simulation import loss_intervals, simulate
from fourtrack.runtime.track.track import Track
from fourtrack.runtime.vehicle.train import Train, Vehicle

ROOT = Path(__file__).resolve().parents[1]
C_H = hertz_coefficient(0.46, 0.30)
SLAB = Track.from_catalog("slab_track", "slab_track_paper")
# the paper's rail on its pads, better damped so that the FE rail's start transient and its
# end reflections die out within a short rail
RAIL = Track.from_catalog("rail_timoshenko", "rail_timoshenko_paper",
                          overrides={"c_support": 5e4})
QUARTER = Vehicle.from_catalog("quarter_car_3dof", "quarter_car_3dof_paper")


def linearised_bogie() -> Train:
    """The paper's bogie with the Hertz springs linearised at its static wheel loads."""
    P0 = Train((Vehicle.from_catalog("bogie_5dof", "bogie_5dof_paper"),)).static_wheel_loads()
    k = linearised_stiffness(P0, C_H)
    return Train((Vehicle.from_catalog("bogie_5dof_hertz", "bogie_5dof_hertz_paper",
                                       overrides={"k_H_wheel_1": k[0], "k_H_wheel_2": k[1]}),))


def test_coefficient_against_the_linearised_stiffness_of_the_paper_bogie():
    # the preset's k_H = 1.249e9 N/m at 65.73 kN was computed by hertz_stiffness; C_H must
    # give it back through dP/d delta = (3/2) C^(2/3) P^(1/3), and P(delta_0) = P0
    P0 = 65730.0
    assert linearised_stiffness(P0, C_H) == pytest.approx(1.249e9, rel=1e-3)
    d0 = static_compression(P0, C_H)
    assert C_H * d0**1.5 == pytest.approx(P0, rel=1e-12)


def test_newton_step_against_closed_forms():
    # one wheel, S = s: N + P0 = C [d0 + c - s N]^1.5; with c large negative the wheel
    # lifts off (N = -P0); with s = 0 the force is C (d0 + c)^1.5 - P0 in closed form
    P0, C = np.array([6e4]), np.array([C_H])
    d0 = static_compression(P0, C)
    N = solve_forces(np.array([-1e-3]), np.array([[1e-10]]), P0, C, d0, np.zeros(1))
    assert N[0] == -P0[0]
    N = solve_forces(np.array([2e-5]), np.zeros((1, 1)), P0, C, d0, np.zeros(1))
    assert N[0] == pytest.approx(C[0] * (d0[0] + 2e-5) ** 1.5 - P0[0], rel=1e-12)


def test_loss_intervals_against_a_hand_made_history():
    t = np.arange(6.0)
    d = np.array([[1.0, -1.0, -1.0, 1.0, 1.0, -1.0]]).T      # crossings at 0.5, 2.5, 4.5
    assert loss_intervals(t, d) == [[(0.5, 2.5), (4.5, 5.0)]]


def test_impulse_responses_sum_to_the_static_receptance():
    # sum_k h[k] is the response to a constant unit force: the receptance at Omega = 0
    positions = np.array([0.0, 2.5])
    imp = contact_impulses(SLAB, 30.0, positions, 5e-5, tol=1e-6, layers=2)
    A0 = SLAB.poles(np.zeros(1), 30.0)
    for layer in range(2):
        got = imp.h[layer].sum(axis=0)[imp.pairs]
        want = A0.matrix(positions, layer)[0].real
        np.testing.assert_allclose(got, want, rtol=2e-6, atol=2e-6 * np.abs(want).max())


def test_small_dip_equals_the_linearised_linear_model_and_the_difference_is_quadratic():
    train = linearised_bogie()
    dip = CosineDip(start=1.0, length=0.5, depth=1e-5)
    lin = simulate(RAIL, train, 30.0, dip, tol=1e-5, f_max=40000.0, points=[1.0])
    n = np.arange(0, int(0.15 / lin.grid.dt))       # the window's samples to 0.15 s
    diffs = []
    for depth in (1e-5, 5e-6):
        res = hertz_passage(RAIL, train, 30.0, C_H, t_end=lin.time[n[-1]],
                            irregularity=CosineDip(start=1.0, length=0.5, depth=depth),
                            t_start=lin.time[0], time_step=lin.grid.dt / 2, tol=1e-6,
                            points=[1.0])
        np.testing.assert_allclose(res.time[::2], lin.time[n], rtol=0, atol=1e-12)
        F_lin = lin.contact_force[n] * depth / 1e-5
        diffs.append(np.abs(res.contact_force[::2] - F_lin).max() / np.abs(F_lin).max())
        assert res.contact_loss()[1].max() == 0
        # the track's other outputs follow the forces
        W_lin = lin.layer_displacement[n] * depth / 1e-5
        assert np.abs(res.layer_displacement[::2] - W_lin).max() < 1e-4 * np.abs(W_lin).max()
        # and the rail at a fixed point under the dip (the linear model's field sums on the
        # forces' spectrum, against the linear model's own)
        P_lin = lin.point_displacement[n] * depth / 1e-5
        known = ~np.isnan(P_lin[:, 0])
        assert known.sum() > 1000
        assert (np.abs(res.point_displacement[::2][known] - P_lin[known]).max()
                < 1e-4 * np.abs(P_lin[known]).max())
    assert diffs[0] < 1e-4
    # relative to the force variation (itself linear in the depth) the difference halves
    # with the depth: in newtons it falls like the depth squared
    assert 1.6 < diffs[0] / diffs[1] < 2.6


def rigid_track_speed(P0: float, m_u: float, R: float) -> float:
    """First loss of contact of a rounded flat on a rigid rail with an elastic Hertz contact.

    Rolling over the flat ``d (1 - cos(2 pi s / l)) / 2``, ``d = l^2 / (16 R)``, the rail
    surface falls away at ``v^2 pi^2 / (8 R)`` where the flat begins: a step in the
    acceleration the wheel must follow (the quasi-static bound ``v_qs = sqrt(8 R P0 / m_u) /
    pi`` is where it equals the ``P0 / m_u`` that gravity and the suspension give).  The
    wheel on the Hertz spring answers the step by a swing: with the energy
    ``(2/5) C delta^(5/2)`` it reaches ``delta = 0`` when ``m_u a >= (3/5) P0`` (the first swing
    is short against the flat), so ``v = sqrt(3/5) v_qs`` whatever the flat's size and
    ``C_H``."""
    return np.sqrt(3 / 5) * np.sqrt(8 * R * P0 / m_u) / np.pi


def test_rigid_track_first_loss_of_contact():
    from scipy.integrate import solve_ivp

    # rigid against the contact in bending and in shear (the shear's local compliance
    # 1 / (2 sqrt(k GA)) would otherwise be a tenth of the stiff contact's)
    rigid = Track.from_catalog("rail_timoshenko", "rail_timoshenko_paper", overrides={
        "k_support": 1e15, "c_support": 2e8, "EI_rail": 6.4e10, "GA_rail": 2.62e12})
    # the wheel alone on its static load (a suspension this soft does not act in 10 ms)
    train = Train((Vehicle.from_catalog("quarter_car_3dof", "quarter_car_3dof_paper",
                                        overrides={"c1": 0.0, "k1": 1.0}),))
    P0, m_u, R = train.static_wheel_loads()[0], 880.0, 0.46
    C = 1e3 * C_H           # a stiff contact: its swing (0.5 ms) short against the flat
    v_c = rigid_track_speed(P0, m_u, R)
    flat = WheelFlat(length=0.05, radius=R, start=0.1)
    for f, loses in ((0.95, False), (1.04, True)):
        v = f * v_c
        res = hertz_passage(rigid, train, v, C, t_end=0.15 / v + 5e-3,
                            wheel_irregularities={0: flat}, time_step=1e-5, tol=1e-4)
        assert (res.contact_loss()[1][0] > 0) == loses, f
    # the first swing's smallest force below the threshold against the wheel's ODE on a
    # rigid rail (later swings differ: the ODE has no damping at all)
    v = 0.95 * v_c
    T, d = flat.length / v, flat.amplitude
    d0 = (P0 / C) ** (2 / 3)

    def rhs(t, y):
        a = d * (2 * np.pi / T) ** 2 / 2 * np.cos(2 * np.pi * t / T)
        return [y[1], (P0 - C * max(y[0], 0.0) ** 1.5) / m_u - a]

    ode = solve_ivp(rhs, [0, 1e-3], [d0, 0.0], max_step=T / 5000, rtol=1e-10, atol=1e-15)
    want = (C * np.maximum(ode.y[0], 0) ** 1.5).min()
    res = hertz_passage(rigid, train, v, C, t_end=0.1 / v + 1e-3,
                        wheel_irregularities={0: flat}, time_step=1e-5, tol=1e-4)
    first = res.time >= 0.1 / v                 # the flat's entry: tread position 0.1 m
    assert res.total_contact_force[first].min() == pytest.approx(want, abs=1e-3 * P0)
    # the paper's compliant rail raises the speed of the first loss
    soft = hertz_passage(Track.from_catalog("rail_timoshenko", "rail_timoshenko_paper"),
                         Train((QUARTER,)), 1.3 * v_c, C_H, t_end=0.15 / (1.3 * v_c) + 5e-3,
                         wheel_irregularities={0: flat}, time_step=2e-5, tol=1e-4)
    assert soft.contact_loss()[1][0] == 0


@pytest.fixture(scope="module")
def fe_rail():
    return MovingWheelOnRail(dict(RAIL.params), length=30.0, h=0.025)


@pytest.mark.parametrize("v, shape", [(10.0, "rounded"), (20.0, "rounded"), (30.0, "rounded"),
                                      (40.0, "rounded"), (30.0, "new")])
def test_flat_against_a_finite_element_rail(fe_rail, v, shape):
    """50 mm flat on the quarter car: peak force and time without contact."""
    mod, p = QUARTER.module, QUARTER.params
    vehicle = (mod.mass_matrix(p), mod.damping_matrix(p), mod.stiffness_matrix(p), 2)
    P0 = Train((QUARTER,)).static_wheel_loads()[0]
    flat = WheelFlat(length=0.05, radius=0.46, start=0.2, shape=shape)
    t_end, dt = 0.25 / v + 0.01, 1e-5
    t_fe, P_fe = fe_rail.passage(vehicle, P0, C_H, v, flat.profile, t_end, dt)
    res = hertz_passage(RAIL, Train((QUARTER,)), v, C_H, t_end=t_end,
                        wheel_irregularities={0: flat}, time_step=dt, tol=1e-5)
    P = res.total_contact_force[:, 0]
    # the new flat's slope jumps at its edges: its landing is harsher and the FE rail's peak
    # converges slowly with its mesh (307.4, 310.3, 312.8 kN at h = 25, 12.5, 6.25 mm,
    # seen once; the package: 313.3 kN, the same to 1e-4 at dt / 4)
    assert P.max() == pytest.approx(P_fe.max(), rel=1.5e-2 if shape == "rounded" else 2.5e-2)
    loss_fe = loss_intervals(t_fe, P_fe[:, None] - 1e-9 * P0)[0]
    lost = sum(b - a for a, b in loss_fe)
    assert res.contact_loss()[1][0] == pytest.approx(lost, rel=0.05, abs=2 * dt)
    assert (lost > 0) == (v >= 30.0)          # the FE's own verdict, seen once


def test_peak_force_converges_at_second_order_in_the_step():
    flat = WheelFlat(length=0.05, radius=0.46, start=0.2)
    peaks = []
    for dt in (4e-5, 2e-5, 1e-5, 5e-6):
        res = hertz_passage(RAIL, Train((QUARTER,)), 20.0, C_H, t_end=0.02,
                            wheel_irregularities={0: flat}, time_step=dt, tol=1e-5)
        peaks.append(res.total_contact_force.max())
    e = np.abs(np.diff(peaks))
    rates = e[:-1] / e[1:]
    assert np.all((3.0 < rates) & (rates < 5.5)), rates


def test_energy_of_a_passage():
    """``-int N d(dw)/dt dt`` (the work of the irregularity on the contact) equals the
    vehicle's dissipation and energy change plus the work on the track, the last one by
    Parseval with the exact receptance (not the impulse responses the stepping used)."""
    train = Train((QUARTER,))
    dip = CosineDip(start=0.5, length=0.1, depth=1.5e-3)      # deep and short: contact lost
    dt = 2e-5
    res = hertz_passage(RAIL, train, 30.0, C_H, t_end=0.1, irregularity=dip, time_step=dt,
                        tol=1e-6)
    assert res.contact_loss()[1][0] > 0
    N, r = res.contact_force[:, 0], res.irregularity[:, 0]
    # trapezoidal sums: the forces are linear between the steps
    Nm = (N[1:] + N[:-1]) / 2
    work_in = -np.sum(Nm * np.diff(r))
    hertz = 0.4 * C_H * np.maximum(res.compression[:, 0], 0) ** 2.5
    d_hertz = hertz[-1] - hertz[0] - res.static_load[0] * (res.compression[-1, 0]
                                                            - res.compression[0, 0])
    # the vehicle from its DOF histories and matrices
    mod, p = QUARTER.module, QUARTER.params
    M, C, K = mod.mass_matrix(p), mod.damping_matrix(p), mod.stiffness_matrix(p)
    x = res.vehicle_dofs[0]
    vel = np.zeros_like(x)
    for n in range(1, x.shape[0]):               # Newmark's velocities
        vel[n] = 2 * (x[n] - x[n - 1]) / dt - vel[n - 1]
    vm = (vel[1:] + vel[:-1]) / 2
    dissipated = dt * np.einsum("ni,ij,nj->", vm, C, vm)
    energy = 0.5 * (vel[-1] @ M @ vel[-1] + x[-1] @ K @ x[-1])
    # the track: (1 / pi) int_0^inf Re(i Omega A) |N(Omega)|^2 dOmega, N linear between steps
    n_fft = 2 ** 18
    Omega = 2 * np.pi * np.fft.rfftfreq(n_fft, dt)
    Nw = np.fft.rfft(N, n_fft) * dt * np.sinc(Omega * dt / (2 * np.pi)) ** 2
    A = RAIL.receptance(Omega, 30.0)
    track = np.sum(np.real(1j * Omega * A) * np.abs(Nw) ** 2) * (Omega[1] - Omega[0]) / np.pi
    # (the forces are zero outside the output: the integral is the work on [t0, t_end])
    balance = dissipated + energy + track + d_hertz
    assert balance == pytest.approx(work_in, rel=2e-3)


def hertz_scenario(folder: Path, extra: str = "", contact: str = 'model = "hertz"') -> Path:
    text = (ROOT / "examples" / "wheel_flat_hertz.toml").read_text()
    text = text.replace('[contact]\nmodel = "hertz"', f"[contact]\n{contact}")
    path = folder / "s.toml"
    path.write_text(text + extra)
    return path


def test_run_json_contract(tmp_path, capsys):
    code = main(["run", str(hertz_scenario(tmp_path)), "--format", "json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "lose contact" not in err                  # the linear model's warning is gone
    d = json.loads(out)
    jsonschema.validate(d, json.loads((ROOT / "fourtrack" / "schemas" / "run.schema.json")
                                      .read_text()))
    assert d["contact_model"].startswith("hertz")
    t = np.array(d["time_s"])
    assert t[0] == 0.0
    # two turns of the 0.46 m wheel at 30 m/s at least
    assert t[-1] >= 2 * 2 * np.pi * 0.46 / 30.0
    for w in d["wheels"]:
        total = w["static_load_N"] + np.array(w["contact_force_N"])
        assert w["min_total_contact_force_N"] == pytest.approx(total.min())
        assert w["max_total_contact_force_N"] == pytest.approx(total.max())
        assert total.min() >= 0
        assert w["contact_loss_s"] == pytest.approx(sum(b - a for a, b in w["contact_losses"]))
    assert len(d["points"]) == 1


def test_run_table_is_the_json_of_the_dataset(tmp_path, capsys):
    """`fourtrack run` without outputs prints its table from the passage's arrays, without
    the Dataset: every number equals the Dataset's (`--format json`) to the digits printed."""
    path = hertz_scenario(tmp_path)
    assert main(["run", str(path), "--format", "json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert main(["run", str(path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    split = lines.index(next(x for x in lines if x.startswith("Hertz contact")))
    table = [x.split() for x in lines[1:split]]
    extremes = [x.replace("kN", "").replace("ms", "").split() for x in lines[split + 1:]]
    assert len(table) == len(extremes) == len(d["wheels"]) >= 2
    for w, row, ext in zip(d["wheels"], table, extremes, strict=True):
        force = np.array(w["contact_force_N"])
        assert float(row[2]) == pytest.approx(w["position_m"], abs=6e-4)
        assert float(row[3]) == pytest.approx(w["static_load_N"] / 1e3, abs=6e-3)
        assert float(row[4]) == pytest.approx(np.abs(force).max() / 1e3, abs=6e-4)
        assert float(ext[2]) == pytest.approx(w["min_total_contact_force_N"] / 1e3, abs=6e-4)
        assert float(ext[3]) == pytest.approx(w["max_total_contact_force_N"] / 1e3, abs=6e-4)
        assert float(ext[4]) == pytest.approx(1e3 * w["contact_loss_s"], abs=6e-4)


@pytest.mark.parametrize("contact, extra, fragments", [
    ('model = "soft"', "", ["model = 'soft'", "'linear'", "'hertz'"]),
    ('model = "linear"\ncoefficient = 1e11', "", ["coefficient", 'model = "hertz" only']),
    ('model = "hertz"\ncoefficient = 1e11\nwheel_radius = 0.46', "", ["not both"]),
    ('model = "hertz"\ncoefficient = -1.0', "", ["coefficient", "-1"]),
    ('model = "hertz"\ntime_step = 0.01', "", ["time_step = 0.01", "[1e-7, 1e-3] s"]),
    ('model = "hertz"', '\n[spectrum]\nname = "german_high"\n', ["[spectrum]"]),
])
def test_bad_contact_tables_are_refused(tmp_path, capsys, contact, extra, fragments):
    code = main(["run", str(hertz_scenario(tmp_path, extra, contact)), "--format", "json"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    for f in fragments:
        assert f in err, (f, err)


def test_a_polygon_from_rest_settles_on_the_linear_periodic_steady_state():
    """A 1 um, 20th-order polygon (never zero) starts from rest on the tread point in
    contact; once the start transient has gone, the response is the linear model's periodic
    steady state (harmonic by harmonic, eq. 42) with the linearised Hertz spring."""
    from fourtrack.runtime.excitation.wheel import PolygonalWheel
    from fourtrack.runtime.passage.periodic import periodic_response

    train = linearised_bogie()
    poly = PolygonalWheel(order=20, amplitude=1e-6, radius=0.46)
    turn = poly.circumference / 30.0
    res = hertz_passage(RAIL, train, 30.0, C_H, t_end=7 * turn,
                        wheel_irregularities={0: poly}, time_step=2e-5, tol=1e-5)
    steady = periodic_response(RAIL, train, 30.0, {0: poly}, res.time).contact_force
    errors = []
    for k in (1, 6):
        turn_k = (res.time >= k * turn) & (res.time < (k + 1) * turn)
        errors.append(np.abs(res.contact_force[turn_k] - steady[turn_k]).max()
                      / np.abs(steady[turn_k]).max())
    assert errors[0] > 3e-3             # the start transient, still there in the 2nd turn
    assert errors[1] < 1e-3


def test_new_flat_chord_profile_and_harmonics():
    """The chord of a new flat: depth R (1 - cos(l / 2R)) (about l^2 / 8R), its mean against
    the trapezoidal rule on the profile, and its harmonics rebuild the profile to ``tol``."""
    flat = WheelFlat(length=0.04, radius=0.46, start=1.0, shape="new")
    assert flat.amplitude == pytest.approx(0.04**2 / (8 * 0.46), rel=(0.04 / 0.46) ** 2)
    assert flat.profile(np.array([1.02]))[0] == pytest.approx(flat.amplitude, rel=1e-12)
    s = np.linspace(0.0, flat.circumference, 400001)
    assert flat.mean == pytest.approx(np.trapezoid(flat.profile(s), s) / flat.circumference,
                                      rel=1e-7)
    m, c = flat.harmonics(1e-3)
    x = np.linspace(0.98, 1.06, 401)
    rebuilt = flat.mean + np.real(np.exp(2j * np.pi * np.outer(x, m) / flat.circumference) @ c)
    assert np.abs(rebuilt - flat.profile(x)).max() < 1e-3 * flat.amplitude
    with pytest.raises(ValueError, match="sagitta"):
        WheelFlat(length=0.04, radius=0.46, depth=1e-4, shape="new")


def test_default_time_step_resolves_the_shortest_feature():
    from fourtrack.runtime.contact.passage import DEFAULT_TIME_STEP, default_time_step
    from fourtrack.runtime.excitation.irregularity import SampledProfile

    assert default_time_step(30.0, CosineDip(0.0, 2.0, 1e-3)) == DEFAULT_TIME_STEP
    flat = WheelFlat(length=0.04, radius=0.46)
    assert default_time_step(60.0, None, {0: flat}) == pytest.approx(0.04 / 60.0 / 40)
    sampled = SampledProfile(x0=0.0, dx=0.005, values=np.zeros(10))
    assert default_time_step(30.0, sampled) == pytest.approx(4 * 0.005 / 30.0 / 40)
