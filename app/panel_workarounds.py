"""Every place the explorer reaches into Bokeh's or Panel's private parts, and why.

Three methods of Bokeh's and Panel's servers are wrapped, once per process, because no
public API lets an app see a request before they act on it. Each has a served test of
the behaviour it needs (``tests/serving/test_panel_behaviours.py``,
``tests/serving/test_hostile.py``), which fails when a release changes that behaviour:

- ``WSHandler.on_message`` (Bokeh): Bokeh assembles a message from any number of frames
  and deserialises whatever it holds (typed arrays, buffers, new roots, any attribute)
  before anything of the app can look at it; the one place to refuse a message that no
  page sends, to refuse a value past a control's bounds in the explorer's words, and to
  pace a session's patches, is before its frames reach Bokeh's receiver. ``guards.py``
  reads the frames and decides what passes. Tested: a typed array, binary buffers, new
  roots are refused; a flood of moves and a burst of clicks are paced.
- ``SessionHandler.get_session`` (Bokeh): Bokeh makes a session for every GET of the page
  or of ``autoload.js``, from any address, with no Host check and no cap; this is where
  Bokeh makes one, for both, and where sessions are made one at a time, so that a class's
  page requests let the open sessions' messages through. Tested: a fifth session from
  one address gets 429, a page for another Host 403; a ping is answered between the
  pages of ten requests sent together.
- ``ComponentResourceHandler.parse_url_path`` (Panel): Panel's ``/components/<module>/``
  route imports whatever module the URL names; only modules already loaded are served.
  Tested: such a URL for a module not loaded gets 404 and the module is not imported.

Two functions set what Panel keeps of a session's document, for a page built on the
build worker after its session exists (``session_build.py``): :func:`local_stylesheets`
(Panel's ``LOCAL_DIST`` and the document's ``dist_url`` template variable) and
:func:`claim_for_thread` (Panel's table of each document's thread). Tested: every
stylesheet of a page is the server's own, and a finished ensemble reaches its page.

Everything else is public: the server's settings (``room.py``), the session lifecycle
(``Document.on_session_destroyed``, ``DocumentReady``), ``param.watch`` and
``pn.io.hold``. Two other kinds of knowledge of Bokeh's insides each live in one place:
its wire protocol in ``guards.py`` and the BokehJS calls of the PNG export in
``views/picture.py``; its CSS class names are in ``bokeh_css.py``.
"""

from __future__ import annotations

import asyncio
import sys
import weakref
from collections.abc import Callable
from functools import wraps
from typing import Any

from bokeh.application.handlers.handler import Handler
from bokeh.document import Document
from bokeh.events import DocumentReady
from bokeh.model import Model
from bokeh.server.session import ServerSession
from bokeh.server.util import check_allowlist
from bokeh.server.views.session_handler import SessionHandler
from bokeh.server.views.ws import WSHandler
from panel.io.resources import LOCAL_DIST
from panel.io.server import ComponentResourceHandler
from panel.io.state import set_curdoc, state
from tornado.ioloop import IOLoop
from tornado.web import HTTPError

from . import guards

log = guards.log  # through serving's handler

# -- values refused before Bokeh reads them -----------------------------------------------

#: Per document: what to do with a value the guard refused, (model, attribute, value).
#: A handler with a ``takes(model, attr, value)`` method also bounds what gets through.
_refusers: weakref.WeakKeyDictionary[Document, Callable[[Model, str, object], None]] = (
    weakref.WeakKeyDictionary()
)


def on_refused_patch(doc: Document,
                     handler: Callable[[Model, str, object], None] | None) -> None:
    """Have ``handler`` told of every value the message guard refuses for ``doc`` (None:
    no more)."""
    if handler is None:
        _refusers.pop(doc, None)
    else:
        _refusers[doc] = handler


def refuse_later(doc: Document, model: Model, attr: str, value: object) -> None:
    """Hand a refused value to ``doc``'s handler, on the document's thread."""
    handler = _refusers.get(doc)
    if handler is not None:
        doc.add_next_tick_callback(lambda: handler(model, attr, value))


def _takes(doc: Document) -> guards.Takes | None:
    return getattr(_refusers.get(doc), "takes", None)


