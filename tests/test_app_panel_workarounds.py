"""The behaviours of Panel and Bokeh that ``app/panel_workarounds.py`` works around.

Each test fails when a release changes the behaviour under a workaround; a strict xfail
marks a behaviour whose fix would make the workaround unnecessary (it then passes,
and the strict xfail fails, naming the workaround to remove).
"""

from __future__ import annotations

import asyncio
import gc
import json
import logging
import sys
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
from app.controls import parts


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


class Answers:
    """A connection as the patch guard answers through it."""

    def error(self, message: object, text: str) -> tuple[str, str]:
        assert sys.exc_info()[0] is None  # made outside the except block: no traceback
        return ("ERROR", text)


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
                if handler is original:
                    with pytest.raises(ValueError):
                        await handler(session, _patch(slider.id, "abc"), None)
                else:  # answered with a short error, no traceback
                    reply = await handler(session, _patch(slider.id, "abc"), Answers())
                    assert reply == ("ERROR", "refused")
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


# -- the room's guards: each Bokeh/Panel behaviour they stand in front of ------------------

def test_bokeh_deserialises_a_typed_array_of_a_patch_and_the_guard_drops_it():
    """``WSHandler.on_message``: Bokeh's receiver decodes a message's content whole, typed
    arrays included, before anything of the app sees it; the guard reads it first."""
    from bokeh.models import ColumnDataSource
    from bokeh.protocol import Protocol
    from bokeh.protocol.receiver import Receiver

    from app import guards

    doc = Document()
    source = ColumnDataSource(data={"x": [1]})
    doc.add_root(source)
    event = {"kind": "ModelChanged", "model": {"id": source.id}, "attr": "made_up", "new": {
        "type": "ndarray", "shape": [2], "dtype": "<U5", "order": "little",
        "array": {"type": "bytes", "data": "AAAA"}}}
    content = json.dumps({"events": [event]})

    async def assemble():
        receiver = Receiver(Protocol())
        for frame in (json.dumps({"msgid": "1", "msgtype": "PATCH-DOC"}), "{}", content):
            message = await receiver.consume(frame)
        return message

    # Bokeh assembles it, whatever it holds; on a loop and thread of its own, as above.
    with ThreadPoolExecutor(1) as pool:
        message = pool.submit(asyncio.run, assemble()).result()
    assert message.content["events"][0]["new"]["type"] == "ndarray"
    patch = guards.read_patch(json.loads(content), doc)
    assert patch.events == [] and patch.dropped


def test_the_message_guard_wraps_bokehs_own_on_message_once():
    from bokeh.server.views.ws import WSHandler

    pw.install_message_guard()
    guarded = WSHandler.on_message
    assert guarded.granpack_guard
    pw.install_message_guard()
    assert WSHandler.on_message is guarded
    # The receiver the guard stands in front of is still made where Bokeh makes it.
    import inspect
    assert "Receiver(protocol)" in inspect.getsource(WSHandler._async_open.__wrapped__
                                                     if hasattr(WSHandler._async_open,
                                                                "__wrapped__")
                                                     else WSHandler._async_open)


def test_bokeh_makes_a_session_in_session_handler_get_session_for_both_page_handlers():
    """``SessionHandler.get_session``: Panel's page and Bokeh's autoload.js both make
    their session there, so one wrapper guards both."""
    from bokeh.server.views.autoload_js_handler import AutoloadJsHandler
    from bokeh.server.views.session_handler import SessionHandler
    from panel.io.server import DocHandler

    pw.install_session_doors()
    guarded = SessionHandler.get_session
    assert guarded.granpack_guard
    assert AutoloadJsHandler.get_session is guarded  # not overridden
    assert issubclass(DocHandler, SessionHandler)
    import inspect
    assert "super().get_session()" in inspect.getsource(DocHandler.get_session)


def test_panel_imports_the_module_a_components_url_names_and_the_guard_does_not():
    """``ComponentResourceHandler.parse_url_path``: Panel imports ``<module>`` first."""
    import inspect

    from panel.io.server import ComponentResourceHandler
    from tornado.web import HTTPError

    original = ComponentResourceHandler.parse_url_path
    original = getattr(original, "__wrapped__", original)
    assert "importlib.import_module(mod)" in inspect.getsource(original)
    pw.install_component_guard()
    handler = object.__new__(ComponentResourceHandler)
    with pytest.raises(HTTPError) as refused:
        ComponentResourceHandler.parse_url_path(handler, "not_a_loaded_module_x/C/__css__/a")
    assert refused.value.status_code == 404
    assert "not_a_loaded_module_x" not in sys.modules


def test_panel_keeps_onload_callbacks_of_a_page_never_drawn_and_forget_onload_drops_them():
    """``state._onload``: weakly keyed by a document its own callbacks hold."""
    doc = Document()
    slider = Slider(start=0, end=10, value=1)
    doc.add_root(slider)
    pn.state._onload[doc] = [(lambda model=slider: model.value, False)]  # as onload keeps it
    held = weakref.ref(doc)
    del doc, slider
    gc.collect()
    assert held() is not None  # the weak key is held by its own value
    pw.forget_onload(held())
    gc.collect()
    assert held() is None


def test_panel_logs_a_refused_value_with_its_traceback_and_a_live_widget_does_not(caplog):
    """``panel.reactive``: Panel logs ``Callback failed`` with the exception first."""
    caplog.set_level(logging.INFO)
    logging.getLogger("panel.reactive").addHandler(caplog.handler)  # Panel's own: no propagation
    with pytest.raises(ValueError):
        pn.widgets.IntInput(value=1)._process_events({"value": "abc"})
    assert any(r.getMessage().startswith("Callback failed") and r.exc_info
               for r in caplog.records)
    caplog.clear()
    live = pw.LiveIntInput(value=1)
    live.on_refused = lambda widget, events: None
    live._process_events({"value": "abc"})
    assert not any(r.exc_info for r in caplog.records)
    logging.getLogger("panel.reactive").removeHandler(caplog.handler)


def test_a_live_widget_hands_on_an_overflowing_value():
    """int(inf) raises OverflowError, not ValueError, inside Panel."""
    got = []
    live = pw.LiveIntInput(value=1)
    live.on_refused = lambda widget, events: got.append(events)
    live._process_events({"value": float("inf")})
    assert got == [{"value": float("inf")}] and live.value == 1
