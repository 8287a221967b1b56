"""What the room's server lets through from a websocket, without a server (``app/guards.py``)."""

from __future__ import annotations

import json
import os

import pytest
from bokeh.document import Document
from bokeh.models import ColumnDataSource, RadioButtonGroup, Slider

from app import guards
from app.caps import MAX_LINK_CHARS
from app.scene import link_text


def changed(model: str, attr: str, new: object) -> dict:
    return {"kind": "ModelChanged", "model": {"id": model}, "attr": attr, "new": new}


def click(model: str) -> dict:
    return {"kind": "MessageSent", "msg_type": "bokeh_event", "msg_data": {
        "type": "event", "name": "button_click",
        "values": {"type": "map", "entries": [["model", {"id": model}]]}}}


@pytest.fixture
def page() -> tuple[Document, Slider, RadioButtonGroup, ColumnDataSource]:
    doc = Document()
    slider = Slider(start=0, end=10, value=1)
    buttons = RadioButtonGroup(labels=["none", "uniform", "point"], active=0)
    source = ColumnDataSource(data={"x": [1.0]})
    for model in (slider, buttons, source):
        doc.add_root(model)
    return doc, slider, buttons, source


def test_only_a_controls_value_gets_through_and_a_burst_collapses(page):
    doc, slider, buttons, source = page
    patch = guards.read_patch({"events": [
        changed(slider.id, "value", 2), changed(slider.id, "value", 3),
        changed(buttons.id, "active", 1), click(slider.id), click(buttons.id),
        changed(source.id, "data", {"type": "map"}), changed(slider.id, "title", "x"),
        changed("elsewhere", "value", 1), {"kind": "RootAdded", "model": {}}, 7,
    ]}, doc)
    assert patch.events == [changed(slider.id, "value", 3), changed(buttons.id, "active", 1),
                            click(buttons.id)]
    assert len(patch.dropped) == 5 and patch.refused == []


def whole_click(model: str, **attributes: object) -> dict:
    """A click as BokehJS writes it for a model it was sent since the page last sent
    anything: the model written out whole."""
    event = click(model)
    event["msg_data"]["values"]["entries"] = [["model", {
        "type": "object", "name": "panel.models.widgets.Button", "id": model,
        "attributes": attributes}]]
    return event


def test_a_click_naming_its_button_whole_gets_through_as_its_id_alone(page):
    doc, _, buttons, _ = page
    patch = guards.read_patch({"events": [
        whole_click(buttons.id, labels=["x"], active=2)]}, doc)
    # Passed on as a click of the document's own model; nothing the page wrote of it.
    assert patch.events == [click(buttons.id)] and patch.dropped == []
    assert buttons.labels == ["none", "uniform", "point"] and buttons.active == 0
    # A model the document does not hold, or one written with more than a model's
    # parts, is still dropped.
    odd = whole_click(buttons.id)
    odd["msg_data"]["values"]["entries"][0][1]["more"] = 1
    patch = guards.read_patch({"events": [whole_click("elsewhere"), odd]}, doc)
    assert patch.events == [] and len(patch.dropped) == 2


def test_what_a_page_reports_of_itself_is_dropped_without_a_log_line(page):
    from bokeh.models import Tooltip
    from panel.models.layout import Column

    doc, slider, *_ = page
    sidebar, tip = Column(), Tooltip(content="words")
    for model in (sidebar, tip):
        doc.add_root(model)
    patch = guards.read_patch({"events": [
        changed(sidebar.id, "scroll_position", 120), changed(tip.id, "visible", False),
        changed(slider.id, "scroll_position", 5)]}, doc)
    # Nothing reaches the document, and only the one no page sends is logged.
    assert patch.events == [] and patch.refused == []
    assert patch.dropped == [f"'scroll_position' of model {slider.id}"]
    # An attribute named by something other than text is dropped, not looked up.
    patch = guards.read_patch({"events": [changed(sidebar.id, ["scroll_position"], 1),
                                          changed(tip.id, {"a": 1}, False)]}, doc)
    assert patch.events == [] and len(patch.dropped) == 2


def test_a_card_opened_gets_through_and_only_a_cards_collapsed(page):
    from panel.models.layout import Card

    doc, slider, *_ = page
    card = Card()
    doc.add_root(card)
    patch = guards.read_patch({"events": [changed(card.id, "collapsed", False),
                                          changed(slider.id, "collapsed", False)]}, doc)
    assert patch.events == [changed(card.id, "collapsed", False)]
    assert len(patch.dropped) == 1
    patch = guards.read_patch({"events": [changed(card.id, "collapsed", "no")]}, doc)
    assert patch.events == [] and len(patch.refused) == 1


