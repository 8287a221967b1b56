"""The explorer's parameter object and what reacts to it, without a browser.

Every control is set through ``Explorer.request``, as the page's widgets set it, and the
data behind the plots (the Bokeh ColumnDataSources the browser would receive) are
checked against granpack computed independently here.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

APP = Path(__file__).resolve().parents[1] / "app"
# The app's modules import each other by name, as `panel serve app` runs them: app/ goes
# first on the path, and modules of the same names imported from elsewhere are dropped.
sys.path.insert(0, str(APP))
for _name in ("adapters", "explorer", "page", "plain", "views"):
    if _name in sys.modules and Path(sys.modules[_name].__file__).parent != APP:
        del sys.modules[_name]

import adapters  # noqa: E402
import explorer  # noqa: E402
import views  # noqa: E402
from explorer import Explorer, Scene, load_presets, scene_from_query, top_load  # noqa: E402

import granpack  # noqa: E402
from granpack import geometry  # noqa: E402


def column_of(values: dict, **changes) -> granpack.Column2D:
    v = {**values, **changes}
    return granpack.Column2D(v["m"], v["layers"], v["phi"], v["eps"], spread=v["spread"],
                             seed=v["seed"])


def network_of(values: dict) -> granpack.Network2D:
    column = column_of(values)
    return granpack.solve_network(column, values["load"],
                                  top_load(column, values["load"], values["magnitude"]))


def drawn_network(e: Explorer) -> np.ndarray:
    return e.curve.line("force network")


@pytest.fixture
def e() -> Explorer:
    return Explorer()


def test_bounds_are_the_models_own_capped_for_a_room():
    assert Scene.param.m.bounds == (1, explorer.MAX_SCENE_M)
    assert Scene.param.layers.bounds == (1, explorer.MAX_SCENE_LAYERS)
    assert explorer.MAX_SCENE_M <= geometry.MAX_M
    assert explorer.MAX_SCENE_LAYERS <= geometry.MAX_LAYERS
    assert Scene.param.spread.bounds == (0.0, geometry.MAX_SPREAD)
    assert Scene.param.load.objects == list(granpack.network.LOADS)
    for name in ("phi", "eps"):
        assert Scene.param[name].bounds == (0.0, 90.0)
        assert Scene.param[name].inclusive_bounds == (True, False)
    for name in explorer.SCENE_PARAMS:
        assert Scene.param[name].doc, f"{name} has no help text"


def test_the_default_scene_draws_every_particle_and_contact(e):
    values = e.scene.values()
    column = column_of(values)
    base = column.m + column.layers % 2  # the base layer continues the stacking
    assert len(e.map.grains.data["x"]) == column.particles[0].size + base
    assert len(e.map.contacts.data["x0"]) == column.layers * column.contacts_per_row
    np.testing.assert_allclose(drawn_network(e), network_of(values).base_pressure, rtol=1e-6)
    assert e.status.startswith("Computed in ")
    for source in (e.map.grains, e.map.contacts, e.curve.curves, e.saturation.model):
        for name, column_data in source.data.items():
            for item in column_data if name in ("xs", "ys") else [column_data]:
                arr = np.asarray(item)
                if arr.dtype.kind == "f":
                    assert np.all(np.isfinite(arr)), f"{source.name}.{name} is not finite"


@pytest.mark.parametrize(("m", "layers"), [(1, 1), (5, 7), (23, 40)])
def test_m_and_layers_set_the_number_of_particles_and_contacts(e, m, layers):
    assert e.request("m", m) and e.request("layers", layers)
    column = column_of(e.scene.values())
    assert len(e.map.contacts.data["fn"]) == layers * 2 * m
    assert len(e.map.grains.data["x"]) == column.particles[0].size + m + layers % 2
    assert len(drawn_network(e)) == layers


def test_phi_changes_forces_and_curve_but_not_positions(e):
    x0 = np.array(e.map.contacts.data["x0"])
    grains = np.array(e.map.grains.data["y"])
    forces = np.array(e.map.contacts.data["force"])
    curve = drawn_network(e)
    assert e.request("phi", 25.0)
    np.testing.assert_array_equal(e.map.contacts.data["x0"], x0)
    np.testing.assert_array_equal(e.map.grains.data["y"], grains)
    assert not np.allclose(e.map.contacts.data["force"], forces)
    assert not np.allclose(drawn_network(e), curve)
    # More wall friction carries more of the weight: less reaches the base.
    assert drawn_network(e)[-1] < curve[-1]
    np.testing.assert_allclose(drawn_network(e), network_of(e.scene.values()).base_pressure,
                               rtol=1e-6)


def test_eps_changes_the_forces_as_the_model_says(e):
    assert e.request("eps", 5.0)
    expected = network_of(e.scene.values()).forces.ravel()
    np.testing.assert_allclose(e.map.contacts.data["force"], expected, rtol=1e-6)


def test_spread_and_seed_move_the_particles(e):
    y = np.array(e.map.grains.data["y"])
    assert e.request("seed", 7)
    y7 = np.array(e.map.grains.data["y"])
    assert not np.allclose(y7, y)
    assert e.request("spread", 0.0)
    flat = np.array(e.map.grains.data["y"])
    assert e.request("seed", 8)  # equal radii: the seed draws nothing
    np.testing.assert_array_equal(e.map.grains.data["y"], flat)
    r = np.asarray(e.map.grains.data["r"])
    np.testing.assert_allclose(r, 1e3 * geometry.Column2D(10, 1, 0, 0).r_m, rtol=1e-6)


@pytest.mark.parametrize(("load", "m", "arrows"), [("none", 10, 0), ("uniform", 10, 10),
                                                   ("point", 9, 1), ("point", 10, 2)])
def test_the_load_type_puts_arrows_on_the_loaded_grains(e, load, m, arrows):
    assert e.request("m", m) and e.request("load", load)
    assert len(e.map.loads.data["x"]) == arrows
    total = top_load(column_of(e.scene.values()), load, e.scene.magnitude)
    assert math.isclose(float(np.sum(e.map.loads.data["load"])), total, rel_tol=1e-6)


def test_load_magnitude_reuses_the_solved_column_and_scales_linearly(e):
    assert e.request("load", "uniform")
    solves = e.solves
    p = {}
    for magnitude in (0.0, 100.0, 300.0):
        assert e.request("magnitude", magnitude)
        p[magnitude] = drawn_network(e).astype(float)
    assert e.solves == solves  # a new magnitude is an array operation, not a solve
    np.testing.assert_allclose(p[300.0] - p[0.0], 3 * (p[100.0] - p[0.0]), rtol=1e-5)
    np.testing.assert_allclose(p[300.0], network_of(e.scene.values()).base_pressure,
                               rtol=1e-6)
    # "100 grain weights on each top grain": the top layer feels m * 100 grain weights.
    column = column_of(e.scene.values())
    assert math.isclose(top_load(column, "uniform", 100.0),
                        100.0 * column.m * column.particle_weights[0])


def test_a_refused_combination_keeps_the_picture_and_says_why(e):
    forces = np.array(e.map.contacts.data["force"])
    status = e.status
    assert not e.request("eps", 40.0)
    assert "theta + eps must stay below 90 degrees" in e.message
    assert e.message.startswith("Refused eps = 40")
    assert e.scene.eps == 15.0  # the control shows what the picture was drawn with
    assert e.drawn["eps"] == 15.0
    np.testing.assert_array_equal(e.map.contacts.data["force"], forces)
    assert e.status == status
    assert e.request("eps", 20.0) and e.message == ""


@pytest.mark.parametrize(("name", "value", "says"), [
    ("phi", 90.0, "phi must lie in [0, 90) degrees; got 90"),
    ("m", 0, "m must lie in [1, 1000]; got 0"),
    ("m", 2.5, "m must be a whole number"),
    ("magnitude", -1.0, "magnitude must lie in [0, 1e+06] grain weights"),
    ("load", "sideways", "load must be one of none, uniform, point"),
    ("spread", math.nan, "spread must be a finite number in [0, 0.4]"),
    ("phi", 80.0, "phi must stay below theta + eps"),
    ("r_ratio", 2.0, "must be at least sqrt(3)"),
    ("layers", 100_000, "at most 1,000,000 contacts for the explorer to draw"),
])
def test_values_out_of_range_are_refused_with_the_parameter_and_its_range(e, name, value,
                                                                          says):
    before = e.scene.values()
    assert not e.request(name, value)
    assert says in e.message
    assert e.scene.values() == before == e.drawn


def test_large_scenes_are_drawn_as_an_image_of_the_contact_forces(e):
    assert e.request("m", 50) and e.request("layers", 1000)
    assert e.map.mode == "image"
    image = e.map.image.data["image"][0]
    assert image.shape == (1000, 100)
    forces = network_of(e.scene.values()).forces
    np.testing.assert_allclose(image[::-1], forces, rtol=1e-6)  # bottom row first
    assert len(e.map.contacts.data["x0"]) == 0
    assert len(e.map.grains.data["x"]) == 50  # only the base layer
    assert e.request("layers", 100)
    assert e.map.mode == "segments" and len(e.map.contacts.data["x0"]) == 100 * 100


def test_r_ratio_moves_the_markers_of_the_3d_view(e):
    assert e.request("r_ratio", 10.0)
    d = np.asarray(e.saturation.markers.data["d"])
    np.testing.assert_allclose(d, [2e3 * 10.0 * r for r in explorer.GRAIN_RADII.values()])
    inputs = adapters.meanfield3d_inputs(column_of(e.scene.values()))
    expected = [granpack.MeanField3D(10.0 * r, r, **inputs).saturation_pressure
                for r in explorer.GRAIN_RADII.values()]
    np.testing.assert_allclose(e.saturation.markers.data["p"], expected, rtol=1e-9)


def test_without_wall_friction_nothing_saturates_and_nothing_is_infinite(e):
    assert e.request("phi", 0.0)
    assert "saturation (mean field)" not in e.curve.curves.data["label"]
    assert any("no saturation" in t for t in e.curve.texts.data["text"])
    assert "no saturation" in e.saturation.note.text
    assert len(e.saturation.model.data["xs"]) == 0
    # Janssen's slab without friction is hydrostatic, and so is the network.
    np.testing.assert_allclose(e.curve.line("Janssen slab (K = 1 − sin ε)"),
                               drawn_network(e), rtol=1e-5)


def test_compare_draws_other_loads_and_other_widths(e):
    assert e.request("load", "uniform") and e.request("compare", "loads")
    labels = list(e.curve.curves.data["label"])
    assert [lb for lb in labels if "grain weights" in lb] == [
        "0 grain weights", "25 grain weights", "50 grain weights", "75 grain weights"]
    assert e.request("m", 20) and e.request("compare", "widths")
    labels = list(e.curve.curves.data["label"])
    assert "m = 10" in labels and "m = 15" in labels
    other = column_of(e.scene.values(), m=10)
    expected = granpack.base_curve(other, "uniform", top_load(other, "uniform", 100.0))
    np.testing.assert_allclose(e.curve.line("m = 10"),
                               expected.vertical_load / adapters.base_area(other), rtol=1e-6)


def test_every_preset_draws_its_figure():
    e = Explorer()
    for key, preset in load_presets().items():
        e.apply_preset(key)
        assert e.message == ""
        assert e.caption.startswith(preset["label"])
        assert e.drawn == {**Scene().values(), **preset["scene"]}
    e.apply_preset("fig5")
    assert {"m = 10", "m = 15"} <= set(e.curve.curves.data["label"])
    e.apply_preset("fig3c")
    assert len(e.map.loads.data["x"]) == 2  # m = 10: the two central grains
    assert e.request("phi", 16.0) and e.caption == ""  # moved away from the figure


def test_a_link_holds_the_scene():
    scene = Scene(phi=20.5, m=12, load="point", magnitude=250.0, compare="widths")
    again, note = scene_from_query(scene.to_query())
    assert note == ""
    assert again.values() == scene.values()


def test_a_link_out_of_range_opens_the_nearest_valid_scene():
    scene, note = scene_from_query({"layers": "2e7", "m": "-3", "load": "pt", "seed": "x",
                                    "spread": "0.3"})
    assert scene.m == 1 and scene.layers == explorer.MAX_SCENE_LAYERS
    assert scene.load == "none" and scene.seed == Scene().seed and scene.spread == 0.3
    assert "m = -3 lies outside [1, 1000]; took 1" in note
    assert "layers = 2e7 lies outside [1, 100000]; took 100000" in note
    assert "load = pt is not one of none, uniform, point" in note
    assert "seed = x is not a number in [0, 9.22337e+18]; kept 1" in note
    # In range each, but more than the explorer draws together: only layers moves back.
    scene, note = scene_from_query({"layers": "1e5", "m": "20"})
    assert scene.m == 20 and scene.layers == explorer.MAX_DRAWN_CONTACTS // 40
    assert "at most 1,000,000 contacts for the explorer to draw" in note
    assert explorer.probe(scene.values()) is None


def test_a_link_past_a_range_and_a_limit_moves_only_that_parameter():
    scene, note = scene_from_query({"phi": "95"})
    assert "phi = 95 lies outside [0, 90) degrees; took 89.5" in note
    assert "the model refuses this scene (phi must stay below theta + eps" in note
    column = column_of(scene.values())
    limit = math.degrees(float(column.theta.min())) + column.eps
    assert limit - Scene.param.phi.step <= scene.phi < limit
    assert {k: v for k, v in scene.values().items() if k != "phi"} == {
        k: v for k, v in Scene().values().items() if k != "phi"}


def test_a_link_past_a_limit_of_the_model_opens_the_nearest_scene_it_accepts():
    scene, note = scene_from_query({"eps": "40"})
    assert "theta + eps must stay below 90 degrees" in note
    column = column_of(scene.values())
    limit = 90.0 - math.degrees(float(column.theta.max()))
    assert limit - Scene.param.eps.step <= scene.eps < limit
    Explorer(scene)  # it draws


def test_the_janssen_adapter_is_hydrostatic_without_friction():
    column = granpack.Column2D(8, 30, 0.0, 10.0, spread=0.2, seed=3)
    net = granpack.solve_network(column, "uniform", 5.0)
    np.testing.assert_allclose(adapters.janssen_slab_curve(column, 5.0), net.base_pressure,
                               rtol=1e-12)


def test_sticky_ranges_hold_still_for_small_changes():
    sticky = views.StickyRange("test")
    sticky.fit(0.0, 900.0)
    assert (sticky.range.start, sticky.range.end) == (0.0, 1000.0)
    sticky.fit(0.0, 700.0)  # inside, and not much smaller: no new ticks
    assert sticky.range.end == 1000.0
    sticky.fit(0.0, 1200.0)
    assert sticky.range.end == 1500.0
    sticky.fit(-20.0, 100.0)
    assert sticky.range.start < -20.0 and 100.0 <= sticky.range.end < 1500.0
