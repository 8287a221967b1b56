"""The page: one control per parameter, linked both ways, without a browser."""

from __future__ import annotations

import gc
import weakref

import panel as pn
import pytest
from bokeh.core.validation.check import check_integrity
from bokeh.core.validation.warnings import EMPTY_LAYOUT
from bokeh.document import Document
from bokeh.models import Slider, Spinner

from app.controls import (
    CONTROLS,
    SILO_CONTROLS,
    EditableSlider,
    control_names,
    control_of,
    controls_in,
    guard,
    parts,
)
from app.page import FOLDED, FOLDED_FIT, SHOWN_WITH, build_page
from app.scene import Scene, SessionSettings


def unfold(page: pn.viewable.Viewable) -> None:
    """Open every folded card and show the silo's tab, as a person would: what they
    hold is put on the page only then."""
    for card in page.select(pn.Card):
        card.collapsed = False
    tabs = next(iter(page.select(pn.Tabs)))
    tabs.active = len(tabs) - 1  # the silo's tab, with its own controls


def controls(page: pn.viewable.Viewable) -> dict:
    """The page's control of each parameter, every fold opened (a setting whose switch
    is off has none yet)."""
    unfold(page)
    return page.controls


@pytest.fixture
def page() -> pn.viewable.Viewable:
    return build_page({"m": "12", "phi": "20.5"})


def test_every_parameter_has_one_control_and_every_control_a_parameter(page):
    names = set(Scene.names()) | set(SessionSettings.names())
    assert set(CONTROLS) == names
    # Folded away, and the silo's tab not yet shown: their controls are not on the page,
    # nor made: a control is made when it is put on the page.
    shown = set(controls_in(page))
    assert shown == (names - set(FOLDED) - set(FOLDED_FIT) - set(SILO_CONTROLS)
                     - set(SHOWN_WITH))
    assert set(page.controls) == shown
    # Opened, every control is on the page but those whose switch is off.
    unfold(page)
    assert set(controls_in(page)) == set(page.controls) == names - set(SHOWN_WITH)
    for switch, value in (("load", "uniform"), ("ensemble", True), ("dem", True)):
        assert page.explorer.request(switch, value)
    assert set(controls_in(page)) == names
    assert controls_in(page) == page.controls  # one control each, the same one


def test_a_setting_is_put_on_the_page_when_what_it_sets_is_first_on(page):
    explorer = page.explorer
    assert not {"magnitude", "packings"} & set(controls_in(page))
    assert explorer.request("load", "uniform")
    assert "magnitude" in controls_in(page) and shown(page, page.controls["magnitude"])
    assert explorer.request("ensemble", True)
    assert "packings" in controls_in(page) and shown(page, page.controls["packings"])
    assert explorer.request("load", "none")  # hidden again, and kept on the page
    assert "magnitude" in controls_in(page) and not shown(page, page.controls["magnitude"])
    made = page.controls["magnitude"]
    assert explorer.request("load", "point")  # shown again, put on the page once only
    magnitude = page.controls["magnitude"].layout
    assert page.controls["magnitude"] is made  # made once, as it was put on the page once
    assert sum(o is magnitude for c in page.select(pn.layout.ListLike) for o in c) == 1
    assert shown(page, page.controls["magnitude"])


def test_a_fold_and_the_silo_tab_get_their_parts_when_first_opened(page):
    cards = {card.title: card for card in page.select(pn.Card)}
    assert all(len(card) == 0 for card in cards.values())
    tabs = next(iter(page.select(pn.Tabs)))
    silo = tabs[len(tabs) - 1]
    assert not controls_in(silo)
    more = cards["More controls"]
    more.collapsed = False
    assert set(controls_in(more)) == set(FOLDED)
    parts = len(more)
    more.collapsed = True
    more.collapsed = False  # filled once, not twice
    assert len(more) == parts
    tabs.active = len(tabs) - 1
    assert set(controls_in(silo)) == set(SILO_CONTROLS)


def shown(page: pn.viewable.Viewable, widget: pn.widgets.Widget) -> bool:
    """Whether ``widget`` is on the page, and it and the layout that holds it (with its
    label) are visible."""
    widget = getattr(widget, "layout", widget)  # an editable slider's whole layout
    holders = [c for c in page.select(pn.layout.ListLike) if any(o is widget for o in c)]
    return bool(holders) and widget.visible and all(c.visible for c in holders)


