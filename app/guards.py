"""What a room's server takes from a websocket, checked before Bokeh reads any of it.

A page of the explorer sends the server very little: new values of its controls
(``value``/``value_throttled`` of a slider or number box, ``active`` of a button group
or checkbox), clicks of its buttons, and the few properties BokehJS itself reports (plot
ranges and sizes, the browser's settings). :func:`read_message` lets through only
that, before Bokeh deserialises anything: a message of another type, with binary
buffers or past :data:`MAX_MESSAGE_BYTES` is refused whole (the connection is closed);
an event that changes a data source, adds or removes a root, names an attribute the
page never sends, a model of another document, or carries a typed payload (an ndarray,
bytes, a map) is dropped, and the rest of the message goes on. A value of the right
shape that Bokeh's typed property would refuse never reaches Bokeh either: it goes to
the page's refusal handler, which says why and puts the control back.

Within one message a burst collapses: of several changes of one property only the last
is kept, of several clicks only the last. Between messages, :class:`Gate` lets one
patch of a session through at a time and merges the ones that arrive meanwhile.

This module is the one place of the app that knows Bokeh's wire protocol: a message as
three text frames (header, metadata, content; :class:`Reader`, :func:`frames`), its
message types, and the JSON of a PATCH-DOC's events (``ModelChanged``, ``MessageSent``).
``panel_workarounds.install_message_guard`` only hands it the frames.
"""

from __future__ import annotations

import fcntl
import json
import logging
import os
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from bokeh.document import Document
from bokeh.model import Model
from bokeh.models import (
    Checkbox,
    FileInput,
    LayoutDOM,
    RadioButtonGroup,
    Range,
    Tabs,
    Tooltip,
)
from bokeh.models.widgets import AbstractSlider, InputWidget
from panel.models.browser import BrowserInfo
from panel.models.layout import Card
from panel.models.layout import Column as PanelColumn
from panel.models.location import Location
from panel.models.widgets import FileDownload

log = logging.getLogger("granpack.serving.guards")  # through serving's handler

#: Characters of one whole message, header, metadata and content together (a page sends
#: no binary buffers). A slider move is under 300; the largest a page sends is a curve
#: file to fit, whose text comes base64-encoded in one message: 1 MB holds some 700 kB
#: of CSV, tens of thousands of rows.
MAX_MESSAGE_BYTES = 1_000_000
#: Characters of one text value: a page sends only short ones (a time zone, a language).
MAX_TEXT = 256
#: Events in one message: a page sends one or two at a time.
MAX_EVENTS = 100
#: Characters of a refusal as it is logged.
LOG_CHARS = 200
#: Message types a page sends.
MSGTYPES = frozenset({"PATCH-DOC", "PULL-DOC-REQ", "SERVER-INFO-REQ"})
#: Bokeh events a page sends: the button's click, and the one BokehJS sends once drawn.
EVENTS = frozenset({"button_click", "document_ready"})
#: Values BokehJS writes as a typed number: nan and the infinities.
NUMBERS = frozenset({"nan", "inf", "+inf", "-inf", "infinity", "-infinity"})


def _kinds(*types: type) -> Callable[[Model], bool]:
    return lambda model: isinstance(model, types)


#: Attributes a page sends, and the models it sends them for.
ATTRS: dict[str, Callable[[Model], bool]] = {
    "value": _kinds(AbstractSlider, InputWidget),
    "value_throttled": _kinds(AbstractSlider, InputWidget),
    "active": _kinds(RadioButtonGroup, Checkbox, Tabs),  # a tab chosen: the silo's
    # A folded card opened: its controls are put on the page then (app/deferred.py).
    "collapsed": _kinds(Card),
    "filename": _kinds(FileInput), "mime_type": _kinds(FileInput),
    # A CSV download button: its click asks the server for the file.
    "clicks": _kinds(FileDownload),
    "start": _kinds(Range), "end": _kinds(Range),
    **{size: _kinds(LayoutDOM) for size in (
        "inner_width", "inner_height", "outer_width", "outer_height", "visible")},
    **{info: _kinds(BrowserInfo) for info in (
        "dark_mode", "device_pixel_ratio", "language", "webdriver", "timezone",
        "timezone_offset", "webgl")},
    **{part: _kinds(Location) for part in (
        "href", "hostname", "pathname", "protocol", "port", "search", "hash", "reload")},
}

