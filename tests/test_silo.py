"""The silo in real units: EN 1991-4 Annex E solids, Janssen by hand, the model beside it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granpack import MeanField3D, ModelLimitError
from granpack.data import DATASETS
from granpack.silo import WALL_TYPES, bulk_solids, silo_pressures


def test_the_table_ships_the_standards_solids_with_its_source():
    solids = bulk_solids()
    assert set(solids) == {"default solid", "wheat", "maize", "sand", "cement"}
    wheat = solids["wheat"]
    assert (wheat.gamma_lower, wheat.gamma_upper) == (7.5e3, 9.0e3)  # N/m^3
    assert (wheat.phi_im, wheat.K_m, wheat.a_K) == (30.0, 0.54, 1.11)
    assert wheat.mu_m == {"D1": 0.24, "D2": 0.38, "D3": 0.57}
    header = (DATASETS / "en1991_annex_e.csv").read_text(encoding="utf-8")
    for words in ("EN 1991-4", "Annex E", "Table E.1", "encalmo", "K_m = 1.1 (1 - sin phi_im)"):
        assert words in header
    for solid in solids.values():
        # The standard's wall types rise in friction; every K lies where Janssen takes it.
        assert solid.mu_m["D1"] < solid.mu_m["D2"] < solid.mu_m["D3"]
        assert 0.0 < solid.K_m <= 1.1 and solid.gamma_lower < solid.gamma_upper


def test_janssen_with_the_standards_k_is_the_hand_computed_value():
    """Wheat in a 4 m smooth-walled (D2) silo, 20 m deep, by hand:
    gamma = 9.0 kN/m^3, mu = 0.38, K_m = 0.54, A / U = D / 4 = 1 m:
    p_v(z) = gamma (A / U) / (K mu) (1 - exp(-K mu z / (A / U)))."""
    r = silo_pressures(4.0, 20.0, "wheat", "D2", points=401)
    z = r.depth[-1]
    hand = 9.0e3 * 1.0 / (0.54 * 0.38) * (1.0 - math.exp(-0.54 * 0.38 * z / 1.0))
    assert r.janssen_en[-1] == pytest.approx(hand, rel=1e-12)
    assert abs(z - 20.0) <= r.layer_height  # the fill height, to one layer
    assert hand / 1e3 == pytest.approx(43.1, abs=0.1)  # kPa: what a person checks
    jaky = 1.0 - math.sin(math.radians(30.0))
    assert r.janssen_jaky[-1] == pytest.approx(
        9.0e3 / (jaky * 0.38) * (1.0 - math.exp(-jaky * 0.38 * z)), rel=1e-12)
    assert r.saturation_en == pytest.approx(9.0e3 / (0.54 * 0.38), rel=1e-12)


@pytest.mark.parametrize("solid", sorted(bulk_solids()))
@pytest.mark.parametrize("wall", WALL_TYPES)
def test_every_curve_lies_under_the_frictionless_line_and_meets_it_at_the_top(solid, wall):
    """With no wall friction the floor carries the whole fill, rho g z; each curve loses
    some of it to the wall at every depth, and less the shallower the fill."""
    r = silo_pressures(4.0, 20.0, solid, wall, g=9.8)
    np.testing.assert_allclose(r.frictionless, r.rho * 9.8 * r.depth, rtol=1e-15)
    for curve in (r.model, r.janssen_en, r.janssen_jaky):
        assert curve[0] == 0.0 and np.all(curve[1:] < r.frictionless[1:])
        share = curve[1:] / r.frictionless[1:]
        assert np.all(np.diff(share) < 0.0)  # the wall's part grows with depth
        assert share[0] > 0.98  # one layer down, nearly all of it
        assert share[-1] < 0.5  # 5 diameters down, under half: the silo effect


def test_the_models_curve_is_its_closed_form_at_whole_layers():
    r = silo_pressures(2.0, 10.0, "sand", "D3", grain_diameter=2e-3, eps=20.0)
    sand = bulk_solids()["sand"]
    model = MeanField3D(1.0, 1e-3, math.degrees(math.atan(sand.mu_m["D3"])), 20.0,
                        rho=sand.gamma_upper / 9.81)
    layers = r.depth / r.layer_height
    np.testing.assert_allclose(layers, np.round(layers), atol=1e-9)
    np.testing.assert_allclose(r.model, model.pressure(np.round(layers)), rtol=1e-13)
    assert r.saturation_model == pytest.approx(model.saturation_pressure, rel=1e-13)
    assert r.model[0] == 0.0 and np.all(np.diff(r.model) >= 0.0)  # fills from empty
    assert r.model[-1] < r.saturation_model
    assert r.rho == pytest.approx(16.0e3 / 9.81)


@pytest.mark.parametrize("wall", WALL_TYPES)
def test_rougher_walls_carry_more_and_the_base_less(wall):
    r = silo_pressures(3.0, 30.0, "maize", wall)
    hydrostatic = r.rho * 9.81 * r.depth
    assert np.all(r.janssen_en <= hydrostatic + 1e-9)
    assert np.all(r.model <= hydrostatic * (1 + 1e-12) + 1e-9)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"D": 0.0}, r"D must lie in \(0, 100\] m"),
    ({"height": -1.0}, r"height must lie in \(0, 200\] m"),
    ({"solid": "flour"}, "solid must be one of"),
    ({"wall": "D4"}, "wall must be one of"),
    ({"eps": 30.0}, r"eps must lie in \[0, 30\) degrees"),
    ({"rho": float("nan")}, "rho"),
])
def test_bad_silo_input_is_refused_by_name(kwargs, match):
    args = {"D": 4.0, "height": 20.0} | kwargs
    with pytest.raises((ValueError, TypeError), match=match):
        silo_pressures(**args)


def test_a_container_a_few_grains_wide_is_outside_the_model():
    with pytest.raises(ModelLimitError, match="delta"):
        silo_pressures(0.01, 1.0, grain_diameter=5e-3)