# -- the websocket: only what a page sends ----------------------------------------------------

#: Per document: its gate (one patch at a time, whichever connection sends it).
_gates: weakref.WeakKeyDictionary[Document, guards.Gate] = weakref.WeakKeyDictionary()


class _Connection:
    """What the guard knows of one websocket: its reader, and whether it is done."""

    def __init__(self) -> None:
        self.reader = guards.Reader()
        self.first = True  # no message of this connection has been read yet
        self.closed = False
        self.lock = asyncio.Lock()


def _feed(handler: WSHandler, original: Callable[..., Any], frames: list[str]) -> None:
    """Hand a message's frames to Bokeh's own ``on_message``, one message at a time."""
    state: _Connection = handler.granpack_guard_state  # type: ignore[attr-defined]

    async def feed() -> None:
        async with state.lock:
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
            if via is not None and patch.events:
                _feed(via, original, guards.patch_frames(patch))

        def last_cost() -> float:
            held = doc_ref()
            return cost(held) if held is not None else 0.0

        gate = _gates[doc] = guards.Gate(send, IOLoop.current().call_later, last_cost)
    gate.via = weakref.ref(handler)  # type: ignore[attr-defined]
    return gate


def install_message_guard(cost: Callable[[Document], float] = lambda doc: 0.0) -> None:
    """Let only what a page sends reach Bokeh (``guards.Reader``, ``guards.read_patch``),
    and a session's patches one at a time through its :class:`guards.Gate` (``cost(doc)``:
    the seconds of the document's last redraw); once per process."""
    original = WSHandler.on_message
    if getattr(original, "granpack_guard", False):
        return

    @wraps(original)
    async def guarded(self: WSHandler, fragment: str | bytes) -> None:
        state: _Connection | None = getattr(self, "granpack_guard_state", None)
        if state is None:
            state = self.granpack_guard_state = _Connection()  # type: ignore[attr-defined]
        if state.closed:
            return
        try:
            message = state.reader.read(fragment)
            if message is None:
                return
            connection = self.connection
            if connection is None:
                raise guards.Refused("a message before the session was open")
            if state.first and connection.session.connection_count > 1:
                # A page holds one connection to its session; a second shares its scene.
                raise guards.Refused("a second connection to one session")
            state.first = False
            if message.msgtype != "PATCH-DOC":
                _feed(self, original, message.frames())
                return
            doc = connection.session.document
            patch = guards.read_patch(message.content, doc, _takes(doc))
            for dropped in patch.dropped:
                log.info("granpack: dropped %s", guards.short(dropped))
            for model, attr, value in patch.refused:
                log.info("granpack: refused %s = %s", attr, guards.short(value, 80))
                refuse_later(doc, model, attr, value)
            if patch.events:
                _gate(self, original, doc, cost).offer(patch)
        except guards.Refused as exc:
            state.closed = True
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


#: This process's sessions whose page has been drawn, by id: the address that opened
#: each, and the session (weakly). One whose websocket has since gone (its tab closed or
#: reloaded) waits only for Bokeh to free it (:meth:`guards.Doors.admit`).
_drawn: dict[str, tuple[str, weakref.ref[ServerSession]]] = {}


def _gone(address: str) -> int:
    """How many of this process's sessions of ``address`` have lost their drawn page."""
    return sum(1 for owner, ref in list(_drawn.values())
               if owner == address and (session := ref()) is not None
               and session.connection_count == 0)


def _mark_drawn(session: ServerSession, address: str) -> None:
    """Note ``session`` in :data:`_drawn` once BokehJS says its page is drawn."""
    def ready(event: DocumentReady) -> None:
        _drawn[session_id] = (address, ref)

    session_id, ref = session.id, weakref.ref(session)
    session.document.on_event(DocumentReady, ready)


def _free_place(session_context: Any) -> None:
    _drawn.pop(session_context.id, None)
    doors.closed(session_context.id)


