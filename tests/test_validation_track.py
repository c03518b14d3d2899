"""Bad track declarations and parameter sets give errors that name the item."""

from __future__ import annotations

import pytest

from fourtrack.derive.declarations import (
    DeclarationError,
    Layer,
    Support,
    TrackDeclaration,
    load_track,
    track_from_dict,
)
from fourtrack.runtime.catalog.parameters import (
    ParameterError,
    load_parameter_set,
    parameter_set_from_dict,
)

GOOD = {"name": "t", "layers": [{"name": "rail", "kind": "timoshenko"}],
        "supports": [{"name": "pad"}]}


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.update(colour="red"), r"unknown keys \['colour'\]; allowed: description, layers"),
    (lambda d: d["layers"][0].update(kind="steel"),
     r"layer 'rail': unknown kind 'steel'; allowed: timoshenko, euler_bernoulli, mass"),
    (lambda d: d["layers"][0].update(stiff=1), r"layers\[0\]: unknown keys \['stiff'\]"),
    (lambda d: d.update(layers=[], supports=[]), r"the layer stack is empty"),
    (lambda d: d["supports"].append({"name": "x"}), r"1 layers need 1 supports .* got 2"),
    (lambda d: d["supports"][0].update(name="rail"), r"duplicate layer/support names \['rail'\]"),
    (lambda d: d["supports"][0].update(kind="spring"), r"unknown kind 'spring'; allowed: kelvin_voigt, impedance"),
    (lambda d: d["layers"][0].update(kind="mass"), r"top layer 'rail' .* must be a beam"),
    (lambda d: d["layers"][0].update(name="Rail"), r"name 'Rail' is not allowed"),
    (lambda d: d["layers"][0].update(kind="mass", shear=False), r"apply to kind 'timoshenko' only"),
])
def test_bad_declarations(mutate, message):
    import copy

    data = copy.deepcopy(GOOD)
    mutate(data)
    with pytest.raises(DeclarationError, match=message):
        track_from_dict(data, "my.toml")


def test_impedance_only_at_the_bottom():
    with pytest.raises(DeclarationError, match="only the last support"):
        TrackDeclaration("t", (Layer("a", "timoshenko"), Layer("b", "mass")),
                         (Support("s1", "impedance"), Support("s2")))


def test_file_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [")
    with pytest.raises(DeclarationError, match="bad.toml: not valid TOML"):
        load_track(bad)
    with pytest.raises(DeclarationError, match="nothere.toml: no such file"):
        load_track(tmp_path / "nothere.toml")


def paper_values():
    return dict(load_parameter_set("slab_track_paper").values)


def test_preset_loads_with_table_1_values():
    p = load_parameter_set("slab_track_paper")
    assert p.model == "slab_track"
    # Table 1 by hand: E1 I1, rho1 A1, rho2 A2
    assert p["EI_rail"] == pytest.approx(2.10e11 * 3.05e-5, rel=1e-12)
    assert p["rhoA_rail"] == pytest.approx(7800 * 7.69e-3, rel=1e-12)
    assert p["rhoI_slab"] == pytest.approx(2400 * 9.33e-3, rel=1e-12)
    assert p["k_pad"] == 3.3e7 and p["c_subgrade"] == 3.0e4


@pytest.mark.parametrize("change, message", [
    (dict(EI_rail=-1.0), r"EI_rail = -1.0 \(bending stiffness E I \(rail\), N m\^2\) must be > 0"),
    (dict(rhoA_slab=0.0), r"rhoA_slab = 0.0 .* must be > 0"),
    (dict(c_pad=-5.0), r"c_pad = -5.0 .* must be >= 0"),
    (dict(k_pad="stiff"), r"k_pad: value 'stiff' is not a real number"),
    (dict(k_pad=float("nan")), r"k_pad: value nan is not finite"),
    (dict(k_rail=1.0), r"unknown parameters \['k_rail'\] for model 'slab_track'"),
])
def test_bad_parameter_values(change, message):
    values = {**paper_values(), **change}
    with pytest.raises(ParameterError, match=message):
        parameter_set_from_dict({"model": "slab_track", "parameters": values}, "set.toml")


def test_missing_parameter_and_wrong_unit():
    values = paper_values()
    del values["GA_slab"]
    with pytest.raises(ParameterError, match=r"set.toml: missing parameters \['GA_slab'\]"):
        parameter_set_from_dict({"model": "slab_track", "parameters": values}, "set.toml")
    values = {**paper_values(), "k_pad": {"value": 3.3e7, "unit": "N/m"}}
    with pytest.raises(ParameterError, match="k_pad has unit 'N/m'; the model expects 'N/m\\^2'"):
        parameter_set_from_dict({"model": "slab_track", "parameters": values}, "set.toml")


def test_unknown_model_preset_and_override():
    with pytest.raises(ParameterError, match="model 'tram' is not in the catalog"):
        parameter_set_from_dict({"model": "tram", "parameters": {}}, "set.toml")
    with pytest.raises(ParameterError, match="unknown parameter set 'nope'; presets: "):
        load_parameter_set("nope")
    p = load_parameter_set("slab_track_paper")
    assert p.with_overrides({"c_pad": 5e4})["c_pad"] == 5e4
    with pytest.raises(ParameterError, match=r"unknown parameters \['c_rail'\]"):
        p.with_overrides({"c_rail": 1.0})
