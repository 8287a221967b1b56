"""The paper's Fig. 4 and 5: base pressure against column height, with the ensemble band."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import panel as pn
from bokeh.models import (
    ColumnDataSource,
    CustomJSHover,
    GlyphRenderer,
    HoverTool,
    MultiLine,
    NumeralTickFormatter,
    Text,
    VArea,
    glyphs,
)

from ..bokeh_css import ROW_LEGEND
from ..export import base_curves_csv
from ..presenter import TALL_LABELS
from ..solution import BaseCurves, EnsembleCurve, Solution
from .base import (
    BLUE,
    GREEN,
    GREY,
    GREY_LINE,
    NARROW_GROW,
    ORANGE,
    StickyRange,
    View,
    f32,
    ints,
    narrow_plot,
    styled_figure,
    update_source,
)
from .legend import Box, Legend, Line

#: The ensemble (fidelity level 4): its mean curve and its 5-95 % band.
ENSEMBLE_COLOR, BAND_ALPHA = "#cc79a7", 0.3
COMPARE_COLORS = ("#5a8fc2", "#3f7cb8", "#2765a6", "#164f8f", "#0b3a6f")
# Short, for a projector's first screen: the about text gives each its equation.
NETWORK = "force network"
MEANFIELD = "mean field"
JANSSEN = "Janssen"
SATURATION = "saturation"
HYDROSTATIC = "no friction"
#: The curves: label -> colour, width, dash.
CURVE_STYLES = {
    NETWORK: (BLUE, 3.5, "solid"),
    MEANFIELD: (ORANGE, 3.0, "dashdot"),
    JANSSEN: (GREEN, 3.0, "dotted"),
    SATURATION: (GREY, 2.0, "dashed"),
    HYDROSTATIC: (GREY_LINE, 2.0, "solid"),
}
COMPARED = "compared curves, labelled"
ENSEMBLE = "ensemble: mean and 5-95 % band"
#: The curves the tooltip reads at the hovered layer, by the name its fields give them.
HOVERED = {"meanfield": MEANFIELD, "janssen": JANSSEN, "hydrostatic": HYDROSTATIC}
#: A curve's pressure at the hovered layer (``$index``), Pa, read from the curves' own
#: source: the tooltip's ``$index{janssen}`` names the curve. So a redraw sends each
#: curve once, not again in the tooltip's table.
CURVE_AT_JS = """
const k = curves.data.label.indexOf(names[format]);
const v = k < 0 ? NaN : Number(curves.data.ys[k][value]);
return Number.isFinite(v) ? Math.round(v).toLocaleString("en-US") : "–";
"""
#: The legend's width beside the plot, px: its longest label on one or two lines.
LEGEND_WIDTH = 190
#: Labels written on the plot closer than this share of the y axis are pushed apart.
LABEL_GAP = 0.07
#: A label's lift above its point, px (Bokeh's y_offset: negative is up).
LABEL_LIFT = -3.0
#: A note's gap to the plot's edge, px, and its size: 14 px text, about 7.7 px a
#: character, lines 1.2 times as tall (Bokeh's). It must fit the smallest plot, a
#: phone's (about 280 x 220 px).
NOTE_GAP_PX, NOTE_CHAR_PX, NOTE_LINE_PX = 6.0, 7.7, 16.8
SMALLEST_FRAME_PX = (280.0, 220.0)
#: The notes on the plot, each in lines that fit its smallest width.
NO_SATURATION_NOTE = ("no saturation without", "wall friction (φ = 0)")
OTHER_LOADS_NOTE = ("other loads: first put a", "uniform or point load on top")


def note_corner(curves: Sequence[tuple[np.ndarray, np.ndarray]], x_end: float,
                y_range: tuple[float, float], lines: Sequence[str]) -> str:
    """The corner, "bottom" (right) or "top" (left), where a note of ``lines`` lies clear
    of every curve (each its layers and pressures, Pa) on the smallest plot, whose x
    runs from 0 to ``x_end`` layers and y over ``y_range``, Pa; "bottom" if neither is.

    Bottom right suits most scenes: with no load on top every curve rises from naught.
    A load on top lifts them there, and the top left is clear unless they level off
    high at once."""
    width = (NOTE_CHAR_PX * max(map(len, lines)) + NOTE_GAP_PX) / SMALLEST_FRAME_PX[0]
    height = (NOTE_LINE_PX * len(lines) + NOTE_GAP_PX) / SMALLEST_FRAME_PX[1]
    for corner, xs, ys in (("bottom", (1 - width, 1), (0, height)),
                           ("top", (0, width), (1 - height, 1))):
        if not _crossed(curves, x_end, y_range, xs, ys):
            return corner
    return "bottom"


def label_place(curves: Sequence[tuple[np.ndarray, np.ndarray]], x_end: float,
                y_range: tuple[float, float], level: float, text: str) -> tuple[float, str]:
    """Where a label of ``text`` for the line at ``level`` (Pa), at the plot's right end,
    lies clear of ``curves`` on the smallest plot: its height, Pa, and its baseline.

    On its line, over it ("bottom") or under it ("top"), where either is clear; else
    just over every curve there, or just under them, where the plot has room: in a
    deep, narrow column the curves level off at the line, the mean field just over it
    and the network just under it. On its line, over it, if nothing is clear."""
    width = (NOTE_CHAR_PX * len(text) + NOTE_GAP_PX) / SMALLEST_FRAME_PX[0]
    height = (NOTE_LINE_PX + NOTE_GAP_PX) / SMALLEST_FRAME_PX[1]
    gap = NOTE_GAP_PX / SMALLEST_FRAME_PX[1]
    lo, hi = y_range
    if not hi > lo or not x_end > 0.0:
        return level, "bottom"
    at = (level - lo) / (hi - lo)
    span = (1 - width, 1)
    for baseline, ys in (("bottom", (at, at + height)), ("top", (at - height, at))):
        if not _crossed(curves, x_end, y_range, span, ys):
            return level, baseline
    # The curves near the line there (within two labels' height of it), in the plot's
    # height: the label goes over the highest of them, or under the lowest.
    grid = np.linspace(span[0], span[1], 101) * x_end
    there = np.concatenate([(np.interp(grid, xs, ys, left=np.nan, right=np.nan) - lo)
                            / (hi - lo) for xs, ys in curves])
    near = there[np.abs(there - at) <= 2 * height]
    if not near.size:  # only a steep line crossed a box, between two samples here
        return level, "bottom"
    top, bottom = float(near.max()), float(near.min())
    if top + gap + height <= 1.0:
        return lo + (top + gap) * (hi - lo), "bottom"
    if bottom - gap - height >= 0.0:
        return lo + (bottom - gap) * (hi - lo), "top"
    return level, "bottom"


def _crossed(curves: Sequence[tuple[np.ndarray, np.ndarray]], x_end: float,
             y_range: tuple[float, float], box_x: tuple[float, float],
             box_y: tuple[float, float]) -> bool:
    """Whether a curve (layers, Pa) runs through the box of the plot's width and height
    shares ``box_x``, ``box_y``; the plot's x runs from 0 to ``x_end``, its y over
    ``y_range``. With no plot to place it in yet, none does."""
    lo, hi = y_range
    if not hi > lo or not x_end > 0.0:
        return False
    grid = np.linspace(0.0, 1.0, 401)  # of the plot's width
    inside = (grid >= box_x[0]) & (grid <= box_x[1])
    for xs, ys in curves:
        y = (np.interp(grid * x_end, xs, ys, left=np.nan, right=np.nan) - lo) / (hi - lo)
        # A segment between two samples passes the box if its span meets the box's.
        a, b = y[:-1], y[1:]
        if (inside[:-1] & inside[1:] & (np.fmax(a, b) >= box_y[0])
                & (np.fmin(a, b) <= box_y[1])).any():
            return True
    return False


class BaseCurvePlot(View):
    """Base pressure against the number of layers: the network, the 2-D mean field,
    Janssen's slab, the saturation level, compared curves and the ensemble's band."""

    key = "basecurve"
    title = "Base pressure (Fig. 4, 5)"
    tab = "Base pressure"
    heading_title = "Fig. 4, 5"
    order = 10
    parts = ("curves", "ensemble")
    filename = "base-pressure"
    legend = Legend.of(
        [([Line(c, w, d)], label) for label, (c, w, d) in CURVE_STYLES.items()]
        + [([Line(COMPARE_COLORS[1], 2), Line(COMPARE_COLORS[3], 2)], COMPARED),
           ([Line(ENSEMBLE_COLOR, 3, "dashed"), Box(ENSEMBLE_COLOR, BAND_ALPHA, False)],
            ENSEMBLE)]
    )

    def __init__(self) -> None:
        self.curves = ColumnDataSource(dict(xs=[], ys=[], label=[], color=[], width=[],
                                            dash=[]), name="curves")
        self.texts = ColumnDataSource(dict(x=[], y=[], text=[], align=[], baseline=[],
                                           lift=[]), name="curve-labels")
        self.x = StickyRange("curve-x")
        self.y = StickyRange("curve-y")
        fig = styled_figure("base-curve", "column height (layers)", "base pressure (Pa)",
                            x_range=self.x.range, y_range=self.y.range)
        fig.yaxis.formatter = NumeralTickFormatter(format="0,0")
        # The ensemble's band under every curve, and its mean: their renderers are made
        # when it is first shown (_with_band), and hidden while it is off.
        self.band = ColumnDataSource(dict(x=[], low=[], high=[], mean=[]), name="ensemble")
        self._band: GlyphRenderer | None = None
        self._mean: GlyphRenderer | None = None
        fig.add_glyph(self.curves, MultiLine(xs="xs", ys="ys", line_color="color",
                                             line_width="width", line_dash="dash"))
        fig.add_glyph(self.texts, Text(x="x", y="y", text="text", text_align="align",
                                       text_baseline="baseline", text_font_size="14px",
                                       text_color="#333333", y_offset="lift"))
        # Each curve's own value under the cursor's column height: a line drawn
        # transparent along the network holds one row per layer, and the tooltip follows
        # its x; the other curves are read from their own source at that row.
        self.table = ColumnDataSource(dict(x=[], depth=[], network=[]), name="curve-table")
        probe = fig.add_glyph(self.table, glyphs.Line(x="x", y="network", line_alpha=0.0))
        curve_at = CustomJSHover(args=dict(curves=self.curves, names=HOVERED),
                                 code=CURVE_AT_JS, name="curve-at")
        fig.add_tools(HoverTool(renderers=[probe], mode="vline", tooltips=[
            ("column height", "@x{0} layers, @depth{0.000} m"),
            ("force network", "@network{0,0} Pa"), ("mean field", "$index{meanfield} Pa"),
            ("Janssen", "$index{janssen} Pa"), ("no friction", "$index{hydrostatic} Pa")],
            formatters={"$index": curve_at}))
        super().__init__(fig, self.legend)
        # The legend names only what is drawn: each part of the plot says what it draws
        # (:meth:`shows`), the curves here, the overlay's on the same figure its own.
        self.legend_pane = pn.pane.HTML("", width=LEGEND_WIDTH, css_classes=["curve-legend"])
        self._named: dict[str, tuple[str, ...]] = {}
        self._low, self._high = 0.0, 1.0  # the curves' own extent, Pa
        self._texts: dict[str, list] = dict(x=[], y=[], text=[], baseline=[], lift=[])
        self._ensemble: EnsembleCurve | None = None

    def layout(self) -> pn.Column:
        # The legend as it is once every view on this figure has added its rows, under
        # the plot in one or two lines: beside it, it would take a fifth of its width.
        self.figure.min_height = 240
        self.figure.tags = [*self.figure.tags, TALL_LABELS]  # two lines under the plot
        self.legend_pane.param.update(width=None, sizing_mode="stretch_width", margin=(0, 10),
                                      stylesheets=[*self.legend_pane.stylesheets, ROW_LEGEND])
        return pn.Column(
            *self.heading(),
            pn.pane.Bokeh(narrow_plot(self.figure), sizing_mode="stretch_both", min_height=220),
            self.legend_pane, sizing_mode="stretch_both", stylesheets=[NARROW_GROW],
        )

    def shows(self, part: str, labels: Sequence[str]) -> None:
        """Say that ``part`` of the plot now draws the legend rows ``labels``: the
        legend on the page and on the PNG then names just what is drawn."""
        labels = tuple(labels)
        if self._named.get(part) == labels:
            return
        self._named[part] = labels
        drawn = self.legend.only({label for named in self._named.values() for label in named})
        self.legend_pane.object = drawn.html()
        self.picture.show(drawn)

    def csv_of(self, solution: Solution) -> str:
        return base_curves_csv(solution.curves, solution.scene, solution.ensemble)

    def line(self, label: str) -> np.ndarray:
        """The pressures of one curve as the browser has them (for tests), Pa."""
        return np.asarray(self.curves.data["ys"][list(self.curves.data["label"]).index(label)])

    def draw(self, solution: Solution, changed: frozenset[str]) -> None:
        """Show the solution's curves and its ensemble; what did not change is not re-sent."""
        if "curves" in changed:
            self._compare_loads = solution.scene.get("compare") == "loads"
            self._show_curves(solution.curves)
        if "ensemble" in changed:
            self._ensemble = ensemble = solution.ensemble
            if ensemble is None or ensemble.done == 0:
                self._clear_ensemble()
            else:
                self._show_ensemble(ensemble)

    def _show_ensemble(self, ensemble: EnsembleCurve) -> None:
        layers = np.arange(1, ensemble.mean.size + 1, dtype=np.int32)
        band, mean = self._with_band()
        update_source(self.band, x=layers, low=f32(ensemble.low), high=f32(ensemble.high),
                      mean=f32(ensemble.mean))
        band.visible = mean.visible = True
        self.shows("ensemble", [ENSEMBLE])
        # The axis holds the curves and the band together, so the curves stay in view.
        self.y.fit(min(self._low, float(ensemble.low.min())),
                   max(self._high, float(ensemble.high.max())))
        self._band_text(ensemble)

    def _with_band(self) -> tuple[GlyphRenderer, GlyphRenderer]:
        """The band's renderers, made the first time it is shown: the band under every
        curve, its mean over the curves, as they are drawn."""
        if self._band is None or self._mean is None:
            self._band = GlyphRenderer(data_source=self.band, glyph=VArea(
                x="x", y1="low", y2="high", fill_color=ENSEMBLE_COLOR, fill_alpha=BAND_ALPHA))
            self._mean = GlyphRenderer(data_source=self.band, glyph=glyphs.Line(
                x="x", y="mean", line_color=ENSEMBLE_COLOR, line_width=3, line_dash="dashed"))
            drawn = self.figure.renderers  # the curves first
            self.figure.renderers = [self._band, drawn[0], self._mean, *drawn[1:]]
        return self._band, self._mean

    def _band_text(self, ensemble: EnsembleCurve | None) -> None:
        """The band's width at the base, written beside it: at small spreads the
        packings differ by a few per cent, a band only a few pixels wide."""
        texts = dict(self._texts)
        if ensemble is not None and ensemble.mean.size:
            i = ensemble.mean.size - 1
            width = float(ensemble.high[i] - ensemble.low[i])
            share = 100 * width / float(ensemble.mean[i]) if ensemble.mean[i] else 0.0
            texts["x"] = [*texts["x"], float(i + 1)]
            texts["y"] = [*texts["y"], float(ensemble.low[i])]
            texts["text"] = [*texts["text"], f"5-95 % band at the base: {width:,.0f} Pa "
                                              f"({share:.1f} % of the mean)"]
            texts["baseline"] = [*texts["baseline"], "bottom"]
            texts["lift"] = [*texts["lift"], LABEL_LIFT]
        # Labels in the left half of the plot start at their point, others end there.
        half = 0.5 * self.x.range.end
        update_source(self.texts, x=f32(texts["x"]), y=f32(texts["y"]), text=texts["text"],
                      align=["left" if x < half else "right" for x in texts["x"]],
                      baseline=texts["baseline"], lift=f32(texts["lift"]))

    def _clear_ensemble(self) -> None:
        if self._band is not None and self._mean is not None:
            self._band.visible = self._mean.visible = False
        self.shows("ensemble", [])
        update_source(self.band, x=[], low=[], high=[], mean=[])
        self._band_text(None)

    def _show_curves(self, curves: BaseCurves) -> None:
        n = ints(curves.layers)
        last = int(curves.layers[-1])
        rows = []  # drawn in order: compared curves underneath, the network on top
        for i, (label, p) in enumerate(curves.compare):
            rows.append((label, n, p, (COMPARE_COLORS[-1 - i % len(COMPARE_COLORS)], 2.0,
                                       "solid")))
        if curves.hydrostatic is not None:
            rows.append((HYDROSTATIC, n, curves.hydrostatic, CURVE_STYLES[HYDROSTATIC]))
        if curves.saturation is not None:
            rows.append((SATURATION, [int(curves.layers[0]), last],
                         np.array([curves.saturation] * 2), CURVE_STYLES[SATURATION]))
        for label, p in ((JANSSEN, curves.janssen), (MEANFIELD, curves.meanfield),
                         (NETWORK, curves.network)):
            rows.append((label, n, p, CURVE_STYLES[label]))
        update_source(self.curves, xs=[r[1] for r in rows], ys=[f32(r[2]) for r in rows],
                      label=[r[0] for r in rows], color=[r[3][0] for r in rows],
                      width=f32([r[3][1] for r in rows]), dash=[r[3][2] for r in rows])
        self.shows("curves", [label for label in CURVE_STYLES if label in {r[0] for r in rows}]
                   + ([COMPARED] if curves.compare else []))
        empty = np.zeros(0)
        depth = curves.depth if curves.depth is not None else empty
        update_source(self.table, x=n, depth=f32(depth), network=f32(curves.network))
        end = float(last + max(1, last // 50))
        self.x.set(0.0, end)
        if depth.size:  # depth in metres beside layers (the tooltip has each one's)
            # Two lines: one would be cut at the plot's edge on a laptop.
            label = (f"column height (layers)\n"
                     f"one layer ≈ {1e3 * float(depth[-1]) / last:.2g} mm")
            if self.figure.xaxis[0].axis_label != label:
                self.figure.xaxis[0].axis_label = label
        # The hydrostatic line grows without bound: it sets no axis of its own, so the
        # curves of the model keep the plot.
        fitted = [r for r in rows if r[0] != HYDROSTATIC]
        self._low = min(float(np.min(r[2])) for r in fitted)
        self._high = max(float(np.max(r[2])) for r in fitted)
        self.y.fit(self._low, self._high)
        texts = [(*label, "bottom", LABEL_LIFT) for label in self._labels(curves, last)]
        y_range = (self.y.range.start, self.y.range.end)
        drawn = [(r[0], np.asarray(r[1], float), np.asarray(r[2], float)) for r in rows]
        if curves.saturation is not None:
            # Over its line, or under it where a curve runs over it (the mean field in a
            # deep, narrow column): the curves level off there.
            label = f"saturation {curves.saturation:,.0f} Pa"
            at, side = label_place([(x, y) for name, x, y in drawn if name != SATURATION],
                                   end, y_range, curves.saturation, label)
            texts.append((last, at, label, side,
                          LABEL_LIFT if side == "bottom" else -LABEL_LIFT))
        # The notes, in a corner no curve runs through, in lines that fit a phone's
        # plot: written across the plot, a line ran through them, and on a phone
        # they were cut at its left edge.
        lines = [*(NO_SATURATION_NOTE if curves.saturation is None else ()),
                 *(OTHER_LOADS_NOTE if not curves.compare and curves.load == "none"
                   and self._compare_loads else ())]
        if lines:
            corner = note_corner([(x, y) for _, x, y in drawn], end, y_range, lines)
            texts.append((last, y_range[0], "\n".join(lines), "bottom", -NOTE_GAP_PX)
                         if corner == "bottom" else
                         (0.01 * end, y_range[1], "\n".join(lines), "top", NOTE_GAP_PX))
        self._texts = {key: [t[i] for t in texts]
                       for i, key in enumerate(("x", "y", "text", "baseline", "lift"))}
        self._band_text(self._ensemble)

    #: Whether the scene asks to compare other loads (set by :meth:`draw`).
    _compare_loads = False

    def _labels(self, curves: BaseCurves, last: int) -> list[tuple[float, float, str]]:
        """Labels of the network and the compared curves, written where the curves lie
        furthest apart (near the top for other loads, at the base for other widths) and
        pushed apart where they would overlap."""
        if not curves.compare:
            return []
        named = [(label, np.asarray(p, float)) for label, p in curves.compare]
        named.append(("this scene", np.asarray(curves.network, float)))
        stack = np.vstack([p for _, p in named])
        at = int(np.argmax(stack.max(axis=0) - stack.min(axis=0)))
        at = min(max(at, last // 6), last - 1)  # not on the y axis itself
        gap = LABEL_GAP * (self.y.range.end - self.y.range.start)
        order = sorted(range(len(named)), key=lambda k: stack[k, at])
        placed: list[float] = []
        for k in order:
            y = float(stack[k, at])
            if placed and y - placed[-1] < gap:
                y = placed[-1] + gap
            placed.append(y)
        return [(at + 1, y, named[k][0]) for k, y in zip(order, placed, strict=True)]