def test_the_controls_show_the_linked_scene(page):
    widgets = controls(page)
    scene = page.explorer.scene
    for name in set(Scene.names()) - set(SHOWN_WITH):
        assert widgets[name].value == getattr(scene, name), name
    assert widgets["m"].value == 12 and widgets["phi"].value == 20.5
    # No load on top: its magnitude means nothing, and is not shown (nor made); nor are
    # the settings of the ensemble and the DEM while they are off.
    assert not {"magnitude", "packings", "protocol"} & set(widgets)
    assert page.explorer.request("load", "uniform")
    assert widgets["magnitude"].value == scene.magnitude  # made now, with the scene's value
    assert shown(page, widgets["magnitude"])


def test_a_control_moves_the_scene_and_a_refused_value_snaps_back(page):
    widgets, explorer = controls(page), page.explorer
    widgets["layers"].value = 80
    assert explorer.drawn["layers"] == 80
    widgets["eps"].value = 40.0
    assert explorer.message.startswith("Refused eps = 40")
    assert widgets["eps"].value == 15.0 == explorer.drawn["eps"]
    widgets["load"].value = "uniform"
    assert widgets["magnitude"].layout.visible
    widgets["ensemble"].value = True
    assert widgets["packings"].layout.visible
    explorer.apply_preset("fig3c")  # the scene moves the controls too
    assert widgets["m"].value == 10 and widgets["load"].value == "point"


def test_a_value_past_a_controls_range_is_named_by_the_scene_and_put_back(page):
    widgets, explorer = controls(page), page.explorer
    box = next(p for p in parts(widgets["m"]) if isinstance(p, Spinner))
    box.value = 5000  # the box has no bounds of its own: the scene is the one bound
    assert explorer.message.startswith("Refused: m must lie in [1, 1000]; got 5000")
    assert box.value == 12 and explorer.drawn["m"] == 12 and widgets["m"].value == 12


def test_an_editable_slider_moves_both_parts_and_its_range_holds_a_typed_value(page):
    widgets, explorer = controls(page), page.explorer
    layers = widgets["layers"]
    slider, box = parts(layers)
    assert isinstance(layers, EditableSlider) and slider.end == 1000  # its soft bound
    box.value = 4000  # past the slider, within the scene's bounds
    assert explorer.drawn["layers"] == 4000 == slider.value and slider.end == 4000
    slider.value = 200
    assert explorer.drawn["layers"] == 200 == box.value and slider.end == 1000
    assert explorer.request("load", "uniform")
    widgets["magnitude"].disabled = True
    assert all(part.disabled for part in parts(widgets["magnitude"]))


def _document_of(page: pn.viewable.Viewable) -> Document:
    doc = Document()
    doc.add_root(page.get_root(doc))
    return doc


def _model(doc: Document, name: str, kind: str) -> object:
    return next(m for m in doc.models if type(m).__name__ == kind and control_of(m) == name)


@pytest.mark.parametrize(("name", "kind", "value", "says"), [
    ("m", "Slider", float("inf"), "m must be a whole number"),
    ("m", "Spinner", 5000, "m must lie in [1, 1000]"),
    ("phi", "Slider", float("nan"), "phi must be a finite number"),
    ("seed", "Spinner", 10**400, "seed must lie in"),
    ("seed", "Spinner", 7.5, "seed must be a whole number"),
    ("layers", "Spinner", 2.5, "layers must be a whole number"),
])
def test_the_guard_refuses_what_the_scene_refuses_before_any_widget_sees_it(
        name, kind, value, says):
    page = build_page({"m": "12"})
    doc = _document_of(page)
    widgets, explorer = controls(page), page.explorer
    rules = guard(explorer, widgets)
    model = _model(doc, name, kind)
    assert rules.takes(model, "value", value) is False
    assert rules.takes(model, "value", getattr(explorer.owner(name), name)) is True
    before = dict(explorer.drawn)
    rules(model, "value", value)  # as the message guard hands it on
    assert says in explorer.message and explorer.drawn == before
    assert widgets[name].value == before.get(name, getattr(explorer.owner(name), name))


