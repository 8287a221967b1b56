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
- ``state._onload``: Panel keeps a session's ``pn.state.onload`` callbacks until its page
  says it is drawn, keyed weakly by the document the callbacks themselves hold; a page
  loaded but never connected (a reload, a hostile client) thus keeps its session's
  explorer for as long as the server runs.
- ``ServerSession._handle_patch``: a value of the wrong type sent over the websocket is
  refused by Bokeh's typed properties while the patch is applied; Bokeh logs it with a
  traceback and the whole message and answers the browser with the traceback, but
  nobody tells the person at the screen, and the browser's widget keeps the refused
  value. (The message guard below refuses such values first; this is the fallback.)
- ``WSHandler.on_message``: Bokeh assembles a message from any number of frames and
  deserialises whatever it holds (typed arrays, buffers, new roots, any attribute)
  before anything of the app can look at it; the one place to refuse a message that no
  page sends, and to pace a session's patches, is before its fragments reach Bokeh's
  receiver (``guards.py`` decides what passes).
- ``SessionHandler.get_session``: Bokeh makes a session for every GET of the page or of
  ``autoload.js``, from any address, with no Host check and no cap; this is where Bokeh
  makes one, for both.
- ``ComponentResourceHandler.parse_url_path``: Panel's ``/components/<module>/...`` route
  imports whatever module the URL names; only modules already loaded are served.
- Panel's ``panel.reactive`` logger: a value a live widget refuses is logged by Panel as
  an exception with its traceback before it is re-raised; the explorer logs one line.
"""

from __future__ import annotations

import asyncio
import contextvars
import json
import logging
import sys
import weakref
from collections.abc import Callable
from functools import wraps
from typing import Any

import panel as pn
from bokeh.document import Document
from bokeh.model import Model
from bokeh.server.session import ServerSession
from bokeh.server.util import check_allowlist
from bokeh.server.views.session_handler import SessionHandler
from bokeh.server.views.ws import WSHandler
from panel.io.server import ComponentResourceHandler
from panel.links import Callback
from tornado.ioloop import IOLoop
from tornado.web import HTTPError

from . import guards

log = logging.getLogger("granpack.serving.guards")  # through serving's handler

#: ms a live widget waits before handling a change from the browser (Panel: 50).
LIVE_DEBOUNCE_MS = 5

#: Told of a value a widget's own parameters refused: (widget, {property: value}).
OnRefused = Callable[[pn.widgets.Widget, dict[str, Any]], None]


#: Set while a live widget with a refusal handler processes a browser event.
_handled: contextvars.ContextVar[bool] = contextvars.ContextVar("granpack_handled",
                                                                default=False)


class _DropHandledFailure(logging.Filter):
    """Drops Panel's traceback of a value a live widget hands to its refusal handler."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not (_handled.get() and record.getMessage().startswith("Callback failed"))


logging.getLogger("panel.reactive").addFilter(_DropHandledFailure())

#: What a widget's parameters raise for a value they refuse (int(inf) is an OverflowError).
REFUSALS = (TypeError, ValueError, IndexError, KeyError, OverflowError)


class Live:
    """A widget that handles a change from the browser at once, answers it in one
    message, and hands a value its parameters refuse to :attr:`on_refused`."""

    _debounce = LIVE_DEBOUNCE_MS
    on_refused: OnRefused | None = None

    def _process_events(self, events: dict[str, Any]) -> None:
        with pn.io.hold():
            token = _handled.set(self.on_refused is not None)
            try:
                super()._process_events(events)  # type: ignore[misc]
            except REFUSALS:
                if self.on_refused is None:
                    raise
                log.info("granpack: refused %s", guards.short(events))
                self.on_refused(self, events)  # type: ignore[arg-type]
            finally:
                _handled.reset(token)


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


def forget_onload(doc: Document) -> None:
    """Drop the ``onload`` callbacks of a destroyed session's document that never ran."""
    pn.state._onload.pop(doc, None)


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


def refuse_later(doc: Document, model: Model, attr: str, value: object) -> None:
    """Hand a value Bokeh would refuse to ``doc``'s handler, on the document's thread."""
    handler = _refusers.get(doc)
    if handler is not None:
        doc.add_next_tick_callback(lambda: handler(model, attr, value))


