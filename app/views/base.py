"""What the views share: figures styled for a room, in-place updates, axes, legends.

A view owns a Bokeh figure and its ColumnDataSources, built once; its ``update`` sends
the browser only the columns that changed (:func:`update_source`). Numbers go out as
float32, long arrays as binary, short ones as JSON lists.

Every redraw repaints each figure whole, and in Bokeh 3.9 each renderer of a figure
costs a style recalculation of the page on every paint. So each figure holds few
renderers (one multi-line for all curves of a plot, one scatter for all points), and
what never changes -- titles, legends, the colour scale -- is static HTML beside it
(:mod:`.legend`); a view's PNG export draws them back on (:mod:`.picture`).

:class:`View` is what every picture is: it declares its key, title, tab, the parts of
the Solution it draws and what its CSV holds, once, as class attributes; the class
itself registers it, so that the page's tabs, buttons and :class:`~app.views.Views`
follow from the view's own file.
"""

from __future__ import annotations

import html
import io
from collections.abc import Callable, Sequence
from operator import attrgetter
from typing import Any, ClassVar

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, Grid, Range1d
from bokeh.plotting import figure

from ..bokeh_css import ROW_LEGEND
from ..presenter import TALL_LABELS
from ..solution import Solution
from .legend import Legend
from .picture import Picture

#: Colours of the series in the line plots: Okabe-Ito's colour-blind safe set, its orange
#: darkened so that every line stands out from the white plot at 3:1 or more (WCAG 1.4.11).
BLUE, ORANGE, GREEN, GREY = "#0072b2", "#b87800", "#009e73", "#555555"
#: A reference line drawn under the curves: no friction (the base curve, the silo).
GREY_LINE = "#767676"
MM = 1e3  # m -> mm, for axes a class reads
#: Shorter arrays go to the browser as JSON lists: Bokeh sends each numpy array as two
#: websocket frames of its own, which costs more than the numbers of a short one.
BINARY_MIN = 256


def styled_figure(name: str, x_label: str, y_label: str, grid: bool = True,
                  **kwargs: Any) -> figure:
    """A figure styled to read from the back of a room; its title is HTML beside it, so
    that the figure has none (not an empty one: every model is a session's to build).
    ``grid=False``: no grid, not a hidden one."""
    fig = figure(title=None, toolbar_location="above", sizing_mode="stretch_both", name=name,
                 x_axis_label=x_label, y_axis_label=y_label,
                 tools="pan,wheel_zoom,box_zoom,reset", **kwargs)
    if not grid:
        fig.center = [r for r in fig.center if not isinstance(r, Grid)]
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


def titled_plot(heading: list[pn.viewable.Viewable], fig: figure,
                legend: pn.pane.HTML, *, legend_under: bool = False) -> pn.Column:
    """A line plot on the page: its ``heading`` (:meth:`View.heading`) above, the figure
    and its legend side by side; on a narrow screen the legend goes under the figure, and
    with ``legend_under`` so it does wherever the pictures' box is narrower than
    :data:`LEGEND_UNDER_PX` (for a long legend), the plot then as tall as its least
    height and what follows it below it (the page scrolls); in presenter mode that least
    height is the taller one its labels need (``TALL_LABELS``)."""
    fig.min_height = fig.min_height or 240  # readable where the screen is small
    if legend_under and TALL_LABELS not in fig.tags:
        fig.tags = [*fig.tags, TALL_LABELS]
    # The legend starts level with the plot's frame, under its toolbar: by a padding,
    # not a margin, which would push its box below the plot's and over what follows.
    legend.margin = (0, 6)
    legend.stylesheets = [*legend.stylesheets, BOXED_LEGEND, NARROW_LEGEND]
    row_sheets, box_sheets = [NARROW_STACK], [NARROW_GROW]
    if legend_under:
        row_sheets.append(f"{STACKED_QUERY} {{ {STACKED} }}")
        box_sheets.append(GROWN_WHEN_STACKED)
        legend.stylesheets = [*legend.stylesheets, f"{STACKED_QUERY} {{ {LEGEND_UNDER} }}"]
    return pn.Column(
        *heading,
        pn.Row(pn.pane.Bokeh(narrow_plot(fig), sizing_mode="stretch_both", min_height=220),
               legend, sizing_mode="stretch_both", stylesheets=row_sheets),
        sizing_mode="stretch_both", stylesheets=box_sheets,
    )


