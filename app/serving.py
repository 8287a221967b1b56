"""Serving the explorer to a room: one explorer per session, refused values, clean-up.

Every browser tab is a Bokeh session with a document and an :class:`Explorer` of its
own, built when the tab opens on the build worker (``session_build.py``), off the event
loop; nothing of a scene is shared between sessions. :func:`attach` ties an explorer to
its session: its ensembles run on the shared worker pool and come back on the session's
thread, and when Bokeh destroys the session (the tab closed, then
``--unused-session-lifetime`` passed) the explorer drops its arrays at once, so that
the memory is back even while something still holds the explorer. The server logs how
many explorers are still alive after each clean-up.

Values reach the server in two layers. The room's message guard reads every value a
page sends before Bokeh does: one of the wrong type (a string for a number) or past the
bounds of its control's parameter (m = 1e9, inf) goes to the session's refusal handler
(``controls.guard``), which has the explorer say why, in the words of
:meth:`Scene.check`, and puts the control back; nothing reaches Panel's widgets that
they would refuse. A value within the bounds that the model refuses (a combination past
its limits) is refused by the explorer itself, the same way.

Before any of that, :func:`install_room_guards` makes the server take only what a page
sends (``guards.py``): a message no page sends closes its connection, a session's patches
go through one at a time, paced by the cost of its last redraw, and a page is served
only for the server's own Host and within the caps on sessions per address and in all.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import gc
import logging
import math
import os
import sys
import time
import weakref
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any

import panel as pn
from bokeh.core.property.descriptors import UnsetValueError
from bokeh.document import Document
from bokeh.events import DocumentReady
from bokeh.model import Model
from panel.io.state import set_curdoc
from tornado.ioloop import IOLoop

from . import panel_workarounds
from .background import JobRunner
from .panel_workarounds import on_refused_patch

if TYPE_CHECKING:
    from bokeh.application import Application

    from .explorer import Explorer

log = logging.getLogger("granpack.serving")
if not log.handlers:  # ``panel serve`` configures only Bokeh's own logger
    _handler = logging.StreamHandler(sys.stderr)
    # The process id: with --num-procs each serving process counts its own sessions.
    _handler.setFormatter(logging.Formatter("%(asctime)s %(process)d %(message)s"))
    log.addHandler(_handler)
    log.setLevel(logging.INFO)
    log.propagate = False

#: Seconds the room must be quiet (no session closed, made or built, no page waiting
#: for its build, and no picture redrawn) before the explorers still alive are counted,
#: and at most COUNT_WITHIN after the first close not yet counted (:class:`Counts`).
COUNT_AFTER, COUNT_WITHIN = 2.0, 300.0
#: Explorers of sessions not yet destroyed (weak: a destroyed one must be collectable).
_alive: weakref.WeakSet = weakref.WeakSet()
#: Seconds the last redraw of each session's document took.
_costs: weakref.WeakKeyDictionary[Document, float] = weakref.WeakKeyDictionary()
#: Environment variables that set the caps (``python -m app.room`` sets them).
MAX_SESSIONS_ENV, MAX_PER_CLIENT_ENV = "GRANPACK_MAX_SESSIONS", "GRANPACK_MAX_PER_CLIENT"
#: The file in which the processes of one room count its sessions (``--num-procs``).
DOORS_FILE_ENV = "GRANPACK_DOORS_FILE"


def redraw_cost(doc: Document) -> float:
    """Seconds the last redraw of ``doc``'s explorer took (0 before the first)."""
    return _costs.get(doc, 0.0)


def install_room_guards(application: Application) -> None:
    """Everything a served ``application`` needs before its first page: what a websocket
    may send, the caps on sessions, the Host check, and the closed ``/components`` route.

    The caps come from the environment, which ``python -m app.room`` sets; ``panel serve
    app`` alone (one person, who may reload many times within a session's lifetime)
    has none.
    """
    doors = panel_workarounds.doors
    doors.total = int(os.environ.get(MAX_SESSIONS_ENV, sys.maxsize))
    doors.per_client = int(os.environ.get(MAX_PER_CLIENT_ENV, sys.maxsize))
    doors.path = os.environ.get(DOORS_FILE_ENV) or None  # shared by the room's processes
    if doors.path is not None:  # a page and its websocket may reach different processes
        application.add(panel_workarounds.JoinedSessions())
    panel_workarounds.install_message_guard(redraw_cost)
    panel_workarounds.install_session_doors()
    panel_workarounds.install_component_guard()
    if doors.total < sys.maxsize:
        log.info("granpack: at most %d sessions, %d per address%s", doors.total,
                 doors.per_client, " (counted by every process)" if doors.path else "")


