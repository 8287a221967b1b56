"""The behaviours of Panel and Bokeh that ``app/panel_workarounds.py`` works around.

Each test fails when a release changes the behaviour under a workaround; a strict xfail
marks a behaviour whose fix would make the workaround unnecessary (it then passes,
and the strict xfail fails, naming the workaround to remove).
"""

from __future__ import annotations

import asyncio
import gc
import logging
import weakref
from concurrent.futures import ThreadPoolExecutor

import panel as pn
import pytest
from bokeh.document import Document
from bokeh.models import Slider
from bokeh.protocol.messages.patch_doc import patch_doc
from bokeh.server.session import ServerSession
from panel.io.state import set_curdoc

from app import panel_workarounds as pw
from app.page import parts


class FakeDoc:
    """A served document as ``Syncable._server_change`` sees it: it only schedules."""

    session_context = True

    def __init__(self) -> None:
        self.timeouts: list[int] = []

    def add_timeout_callback(self, callback: object, timeout: int) -> None:
        self.timeouts.append(timeout)


def live_slider_part() -> pn.widgets.Widget:
    slider = pw.LiveFloatSlider(start=0.0, end=1.0, value=0.5, fixed_start=0.0, fixed_end=1.0)
    return next(w for w in parts(slider)
                if isinstance(w, pw.Live) and isinstance(w, pn.widgets.FloatSlider))


@pytest.fixture
def quiet_panel(caplog: pytest.LogCaptureFixture) -> None:
    """Panel logs a refused value as an exception before it re-raises it."""
    caplog.set_level(logging.CRITICAL, logger="panel")


def test_panel_debounces_a_browser_change_and_a_live_widget_waits_less():
    """``_debounce``: Panel schedules a change from the browser that many ms later."""
    for widget, wait in ((pn.widgets.FloatSlider(), 50), (live_slider_part(), 5)):
        doc = FakeDoc()
        try:
            widget._server_change(doc, "ref", None, "value", 0.5, 0.75)
        finally:
            pn.state._change_callbacks.pop(doc, None)
        assert doc.timeouts == [wait], type(widget).__name__
    assert pw.LIVE_DEBOUNCE_MS < pn.widgets.FloatSlider._debounce


def test_panel_raises_a_value_a_widget_refuses_and_a_live_widget_hands_it_on(quiet_panel):
    """``_process_events``: Panel re-raises what the widget's parameters refuse."""
    with pytest.raises(ValueError):
        pn.widgets.IntInput(value=1)._process_events({"value": "abc"})
    got = []
    live = pw.LiveIntInput(value=1)
    live.on_refused = lambda widget, events: got.append((widget, events))
    live._process_events({"value": "abc"})
    assert got == [(live, {"value": "abc"})] and live.value == 1
    with pytest.raises(ValueError):  # with nobody to tell, it still raises
        pw.LiveIntInput(value=1)._process_events({"value": "abc"})


def test_a_live_widget_holds_what_its_change_sets_off():
    """``_process_events``: the changes a browser event makes go out in one message."""
    held = []
    live = pw.LiveIntInput(value=1)
    doc = Document()
    live.param.watch(lambda e: held.append(doc.callbacks.hold_value), "value")
    with set_curdoc(doc):
        live._process_events({"value": 2})
    assert held == ["combine"]
    assert doc.callbacks.hold_value is None  # and are sent once it is done


def test_an_editable_slider_builds_its_parts_from_the_classes_it_names():
    """``_slider_widget`` / ``_input_widget``: the parts are live, so the whole slider is."""
    kinds = ((pw.LiveFloatSlider, pn.widgets.FloatSlider, pn.widgets.FloatInput),
             (pw.LiveIntSlider, pn.widgets.IntSlider, pn.widgets.IntInput))
    for cls, slider_type, input_type in kinds:
        inner = parts(cls(start=0, end=10, value=1, fixed_start=0, fixed_end=10))[1:]
        assert len(inner) == 2 and all(isinstance(part, pw.Live) for part in inner)
        assert {type(part).__mro__[2] for part in inner} == {slider_type, input_type}


def _page_with_a_slider() -> tuple[weakref.ref, pn.Column]:
    slider = pn.widgets.EditableFloatSlider(start=0.0, end=1.0, value=0.5)
    return weakref.ref(slider), pn.Column(slider)


@pytest.mark.xfail(strict=True, reason="Panel 1.9 keeps every jscallback source in "
                   "Callback.registry: remove panel_workarounds.forget_links once this passes")
def test_panel_lets_go_of_an_editable_slider_nothing_holds():
    slider, page = _page_with_a_slider()
    del page
    gc.collect()
    assert slider() is None


def test_forget_links_lets_go_of_an_editable_slider():
    slider, page = _page_with_a_slider()
    pw.forget_links(page)
    del page
    gc.collect()
    assert slider() is None


def _patch(model_id: str, value: object) -> patch_doc:
    content = {"events": [{"kind": "ModelChanged", "model": {"id": model_id}, "attr": "value",
                           "new": value}]}
    return patch_doc({"msgid": "1", "msgtype": "PATCH-DOC"}, {}, content)


def test_bokeh_raises_a_value_of_the_wrong_type_in_a_patch_and_the_guard_tells(monkeypatch):
    """``ServerSession._handle_patch``: the refusal raises there, and only there."""
    pw.install_patch_guard()
    guarded = ServerSession._handle_patch
    assert guarded.granpack_guard
    pw.install_patch_guard()  # once per process
    assert ServerSession._handle_patch is guarded
    original = guarded.__wrapped__  # Bokeh's own

    def refuse(handler) -> tuple[list, list, Slider]:
        """Apply a patch with a string for a slider's value through ``handler``."""
        doc = Document()
        slider = Slider(start=0, end=10, value=1)
        doc.add_root(slider)
        later: list = []
        monkeypatch.setattr(doc, "add_next_tick_callback", later.append)
        told: list = []
        pw.on_refused_patch(doc, lambda model, attr, value: told.append((model, attr, value)))

        async def apply() -> None:
            session = ServerSession("s", doc)
            try:
                with pytest.raises(ValueError):
                    await handler(session, _patch(slider.id, "abc"), None)
                for callback in later:  # on the document's thread
                    callback()
            finally:
                session.destroy()

        # A loop of its own, on a thread of its own: the browser tests' driver holds a
        # running loop on this thread for the whole session.
        with ThreadPoolExecutor(1) as pool:
            pool.submit(asyncio.run, apply()).result()
        return later, told, slider

    later, told, _ = refuse(original)
    assert later == told == []  # Bokeh itself tells nobody
    later, told, slider = refuse(guarded)
    assert len(later) == 1 and told == [(slider, "value", "abc")]