@pytest.mark.parametrize("new", [
    {"type": "ndarray", "shape": [2], "dtype": "<U50000000"},
    {"type": "bytes", "data": "AAAA"}, [1, 2], "x" * (guards.MAX_TEXT + 1),
])
def test_a_typed_or_long_value_is_dropped_before_bokeh_reads_it(page, new):
    doc, slider, *_ = page
    patch = guards.read_patch({"events": [changed(slider.id, "value", new)]}, doc)
    assert patch.events == [] and patch.dropped


@pytest.mark.parametrize(("attr", "new"), [
    ("value", "abc"), ("active", "uniform"), ("active", -1), ("active", 3), ("active", True),
])
def test_a_value_bokeh_would_refuse_goes_to_the_refusal_handler(page, attr, new):
    doc, slider, buttons, _ = page
    model = slider if attr == "value" else buttons
    patch = guards.read_patch({"events": [changed(model.id, attr, new)]}, doc)
    assert patch.events == [] and patch.refused == [(model, attr, new)]


def test_nan_and_infinity_are_values_a_slider_sends(page):
    doc, slider, *_ = page
    patch = guards.read_patch({"events": [
        changed(slider.id, "value", {"type": "number", "value": "nan"})]}, doc)
    assert len(patch.events) == 1


@pytest.mark.parametrize("header", [
    '{"msgid": "1", "msgtype": "PATCH-DOC", "num_buffers": 1}',
    '{"msgid": "1", "msgtype": "EVENT"}', '[1]', 'not json', b"{}",
    '{"msgid": "' + "1" * 100 + '", "msgtype": "PATCH-DOC"}',
])
def test_a_header_no_page_sends_is_refused(header):
    with pytest.raises(guards.Refused):
        guards.read_header(header)


def test_too_many_events_are_refused(page):
    doc, slider, *_ = page
    with pytest.raises(guards.Refused):
        guards.read_patch({"events": [changed(slider.id, "value", 1)] * 101}, doc)


class Clock:
    def __init__(self) -> None:
        self.now = 0.0
        self.timers: list[tuple[float, object]] = []

    def later(self, delay: float, callback) -> None:
        self.timers.append((self.now + delay, callback))

    def run(self) -> None:
        while self.timers:
            self.timers.sort(key=lambda t: t[0])
            when, callback = self.timers.pop(0)
            self.now = max(self.now, when)
            callback()


def test_the_gate_lets_one_patch_through_per_gap_and_merges_the_rest(page):
    doc, slider, *_ = page
    clock, sent = Clock(), []
    gate = guards.Gate(sent.append, clock.later, cost=lambda: 0.2, clock=lambda: clock.now)
    for value in range(10):
        gate.offer(guards.read_patch({"events": [changed(slider.id, "value", value)]}, doc))
    assert [p.events for p in sent] == [[changed(slider.id, "value", 0)]]
    clock.run()
    # The nine that came during the first redraw's gap went through as one: the last.
    assert [p.events for p in sent] == [[changed(slider.id, "value", 0)],
                                        [changed(slider.id, "value", 9)]]
    assert gate.merged == 8
    assert clock.now == pytest.approx(guards.GAP_FACTOR * 0.2)


def test_the_doors_count_sessions_by_address_and_in_all():
    doors = guards.Doors(per_client=2, total=3)
    for i, address in enumerate(["a", "a", "b"]):
        doors.admit(address)
        doors.opened(address, f"s{i}")
    with pytest.raises(guards.RoomFull) as full:
        doors.admit("c")
    assert full.value.status == 503
    doors.closed("s2")
    with pytest.raises(guards.RoomFull) as full:
        doors.admit("a")
    assert full.value.status == 429
    doors.admit("b")  # a closed session no longer counts
    doors.failed("b")
    assert doors.pending == {} and doors.count() == {"a": 2}
    doors.closed("s2")  # told twice: no harm
    assert doors.count() == {"a": 2}


def test_a_tab_gone_counts_against_twice_the_cap_of_its_address_and_in_all():
    doors = guards.Doors(per_client=2, total=5)
    for i in range(2):
        doors.admit("a")
        doors.opened("a", f"s{i}")
    with pytest.raises(guards.RoomFull) as full:
        doors.admit("a")  # two tabs open: the cap
    assert full.value.status == 429
    # Both reloaded: their sessions wait to be freed, and the new pages are let in.
    doors.admit("a", gone=2)
    doors.opened("a", "s2")
    doors.admit("a", gone=2)
    doors.opened("a", "s3")
    with pytest.raises(guards.RoomFull) as full:
        doors.admit("a", gone=3)  # four held: twice the cap, whatever has gone
    assert full.value.status == 429
    doors.admit("b")
    doors.opened("b", "s4")
    with pytest.raises(guards.RoomFull) as full:
        doors.admit("c")  # the room's total counts the gone ones
    assert full.value.status == 503
    assert doors.count() == {"a": 4, "b": 1}