def _libc_trim() -> Callable[[int], int] | None:
    try:
        return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").malloc_trim
    except (OSError, AttributeError):  # not glibc: its allocator keeps what it keeps
        return None


_trim = _libc_trim()


def alive() -> int:
    """Explorers still alive in this process, after a full garbage collection (of what
    :meth:`Counts.busy` froze too); what is still alive then is frozen again.

    Then glibc is asked to hand the freed heap back to the system: without it the
    server's resident memory stays at its peak for as long as it runs, though it is
    reused by the next sessions.
    """
    gc.unfreeze()
    gc.collect()
    gc.freeze()
    if _trim is not None:
        _trim(0)
    return len(_alive)


class Counts:
    """The log of each closed session, with the explorers still alive in the process.

    A count is a full garbage collection (:func:`alive`), which holds the event loop
    0.1-1.2 s in a room of many sessions. So it waits for a quiet room: a class that
    leaves at once is counted once, not once a tab; a class that joins (its pages
    built in turn for a minute or so) is not stopped by counts of the tabs that closed
    meanwhile; and a tab closed in a lesson freezes nobody's slider while the others
    move theirs (:meth:`redrawn`). Until then the closed pages' memory stays held, at
    most COUNT_WITHIN s. On the event loop, but for :meth:`redrawn`.
    """

    def __init__(self) -> None:
        self.uncounted: list[str] = []  # sessions closed and not counted yet
        self.first = 0.0  # when the first of them closed, loop time
        self.building = 0  # pages waiting for the build worker or on it
        self.last_redraw = -math.inf  # time.monotonic() of the last picture redrawn
        self._handle: object | None = None

    def closed(self, session_id: str) -> None:
        """Session ``session_id`` closed: log it at the next count."""
        if not self.uncounted:
            self.first = IOLoop.current().time()
        self.uncounted.append(session_id)
        self.busy()

    def redrawn(self) -> None:
        """A session's picture was redrawn (on the loop, or on the build worker for a
        page's first): the room is not quiet."""
        self.last_redraw = time.monotonic()

    def build(self, change: int) -> None:
        """A page was queued for the build worker (+1), or its build ended (-1)."""
        self.building += change
        self.busy()

    def busy(self) -> None:
        """A session was just closed, made or built: leave what is alive now out of
        Python's automatic full garbage collections until the next count
        (``gc.freeze``), and put a count still to come off by COUNT_AFTER s.

        In a class that joins, each automatic full pass walked every page made before
        it, holding the event loop (on whichever thread it ran): 13 passes in 20 tabs,
        from 50 ms at the first tabs to 570 ms by the last."""
        gc.freeze()
        if self.uncounted:
            self._schedule()

    def _schedule(self) -> None:
        loop = IOLoop.current()
        if self._handle is not None:
            loop.remove_timeout(self._handle)
        due = min(loop.time() + COUNT_AFTER, self.first + COUNT_WITHIN)
        self._handle = loop.call_at(due, self._count)

    def _count(self) -> None:
        self._handle = None
        stirring = self.building or time.monotonic() < self.last_redraw + COUNT_AFTER
        if stirring and IOLoop.current().time() < self.first + COUNT_WITHIN:
            self._schedule()  # a page is still being built, or a slider moved: not quiet
            return
        left = alive()
        for session_id in self.uncounted:
            log.info("granpack: session %s closed; %d explorer(s) alive", session_id, left)
        self.uncounted.clear()


#: This process's count.
counts = Counts()


def session_document() -> Document | None:
    """The document of the session being built, or None outside a served session."""
    doc = pn.state.curdoc
    return doc if doc is not None and doc.session_context is not None else None


