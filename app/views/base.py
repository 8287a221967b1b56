"""What the views share: figures styled for a room, in-place updates, axes, legends.

A view owns a Bokeh figure and its ColumnDataSources, built once; its ``update`` sends
the browser only the columns that changed (:func:`update_source`). Numbers go out as
float32, long arrays as binary, short ones as JSON lists.

Every redraw repaints each figure whole, and in Bokeh 3.9 each renderer of a figure
costs a style recalculation of the page on every paint. So each figure holds few
renderers (one multi-line for all curves of a plot, one scatter for all points), and
what never changes -- titles, legends, the colour scale -- is static HTML beside it
(:mod:`.legend`); a view's PNG export draws them back on (:mod:`.picture`).
"""

from __future__ import annotations

import html
import io
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, Range1d
from bokeh.plotting import figure

from ..solution import Solution
from .picture import Picture

#: Colours of the series in the line plots (colour-blind safe, Okabe-Ito).
BLUE, ORANGE, GREEN, GREY = "#0072b2", "#e69f00", "#009e73", "#555555"
MM = 1e3  # m -> mm, for axes a class reads
#: Shorter arrays go to the browser as JSON lists: Bokeh sends each numpy array as two
#: websocket frames of its own, which costs more than the numbers of a short one.
BINARY_MIN = 256


class View(Protocol):
    """A picture of one part of a :class:`Solution`: built once, updated in place."""

    def update(self, solution: Solution) -> None:
        """Show ``solution``; a part that is the same object as last time is not re-sent."""

    def __panel__(self) -> pn.viewable.Viewable:
        """The view on a page."""


def styled_figure(name: str, x_label: str, y_label: str, **kwargs: Any) -> figure:
    """A figure styled to read from the back of a room; its title is HTML beside it."""
    fig = figure(toolbar_location="above", sizing_mode="stretch_both", name=name,
                 x_axis_label=x_label, y_axis_label=y_label,
                 tools="pan,wheel_zoom,box_zoom,reset", **kwargs)
    for axis in (*fig.xaxis, *fig.yaxis):
        axis.axis_label_text_font_size = "16px"
        axis.axis_label_text_font_style = "normal"
        axis.major_label_text_font_size = "14px"
    fig.toolbar.logo = None
    return fig


def f32(values: Sequence[float] | np.ndarray) -> np.ndarray | list[float]:
    """Numbers as the browser gets them: float32 (7 digits), binary only when long."""
    arr = np.asarray(values, dtype=np.float32)
    if arr.ndim != 1 or arr.size >= BINARY_MIN:
        return np.ascontiguousarray(arr)
    return [float(f"{x:.7g}") for x in arr.tolist()]


def ints(values: np.ndarray) -> np.ndarray | list[int]:
    """Whole numbers as the browser gets them: int32, binary only when long."""
    arr = np.asarray(values, dtype=np.int32)
    return arr if arr.size >= BINARY_MIN else arr.tolist()


def _same(old: Sequence | None, new: Sequence) -> bool:
    if old is None or len(old) != len(new):
        return False
    if len(new) and isinstance(new[0], np.ndarray | list):  # one array per glyph
        return all(np.array_equal(a, b) for a, b in zip(old, new, strict=True))
    return bool(np.array_equal(np.asarray(old), np.asarray(new)))


def update_source(source: ColumnDataSource, **columns: Sequence) -> None:
    """Give ``source`` these columns (all of its columns), sending only those that changed.

    Bokeh re-sends a column whenever it is assigned, equal or not; a column that did
    not change would cost the browser its transfer, its decoding and its repaint.
    """
    changed = {k: v for k, v in columns.items() if not _same(source.data.get(k), v)}
    if not changed:
        return
    length = {len(c) for c in columns.values()}
    if set(columns) == set(source.data) and length == {len(c) for c in source.data.values()}:
        source.data.update(changed)
    else:  # new lengths: every column at once, so that they never disagree
        source.data = dict(columns)


#: Steps of the "nice" axis ends: 1, 1.5, 2, 2.5, 3, 4, 5, 6, 8 times a power of ten.
_NICE = (1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)


def _nice_ceiling(x: float) -> float:
    """The smallest nice number at or above ``x`` > 0."""
    power = 10.0 ** np.floor(np.log10(x))
    return float(next(step * power for step in _NICE if step * power >= x * (1 - 1e-12)))