def test_a_session_two_processes_hold_counts_once_until_both_have_let_it_go(tmp_path):
    # A room of two processes: the page of session s1 was made by the other one (a live
    # process stands for it), and its websocket reached this one, which made it again.
    path = tmp_path / "doors.json"
    other = str(os.getppid())
    path.write_text(json.dumps({other: {"owners": {"s1": "a"}, "pending": {}}}))
    doors = guards.Doors(per_client=2, total=3, path=str(path))
    assert not doors.joined("s9")  # no process made its page: not counted here
    assert doors.joined("s1")
    assert doors.count() == {"a": 1}  # held by both processes, counted once
    doors.admit("a")
    doors.opened("a", "s2")
    with pytest.raises(guards.RoomFull) as full:
        doors.admit("a")
    assert full.value.status == 429
    # The other process destroys its copy, never used; the websocket's still counts.
    shared = json.loads(path.read_text())
    shared[other]["owners"].clear()
    path.write_text(json.dumps(shared))
    assert doors.count() == {"a": 2}
    doors.closed("s1")
    assert doors.count() == {"a": 1}


def test_a_process_stopping_after_its_room_has_ended_does_not_make_its_file_again(tmp_path):
    path = tmp_path / "doors.json"
    path.write_text("{}")  # made by the room before its processes start
    doors = guards.Doors(per_client=2, total=3, path=str(path))
    doors.admit("a")
    doors.opened("a", "s1")
    assert json.loads(path.read_text())[str(os.getpid())]["owners"] == {"s1": "a"}
    path.unlink()  # the room has ended and removed it; this process's sessions close
    doors.closed("s1")
    assert not path.exists() and doors.count() == {}


def test_a_value_past_the_apps_own_bounds_goes_to_the_refusal_handler(page):
    doc, slider, *_ = page
    takes = lambda model, attr, value: value <= 5  # noqa: E731
    patch = guards.read_patch({"events": [changed(slider.id, "value", 7),
                                          changed(slider.id, "value_throttled", 3)]}, doc,
                              takes)
    assert patch.refused == [(slider, "value", 7)]
    assert patch.events == [changed(slider.id, "value_throttled", 3)]
    # A typed infinity is asked about as the number it stands for.
    seen = []
    guards.read_patch({"events": [changed(slider.id, "value", {"type": "number",
                                                               "value": "-Infinity"})]},
                      doc, lambda model, attr, value: seen.append(value) or True)
    assert seen == [float("-inf")]


def test_a_message_is_read_frame_by_frame_and_one_no_page_sends_is_refused():
    reader = guards.Reader()
    with pytest.raises(guards.Refused, match="binary buffers"):
        reader.read('{"msgid": "1", "msgtype": "PATCH-DOC", "num_buffers": 2}')
    reader = guards.Reader()
    reader.read('{"msgid": "1", "msgtype": "PATCH-DOC"}')
    with pytest.raises(guards.Refused, match="metadata"):
        reader.read(b"{}")
    reader = guards.Reader()
    reader.read('{"msgid": "1", "msgtype": "PATCH-DOC"}')
    reader.read("{}")
    with pytest.raises(guards.Refused, match="more than"):
        reader.read("x" * guards.MAX_MESSAGE_BYTES)
    reader = guards.Reader()
    for _ in range(guards.MAX_PULLS):
        for frame in guards.frames("PULL-DOC-REQ", {}):
            message = reader.read(frame)
        assert message.msgtype == "PULL-DOC-REQ"
    with pytest.raises(guards.Refused, match="requests for the whole document"):
        for frame in guards.frames("PULL-DOC-REQ", {}):
            reader.read(frame)


def test_a_links_text_loses_control_and_bidi_characters_and_a_long_one_is_refused():
    assert link_text("1\u202e2\x003") == "123"
    with pytest.raises(ValueError):
        link_text("9" * (MAX_LINK_CHARS + 1))


def test_a_log_line_is_short_and_one_line():
    line = guards.short("a\nb" + "x" * 1000)
    assert "\n" not in line and len(line) < guards.LOG_CHARS + 30