def test_a_page_nothing_holds_is_collected_with_its_controls():
    page = build_page()
    slider = weakref.ref(controls(page)["phi"])
    explorer = weakref.ref(page.explorer)
    del page
    gc.collect()
    assert slider() is None and explorer() is None


def test_the_control_of_a_bokeh_model_is_found_by_its_parameter(page):
    doc = Document()
    doc.add_root(page.get_root(doc))
    sliders = [m for m in doc.models if isinstance(m, Slider)]
    assert {control_of(m) for m in sliders} >= {"phi", "m", "layers"}
    assert control_of(page.explorer.views.status.holder) is None
    # One walk names the models of every control on the page, and nothing else.
    names = control_names(doc)
    assert set(names.values()) == set(controls_in(page))
    for m in doc.models:
        if isinstance(m, Slider | Spinner):
            assert names[m.id] == control_of(m) is not None
    assert page.explorer.views.status.holder.id not in names


def test_the_folds_hold_their_controls_and_the_progress_bars_stay_in_view(page):

    unfold(page)
    cards = {card.title: card for card in page.select(pn.Card)}
    assert set(controls_in(cards["More controls"])) == set(FOLDED)
    assert set(controls_in(cards["Fit to data"])) == set(FOLDED_FIT)
    for card in cards.values():  # a running job's bar is never folded away
        assert not any(
            css in ("dem-progress", "ensemble-progress")
            for item in card.select() for css in getattr(item, "css_classes", None) or ())


def test_the_page_passes_bokehs_checks_folded_and_unfolded(page):
    """The room leaves Bokeh's check of each new document off (``session_build.py``):
    the page is checked here instead, as built and with every part put on it."""
    doc = Document()
    doc.add_root(page.get_root(doc))
    for stage in ("built", "unfolded"):
        issues = check_integrity(list(doc.models))
        assert issues.error == [], (stage, issues.error)
        # The one warning: the empty boxes that hold the controls put on the page later.
        assert {issue.code for issue in issues.warning} <= {EMPTY_LAYOUT.code}, stage
        unfold(page)


def test_no_part_of_the_page_needs_the_browsers_module_loader(page):
    """An ES-module component (Panel's ``JSComponent``) makes every page start
    es-module-shims in the browser, about a tenth of its first paint: the page's own
    scripted parts are ``ReactiveHTML`` (``app.a11y``, ``app.views.status``)."""
    from panel.models.esm import ReactiveESM

    doc = _document_of(page)
    unfold(page)
    assert not [m for m in doc.models if isinstance(m, ReactiveESM)]
    assert any(type(m).__name__ == "ReactiveHTML" and "aria-live" in str(m.html)
               for m in doc.models)  # the status line is among them


def test_every_controls_help_is_on_the_page_with_its_label_as_one_element(page):
    """Each control's help is in its label's own element, after its "?" (``app.helptip``),
    not in a tooltip model of its own: Panel's ``TooltipIcon`` was three Bokeh models a
    control, beside its label's and its row's."""
    import html

    from bokeh.models import Div
    from panel.models.markup import HTML

    from app.about import help_text
    from app.page import widget_label

    doc = _document_of(page)
    unfold(page)
    # A Bokeh Div's html, and a Panel HTML pane's (which its model holds escaped).
    texts = [m.text for m in doc.models if isinstance(m, Div)]
    texts += [html.unescape(m.text) for m in doc.models if isinstance(m, HTML)]
    for name in controls(page):
        words = help_text(name)
        if words is None:
            continue
        holding = [t for t in texts if html.escape(words) in t]
        assert len(holding) == 1, name
        if name not in ("ensemble", "dem", "dem3d", "fit_eps"):  # a checkbox has its own
            label = html.escape(widget_label(page.explorer, name))
            assert label in holding[0].split('class="help-icon"')[0], name
        # Under the silo's plot, near the screen's bottom edge, the words open upwards.
        assert ('class="labelled above"' in holding[0]) == (name in SILO_CONTROLS), name
    assert not [m for m in doc.models if type(m).__name__ == "TooltipIcon"]
