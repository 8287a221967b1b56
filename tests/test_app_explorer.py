"""The explorer and its views, without a browser.

Every control is set through ``Explorer.request``, as the page's widgets set it, and the
data behind the plots (the Bokeh ColumnDataSources the browser would receive) are
checked against granpack computed independently here.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import granpack
from app.explorer import Explorer
from app.scene import Scene, load_presets
from app.views.basecurve import JANSSEN, NETWORK, SATURATION
from granpack import geometry
from granpack.loads import top_load
from granpack.saturation import GRAIN_RADII


def column_of(values: dict, **changes) -> granpack.Column2D:
    v = {**values, **changes}
    return granpack.Column2D(v["m"], v["layers"], v["phi"], v["eps"], spread=v["spread"],
                             seed=v["seed"])


def top_of(values: dict) -> float:
    return top_load(column_of(values), values["load"], values["magnitude"])


def network_of(values: dict) -> granpack.Network2D:
    return granpack.solve_network(column_of(values), values["load"], top_of(values))


def drawn_network(e: Explorer) -> np.ndarray:
    return e.views.basecurve.line(NETWORK)


@pytest.fixture
def e() -> Explorer:
    return Explorer()


def test_the_default_scene_draws_every_particle_and_contact(e):
    fmap = e.views.forcemap
    values = e.scene.values()
    column = column_of(values)
    base = column.m + column.layers % 2  # the base layer continues the stacking
    assert len(fmap.grains.data["x"]) == column.particles[0].size + base
    assert len(fmap.contacts.data["x0"]) == column.layers * column.contacts_per_row
    np.testing.assert_allclose(drawn_network(e), network_of(values).base_pressure, rtol=1e-6)
    assert re.match(r"\d+ ms · [\d,]+ contacts · f_max = \S+ N$", e.status), e.status
    for source in (fmap.grains, fmap.contacts, e.views.basecurve.curves,
                   e.views.saturation.model):
        for name, column_data in source.data.items():
            for item in column_data if name in ("xs", "ys") else [column_data]:
                arr = np.asarray(item)
                if arr.dtype.kind == "f":
                    assert np.all(np.isfinite(arr)), f"{source.name}.{name} is not finite"


@pytest.mark.parametrize(("m", "layers"), [(1, 1), (5, 7), (23, 40)])
def test_m_and_layers_set_the_number_of_particles_and_contacts(e, m, layers):
    assert e.request("m", m) and e.request("layers", layers)
    column = column_of(e.scene.values())
    fmap = e.views.forcemap
    assert len(fmap.contacts.data["force"]) == layers * 2 * m
    assert len(fmap.grains.data["x"]) == column.particles[0].size + m + layers % 2
    assert len(drawn_network(e)) == layers


def test_phi_changes_forces_and_curve_but_not_positions(e):
    fmap = e.views.forcemap
    x0 = np.array(fmap.contacts.data["x0"])
    grains = np.array(fmap.grains.data["y"])
    forces = np.array(fmap.contacts.data["force"])
    curve = drawn_network(e)
    assert e.request("phi", 25.0)
    np.testing.assert_array_equal(fmap.contacts.data["x0"], x0)
    np.testing.assert_array_equal(fmap.grains.data["y"], grains)
    assert not np.allclose(fmap.contacts.data["force"], forces)
    assert not np.allclose(drawn_network(e), curve)
    # More wall friction carries more of the weight: less reaches the base.
    assert drawn_network(e)[-1] < curve[-1]
    np.testing.assert_allclose(drawn_network(e), network_of(e.scene.values()).base_pressure,
                               rtol=1e-6)


def test_eps_changes_the_forces_as_the_model_says(e):
    assert e.request("eps", 5.0)
    expected = network_of(e.scene.values()).forces.ravel()
    np.testing.assert_allclose(e.views.forcemap.contacts.data["force"], expected, rtol=1e-6)


def test_spread_and_seed_move_the_particles(e):
    grains = e.views.forcemap.grains
    y = np.array(grains.data["y"])
    assert e.request("seed", 7)
    y7 = np.array(grains.data["y"])
    assert not np.allclose(y7, y)
    assert e.request("spread", 0.0)
    flat = np.array(grains.data["y"])
    assert e.request("seed", 8)  # equal radii: the seed draws nothing
    np.testing.assert_array_equal(grains.data["y"], flat)
    r = np.asarray(grains.data["r"])
    np.testing.assert_allclose(r, 1e3 * geometry.Column2D(10, 1, 0, 0).r_m, rtol=1e-6)


@pytest.mark.parametrize(("load", "m", "arrows"), [("none", 10, 0), ("uniform", 10, 10),
                                                   ("point", 9, 1), ("point", 10, 2)])
def test_the_load_type_puts_arrows_on_the_loaded_grains(e, load, m, arrows):
    assert e.request("m", m) and e.request("load", load)
    loads = e.views.forcemap.loads
    assert len(loads.data["x"]) == arrows
    total = top_of(e.scene.values())
    assert math.isclose(float(np.sum(loads.data["load"])), total, rel_tol=1e-6)


def test_load_magnitude_reuses_the_solved_column_and_scales_linearly(e):
    assert e.request("load", "uniform")
    solves = e.solver.solves
    p = {}
    for magnitude in (0.0, 100.0, 300.0):
        assert e.request("magnitude", magnitude)
        p[magnitude] = drawn_network(e).astype(float)
    assert e.solver.solves == solves  # a new magnitude is an array operation, not a solve
    np.testing.assert_allclose(p[300.0] - p[0.0], 3 * (p[100.0] - p[0.0]), rtol=1e-5)
    np.testing.assert_allclose(p[300.0], network_of(e.scene.values()).base_pressure,
                               rtol=1e-6)
    # "100 grain weights on each top grain": the top layer feels m * 100 grain weights.
    column = column_of(e.scene.values())
    assert math.isclose(top_load(column, "uniform", 100.0),
                        100.0 * column.m * column.particle_weights[0])


def test_a_refused_combination_keeps_the_picture_and_says_why(e):
    contacts = e.views.forcemap.contacts
    forces = np.array(contacts.data["force"])
    status = e.status
    assert not e.request("eps", 40.0)
    assert "theta + eps must stay below 90 degrees" in e.message
    assert e.message.startswith("Refused eps = 40")
    assert e.scene.eps == 15.0  # the control shows what the picture was drawn with
    assert e.drawn["eps"] == 15.0
    np.testing.assert_array_equal(contacts.data["force"], forces)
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
    ("layers", 100_000, "at most 250,000 contacts for the explorer to draw"),
])
def test_values_out_of_range_are_refused_with_the_parameter_and_its_range(e, name, value,
                                                                          says):
    before = e.scene.values()
    assert not e.request(name, value)
    assert says in e.message
    assert e.scene.values() == before == e.drawn


def test_large_scenes_are_drawn_as_an_image_of_the_contact_forces(e):
    fmap = e.views.forcemap
    # The image's renderers are made with the first packing drawn as one.
    assert fmap.image not in fmap.figure.references()
    assert e.request("m", 50) and e.request("layers", 1000)
    assert fmap.mode == "image"
    assert fmap.image in fmap.figure.references() and fmap.image in fmap.overview.references()
    images = [r for r in fmap.figure.renderers if r.data_source is fmap.image]
    assert len(images) == 1 and images[0].visible
    assert fmap.figure.renderers.index(images[0]) == 2  # over the grains, under the contacts
    image = fmap.image.data["image"][0]
    assert image.shape == (1000, 100)
    forces = network_of(e.scene.values()).forces
    np.testing.assert_allclose(image[::-1], forces, rtol=1e-6)  # bottom row first
    assert len(fmap.contacts.data["x0"]) == 0
    assert len(fmap.grains.data["x"]) == 50  # only the base layer
    assert "(drawn as an image)" in e.status
    assert e.request("layers", 100)
    assert fmap.mode == "segments" and len(fmap.contacts.data["x0"]) == 100 * 100
    assert not images[0].visible


def test_r_ratio_moves_the_markers_of_the_3d_view(e):
    assert e.request("r_ratio", 10.0)
    markers = e.views.saturation.markers
    d = np.asarray(markers.data["d"])
    np.testing.assert_allclose(d, [2e3 * 10.0 * r for r in GRAIN_RADII.values()])
    column = column_of(e.scene.values())
    expected = [granpack.MeanField3D.from_column(column, 10.0 * r, r).saturation_pressure
                for r in GRAIN_RADII.values()]
    np.testing.assert_allclose(markers.data["p"], expected, rtol=1e-9)


def test_without_wall_friction_nothing_saturates_and_nothing_is_infinite(e):
    curve, saturation = e.views.basecurve, e.views.saturation
    assert e.request("phi", 0.0)
    assert SATURATION not in curve.curves.data["label"]
    assert any("no saturation" in t for t in curve.texts.data["text"])
    assert "no saturation" in saturation.note.text
    assert len(saturation.model.data["xs"]) == 0
    # Janssen's slab without friction is hydrostatic, and so is the network.
    np.testing.assert_allclose(curve.line(JANSSEN), drawn_network(e), rtol=1e-5)


@pytest.mark.parametrize("scene", [{}, {"load": "uniform", "magnitude": 300.0},
                                   {"load": "point", "phi": 25.0, "spread": 0.2, "m": 7},
                                   {"phi": 0.0, "layers": 300}])
def test_the_janssen_curve_drawn_is_granpacks(e, scene):
    """One definition of Janssen's slab of a column: granpack's, as the fidelity table's."""
    for name, value in scene.items():
        assert e.request(name, value)
    values = e.scene.values()
    expected = granpack.janssen_column(column_of(values), top_of(values))
    np.testing.assert_allclose(e.views.basecurve.line(JANSSEN), expected, rtol=1e-6)