#: What a page reports of its own accord and the server never reads, dropped without a
#: log line: the sidebar's scroll position as it is scrolled, a hover tip shown or hidden.
QUIET: dict[str, Callable[[Model], bool]] = {
    "scroll_position": _kinds(PanelColumn), "visible": _kinds(Tooltip),
}


class Refused(Exception):
    """A message no page sends: its connection is closed."""


def short(text: object, chars: int = LOG_CHARS) -> str:
    """``text`` as one log line: no line breaks, at most ``chars`` characters."""
    line = " ".join(str(text).split())
    return line if len(line) <= chars else line[:chars] + f"… ({len(line):,} chars)"


def plain(value: object, long: bool = False) -> bool:
    """Whether ``value`` is a JSON scalar a control sends: no typed payload, no map, no
    text past MAX_TEXT unless ``long`` (a file's contents, bounded by the message)."""
    if value is None or isinstance(value, bool | int | float):
        return True
    if isinstance(value, str):
        return long or len(value) <= MAX_TEXT
    return (isinstance(value, dict) and set(value) == {"type", "value"}
            and value["type"] == "number" and str(value["value"]).lower() in NUMBERS)


def _number(value: object) -> object:
    """A typed number as Python reads it (float('nan')); other values as they are."""
    if isinstance(value, dict):
        return float(str(value["value"]).lower().replace("infinity", "inf"))
    return value


def acceptable(model: Model, attr: str, value: object) -> bool:
    """Whether Bokeh's property ``model.attr`` takes ``value`` (a button group's
    ``active`` also only an index of its buttons, not -1 for the last)."""
    value = _number(value)
    if isinstance(model, RadioButtonGroup) and attr == "active":
        return (isinstance(value, int) and not isinstance(value, bool)
                and 0 <= value < len(model.labels))
    try:
        return bool(model.lookup(attr).property.is_valid(value))
    except (AttributeError, OverflowError, TypeError, ValueError):
        return False


@dataclass
class Patch:
    """The events of a PATCH-DOC a page may send, the values to refuse, what was dropped."""

    events: list[dict[str, Any]] = field(default_factory=list)
    refused: list[tuple[Model, str, object]] = field(default_factory=list)
    dropped: list[str] = field(default_factory=list)

    def merge(self, later: Patch) -> Patch:
        """This patch followed by ``later``, collapsed."""
        return Patch(collapse([*self.events, *later.events]), [*self.refused, *later.refused],
                     [*self.dropped, *later.dropped])


def _key(event: dict[str, Any]) -> tuple[str, ...]:
    if event["kind"] == "ModelChanged":
        return ("change", event["model"]["id"], event["attr"])
    return ("event", event["msg_data"]["name"])