#: px: in a pictures' box narrower than this a long legend (Fig. 7's eight rows, the
#: silo's note) goes under its plot (:func:`titled_plot`); beside it, in half of a
#: 1280 px screen, it left the plot 290 px and ran out of its box, over what follows.
LEGEND_UNDER_PX = 860
#: The container name of the box the pictures are shown in (the page's tabs), whose width
#: a :func:`titled_plot` asks for its legend's place; :data:`PICTURES_BOX` makes a box it.
PICTURES = "pictures"
PICTURES_BOX = f":host {{ container: {PICTURES} / inline-size; }}"
STACKED_QUERY = f"@container {PICTURES} (max-width: {LEGEND_UNDER_PX}px)"
#: A legend under its plot: as wide as the plot and as tall as its rows, which run side
#: by side (``ROW_LEGEND``'s rule) instead of one under another.
LEGEND_UNDER = (":host { width: auto !important; min-width: 0 !important; "
                "align-self: stretch !important; flex: 0 0 auto !important; "
                "height: auto !important; max-height: none !important; "
                "padding-top: 0 !important; overflow-y: visible !important; } "
                "div:has(> .legend) { width: auto !important; min-width: 0 !important; } "
                + ROW_LEGEND)


#: On a narrow screen (a phone) a plot's legend goes under it, and the plot keeps a
#: readable height of its own instead of a share of the window's.
NARROW = "(max-width: 980px)"
STACKED = (":host { flex-direction: column !important; height: auto !important; "
           "max-height: none !important; flex: 0 0 auto !important; }")
NARROW_STACK = f"@media {NARROW} {{ {STACKED} }}"
#: On a narrow screen a titled plot is as tall as its plot and legend, so that what
#: follows it starts below them instead of over them.
GROWN = ":host { height: auto !important; max-height: none !important; flex: 0 0 auto !important; }"
NARROW_GROW = f"@media {NARROW} {{ {GROWN} }}"
#: A box that holds a titled plot with its legend under it, as tall as what it holds.
GROWN_WHEN_STACKED = f"{STACKED_QUERY} {{ {GROWN} }}"
#: Beside the plot a long legend scrolls within the plot's height instead of running
#: over what lies below it.
BOXED_LEGEND = ":host { overflow-y: auto; padding-top: 30px; box-sizing: border-box; }"
#: A row's flex basis is a width; stacked into a column it would become a height.
NARROW_LEGEND = (f"@media {NARROW} {{ :host {{ flex: 0 0 auto !important; "
                 "height: auto !important; max-height: none !important; }} }}")
NARROW_PLOT = (f"@media {NARROW} {{ :host {{ height: 340px !important; "
               "width: 100% !important; flex: 0 0 auto !important; }} }}")


def narrow_plot(fig: figure) -> figure:
    """``fig``, 340 px tall on a narrow screen instead of its least height (240 px).
    The style sheet goes on the figure: those of a ``pn.pane.Bokeh`` reach no element."""
    if NARROW_PLOT not in fig.stylesheets:
        fig.stylesheets = [*fig.stylesheets, NARROW_PLOT]
    return fig


# -- the view: one picture of parts of a Solution ---------------------------------------

#: Every view class by its key, in the order their modules defined them.
_REGISTRY: dict[str, type[View]] = {}


def registered() -> tuple[type[View], ...]:
    """Every view class: those standing on their own by :attr:`View.order`, then those
    drawn in another's tab (:attr:`View.host`) by theirs, so a host comes first."""
    def place(view: type[View]) -> tuple[int, int, int]:
        if view.host is None:
            return (0, view.order, 0)
        return (1, view.host.order, view.order)

    return tuple(sorted(_REGISTRY.values(), key=place))


def _same_part(old: object, new: object) -> bool:
    """A part is unchanged if it is the same object; a number or text, if it is equal."""
    return old is new or (isinstance(new, int | float | str) and old == new)