def install_patch_guard() -> None:
    """Route values that Bokeh's typed properties refuse to the document's handler
    (:func:`on_refused_patch`), on the document's thread, with one log line and a short
    error for the browser; once per process."""
    original = ServerSession._handle_patch
    if getattr(original, "granpack_guard", False):
        return

    @wraps(original)
    async def guarded(self: ServerSession, message: Any, connection: Any) -> Any:
        try:
            return await original(self, message, connection)
        except (TypeError, ValueError, AttributeError, KeyError, OverflowError) as exc:
            doc, content = self.document, message.content
            log.info("granpack: refused a patch: %s", guards.short(exc))
            doc.add_next_tick_callback(lambda: _refused_patch(doc, content))
        # Made outside the except block, so that it carries no traceback.
        return connection.error(message, "refused")

    guarded.granpack_guard = True  # type: ignore[attr-defined]
    ServerSession._handle_patch = guarded  # type: ignore[method-assign]


# -- the websocket: only what a page sends ----------------------------------------------------

#: Per document: its gate (one patch at a time, whichever connection sends it).
_gates: weakref.WeakKeyDictionary[Document, guards.Gate] = weakref.WeakKeyDictionary()
#: PULL-DOC-REQs one connection may send: a page sends one, when it connects.
MAX_PULLS = 2


class _Reading:
    """What one connection has read so far of its current message."""

    def __init__(self) -> None:
        self.header: dict[str, Any] | None = None
        self.metadata: str | None = None
        self.size = 0  # characters of the message so far
        self.pulls = 0
        self.first = True  # no message of this connection has been read yet
        self.closed = False
        self.lock = asyncio.Lock()


def _feed(handler: WSHandler, original: Callable[..., Any], frames: list[str]) -> None:
    """Hand a message's frames to Bokeh's own ``on_message``, one message at a time."""
    reading: _Reading = handler.granpack_reading  # type: ignore[attr-defined]

    async def feed() -> None:
        async with reading.lock:
            for frame in frames:
                if handler.ws_connection is None:  # closed while this waited: Bokeh has
                    return  # already let go of its session
                await original(handler, frame)
    IOLoop.current().add_callback(feed)


def _gate(handler: WSHandler, original: Callable[..., Any], doc: Document,
          cost: Callable[[Document], float]) -> guards.Gate:
    """The document's gate, handing patches on through ``handler`` (its newest
    connection)."""
    gate = _gates.get(doc)
    if gate is None:
        doc_ref = weakref.ref(doc)

        def send(patch: guards.Patch) -> None:
            via = gate.via() if gate is not None else None
            if via is None or not patch.events:
                return
            header = {"msgid": guards.new_id(), "msgtype": "PATCH-DOC"}
            _feed(via, original, [json.dumps(header), "{}",
                                  json.dumps({"events": patch.events})])

        def last_cost() -> float:
            held = doc_ref()
            return cost(held) if held is not None else 0.0

        gate = _gates[doc] = guards.Gate(send, IOLoop.current().call_later, last_cost)
    gate.via = weakref.ref(handler)  # type: ignore[attr-defined]
    return gate


def install_message_guard(cost: Callable[[Document], float] = lambda doc: 0.0) -> None:
    """Let only what a page sends reach Bokeh (``guards.read_message``), and a session's
    patches one at a time through its :class:`guards.Gate` (``cost(doc)``: the seconds of
    the document's last redraw); once per process."""
    original = WSHandler.on_message
    if getattr(original, "granpack_guard", False):
        return

    @wraps(original)
    async def guarded(self: WSHandler, fragment: str | bytes) -> None:
        reading: _Reading | None = getattr(self, "granpack_reading", None)
        if reading is None:
            reading = self.granpack_reading = _Reading()  # type: ignore[attr-defined]
        if reading.closed:
            return
        try:
            reading.size = len(fragment) + (reading.size if reading.header is not None else 0)
            if reading.size > guards.MAX_MESSAGE_BYTES:
                raise guards.Refused(f"a message of more than {reading.size:,} characters")
            if reading.header is None:
                reading.header = guards.read_header(fragment)
                return
            if reading.metadata is None:
                if not isinstance(fragment, str) or len(fragment) > guards.MAX_TEXT:
                    raise guards.Refused("metadata past a page's")
                reading.metadata = fragment
                return
            header, reading.header, reading.metadata = reading.header, None, None
            content = guards.read_content(fragment)
            connection = self.connection
            if connection is None:
                raise guards.Refused("a message before the session was open")
            if reading.first and connection.session.connection_count > 1:
                # A page holds one connection to its session; a second shares its scene.
                raise guards.Refused("a second connection to one session")
            reading.first = False
            if header["msgtype"] == "PULL-DOC-REQ":
                reading.pulls += 1
                if reading.pulls > MAX_PULLS:
                    raise guards.Refused(f"{reading.pulls} requests for the whole document")
            if header["msgtype"] != "PATCH-DOC":
                _feed(self, original, [json.dumps(header), "{}", json.dumps(content)])
                return
            doc = connection.session.document
            patch = guards.read_patch(content, doc)
            for dropped in patch.dropped:
                log.info("granpack: dropped %s", guards.short(dropped))
            for model, attr, value in patch.refused:
                log.info("granpack: refused %s = %s", attr, guards.short(value, 80))
                refuse_later(doc, model, attr, value)
            if patch.events:
                _gate(self, original, doc, cost).offer(patch)
        except guards.Refused as exc:
            reading.closed = True
            log.info("granpack: closed a connection that sent %s", guards.short(exc))
            self.close(1008, "refused")

    guarded.granpack_guard = True  # type: ignore[attr-defined]
    WSHandler.on_message = guarded  # type: ignore[method-assign]