def schedule_on(doc: Document) -> Callable[[Callable[[], None]], None]:
    """Run callbacks on ``doc``'s thread, with Panel's current document set to it.

    ``add_next_tick_callback`` is the one Document method Bokeh allows from other
    threads; the callback runs under the document lock. Its changes go out the way
    Panel sends those of a control's event (``pn.io.unlocked``): while the socket is
    busy Panel holds a patch back and sends it a moment later, and a patch sent by
    Bokeh's own path would overtake it, so that a finished ensemble's band could be
    replaced by the stale "waiting" sent before it. A document already destroyed takes
    no callback: the result is dropped.
    """
    def schedule(callback: Callable[[], None]) -> None:
        def run() -> None:
            with set_curdoc(doc), pn.io.unlocked():
                callback()
        try:
            doc.add_next_tick_callback(run)
        except (RuntimeError, ValueError):
            pass  # the session is gone: nobody is left to show it to
    return schedule


@contextlib.contextmanager
def held_in(doc: Document | None) -> Iterator[None]:
    """In a Bokeh widget's callback: ``doc`` (its document, if it has one) as Panel's
    current document and Panel's changes held, so that they go to the browser in one
    message, as a Panel widget's callback sends them."""
    with set_curdoc(doc) if doc is not None else contextlib.nullcontext(), pn.io.hold():
        yield


def when_drawn(callback: Callable[[], None], doc: Document | None = None) -> None:
    """Run ``callback`` once the page of ``doc`` (default: the current session's) says
    BokehJS has drawn it; outside a served session, never.

    Bokeh's own ``DocumentReady`` event, on the document: what it holds goes with the
    document, so a page loaded but never drawn keeps nothing alive once its session is
    destroyed (Panel's ``pn.state.onload`` keeps such callbacks in a table of its own).
    """
    doc = doc if doc is not None else session_document()
    if doc is None:
        return
    doc_ref = weakref.ref(doc)
    done = False

    def ready(event: DocumentReady) -> None:
        nonlocal done
        shown = doc_ref()
        if done or shown is None:  # a page sends it once, a reconnection again
            return
        done = True
        with set_curdoc(shown):
            callback()

    doc.on_event(DocumentReady, ready)


def attach(explorer: Explorer, page: pn.viewable.Viewable | None = None,
           on_refused: Callable[[Model, str, object], None] | None = None,
           doc: Document | None = None) -> None:
    """Tie ``explorer`` and its ``page`` to the served session of ``doc`` (default: the
    current one): its ensembles run on the shared workers, values Bokeh refuses go to
    ``on_refused``, and when the session is destroyed everything is let go.

    Outside a served session (tests, notebooks) this does nothing: the explorer keeps
    solving its ensembles inline.
    """
    doc = doc if doc is not None else session_document()
    if doc is None:
        return
    explorer.runner = JobRunner(schedule_on(doc))
    _alive.add(explorer)
    if on_refused is not None:
        on_refused_patch(doc, on_refused)
    explorer_ref, doc_ref = weakref.ref(explorer), weakref.ref(doc)
    page_ref = weakref.ref(page) if page is not None else lambda: None

    def redrawn(*_: Any) -> None:
        held, shown_doc = explorer_ref(), doc_ref()
        if held is not None and shown_doc is not None and held.solution is not None:
            _costs[shown_doc] = held.solution.seconds
            counts.redrawn()

    explorer.param.watch(redrawn, "status")

    def destroyed(session_context: Any) -> None:
        held, gone, shown = explorer_ref(), doc_ref(), page_ref()
        if held is not None:
            held.release()
        if gone is not None:  # the handler holds the explorer, which holds the document
            on_refused_patch(gone, None)
            # A page whose websocket never came (a tab closed at once, a link preview,
            # or in a room of several processes the other one took it): its models are
            # still "new", never sent, and Bokeh's destroy leaves that set; the document
            # is held on by Panel's table of views (its notification area's entry), so
            # through it every model and the page would stay. Forget them as sent.
            gone.models.flush_synced()
        del held, gone, shown
        # Bokeh still holds the session's document while it runs this callback; count
        # the survivors once it has let go.
        counts.closed(session_context.id)

    doc.on_session_destroyed(destroyed)
    log.info("granpack: session %s opened; %d explorer(s) alive in process %d%s",
             doc.session_context.id, len(_alive), os.getpid(),
             ", its page made ahead" if getattr(page, "made_ahead", False) else "")


def resend(model: Model, attr: str) -> None:
    """Send the server's value of ``model.attr`` to the browser again (it holds another).
    A property of which only the page sets values (a box's ``value_throttled``, sent
    with its typed ``value``) has none on the server: nothing to send; the control's
    ``value`` is put back."""
    try:
        value = getattr(model, attr)
    except UnsetValueError:
        return
    model.trigger(attr, value, value)