def collapse(events: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Only the last of several changes of one property, the last of several clicks (of
    any button: a later preset replaces an earlier one), each where it came last."""
    last = {_key(event): i for i, event in enumerate(events)}
    return [event for i, event in enumerate(events) if last[_key(event)] == i]


#: The keys of a model a page writes out whole instead of as a reference ({"id": ...}).
WHOLE_MODEL = frozenset({"type", "name", "id", "attributes"})


def _event_model(event: dict[str, Any]) -> str | None:
    """The id of the model an event names. BokehJS names a model it was sent since the
    page last sent anything by writing it out whole, attributes and all (a button of a
    card just opened, clicked first): only its id is read, and the event is passed on
    with that id alone, so the attributes never reach the document."""
    entries = event.get("values", {}).get("entries", [])
    for entry in entries if isinstance(entries, list) else ():
        if not (isinstance(entry, list) and len(entry) == 2 and entry[0] == "model"
                and isinstance(entry[1], dict)):
            continue
        ref = entry[1]
        if set(ref) == {"id"} or (ref.get("type") == "object" and set(ref) <= WHOLE_MODEL):
            return ref.get("id") if isinstance(ref.get("id"), str) else None
    return None


#: Whether a value a page sent for ``model.attr`` is one the app takes: (model, attr, value).
Takes = Callable[[Model, str, object], bool]


def _read_event(event: object, doc: Document, patch: Patch, takes: Takes | None) -> None:
    if not isinstance(event, dict):
        patch.dropped.append(f"not an event: {short(event, 60)}")
        return
    kind = event.get("kind")
    if kind == "ModelChanged":
        ref, attr, new = event.get("model"), event.get("attr"), event.get("new")
        model_id = ref.get("id") if isinstance(ref, dict) and set(ref) == {"id"} else None
        model = doc.get_model_by_id(model_id) if isinstance(model_id, str) else None
        if isinstance(attr, str) and model is not None and attr in QUIET \
                and QUIET[attr](model):
            return
        if model is None or not isinstance(attr, str) or attr not in ATTRS \
                or not ATTRS[attr](model):
            patch.dropped.append(f"{attr!r} of model {short(model_id, 40)}")
        elif not plain(new, long=isinstance(model, FileInput) and attr == "value"):
            patch.dropped.append(f"a typed or long value for {attr!r}")
        elif acceptable(model, attr, new) and (takes is None
                                               or takes(model, attr, _number(new))):
            patch.events.append({"kind": kind, "model": {"id": model_id}, "attr": attr,
                                 "new": new})
        else:
            patch.refused.append((model, attr, _number(new)))
        return
    if kind == "MessageSent" and event.get("msg_type") == "bokeh_event":
        data = event.get("msg_data")
        name = data.get("name") if isinstance(data, dict) else None
        if isinstance(data, dict) and data.get("type") == "event" and name in EVENTS:
            model_id = _event_model(data)
            clicked = model_id is not None and doc.get_model_by_id(model_id) is not None
            if name == "document_ready" or clicked:
                values: dict[str, Any] = {"type": "map"}
                if model_id is not None:
                    values["entries"] = [["model", {"id": model_id}]]
                patch.events.append({"kind": kind, "msg_type": "bokeh_event", "msg_data": {
                    "type": "event", "name": name, "values": values}})
                return
    patch.dropped.append(f"a {short(kind, 40)} event")


def read_patch(content: object, doc: Document, takes: Takes | None = None) -> Patch:
    """The part of a PATCH-DOC's content a page may send to ``doc``, collapsed.

    A value Bokeh's typed property refuses, or one ``takes`` refuses (the app's own
    bounds: a control's parameter), goes to :attr:`Patch.refused` instead."""
    events = content.get("events") if isinstance(content, dict) else None
    if not isinstance(events, list) or set(content) - {"events"}:
        raise Refused("a patch without a list of events")
    if len(events) > MAX_EVENTS:
        raise Refused(f"{len(events):,} events in one message")
    patch = Patch()
    for event in events:
        _read_event(event, doc, patch, takes)
    patch.events = collapse(patch.events)
    return patch


def read_header(text: str | bytes) -> dict[str, Any]:
    """A message's header, refused unless it is a page's: a known type, no buffers."""
    header = _json(text, "header")
    if header.get("msgtype") not in MSGTYPES:
        raise Refused(f"a message of type {short(header.get('msgtype'), 40)}")
    if header.get("num_buffers", 0) != 0:
        raise Refused("a message with binary buffers")
    if not isinstance(header.get("msgid"), str) or len(header["msgid"]) > 64:
        raise Refused("a message without a short id")
    return header


def _json(text: str | bytes, part: str) -> dict[str, Any]:
    if not isinstance(text, str):
        raise Refused(f"a binary {part}")
    if len(text) > MAX_MESSAGE_BYTES:
        raise Refused(f"a {part} of {len(text):,} characters")
    try:
        value = json.loads(text)
    except ValueError as exc:  # also an integer past Python's 4300 digits
        raise Refused(f"a {part} that is not JSON ({short(exc, 60)})") from None
    if not isinstance(value, dict):
        raise Refused(f"a {part} that is not a JSON object")
    return value


def read_content(text: str | bytes) -> dict[str, Any]:
    return _json(text, "content")


#: PULL-DOC-REQs one connection may send: a page sends one, when it connects.
MAX_PULLS = 2


@dataclass
class Message:
    """A whole message as a page sends it: its header and its content."""

    header: dict[str, Any]
    content: dict[str, Any]

    @property
    def msgtype(self) -> str:
        return self.header["msgtype"]

    def frames(self) -> list[str]:
        """The message as Bokeh's receiver reads it."""
        return frames(self.msgtype, self.content, self.header["msgid"])


def frames(msgtype: str, content: dict[str, Any], msgid: str | None = None) -> list[str]:
    """The text frames of a message without buffers: header, metadata, content."""
    header = {"msgid": msgid or new_id(), "msgtype": msgtype}
    return [json.dumps(header), "{}", json.dumps(content)]


def patch_frames(patch: Patch) -> list[str]:
    """A PATCH-DOC of ``patch``'s events (merged from several: a new id)."""
    return frames("PATCH-DOC", {"events": patch.events})


class Reader:
    """What one connection has read of its current message, frame by frame.

    :meth:`read` takes the next frame and returns the :class:`Message` once its three
    frames are in (None before), or raises :class:`Refused` for what no page sends: a
    message past :data:`MAX_MESSAGE_BYTES` in all, binary frames or buffers, a type no
    page sends, more than :data:`MAX_PULLS` requests for the whole document.
    """

    def __init__(self) -> None:
        self.header: dict[str, Any] | None = None
        self.metadata: str | None = None
        self.size = 0  # characters of the current message so far
        self.pulls = 0

    def read(self, fragment: str | bytes) -> Message | None:
        self.size = len(fragment) + (self.size if self.header is not None else 0)
        if self.size > MAX_MESSAGE_BYTES:
            raise Refused(f"a message of more than {self.size:,} characters")
        if self.header is None:
            self.header = read_header(fragment)
            return None
        if self.metadata is None:
            if not isinstance(fragment, str) or len(fragment) > MAX_TEXT:
                raise Refused("metadata past a page's")
            self.metadata = fragment
            return None
        message = Message(self.header, read_content(fragment))
        self.header = self.metadata = None
        if message.msgtype == "PULL-DOC-REQ":
            self.pulls += 1
            if self.pulls > MAX_PULLS:
                raise Refused(f"{self.pulls} requests for the whole document")
        return message


# -- one patch of a session at a time ---------------------------------------------------------

#: s between two patches of one session let through, at least.
MIN_GAP = 0.05
#: A session waits this many times its last redraw before its next patch goes through, so
#: that a session redrawing as fast as it can takes at most 1 / (1 + GAP_FACTOR) of the
#: event loop (a fifth) and leaves the rest to the room; a person dragging a slider over
#: a 20 ms scene still sees 10 redraws a second.
GAP_FACTOR = 4.0


class Gate:
    """Lets a session's patches through one at a time, at most one per gap, merging the
    ones that arrive meanwhile into one (the last value of each property, the last
    click).

    ``send`` hands a patch on to Bokeh; ``later(delay, callback)`` runs a callback on the
    event loop; ``cost()`` is the session's last redraw in seconds.
    """

    def __init__(self, send: Callable[[Patch], Any],
                 later: Callable[[float, Callable[[], None]], Any],
                 cost: Callable[[], float] = lambda: 0.0,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._send, self._later, self._cost, self._clock = send, later, cost, clock
        self._pending: Patch | None = None
        self._last_sent = -float("inf")
        self._scheduled = False
        #: Patches handed on, and patches merged into a later one.
        self.sent = self.merged = 0

    def wait(self) -> float:
        """Seconds until the next patch may go through: the last redraw's cost (read now,
        once it has run) sets the gap."""
        gap = max(MIN_GAP, GAP_FACTOR * self._cost())
        return self._last_sent + gap - self._clock()

    def offer(self, patch: Patch) -> None:
        """Hand ``patch`` on now if the gate is open, else merge it into the waiting one."""
        if self._pending is not None:
            self._pending = self._pending.merge(patch)
            self.merged += 1
        else:
            self._pending = patch
        if self._scheduled:
            return
        wait = self.wait()
        if wait <= 0:
            self._flush()
        else:
            self._scheduled = True
            self._later(wait, self._on_time)

    def _on_time(self) -> None:
        self._scheduled = False
        wait = self.wait()  # the redraw may have been slower than when it was scheduled
        if wait > 0:
            self._scheduled = True
            self._later(wait, self._on_time)
        else:
            self._flush()

    def _flush(self) -> None:
        patch, self._pending = self._pending, None
        if patch is None:
            return
        self.sent += 1
        self._last_sent = self._clock()
        self._send(patch)  # the redraw runs now or a few ms later, on this loop


# -- who may open a session ------------------------------------------------------------------

#: Sessions one address may hold at once: a student's tab, a second tab to compare, two
#: more. A closed or reloaded tab's session is held until the unused-session lifetime
#: passes (15 to 20 s in the room); once its page has gone it counts only against twice
#: this (:meth:`Doors.admit`), so that quick reloads are not refused.
MAX_PER_CLIENT = 4
#: Sessions the server holds at once: a class of 30 with some second tabs, and no more
#: than the laptop holds at the largest scenes (about 30 MB each, so 1.2 GB at most).
MAX_SESSIONS = 40


class RoomFull(Exception):
    """A new session refused: ``status`` is the HTTP status to answer with."""

    def __init__(self, status: int, reason: str) -> None:
        super().__init__(reason)
        self.status, self.reason = status, reason


@dataclass
class Doors:
    """Counts sessions by the address that opened them and refuses those past a cap.

    ``admit`` is asked before a session is made, ``opened`` told once it is (or
    ``failed`` if it was not), and ``closed`` once the server has destroyed it.

    With ``path`` (a room served from several processes, ``--num-procs``) the counts
    live in that file, shared by every process and changed under an exclusive ``fcntl``
    lock, so that the caps hold for the whole server whichever process a request
    reaches; each entry names its process, and the entries of a process that has died
    are dropped. Without it they live in this process's memory.

    There a tab's page and its websocket may reach different processes, and each then
    makes the session (Bokeh makes one for a websocket whose id it does not hold): the
    second process is told ``joined``, and the session counts once, under the address
    that asked for the page, until every process holding it has destroyed its copy.
    """

    per_client: int = MAX_PER_CLIENT
    total: int = MAX_SESSIONS
    owners: dict[str, str] = field(default_factory=dict)  # session id -> address
    pending: dict[str, int] = field(default_factory=dict)  # address -> being made
    path: str | None = None

    @contextmanager
    def _held(self) -> Iterator[_Ledger]:
        """This process's owners and reservations to change, beside the other
        processes' (with ``path``: the whole server's, under the file's lock)."""
        if self.path is None:
            yield _Ledger(self.owners, self.pending)
            return
        me = str(os.getpid())
        try:
            # Never made here: the room makes the file before it starts its processes,
            # and removes it as it ends, which a process stopping later must not undo.
            file = open(self.path, "r+", encoding="utf-8")
        except FileNotFoundError:  # the room has ended, and this process is stopping
            yield _Ledger(self.owners, self.pending)
            return
        with file:
            fcntl.flock(file, fcntl.LOCK_EX)
            try:
                file.seek(0)
                text = file.read()
                shared = json.loads(text) if text.strip() else {}
                entries = {pid: e for pid, e in shared.items()
                           if pid == me or _alive(int(pid))}
                mine = entries.setdefault(me, {"owners": {}, "pending": {}})
                others = [e for pid, e in entries.items() if pid != me]
                ledger = _Ledger(mine["owners"], mine["pending"],
                                 [e["owners"] for e in others], [e["pending"] for e in others])
                yield ledger
                file.seek(0)
                file.truncate()
                file.write(json.dumps(entries))
                file.flush()
            finally:
                fcntl.flock(file, fcntl.LOCK_UN)
        self.owners, self.pending = dict(mine["owners"]), dict(mine["pending"])

    def count(self) -> dict[str, int]:
        """Sessions held or being made, by address (of the whole server)."""
        with self._held() as ledger:
            return ledger.counts()

    def admit(self, address: str, gone: int = 0) -> None:
        """Reserve a place for a session of ``address``, or raise :class:`RoomFull`.

        ``gone``: how many of the address's sessions have lost their page (a tab closed
        or reloaded) and wait to be freed. They count against the room's total, and
        against twice ``per_client`` for the address, not against ``per_client``: a
        student reloading four times in 20 s is let in, and an address that opens and
        drops pages holds at most twice the cap meanwhile."""
        with self._held() as ledger:
            counts = ledger.counts()
            if sum(counts.values()) >= self.total:
                raise RoomFull(503, f"the room is full: the server holds {self.total} "
                                    "sessions, its most; try again when a tab has closed")
            held = counts.get(address, 0)
            if held - gone >= self.per_client or held >= 2 * self.per_client:
                raise RoomFull(429, f"this computer has {self.per_client} explorers open, "
                                    "the most one may; close one, then reload in 20 s")
            ledger.pending[address] = ledger.pending.get(address, 0) + 1

    def opened(self, address: str, session_id: str) -> None:
        with self._held() as ledger:
            ledger.unreserve(address)
            ledger.owners[session_id] = address

    def failed(self, address: str) -> None:
        with self._held() as ledger:
            ledger.unreserve(address)

    def joined(self, session_id: str) -> bool:
        """A session made in this process for a websocket, whose page another process
        made: it is held here too, under that page's address. False if no process
        holds it (it is then not counted here)."""
        with self._held() as ledger:
            for owners in ledger.other_owners:
                if session_id in owners:
                    ledger.owners[session_id] = owners[session_id]
                    return True
        return False

    def closed(self, session_id: str) -> None:
        """The session is gone: its place is free."""
        with self._held() as ledger:
            ledger.owners.pop(session_id, None)


@dataclass
class _Ledger:
    """This process's sessions and reservations (changed in place), and the other
    processes' (read only)."""

    owners: dict[str, str]
    pending: dict[str, int]
    other_owners: list[dict[str, str]] = field(default_factory=list)
    other_pending: list[dict[str, int]] = field(default_factory=list)

    def counts(self) -> dict[str, int]:
        counts: dict[str, int] = {}
        for pending in (self.pending, *self.other_pending):
            for address, n in pending.items():
                counts[address] = counts.get(address, 0) + n
        held: dict[str, str] = {}  # a session held by two processes counts once
        for owners in (self.owners, *self.other_owners):
            held.update(owners)
        for address in held.values():
            counts[address] = counts.get(address, 0) + 1
        return counts

    def unreserve(self, address: str) -> None:
        left = self.pending.get(address, 0) - 1
        if left > 0:
            self.pending[address] = left
        else:
            self.pending.pop(address, None)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` still runs (its entries still count)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's: it runs
        return True
    return True


def new_id() -> str:
    """A message id for a patch the gate hands on (merged from several)."""
    return uuid.uuid4().hex
