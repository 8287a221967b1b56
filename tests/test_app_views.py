"""The views: built once, updated in place, sending the browser only what changed."""

from __future__ import annotations

from collections import defaultdict

import pytest
from bokeh.document import Document
from bokeh.document.events import ColumnDataChangedEvent, ModelChangedEvent

from app.explorer import Explorer
from app.views.base import StickyRange


class Sent:
    """What a document would send the browser: the columns changed, per source name."""

    def __init__(self, explorer: Explorer) -> None:
        self.doc = Document()
        for view in (*explorer.views.pictures, explorer.views.status):
            self.doc.add_root(view.figure)
        self.columns: dict[str, set[str]] = defaultdict(set)
        self.doc.on_change(self._record)

    def _record(self, event: object) -> None:
        if isinstance(event, ColumnDataChangedEvent):
            self.columns[event.model.name] |= set(event.cols or event.model.data)
        elif isinstance(event, ModelChangedEvent) and event.attr == "data":
            self.columns[event.model.name] |= set(event.model.data)

    def clear(self) -> None:
        self.columns.clear()


@pytest.fixture
def explorer() -> Explorer:
    return Explorer()


def test_a_new_friction_sends_the_forces_but_not_the_positions(explorer):
    sent = Sent(explorer)
    assert explorer.request("phi", 25.0)
    assert sent.columns["contacts"] == {"force", "fn", "lw"}
    assert "particles" not in sent.columns
    assert "frame" not in sent.columns and "loads" not in sent.columns
    assert sent.columns["curves"] == {"ys"}  # same layers, labels and styles
    assert "experiments" not in sent.columns and "experiment-fits" not in sent.columns
    assert "text" in sent.columns["status"]


def test_a_new_seed_sends_the_positions(explorer):
    sent = Sent(explorer)
    assert explorer.request("seed", 5)
    assert {"x0", "y0"} <= sent.columns["contacts"]
    assert {"x", "y", "r"} <= sent.columns["particles"]


def test_the_ensemble_arriving_redraws_only_its_band_and_the_status(explorer):
    sent = Sent(explorer)
    assert explorer.request("ensemble", True)
    # The band, the status, and the band's width written beside it.
    assert set(sent.columns) == {"ensemble", "status", "curve-labels"}
    sent.clear()
    assert explorer.request("packings", 50)
    assert set(sent.columns) <= {"ensemble", "status", "curve-labels"}


def test_a_refused_value_sends_nothing(explorer):
    sent = Sent(explorer)
    assert not explorer.request("eps", 40.0)
    assert not sent.columns


def test_sticky_ranges_hold_still_for_small_changes_and_forget_the_past():
    sticky = StickyRange("test")
    sticky.fit(0.0, 900.0)
    assert (sticky.range.start, sticky.range.end) == (0.0, 1000.0)
    sticky.fit(0.0, 910.0)  # a small change: the same nice end, no new ticks
    assert sticky.range.end == 1000.0
    sticky.fit(0.0, 1200.0)
    assert sticky.range.end == 1500.0
    sticky.fit(0.0, 700.0)  # the end is the data's alone, whatever came before
    fresh = StickyRange("fresh")
    fresh.fit(0.0, 700.0)
    assert fresh.range.end == sticky.range.end == 800.0
    sticky.fit(-20.0, 100.0)
    assert sticky.range.start < -20.0 and 100.0 <= sticky.range.end < 1500.0


def test_a_tall_column_shows_a_window_of_its_top_and_the_whole_column_beside_it(explorer):
    assert explorer.request("layers", 1000)
    forcemap = explorer.views.forcemap
    window, whole = forcemap.figure.y_range, forcemap.overview.y_range
    column = whole.end - whole.start
    assert window.end == whole.end  # the top of the column
    assert window.end - window.start < 0.1 * column  # a window, not the column
    packing = explorer.solution.contacts.packing
    assert whole.start <= packing.bottom * 1e3 and whole.end >= packing.top * 1e3
    assert forcemap.overview.visible
    # The overview's box drives the map's window.
    (tool,) = [t for t in forcemap.overview.tools if type(t).__name__ == "RangeTool"]
    assert tool.y_range is window


def test_a_short_column_is_drawn_whole_without_an_overview(explorer):
    assert explorer.request("layers", 60)
    forcemap = explorer.views.forcemap
    assert (forcemap.figure.y_range.start, forcemap.figure.y_range.end) == (
        forcemap.overview.y_range.start, forcemap.overview.y_range.end)
    assert not forcemap.overview.visible
