"""The page: one control per parameter, linked both ways, without a browser."""

from __future__ import annotations

import panel as pn
import pytest
from bokeh.document import Document
from bokeh.models import Slider

from app.controls import CONTROLS, control_of, parts
from app.page import build_page
from app.scene import EnsembleSettings, Scene


def controls(page: pn.viewable.Viewable) -> dict[str, pn.widgets.Widget]:
    """The page's control of each parameter, by its css class."""
    out = {}
    for widget in page.select(pn.widgets.Widget):
        for css in widget.css_classes:
            if css.startswith("control-"):
                out[css.removeprefix("control-")] = widget
    return out


@pytest.fixture
def page() -> pn.viewable.Viewable:
    return build_page({"m": "12", "phi": "20.5"})


def test_every_parameter_has_one_control_and_every_control_a_parameter(page):
    names = set(Scene.names()) | set(EnsembleSettings.names())
    assert set(CONTROLS) == names
    assert set(controls(page)) == names


def test_the_controls_show_the_linked_scene(page):
    widgets = controls(page)
    scene = page.explorer.scene
    for name in Scene.names():
        assert widgets[name].value == getattr(scene, name), name
    assert widgets["m"].value == 12 and widgets["phi"].value == 20.5
    assert widgets["magnitude"].disabled  # no load on top: its magnitude means nothing


def test_a_control_moves_the_scene_and_a_refused_value_snaps_back(page):
    widgets, explorer = controls(page), page.explorer
    widgets["layers"].value = 80
    assert explorer.drawn["layers"] == 80
    widgets["eps"].value = 40.0
    assert explorer.message.startswith("Refused eps = 40")
    assert widgets["eps"].value == 15.0 == explorer.drawn["eps"]
    widgets["load"].value = "uniform"
    assert not widgets["magnitude"].disabled
    explorer.apply_preset("fig3c")  # the scene moves the controls too
    assert widgets["m"].value == 10 and widgets["load"].value == "point"


def test_a_value_a_live_part_refuses_is_named_and_put_back(page):
    widgets, explorer = controls(page), page.explorer
    box = next(p for p in parts(widgets["m"]) if isinstance(p, pn.widgets.IntInput))
    box._process_events({"value": 5000})  # past the control's own bounds, as a hand-made client
    assert explorer.message.startswith("Refused: m must lie in [1, 1000]; got 5000")
    assert box.value == 12 and explorer.drawn["m"] == 12


def test_the_control_of_a_bokeh_model_is_found_by_its_parameter(page):
    doc = Document()
    doc.add_root(page.get_root(doc))
    sliders = [m for m in doc.models if isinstance(m, Slider)]
    assert {control_of(m) for m in sliders} >= {"phi", "m", "packings"}
    assert control_of(page.explorer.views.status.figure) is None