# -- who may open a session -------------------------------------------------------------------

#: The one count of sessions by address, for the whole server.
doors = guards.Doors()

ROOM_FULL_PAGE = ("<!doctype html><html><head><meta charset='utf-8'><title>{title}</title>"
                  "</head><body style='font:20px sans-serif;margin:3em'><h1>{title}</h1>"
                  "<p>{reason}.</p></body></html>")


def _same_site(headers: Any) -> bool:
    """Whether the browser says the request is its own (``Sec-Fetch-*``): another site's
    page may link to the explorer (a navigation opens it as usual), but not fetch its
    ``autoload.js`` or frame it to make sessions. Clients that send no such header (not
    a browser) are let through to the caps."""
    site = headers.get("Sec-Fetch-Site", "same-origin")
    if site in ("same-origin", "none"):
        return True
    return (headers.get("Sec-Fetch-Mode") == "navigate"
            and headers.get("Sec-Fetch-Dest", "document") == "document")


def install_session_doors() -> None:
    """Make a session for a page only when its Host is the server's own address (as
    allowed for websockets) and the caps of :data:`doors` allow; once per process."""
    original = SessionHandler.get_session
    if getattr(original, "granpack_guard", False):
        return

    @wraps(original)
    async def guarded(self: SessionHandler) -> ServerSession:
        if not check_allowlist(self.request.host.lower(), self.application.websocket_origins):
            log.info("granpack: refused a page for Host %s", guards.short(self.request.host, 80))
            raise HTTPError(403, reason="unknown host")
        if not _same_site(self.request.headers):
            log.info("granpack: refused a page asked for by another site")
            raise HTTPError(403, reason="asked for by another site")
        address = self.request.remote_ip or "?"
        live = {s.id for c in self.application._applications.values() for s in c.sessions}
        try:
            doors.admit(address, live)
        except guards.RoomFull as full:
            log.info("granpack: refused a session for %s: %s", address, full.reason)
            self.set_status(full.status, reason="The room is full"
                            if full.status == 503 else "Too many tabs")
            self.set_header("Retry-After", "20")
            self.finish(ROOM_FULL_PAGE.format(title="The room is full" if full.status == 503
                                              else "Too many explorers open",
                                              reason=full.reason))
            raise HTTPError(full.status) from None
        try:
            session = await original(self)
        except BaseException:
            doors.failed(address)
            raise
        doors.opened(address, session.id)
        return session

    guarded.granpack_guard = True  # type: ignore[attr-defined]
    SessionHandler.get_session = guarded  # type: ignore[method-assign]


# -- Panel's /components route ----------------------------------------------------------------

def install_component_guard() -> None:
    """Serve ``/components/<module>/...`` only for modules already loaded, so that a URL
    never imports a module (nor runs what importing it does); once per process."""
    original = ComponentResourceHandler.parse_url_path
    if getattr(original, "granpack_guard", False):
        return

    @wraps(original)
    def guarded(self: ComponentResourceHandler, path: str) -> str:
        module = path.split("/", 1)[0]
        if module not in sys.modules:
            raise HTTPError(404, "Module not found")
        return original(self, path)

    guarded.granpack_guard = True  # type: ignore[attr-defined]
    ComponentResourceHandler.parse_url_path = guarded  # type: ignore[method-assign]