class View:
    """A picture of parts of a :class:`Solution`: built once, updated in place.

    A subclass declares, once, as class attributes: its :attr:`key`, :attr:`title`,
    :attr:`tab`, :attr:`order`, the Solution's :attr:`parts` it draws, its files'
    :attr:`filename`; it defines :meth:`draw` (the in-place update of what changed),
    :meth:`layout` (the view on the page) and, for a CSV button, :meth:`csv_of`. Its
    about text is :attr:`about_text` or ``app/texts/<key>.md``. Defining the class
    registers it; :class:`~app.views.Views` then builds it for every page.
    """

    #: The view's name: its attribute of ``Views``, its buttons' and about text's CSS
    #: classes (``csv-<key>``, ``png-<key>``, ``about-<key>``), its text's file name.
    key: ClassVar[str]
    #: The title above the picture and on its PNG, plain text.
    title: ClassVar[str] = ""
    #: The title of its tab among the page's pictures; None: no tab of its own (the
    #: force map stands beside the tabs; a hosted view sits in its host's tab).
    tab: ClassVar[str | None] = None
    #: What the heading above the picture says where its tab already names it (its
    #: PNG keeps :attr:`title`); None: the title.
    heading_title: ClassVar[str | None] = None
    #: Its place among the views: the order of the tabs and of the updates.
    order: ClassVar[int] = 0
    #: The parts of the Solution it draws, as attribute paths (``"contacts.f_max"``).
    #: A solution whose parts are those drawn last time is not drawn again.
    parts: ClassVar[tuple[str, ...]] = ()
    #: Its files' name without the suffix: ``<filename>.csv`` and ``<filename>.png``.
    filename: ClassVar[str] = ""
    #: Its "about this picture" Markdown; None: ``app/texts/<key>.md``, if there is one.
    about_text: ClassVar[str | None] = None
    #: The view under which it sits in one tab; it is built as ``cls(host)``.
    host: ClassVar[type[View] | None] = None
    #: Whether it draws on its host's figure: then it is built only on a page whose
    #: host is that view (not on a page that swaps in another, like ``app.plain``).
    on_host_figure: ClassVar[bool] = True
    #: Its parts are computed only while its tab is shown: a solution without them
    #: leaves the picture (and its CSV) as they were.
    while_shown: ClassVar[bool] = False

    _getters: ClassVar[tuple[Callable[[Solution], Any], ...]] = ()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls._getters = tuple(attrgetter(path) for path in cls.parts)
        if "key" not in cls.__dict__:
            return
        known = _REGISTRY.get(cls.key)
        if known is not None and known.__qualname__ != cls.__qualname__:
            raise TypeError(f"view key {cls.key!r} of {cls.__qualname__} is taken by "
                            f"{known.__qualname__}")
        _REGISTRY[cls.key] = cls  # a module loaded again replaces its own class

    def __init__(self, fig: figure | None = None, legend: Legend | None = None) -> None:
        """A view; with ``fig``, its figure and the figure's PNG export with ``legend``."""
        self.figure = fig
        self.picture: Picture | None = None
        if fig is not None:
            self.picture = Picture(fig, self.title, f"{self.filename}.png", self.key,
                                   legend)
        #: The last solution taken (the one its CSV is of), or None.
        self.solution: Solution | None = None
        #: The parts drawn: a view is built as the picture of a solution without them.
        self._drawn: tuple[Any, ...] = (None,) * len(self.parts)
        self._panel: pn.viewable.Viewable | None = None

    # -- what a view defines ---------------------------------------------------------------

    def draw(self, solution: Solution, changed: frozenset[str]) -> None:
        """Draw ``solution`` in place; ``changed`` names the :attr:`parts` that are not
        those drawn last time (at first, those that are not None)."""
        raise NotImplementedError

    def layout(self) -> pn.viewable.Viewable:
        """The view on the page, built once (:meth:`heading` gives its title row)."""
        raise NotImplementedError

    def csv_of(self, solution: Solution) -> str:
        """What its CSV holds for ``solution``: a view that defines this has a CSV
        button (made by :func:`app.export.csv_text`)."""
        raise NotImplementedError

    # -- what the base does ------------------------------------------------------------------

    @classmethod
    def has_csv(cls) -> bool:
        return cls.csv_of is not View.csv_of

    def update(self, solution: Solution) -> None:
        """Show ``solution``; parts that are the same objects as last time are not re-sent."""
        parts = tuple(get(solution) for get in self._getters)
        if self.while_shown and all(p is None for p in parts):
            return
        self.solution = solution
        changed = frozenset(name for name, old, new in zip(self.parts, self._drawn, parts,
                                                           strict=True)
                            if not _same_part(old, new))
        if changed:
            self._drawn = parts
            self.draw(solution, changed)

    def csv(self) -> str:
        """The numbers on screen as CSV, at full precision ("" before the first)."""
        return "" if self.solution is None else self.csv_of(self.solution)

    def __panel__(self) -> pn.viewable.Viewable:
        if self._panel is None:
            self._panel = self.layout()
        return self._panel

    def heading(self, stretch: bool = True) -> list[pn.viewable.Viewable]:
        """The title with the CSV and PNG buttons beside it, and the about text under
        them; ``stretch``: the row takes the view's width, the buttons at its end."""
        wide: dict[str, Any] = {"sizing_mode": "stretch_width"} if stretch else {}
        row: list[pn.viewable.Viewable] = [
            pn.pane.HTML(title_html(self.heading_title or self.title), margin=(4, 10, 0, 10),
                         **wide)]
        if self.has_csv():
            row.append(pn.widgets.FileDownload(
                callback=lambda: io.StringIO(self.csv()), filename=f"{self.filename}.csv",
                label="CSV", color="light", width=58, height=30, margin=(4, 4),
                css_classes=[f"csv-{self.key}"],
                description="Download the numbers of this picture as a CSV file"))
        if self.picture is not None:
            row.append(self.picture)
        heading: list[pn.viewable.Viewable] = [pn.Row(*row, **wide)]
        about = self.about()
        if about is not None:
            heading.append(about)
        return heading

    def about(self) -> pn.pane.Markdown | None:
        """Its "about this picture" text, folded; None for a view without one."""
        from .. import about as words  # the words live beside the app, not in the views

        body = self.about_text if self.about_text is not None else words.text(self.key)
        return None if body is None else words.about(self.key, body)
