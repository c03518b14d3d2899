"""Generated vehicle modules against sympy, a numeric Schur complement and the presets."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from fourtrack.derive.declarations import DeclarationError, load_toml
from fourtrack.derive.generate import CATALOG
from fourtrack.derive.symbols import Omega
from fourtrack.derive.vehicle import derive_vehicle
from fourtrack.derive.vehicle_declarations import vehicle_from_dict
from fourtrack.runtime.catalog.models import load_vehicle
from fourtrack.runtime.catalog.parameters import ParameterError, load_parameter_set

PRESETS = {"quarter_car_3dof": "quarter_car_3dof_paper", "bogie_5dof": "bogie_5dof_paper",
           "car_10dof": "car_10dof_paper_table3"}


@pytest.fixture(scope="module", params=sorted(PRESETS))
def vehicle(request):
    name = request.param
    decl = vehicle_from_dict(load_toml(CATALOG / "vehicles" / f"{name}.toml"), name)
    return derive_vehicle(decl), load_vehicle(name), load_parameter_set(PRESETS[name])


def test_generated_matrices_equal_sympy(vehicle, rng):
    model, mod, pset = vehicle
    params = dict(pset.values)
    subs = {model.symbols[n]: v for n, v in params.items()}
    Om = rng.uniform(0, 2 * np.pi * 500, 7)
    for sym_mat, fn in ((model.M, mod.mass_matrix), (model.C, mod.damping_matrix),
                        (model.K, mod.stiffness_matrix)):
        np.testing.assert_allclose(fn(params), np.array(sym_mat.subs(subs), dtype=float),
                                   rtol=1e-12)
    Z = sp.lambdify(Omega, model.impedance.subs(subs), "numpy")
    got = mod.impedance(Om, params)
    assert got.shape == (7, len(mod.DOFS), len(mod.DOFS))
    for i, w in enumerate(Om):
        np.testing.assert_allclose(got[i], np.array(Z(w), dtype=complex), rtol=1e-12)


def test_wheel_impedance_is_the_schur_complement(vehicle, rng):
    _, mod, pset = vehicle
    params = dict(pset.values)
    Om = np.concatenate([[0.3], rng.uniform(0, 2 * np.pi * 2000, 50)])
    Z = mod.impedance(Om, params)
    r = len(mod.DOFS) - mod.N_CONTACT
    schur = Z[:, r:, r:] - Z[:, r:, :r] @ np.linalg.solve(Z[:, :r, :r], Z[:, :r, r:])
    np.testing.assert_allclose(mod.wheel_impedance(Om, params), schur, rtol=1e-9,
                               atol=1e-9 * np.abs(schur).max())


def test_mass_definite_stiffness_semidefinite(vehicle):
    _, mod, pset = vehicle
    params = dict(pset.values)
    assert np.linalg.eigvalsh(mod.mass_matrix(params)).min() > 0
    kev = np.linalg.eigvalsh(mod.stiffness_matrix(params))
    assert kev.min() > -1e-9 * kev.max()
    # zero modes = mechanisms with the wheels free (no spring deforms), counted by hand:
    # quarter car: heave; bogie: heave, bogie pitch (wheels follow);
    # car: heave, car pitch, and each bogie's pitch on its single central secondary spring
    n_rigid = {"quarter_car_3dof": 1, "bogie_5dof": 2, "car_10dof": 4}[mod.NAME]
    assert np.sum(np.abs(kev) < 1e-9 * kev.max()) == n_rigid


def test_static_loads_and_positions(vehicle):
    _, mod, pset = vehicle
    params = dict(pset.values)
    loads = mod.static_wheel_loads(params)
    total = np.trace(mod.mass_matrix(params)[np.ix_(*[[i for i, d in enumerate(mod.DOFS)
                                                       if d.endswith("heave")]] * 2)])
    assert loads.sum() == pytest.approx(9.81 * total, rel=1e-12)
    assert mod.static_wheel_loads(params, g=1.0).sum() == pytest.approx(total, rel=1e-12)
    pos = mod.wheel_positions(params)
    assert pos[0] == 0 and np.all(np.diff(pos) >= 0)
    if mod.NAME == "bogie_5dof":
        assert pos[1] == pytest.approx(2.50)   # the paper's text: 2.50 m between wheelsets
    if mod.NAME == "car_10dof":
        np.testing.assert_allclose(pos, [0, 2.5, 19.0, 21.5])


def test_reversed_wheel_geometry_is_refused():
    p = load_parameter_set("bogie_5dof_paper")
    with pytest.raises(ParameterError, match=r"wheel positions must start at l = 0 .* "
                       r"wheel_2 at -2.5 m"):
        p.with_overrides({"a": -1.25})


BASE = {
    "name": "v",
    "bodies": [{"name": "car", "dofs": ["heave", "pitch"],
                "points": [{"name": "f", "offset": "a"}, {"name": "r", "offset": "-a"}]}],
    "wheels": [{"name": "w1", "position": "0"}, {"name": "w2", "position": "2*a"}],
    "elements": [{"name": "s1", "between": ["car.f", "w1"], "stiffness": "k"},
                 {"name": "s2", "between": ["car.r", "w2"], "stiffness": "k"}],
}


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["wheels"].append({"name": "car", "position": "0"}),
     r"duplicate or reserved body/wheel names \['car'\]"),
    (lambda d: d["bodies"].append({"name": "loose"}),
     r"bodies \['loose'\] are not connected to any wheel"),
    (lambda d: d["bodies"][0].update(dofs=["heave"]),
     r"body 'car' has an off-centre attachment 'car.f' .* but no pitch DOF"),
    (lambda d: d["elements"].append({"name": "s3", "between": ["w1", "w1"], "stiffness": "k"}),
     r"element 's3': joins point 'w1' to itself"),
    (lambda d: d["elements"].append({"name": "s3", "between": ["car.f", "car.r"],
                                     "stiffness": "k"}),
     r"element 's3' joins body 'car' to itself"),
    (lambda d: d.update(wheels=[], elements=[]), r"no wheel"),
    (lambda d: d["elements"][0].update(between=["car.x", "w1"]),
     r"refers to unknown point 'car.x'"),
    (lambda d: d["elements"][0].pop("stiffness"), r"give a stiffness, a damping or both"),
    (lambda d: d["elements"][0].update(stiffness="a"),
     r"parameter 'a' is used both as stiffness and as length"),
    (lambda d: d["bodies"][0].update(dofs=["roll"]), r"dofs \['roll'\] not allowed"),
    (lambda d: d["wheels"][0].update(spin=True), r"wheels\[0\]: unknown keys \['spin'\]"),
    (lambda d: d["bodies"][0]["points"][0].update(offset="import os"),
     r"'import os' is not a valid expression"),
    (lambda d: d["elements"].pop(), r"DOFs \['car.heave', 'car.pitch'\] are not restrained"),
])
def test_bad_vehicle_graphs(mutate, message):
    import copy

    data = copy.deepcopy(BASE)
    mutate(data)
    with pytest.raises(DeclarationError, match=message):
        derive_vehicle(vehicle_from_dict(data, "v.toml"))
