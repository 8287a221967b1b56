"""Every place the explorer reaches into Panel's or Bokeh's private parts, and why.

Each touch is a workaround for one behaviour of Panel 1.9 / Bokeh 3.9 that the explorer
cannot change through a public API; ``tests/test_app_panel_workarounds.py`` checks
each behaviour, so that a release that changes it fails a test instead of silently
breaking the page (a strict xfail marks those the release should make unnecessary).

- ``_debounce``: Panel waits 50 ms after a change from the browser before it handles
  it, to gather the moves of a drag. The explorer needs no such wait: moves that arrive
  while a redraw runs are gathered anyway and only the last one is drawn.
- ``_process_events``: Panel sends each change a handler makes (the number box beside
  a slider, then the redraw) as a message of its own; held, they reach the browser
  together, to be painted together. And a value the widget's own parameters refuse
  raises here, where Panel only logs it; caught, the person is told why.
- ``_slider_widget`` / ``_input_widget``: the classes an editable slider builds its
  slider and its number box from; the only way to give those two the behaviour above.
- ``Callback.registry``: Panel keeps every ``jscallback`` source in a class-wide
  registry whose values hold the callback's arguments; an editable slider's box is
  such a source with its own slider as argument, which holds the box again through its
  watchers, so the key never dies, nor the explorer its watchers hold.
- ``ServerSession._handle_patch``: a value of the wrong type sent over the websocket is
  refused by Bokeh's typed properties while the patch is applied; Bokeh logs it and
  answers the browser with an error, but nobody tells the person at the screen, and
  the browser's widget keeps the refused value.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from functools import wraps
from typing import Any

import panel as pn
from bokeh.document import Document
from bokeh.model import Model
from bokeh.server.session import ServerSession
from panel.links import Callback

#: ms a live widget waits before handling a change from the browser (Panel: 50).
LIVE_DEBOUNCE_MS = 5

#: Told of a value a widget's own parameters refused: (widget, {property: value}).
OnRefused = Callable[[pn.widgets.Widget, dict[str, Any]], None]


class Live:
    """A widget that handles a change from the browser at once, answers it in one
    message, and hands a value its parameters refuse to :attr:`on_refused`."""

    _debounce = LIVE_DEBOUNCE_MS
    on_refused: OnRefused | None = None

    def _process_events(self, events: dict[str, Any]) -> None:
        with pn.io.hold():
            try:
                super()._process_events(events)  # type: ignore[misc]
            except (TypeError, ValueError, IndexError, KeyError):
                if self.on_refused is None:
                    raise
                self.on_refused(self, events)  # type: ignore[arg-type]


class LiveFloatInput(Live, pn.widgets.FloatInput):
    pass


class LiveIntInput(Live, pn.widgets.IntInput):
    pass


class LiveButtons(Live, pn.widgets.RadioButtonGroup):
    pass


class _LiveFloatSliderPart(Live, pn.widgets.FloatSlider):
    pass


class _LiveIntSliderPart(Live, pn.widgets.IntSlider):
    pass


class LiveFloatSlider(pn.widgets.EditableFloatSlider):
    """A slider with a box to type a value in, both :class:`Live`."""

    _slider_widget = _LiveFloatSliderPart
    _input_widget = LiveFloatInput


class LiveIntSlider(pn.widgets.EditableIntSlider):
    """The whole-number :class:`LiveFloatSlider`."""

    _slider_widget = _LiveIntSliderPart
    _input_widget = LiveIntInput


def forget_links(page: pn.viewable.Viewable) -> None:
    """Take the widgets of ``page`` out of Panel's registry of JS callbacks, so that
    a closed session's page and everything its watchers hold can be collected."""
    for widget in page.select(pn.widgets.Widget):
        Callback.registry.pop(widget, None)


# -- values Bokeh refuses in a patch from the browser ----------------------------------------

#: Per document: what to do with a value Bokeh refused, (model, attribute, value).
_refusers: weakref.WeakKeyDictionary[Document, Callable[[Model, str, object], None]] = (
    weakref.WeakKeyDictionary()
)


def on_refused_patch(doc: Document,
                     handler: Callable[[Model, str, object], None] | None) -> None:
    """Have ``handler`` told of every value Bokeh refuses in a patch to ``doc`` (None:
    no more); needs :func:`install_patch_guard`."""
    if handler is None:
        _refusers.pop(doc, None)
    else:
        _refusers[doc] = handler


def _refused_patch(doc: Document, content: dict[str, Any]) -> None:
    handler = _refusers.get(doc)
    if handler is None:
        return
    for event in content.get("events", ()):
        if event.get("kind") != "ModelChanged":
            continue
        model = doc.get_model_by_id(event.get("model", {}).get("id", ""))
        if model is not None:
            handler(model, event.get("attr", ""), event.get("new"))


def install_patch_guard() -> None:
    """Route values that Bokeh's typed properties refuse to the document's handler
    (:func:`on_refused_patch`), on the document's thread; once per process."""
    original = ServerSession._handle_patch
    if getattr(original, "granpack_guard", False):
        return

    @wraps(original)
    async def guarded(self: ServerSession, message: Any, connection: Any) -> Any:
        try:
            return await original(self, message, connection)
        except (TypeError, ValueError):
            doc, content = self.document, message.content
            doc.add_next_tick_callback(lambda: _refused_patch(doc, content))
            raise  # Bokeh still logs it and answers the browser with an error

    guarded.granpack_guard = True  # type: ignore[attr-defined]
    ServerSession._handle_patch = guarded  # type: ignore[method-assign]