class StickyRange:
    """An axis range on a coarse grid of nice ends, fixed by the data alone.

    The end is the next nice number (1, 1.5, 2, 2.5, 3, 4, 5, 6, 8 times a power of ten)
    above the data: a curve that changes a little under a slider is seen to change
    against fixed axes, the browser need not lay out new tick labels on every redraw,
    and the same scene always gets the same axes, whatever was shown before it.
    """

    HEADROOM = 1.08

    def __init__(self, name: str) -> None:
        self.range = Range1d(0.0, 1.0, name=name)

    def fit(self, lo: float, hi: float) -> None:
        """Make [lo, hi] visible; the range always includes 0 (pressures start there)."""
        lo, hi = min(lo, 0.0), max(hi, 0.0)
        if not hi - lo > 0.0 or not np.isfinite(hi - lo):
            return
        end = _nice_ceiling(hi * self.HEADROOM) if hi > 0.0 else 0.0
        start = -_nice_ceiling(-lo * self.HEADROOM) if lo < 0.0 else 0.0
        self.set(start, end)

    def set(self, start: float, end: float) -> None:
        """A range fixed by the scene rather than by the data, e.g. the column height."""
        if (self.range.start, self.range.end) != (start, end):
            self.range.update(start=start, end=end, reset_start=start, reset_end=end)


# -- static HTML: titles ---------------------------------------------------------------

def title_html(text: str) -> str:
    """A plot's title, as HTML above its figure."""
    return (f'<div class="plot-title" style="font-size:18px;font-weight:700;color:#1d2b3a">'
            f'{html.escape(text)}</div>')


def titled_plot(title: str, fig: figure, legend: pn.pane.HTML,
                extras: tuple[pn.viewable.Viewable, pn.viewable.Viewable] | None = None,
                picture: Picture | None = None) -> pn.Column:
    """A line plot on the page: its title above (with ``extras``, its CSV download and
    its about text; with ``picture``, its PNG export), the figure and its legend side by
    side; on a narrow screen the legend goes under the figure."""
    fig.min_height = fig.min_height or 240  # readable where the screen is small
    heading: list[pn.viewable.Viewable] = [pn.pane.HTML(title, margin=(4, 10, 0, 10),
                                                        sizing_mode="stretch_width")]
    buttons = [picture] if picture is not None else []
    if extras is not None:
        download, about = extras
        heading = [pn.Row(*heading, download, *buttons, sizing_mode="stretch_width"), about]
    elif buttons:
        heading = [pn.Row(*heading, *buttons, sizing_mode="stretch_width")]
    # The legend starts level with the plot's frame, under its toolbar: by a padding,
    # not a margin, which would push its box below the plot's and over what follows.
    legend.margin = (0, 6)
    legend.stylesheets = [*legend.stylesheets, BOXED_LEGEND, NARROW_LEGEND]
    return pn.Column(
        *heading,
        pn.Row(pn.pane.Bokeh(fig, sizing_mode="stretch_both", min_height=220,
                             stylesheets=[NARROW_PLOT]),
               legend, sizing_mode="stretch_both", stylesheets=[NARROW_STACK]),
        sizing_mode="stretch_both", stylesheets=[NARROW_GROW],
    )


#: On a narrow screen (a phone) a plot's legend goes under it, and the plot keeps a
#: readable height of its own instead of a share of the window's.
NARROW = "(max-width: 980px)"
NARROW_STACK = (f"@media {NARROW} {{ :host {{ flex-direction: column !important; "
                "height: auto !important; max-height: none !important; "
                "flex: 0 0 auto !important; }} }}")
#: On a narrow screen a titled plot is as tall as its plot and legend, so that what
#: follows it starts below them instead of over them.
NARROW_GROW = (f"@media {NARROW} {{ :host {{ height: auto !important; "
               "max-height: none !important; flex: 0 0 auto !important; }} }}")
#: Beside the plot a long legend scrolls within the plot's height instead of running
#: over what lies below it.
BOXED_LEGEND = ":host { overflow-y: auto; padding-top: 30px; box-sizing: border-box; }"
#: A row's flex basis is a width; stacked into a column it would become a height.
NARROW_LEGEND = (f"@media {NARROW} {{ :host {{ flex: 0 0 auto !important; "
                 "height: auto !important; max-height: none !important; }} }}")
NARROW_PLOT = (f"@media {NARROW} {{ :host {{ height: 340px !important; "
               "width: 100% !important; flex: 0 0 auto !important; }} }}")


def extras(view: str, make_csv: Callable[[], str],
           filename: str) -> tuple[pn.widgets.FileDownload, pn.pane.Markdown]:
    """The download of a view's numbers as CSV, and its "about this picture" text."""
    from ..about import about  # the words live beside the app, not in the views

    download = pn.widgets.FileDownload(
        callback=lambda: io.StringIO(make_csv()), filename=filename, label="CSV",
        color="light", width=58, height=30, margin=(4, 4), css_classes=[f"csv-{view}"],
        description="Download the numbers of this picture as a CSV file")
    return download, about(view)
