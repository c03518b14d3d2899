"""The paper's Tables 1-3 typed in from the paper, against the presets built from them."""

from __future__ import annotations

import pytest

from fourtrack.runtime.catalog.parameters import load_parameter_set

# Table 1: slab track (half), upper beam 1 = rail, lower beam 2 = slab
E1, GA_Q1, rho1, A1, I1 = 2.10e11, 2.62e8, 7800.0, 7.69e-3, 3.05e-5
E2, GA_Q2, rho2, A2, I2 = 3.00e10, 7.29e9, 2400.0, 0.70, 9.33e-3
k_p, c_p, k_s, c_s = 3.3e7, 5.0e3, 6.6e7, 3.0e4
# Table 2: three-DOF vehicle (1/8 wagon)
T2 = {"m_w": 880.0, "m_b": 745.0, "m_c": 5075.0, "k1": 9.72e5, "c1": 1.2e4, "k2": 3.52e5,
      "c2": 1.0e4}
# Table 3: five-DOF bogie (1/4 wagon); the wheelset distance d = 2.50 m
T3 = {"m_w": 880.0, "m_b": 1490.0, "m_c": 10150.0, "I_theta": 1600.0, "k1": 9.72e5,
      "c1": 1.2e4, "k2": 7.04e5, "c2": 2.0e4, "a": 2.50 / 2}


def test_table_1_slab_track():
    by_hand = {"EI_rail": E1 * I1, "GA_rail": GA_Q1, "rhoA_rail": rho1 * A1,
               "rhoI_rail": rho1 * I1, "k_pad": k_p, "c_pad": c_p, "EI_slab": E2 * I2,
               "GA_slab": GA_Q2, "rhoA_slab": rho2 * A2, "rhoI_slab": rho2 * I2,
               "k_subgrade": k_s, "c_subgrade": c_s}
    got = dict(load_parameter_set("slab_track_paper").values)
    assert set(got) == set(by_hand)
    for name, value in by_hand.items():
        assert got[name] == pytest.approx(value, rel=1e-12), name


@pytest.mark.parametrize("preset, table", [("quarter_car_3dof_paper", T2),
                                           ("bogie_5dof_paper", T3)])
def test_tables_2_and_3_vehicles(preset, table):
    got = dict(load_parameter_set(preset).values)
    assert set(got) == set(table)
    for name, value in table.items():
        assert got[name] == pytest.approx(value, rel=1e-12), name


def test_rail_only_presets_are_table_1s_rail():
    for preset in ("rail_euler_paper", "rail_timoshenko_paper"):
        got = dict(load_parameter_set(preset).values)
        assert got["EI_rail"] == pytest.approx(E1 * I1, rel=1e-12)
        assert got["rhoA_rail"] == pytest.approx(rho1 * A1, rel=1e-12)
        if "GA_rail" in got:
            assert got["GA_rail"] == pytest.approx(GA_Q1, rel=1e-12)
            assert got["rhoI_rail"] == pytest.approx(rho1 * I1, rel=1e-12)
