"""The scene: bounds from granpack's constants, links, the nearest valid scene, presets."""

from __future__ import annotations

import math

import pytest

import granpack
from app.caps import (
    MAX_DRAWN_CONTACTS,
    MAX_ENSEMBLE_ENTRIES,
    MAX_MAGNITUDE,
    MAX_R_RATIO,
    MAX_ROOM_PACKINGS,
    MAX_SCENE_LAYERS,
    MAX_SCENE_M,
)
from app.explorer import Explorer
from app.links import scene_from_query
from app.scene import Scene, SessionSettings, load_presets
from app.solve import refusal
from granpack import ensemble, geometry, loads
from granpack.saturation import GRAIN_RADII, saturation_lines


def column_of(values: dict) -> granpack.Column2D:
    return granpack.Column2D(values["m"], values["layers"], values["phi"], values["eps"],
                             spread=values["spread"], seed=values["seed"])


def test_bounds_are_the_models_own_capped_for_a_room():
    assert Scene.param.m.bounds == (1, MAX_SCENE_M)
    assert Scene.param.layers.bounds == (1, MAX_SCENE_LAYERS)
    assert MAX_SCENE_M <= geometry.MAX_M
    assert MAX_SCENE_LAYERS <= geometry.MAX_LAYERS
    assert Scene.param.spread.bounds == (0.0, geometry.MAX_SPREAD)
    assert Scene.param.load.objects == list(loads.LOADS)
    for name in ("phi", "eps"):
        assert Scene.param[name].bounds == (0.0, 90.0)
        assert Scene.param[name].inclusive_bounds == (True, False)
    for name in Scene.names():
        assert Scene.param[name].doc, f"{name} has no help text"
    for name in SessionSettings.names():
        assert SessionSettings.param[name].doc, f"{name} has no help text"


def test_the_room_caps_lie_inside_granpacks_limits():
    # The largest load on the largest top layer of the heaviest grains stays a load
    # the model takes.
    heaviest = granpack.Column2D(MAX_SCENE_M, 1, 0.0, 0.0)
    assert loads.top_load(heaviest, "uniform", MAX_MAGNITUDE) <= loads.MAX_TOP_LOAD
    assert MAX_ROOM_PACKINGS <= ensemble.MAX_PACKINGS
    assert MAX_ENSEMBLE_ENTRIES <= ensemble.MAX_ENTRIES
    assert MAX_DRAWN_CONTACTS <= MAX_SCENE_M * 2 * MAX_SCENE_LAYERS
    column = granpack.Column2D(10, 10, 15.0, 15.0)
    saturation_lines(column, MAX_R_RATIO, GRAIN_RADII)  # the widest container is drawn
    with pytest.raises(ValueError, match="r_ratio"):
        saturation_lines(column, math.nextafter(MAX_R_RATIO, math.inf), GRAIN_RADII)


def test_the_nearest_valid_scene_moves_only_continuous_parameters():
    assert "seed" not in Scene.continuous()
    assert set(Scene.continuous()) == {"phi", "eps", "m", "layers", "magnitude", "spread",
                                       "r_ratio", "grain_mm", "density"}
    assert set(Scene.column_inputs) <= set(Scene.names())


def test_a_link_holds_the_scene():
    scene = Scene(phi=20.5, m=12, load="point", magnitude=250.0, compare="widths")
    again, note = scene_from_query(scene.to_query(), refusal)
    assert note == ""
    assert again.values() == scene.values()


def test_a_link_out_of_range_opens_the_nearest_valid_scene():
    scene, note = scene_from_query({"layers": "2e7", "m": "-3", "load": "pt", "seed": "x",
                                    "spread": "0.3"}, refusal)
    assert scene.m == 1 and scene.layers == MAX_SCENE_LAYERS
    assert scene.load == "none" and scene.seed == Scene().seed and scene.spread == 0.3
    assert "m lies outside [1, 1000]; took 1" in note
    assert "layers lies outside [1, 100000]; took 100000" in note
    assert "load is not one of none, uniform, point" in note
    assert "seed is not a number in [0, 9007199254740991]; kept 1" in note
    # In range each, but more than the explorer draws together: only layers moves back.
    scene, note = scene_from_query({"layers": "1e5", "m": "20"}, refusal)
    assert scene.m == 20 and scene.layers == MAX_DRAWN_CONTACTS // 40
    assert f"at most {MAX_DRAWN_CONTACTS:,} contacts for the explorer to draw" in note
    assert refusal(scene.values()) is None


def test_a_link_past_a_range_and_a_limit_moves_only_that_parameter():
    scene, note = scene_from_query({"phi": "95"}, refusal)
    assert "phi lies outside [0, 90) degrees; took 89.5" in note
    assert "the model refuses this scene (phi must stay below theta + eps" in note
    column = column_of(scene.values())
    limit = math.degrees(float(column.theta.min())) + column.eps
    assert limit - Scene.param.phi.step <= scene.phi < limit
    assert {k: v for k, v in scene.values().items() if k != "phi"} == {
        k: v for k, v in Scene().values().items() if k != "phi"}


def test_a_link_past_a_limit_of_the_model_opens_the_nearest_scene_it_accepts():
    scene, note = scene_from_query({"eps": "40"}, refusal)
    assert "theta + eps must stay below 90 degrees" in note
    column = column_of(scene.values())
    limit = 90.0 - math.degrees(float(column.theta.max()))
    assert limit - Scene.param.eps.step <= scene.eps < limit
    Explorer(scene)  # it draws


def test_a_link_with_a_container_too_narrow_takes_the_narrowest_the_model_accepts():
    scene, note = scene_from_query({"r_ratio": "1.5"}, refusal)
    assert "must be at least sqrt(3)" in note
    assert refusal(scene.values()) is None
    assert refusal({**scene.values(), "r_ratio": scene.r_ratio - Scene.param.r_ratio.step})


def test_the_presets_are_valid_scenes_and_a_bad_one_is_named(tmp_path):
    for preset in load_presets().values():
        assert refusal({**Scene().values(), **preset["scene"]}) is None
    bad = tmp_path / "presets.yml"
    bad.write_text("oops:\n  label: x\n  title: y\n  scene: {m: 0}\n", encoding="utf-8")
    with pytest.raises(ValueError, match=r"presets\.yml, preset oops: m must lie in"):
        load_presets(bad)