def test_compare_draws_other_loads_and_other_widths(e):
    curve = e.views.basecurve
    assert e.request("load", "uniform") and e.request("compare", "loads")
    labels = list(curve.curves.data["label"])
    assert [lb for lb in labels if "grain weights" in lb] == [
        "0 grain weights", "25 grain weights", "50 grain weights", "75 grain weights"]
    assert e.request("m", 20) and e.request("compare", "widths")
    labels = list(curve.curves.data["label"])
    assert "m = 10" in labels and "m = 15" in labels
    other = column_of(e.scene.values(), m=10)
    expected = granpack.base_curve(other, "uniform", top_load(other, "uniform", 100.0))
    np.testing.assert_allclose(curve.line("m = 10"),
                               expected.vertical_load / other.base_area, rtol=1e-6)


def test_every_preset_draws_its_figure():
    e = Explorer()
    for key, preset in load_presets().items():
        e.apply_preset(key)
        assert e.message == ""
        assert e.caption.startswith(preset["label"])
        assert e.drawn == {**Scene().values(), **preset["scene"]}
    e.apply_preset("fig5")
    assert {"m = 10", "m = 15"} <= set(e.views.basecurve.curves.data["label"])
    e.apply_preset("fig3c")
    assert len(e.views.forcemap.loads.data["x"]) == 2  # m = 10: the two central grains
    assert e.request("phi", 16.0) and e.caption == ""  # moved away from the figure


def test_release_lets_go_of_the_arrays():
    explorer = Explorer()
    explorer.request("ensemble", True)
    explorer.release()
    assert explorer.solution is None
    assert not explorer.solver.holds