class JoinedSessions(Handler):
    """In a room of several processes: a session this process makes for a websocket
    whose page another process made is counted as that one (``Doors.joined``) and
    freed when destroyed here. Public API: a Bokeh application handler, whose
    ``on_session_created`` Bokeh awaits for every session it makes."""

    async def on_session_created(self, session_context: Any) -> None:
        if session_context.id in doors.owners or not doors.joined(session_context.id):
            return  # a page's own session (the doors count it) or one no page made

        async def free_when_destroyed(doc: Document) -> None:
            doc.on_session_destroyed(_free_place)

        await session_context.with_locked_document(free_when_destroyed)
        log.info("granpack: session %s joined here; its page was made by another process",
                 session_context.id)

    def modify_document(self, doc: Document) -> None:
        """Nothing: the page is built by the application's other handlers."""


#: s: the event loop's time left to the open sessions before each new session is made.
MAKE_GAP_S = 0.02


def install_session_doors() -> None:
    """Make a session for a page only when its Host is the server's own address (as
    allowed for websockets) and the caps of :data:`doors` allow; once per process.

    A session counts from when it is made until Bokeh destroys it (its document's
    ``on_session_destroyed``); once its page was drawn and its websocket has gone, only
    against twice the cap of its address (``guards.Doors.admit``).

    Sessions are made one at a time, each in a turn of the event loop of its own: a class
    whose 20 page requests arrive together would otherwise have them all made back to
    back (each 30-60 ms of the loop, its frame and its HTML), while the open sessions'
    messages wait behind them all. One at a time, an open session's message is handled
    after the page being made, not after the twentieth."""
    original = SessionHandler.get_session
    if getattr(original, "granpack_guard", False):
        return
    one_at_a_time = asyncio.Lock()

    @wraps(original)
    async def guarded(self: SessionHandler) -> ServerSession:
        if not check_allowlist(self.request.host.lower(), self.application.websocket_origins):
            log.info("granpack: refused a page for Host %s", guards.short(self.request.host, 80))
            raise HTTPError(403, reason="unknown host")
        if not _same_site(self.request.headers):
            log.info("granpack: refused a page asked for by another site")
            raise HTTPError(403, reason="asked for by another site")
        address = self.request.remote_ip or "?"
        try:
            doors.admit(address, _gone(address))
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
            async with one_at_a_time:
                # The requests that came with this one wait for the lock, and what else
                # arrived meanwhile (a slider's move and its redraw) goes first.
                await asyncio.sleep(MAKE_GAP_S)
                session = await original(self)
        except BaseException:
            doors.failed(address)
            raise
        if session.id not in doors.owners:  # a new session, not one asked for again
            session.document.on_session_destroyed(_free_place)
            _mark_drawn(session, address)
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


# -- Panel's stylesheets, for a page built before (or without) its HTML ----------------------

def local_stylesheets(doc: Document) -> None:
    """Have the models Panel makes for ``doc`` take its stylesheets from this server.

    Panel gives each model the stylesheets of its CDN and points them at the server's
    copies (``static/extensions/panel/``) from the document's ``dist_url`` template
    variable, which its page handler sets when it writes the page's HTML. A page built
    without that HTML first (made for a websocket in another process of the room, or
    built while its HTML is written) would load them from the CDN: from nowhere, for a
    class without the internet. The value is the page handler's own."""
    with set_curdoc(doc):
        rel_path = state.rel_path
    doc.template_variables.setdefault(
        "dist_url", f"{rel_path}/{LOCAL_DIST}" if rel_path else LOCAL_DIST)


# -- the thread Panel takes a document to be served from ----------------------------------------

def claim_for_thread(doc: Document, thread_id: int) -> None:
    """Have Panel take ``doc`` to be served from thread ``thread_id`` (the event loop's).

    Panel notes the thread that last put a page into a served document
    (``state._thread_id_``, set by ``server_doc``), and from any other thread it defers a
    change to the next tick and refuses ``pn.io.unlocked``. A page built on the build
    worker after its session exists would leave the worker noted, and every redraw on
    the loop would then be taken for one from a foreign thread: a finished ensemble's
    band, sent under ``unlocked``, would not reach the page. Tested by
    ``tests/serving/test_sessions.py::test_two_sessions_keep_their_own_scenes``.
    """
    state._thread_id_[doc] = thread_id
