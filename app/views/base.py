"""The explorer's plots: built once, then updated in place.

Each view owns a Bokeh figure and its ColumnDataSources. ``show`` takes numbers the
model has already computed and sends the browser only the columns that changed: a new
friction angle re-sends the force columns of the map, never the particle positions.
Positions go out as float32 in mm, forces as float32 in N. The views compute no physics.

Every redraw repaints each figure whole, and in Bokeh 3.9 each renderer of a figure
costs a style recalculation of the page on every paint. So each figure holds few
renderers (one multi-line for all curves of a plot, one scatter for all points), and
what never changes -- titles, legends, the colour scale -- is static HTML beside it.
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from bokeh.models import (
    ColumnDataSource,
    CustomJS,
    HoverTool,
    Label,
    LinearColorMapper,
    NumeralTickFormatter,
    Range1d,
)
from bokeh.palettes import Inferno256
from bokeh.plotting import figure

from granpack import Column2D, Network2D
from granpack.network import top_distribution

#: Above this many contacts (layers x 2m) the map is an image, one pixel per contact:
#: a layer is then under 2 px high at projector size, and painting every segment and
#: disc in software rendering costs several hundred ms.
SEGMENT_LIMIT = 20_000

#: Strong chains dark, weak ones pale: the paper's Fig. 3 draws strong chains black.
FORCE_PALETTE = tuple(reversed(Inferno256[:232]))
#: Tension has a colour of its own, outside the force palette.
TENSION_COLOR = "#0a9cf5"
WALL_COLOR = "#2b2b2b"
GRAIN_FILL, GRAIN_LINE, BASE_FILL = "#ecebe6", "#a3a3a3", "#8f8f8f"
LOAD_COLOR = "#1b7f3b"
#: Colours of the series in the line plots (colour-blind safe, Okabe-Ito).
BLUE, ORANGE, GREEN, GREY = "#0072b2", "#e69f00", "#009e73", "#555555"
#: The ensemble (fidelity level 4): its mean curve and its 5-95 % band.
ENSEMBLE_COLOR, BAND_ALPHA = "#cc79a7", 0.3
COMPARE_COLORS = ("#9ecae1", "#6baed6", "#4292c6", "#2171b5", "#08519c")
#: Bokeh's named dashes, and the same as SVG dash arrays for the HTML legends.
DASHES = {"solid": "", "dashed": "6", "dotted": "2 4", "dashdot": "6 4 2 4"}

MM = 1e3  # m -> mm, for axes a class reads
MIN_WIDTH, MAX_WIDTH = 0.4, 5.0  # px: contact line width at f = 0 and at f = f_max
TENSION_WIDTH = 2.5  # px
WALL_WIDTH, LOAD_WIDTH = 5.0, 3.0  # px


def _figure(name: str, x_label: str, y_label: str, **kwargs) -> figure:
    """A figure styled to read from the back of a room; its title is HTML beside it."""
    fig = figure(toolbar_location="above", sizing_mode="stretch_both", name=name,
                 x_axis_label=x_label, y_axis_label=y_label,
                 tools="pan,wheel_zoom,box_zoom,reset,save", **kwargs)
    for axis in (*fig.xaxis, *fig.yaxis):
        axis.axis_label_text_font_size = "16px"
        axis.axis_label_text_font_style = "normal"
        axis.major_label_text_font_size = "14px"
    fig.toolbar.logo = None
    return fig


#: Shorter arrays go to the browser as JSON lists: Bokeh sends each numpy array as two
#: websocket frames of its own, which costs more than the numbers of a short one.
BINARY_MIN = 256


def _f32(values: Sequence[float] | np.ndarray) -> np.ndarray | list[float]:
    """Numbers as the browser gets them: float32 (7 digits), binary only when long."""
    arr = np.asarray(values, dtype=np.float32)
    if arr.ndim != 1 or arr.size >= BINARY_MIN:
        return np.ascontiguousarray(arr)
    return [float(f"{x:.7g}") for x in arr.tolist()]


def _ints(values: np.ndarray) -> np.ndarray | list[int]:
    arr = np.asarray(values, dtype=np.int32)
    return arr if arr.size >= BINARY_MIN else arr.tolist()


def _same(old: Sequence | None, new: Sequence) -> bool:
    if old is None or len(old) != len(new):
        return False
    if len(new) and isinstance(new[0], np.ndarray | list):  # one array per glyph
        return all(np.array_equal(a, b) for a, b in zip(old, new, strict=True))
    return bool(np.array_equal(np.asarray(old), np.asarray(new)))


def _update(source: ColumnDataSource, **columns: Sequence) -> None:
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
    """An axis range that moves only when the data leave it or shrink well inside it.

    A curve that changes under a slider is then seen to change against fixed axes, and
    the browser need not lay out new tick labels on every redraw.
    """

    #: Data shrinking below this share of the range make it shrink too.
    SHRINK = 0.4
    HEADROOM = 1.08

    def __init__(self, name: str) -> None:
        self.range = Range1d(0.0, 1.0, name=name)

    def fit(self, lo: float, hi: float) -> None:
        """Make [lo, hi] visible; the range always includes 0 (pressures start there)."""
        lo, hi = min(lo, 0.0), max(hi, 0.0)
        if not hi - lo > 0.0 or not np.isfinite(hi - lo):
            return
        start, end = self.range.start, self.range.end
        if lo >= start and hi <= end and hi - lo >= self.SHRINK * (end - start):
            return
        end = _nice_ceiling(hi * self.HEADROOM) if hi > 0.0 else 0.0
        start = -_nice_ceiling(-lo * self.HEADROOM) if lo < 0.0 else 0.0
        self.range.update(start=start, end=end, reset_start=start, reset_end=end)

    def set(self, start: float, end: float) -> None:
        """A range fixed by the scene rather than by the data, e.g. the column height."""
        if (self.range.start, self.range.end) != (start, end):
            self.range.update(start=start, end=end, reset_start=start, reset_end=end)


# -- static HTML: titles and legends ---------------------------------------------------------

def _svg(body: str, width: int = 34) -> str:
    return (f'<svg width="{width}" height="14" viewBox="0 0 {width} 14" '
            f'style="vertical-align:middle">{body}</svg>')


def line_swatch(color: str, width: float = 3.0, dash: str = "solid") -> str:
    """A short line as drawn in the plots, for an HTML legend."""
    return _svg(f'<line x1="2" y1="7" x2="32" y2="7" stroke="{color}" stroke-width="{width}" '
                f'stroke-dasharray="{DASHES[dash]}"/>')


def marker_swatch(marker: str, color: str, fill: str | None = None) -> str:
    """A marker as drawn in the plots (circle, square, triangle, diamond, inverted_triangle)."""
    fill = color if fill is None else fill
    shapes = {
        "circle": '<circle cx="9" cy="7" r="5"/>',
        "square": '<rect x="4" y="2" width="10" height="10"/>',
        "triangle": '<path d="M9 1 L15 12 L3 12 Z"/>',
        "diamond": '<path d="M9 0 L16 7 L9 14 L2 7 Z"/>',
        "inverted_triangle": '<path d="M3 2 L15 2 L9 13 Z"/>',
    }
    return _svg(f'<g fill="{fill}" stroke="{color}" stroke-width="2">{shapes[marker]}</g>', 18)


def legend_html(rows: Sequence[tuple[Sequence[str], str]], note: str = "") -> str:
    """Legend rows of (swatches, label), large enough to read on a projector."""
    items = "".join(
        f'<div style="margin:3px 0;padding-left:2.2em;text-indent:-2.2em">{"".join(sw)} '
        f'<span style="vertical-align:middle">{html.escape(label)}</span></div>'
        for sw, label in rows
    )
    top = f'<div style="color:#555;margin-bottom:4px">{html.escape(note)}</div>' if note else ""
    return f'<div class="legend" style="font-size:15px;line-height:1.25">{top}{items}</div>'


def title_html(text: str) -> str:
    return (f'<div class="plot-title" style="font-size:18px;font-weight:700;color:#1d2b3a">'
            f'{html.escape(text)}</div>')


def _force_scale_html() -> str:
    stops = ", ".join(FORCE_PALETTE[:: max(1, len(FORCE_PALETTE) // 12)] + FORCE_PALETTE[-1:])
    bar = (f'<span style="display:inline-block;width:150px;height:12px;vertical-align:middle;'
           f'background:linear-gradient(to right, {stops});border:1px solid #999"></span>')
    return legend_html([
        ([f'<span style="vertical-align:middle">0 </span>{bar}'
          '<span style="vertical-align:middle"> 1</span>'],
         "f / f_max: width and colour"),
        ([line_swatch(TENSION_COLOR, 4)], "tension: the contact would open"),
        ([marker_swatch("inverted_triangle", LOAD_COLOR)], "load on a top grain"),
    ])


def line_widths(fn: np.ndarray) -> np.ndarray:
    """Line width of each contact, px, from f / f_max: tension at least mid-width, so
    that a contact about to open is seen however weak it is."""
    width = MIN_WIDTH + (MAX_WIDTH - MIN_WIDTH) * np.abs(fn)
    return np.where(fn < 0.0, np.maximum(width, TENSION_WIDTH), width)


def geometry_key(column: Column2D) -> tuple:
    """What fixes the particle positions: the same key means the same picture frame."""
    return (column.m, column.layers, column.spread, column.seed, column.r_m)


class ForceMap:
    """The paper's Fig. 3: particles at their true positions, contacts between centres.

    Below :data:`SEGMENT_LIMIT` contacts every contact is a segment whose width and
    colour follow f / f_max; tensile contacts take :data:`TENSION_COLOR`. Above it the
    map is an image of the contact forces, one pixel per contact.
    """

    title = title_html("Contact forces (Fig. 3)")
    legend = _force_scale_html()

    def __init__(self) -> None:
        self.grains = ColumnDataSource(dict(x=[], y=[], r=[], fill=[]), name="particles")
        self.contacts = ColumnDataSource(
            dict(x0=[], y0=[], x1=[], y1=[], row=[], contact=[], force=[], fn=[], lw=[]),
            name="contacts",
        )
        self.image = ColumnDataSource(dict(image=[], x=[], y=[], dw=[], dh=[]),
                                      name="force-image")
        # Walls and the shafts of the load arrows: one renderer for all straight lines.
        self.frame = ColumnDataSource(dict(x0=[], y0=[], x1=[], y1=[], color=[], width=[]),
                                      name="frame")
        self.loads = ColumnDataSource(dict(x=[], y=[], load=[]), name="loads")
        self.mode = "segments"
        self._key: tuple | None = None

        fig = _figure("force-map", "x (mm)", "height (mm)", match_aspect=True,
                      aspect_scale=1.0, min_width=260)
        fig.grid.visible = False
        fig.segment("x0", "y0", "x1", "y1", source=self.frame, line_color="color",
                    line_width="width")
        self._grains = fig.circle("x", "y", radius="r", source=self.grains,
                                  fill_color="fill", line_color=GRAIN_LINE, line_width=0.6)
        # The image maps forces in N, so that its hover reads newtons; its top is f_max.
        self.image_mapper = LinearColorMapper(palette=FORCE_PALETTE, low=0.0, high=1.0,
                                              low_color=TENSION_COLOR)
        self._image = fig.image("image", "x", "y", "dw", "dh", source=self.image,
                                color_mapper=self.image_mapper, visible=False)
        mapper = LinearColorMapper(palette=FORCE_PALETTE, low=0.0, high=1.0,
                                   low_color=TENSION_COLOR)
        self._segments = fig.segment(
            "x0", "y0", "x1", "y1", source=self.contacts, line_width="lw",
            line_color={"field": "fn", "transform": mapper},
        )
        heads = fig.scatter("x", "y", source=self.loads, marker="inverted_triangle",
                            size=12, fill_color=LOAD_COLOR, line_color=LOAD_COLOR)
        fig.add_tools(
            HoverTool(renderers=[self._segments], line_policy="interp",
                      tooltips=[("force", "@force{%.4g} N"), ("under layer", "@row"),
                                ("contact", "@contact")],
                      formatters={"@force": "printf"}),
            HoverTool(renderers=[self._image], tooltips=[("force", "@image{%.4g} N")],
                      formatters={"@image": "printf"}),
            HoverTool(renderers=[heads], tooltips=[("load on grain", "@load{%.4g} N")],
                      formatters={"@load": "printf"}),
        )
        self.figure = fig

    def show(self, network: Network2D) -> None:
        """Draw ``network``; re-send positions only if the packing moved."""
        column = network.column
        key = geometry_key(column)
        mode = "segments" if column.layers * column.contacts_per_row <= SEGMENT_LIMIT \
            else "image"
        if key != self._key or mode != self.mode:
            self._draw_geometry(column, mode)
            self._key, self.mode = key, mode
        forces = network.forces
        f_max = float(np.abs(forces).max())
        if mode == "segments":
            fn = (forces / f_max if f_max > 0.0 else forces).ravel()
            self.contacts.data.update(force=_f32(forces.ravel()), fn=_f32(fn),
                                      lw=_f32(line_widths(fn)))
        else:
            # Image rows run bottom-up; the bottom row is the one on the base.
            self.image.data.update(image=[_f32(forces[::-1])])
            self.image_mapper.high = f_max if f_max > 0.0 else 1.0
        self._show_loads(network)

    def _draw_geometry(self, column: Column2D, mode: str) -> None:
        base_x = column.layer_x(column.layers)
        base_r = float(column.radii[-1])
        if mode == "segments":
            x, y, r, _ = column.particles
            x0, y0, x1, y1 = column.contact_segments()
            rows, cols = np.indices(x0.shape, dtype=np.int32)
            n = x0.size
            grains = (x, y, r, np.full(x.size, GRAIN_FILL))
            self.contacts.data = dict(
                x0=_f32(x0.ravel() * MM), y0=_f32(y0.ravel() * MM),
                x1=_f32(x1.ravel() * MM), y1=_f32(y1.ravel() * MM),
                row=rows.ravel() + 1, contact=cols.ravel() + 1,
                force=np.zeros(n, np.float32), fn=np.zeros(n, np.float32),
                lw=np.zeros(n, np.float32),
            )
            self.image.data = dict(image=[], x=[], y=[], dw=[], dh=[])
        else:
            grains = (np.zeros(0),) * 3 + (np.zeros(0, str),)
            self.contacts.data = {k: np.zeros(0, np.float32) for k in self.contacts.data}
            # Contact c of every row sits at x = (c + 1.5) r_m: a regular grid of 2m
            # columns from r_m to (2m + 1) r_m; rows span the base up to the top layer.
            self.image.data = dict(
                image=[np.zeros((column.layers, column.contacts_per_row), np.float32)],
                x=[column.r_m * MM], y=[0.0], dw=[column.contacts_per_row * column.r_m * MM],
                dh=[float(column.heights[0]) * MM],
            )
        # The base layer, on which the column stands, is drawn darker than the grains.
        x, y, r, fill = (np.concatenate(pair) for pair in zip(grains, (
            base_x, np.zeros(base_x.size), np.full(base_x.size, base_r),
            np.full(base_x.size, BASE_FILL)), strict=True))
        self.grains.data = dict(x=_f32(x * MM), y=_f32(y * MM), r=_f32(r * MM), fill=fill)
        self._segments.visible = mode == "segments"
        self._image.visible = mode == "image"

    def _show_loads(self, network: Network2D) -> None:
        column = network.column
        share = top_distribution(column.m, network.load) * network.top_load
        on = np.flatnonzero(share > 0.0)
        x = column.layer_x(0)[on] * MM
        top = float(column.heights[0] + column.radii[0]) * MM
        length = 2.5 * column.r_m * MM
        head = top + 0.15 * length
        wall_top = top + 2 * column.r_m * MM
        width = column.width * MM
        _update(
            self.frame,
            x0=_f32(np.concatenate([[0.0, width], x])),
            y0=_f32(np.concatenate([[-float(column.radii[-1]) * MM] * 2,
                                    np.full(on.size, top + length)])),
            x1=_f32(np.concatenate([[0.0, width], x])),
            y1=_f32(np.concatenate([[wall_top] * 2, np.full(on.size, head)])),
            color=[WALL_COLOR] * 2 + [LOAD_COLOR] * on.size,
            width=_f32([WALL_WIDTH] * 2 + [LOAD_WIDTH] * on.size),
        )
        _update(self.loads, x=_f32(x), y=np.full(on.size, head, np.float32),
                load=_f32(share[on]))


@dataclass(frozen=True)
class Curves:
    """What the base-pressure plot shows, all in Pa against column height in layers."""

    layers: np.ndarray
    network: np.ndarray
    meanfield: np.ndarray
    janssen: np.ndarray
    saturation: float | None  # None: no saturation (no wall friction)
    compare: Sequence[tuple[str, np.ndarray]] = ()


#: The base-pressure plot's curves: label, colour, width, dash.
CURVE_STYLES = {
    "force network": (BLUE, 3.5, "solid"),
    "mean field (eq. 12, 2-D)": (ORANGE, 3.0, "dashdot"),
    "Janssen slab (K = 1 − sin ε)": (GREEN, 3.0, "dotted"),
    "saturation (mean field)": (GREY, 2.0, "dashed"),
}


class BaseCurvePlot:
    """The paper's Fig. 4 and 5: base pressure against the number of layers."""

    title = title_html("Base pressure against column height (Fig. 4, 5)")
    legend = legend_html(
        [([line_swatch(c, w, d)], label) for label, (c, w, d) in CURVE_STYLES.items()]
        + [([line_swatch(COMPARE_COLORS[1], 2), line_swatch(COMPARE_COLORS[3], 2)],
            "compared curves, labelled"),
           ([line_swatch(ENSEMBLE_COLOR, 3, "dashed"),
             _svg(f'<rect x="2" y="2" width="30" height="10" fill="{ENSEMBLE_COLOR}" '
                  f'fill-opacity="{BAND_ALPHA}"/>')],
            "ensemble of K packings, when on: mean and 5-95 % band")]
    )

    def __init__(self) -> None:
        self.curves = ColumnDataSource(dict(xs=[], ys=[], label=[], color=[], width=[],
                                            dash=[]), name="curves")
        self.texts = ColumnDataSource(dict(x=[], y=[], text=[]), name="curve-labels")
        self.x = StickyRange("curve-x")
        self.y = StickyRange("curve-y")
        fig = _figure("base-curve", "column height (layers)", "base pressure (Pa)",
                      x_range=self.x.range, y_range=self.y.range)
        fig.yaxis.formatter = NumeralTickFormatter(format="0,0")
        # The ensemble's band under every curve; both renderers are hidden while it is
        # off, so that they cost the browser nothing then.
        self.band = ColumnDataSource(dict(x=[], low=[], high=[], mean=[]),
                                     name="ensemble")
        self._band = fig.varea("x", "low", "high", source=self.band, visible=False,
                               fill_color=ENSEMBLE_COLOR, fill_alpha=BAND_ALPHA)
        lines = fig.multi_line("xs", "ys", source=self.curves, line_color="color",
                               line_width="width", line_dash="dash")
        self._mean = fig.line("x", "mean", source=self.band, visible=False,
                              line_color=ENSEMBLE_COLOR, line_width=3, line_dash="dashed")
        fig.text("x", "y", text="text", source=self.texts, text_align="right",
                 text_baseline="bottom", text_font_size="14px", text_color="#333333",
                 y_offset=-3)
        fig.add_tools(HoverTool(renderers=[lines], tooltips=[
            ("", "@label"), ("layers", "$x{0}"), ("pressure", "$y{0,0} Pa")]))
        self.figure = fig

    def show_ensemble(self, mean: np.ndarray, low: np.ndarray, high: np.ndarray) -> None:
        """Draw the ensemble's mean base pressure and its 5-95 % band, Pa, (layers,)."""
        layers = np.arange(1, mean.size + 1, dtype=np.int32)
        _update(self.band, x=layers, low=_f32(low), high=_f32(high), mean=_f32(mean))
        self._band.visible = self._mean.visible = True
        self.y.fit(float(low.min()), float(high.max()))

    def clear_ensemble(self) -> None:
        """Hide the ensemble (its view is off, or its scene is gone)."""
        self._band.visible = self._mean.visible = False
        _update(self.band, x=[], low=[], high=[], mean=[])

    def line(self, label: str) -> np.ndarray:
        """The pressures of one curve as the browser has them (for tests), Pa."""
        return np.asarray(self.curves.data["ys"][list(self.curves.data["label"]).index(label)])

    def show(self, curves: Curves) -> None:
        """Replace the curves; columns and ranges that did not change are not re-sent."""
        n = _ints(curves.layers)
        last = int(curves.layers[-1])
        rows = []  # drawn in order: compared curves underneath, the network on top
        for i, (label, p) in enumerate(curves.compare):
            rows.append((label, n, p, (COMPARE_COLORS[-1 - i % len(COMPARE_COLORS)], 2.0,
                                       "solid")))
        if curves.saturation is not None:
            rows.append(("saturation (mean field)", [int(curves.layers[0]), last],
                         np.array([curves.saturation] * 2),
                         CURVE_STYLES["saturation (mean field)"]))
        for label, p in (("Janssen slab (K = 1 − sin ε)", curves.janssen),
                         ("mean field (eq. 12, 2-D)", curves.meanfield),
                         ("force network", curves.network)):
            rows.append((label, n, p, CURVE_STYLES[label]))
        _update(self.curves, xs=[r[1] for r in rows], ys=[_f32(r[2]) for r in rows],
                label=[r[0] for r in rows], color=[r[3][0] for r in rows],
                width=_f32([r[3][1] for r in rows]), dash=[r[3][2] for r in rows])
        self.x.set(0.0, float(last + max(1, last // 50)))
        self.y.fit(min(float(np.min(r[2])) for r in rows),
                   max(float(np.max(r[2])) for r in rows))
        texts = [(last, float(p[-1]), label) for label, p in curves.compare]
        if curves.saturation is None:
            texts.append((last, 0.93 * self.y.range.end,
                          "no saturation without wall friction (φ = 0)"))
        else:
            texts.append((last, curves.saturation, f"saturation {curves.saturation:,.0f} Pa"))
        _update(self.texts, x=_f32([t[0] for t in texts]), y=_f32([t[1] for t in texts]),
                text=[t[2] for t in texts])


@dataclass(frozen=True)
class SaturationLine:
    """The model's saturation pressure for one grain size over container diameters."""

    label: str
    diameter_mm: np.ndarray
    pressure: np.ndarray
    marker_mm: float  # the current R / r_a, as a diameter for this grain size
    marker_pressure: float


@dataclass(frozen=True)
class Experiment:
    """Measured saturation pressures and their least-squares line (Pa against mm)."""

    label: str
    diameter_mm: np.ndarray
    pressure: np.ndarray
    reconstructed: np.ndarray  # bool: points the paper does not print
    fit_label: str
    slope: float
    intercept: float


class SaturationPlot:
    """The paper's Fig. 7: saturation pressure against container diameter (3-D model)."""

    title = title_html("Saturation pressure against container diameter (Fig. 7)")
    COLORS = (BLUE, ORANGE, GREEN)
    MARKERS = ("circle", "square", "triangle")

    def __init__(self, experiments: Sequence[Experiment]) -> None:
        self.model = ColumnDataSource(dict(xs=[], ys=[], label=[], color=[], dash=[]),
                                      name="model-lines")
        self.markers = ColumnDataSource(dict(d=[], p=[], label=[], color=[]),
                                        name="model-marker")
        self.x = StickyRange("saturation-x")
        self.y = StickyRange("saturation-y")
        fig = _figure("saturation-3d", "container diameter D (mm)",
                      "saturation pressure Pₙ (Pa)", x_range=self.x.range,
                      y_range=self.y.range)
        fig.yaxis.formatter = NumeralTickFormatter(format="0,0")
        exps = list(experiments)
        colors = [self.COLORS[i % 3] for i in range(len(exps))]
        points = dict(d=[], p=[], marker=[], line=[], fill=[], label=[])
        for exp, color, marker in zip(exps, colors, self.MARKERS * len(exps), strict=False):
            k = len(exp.diameter_mm)
            points["d"] += list(exp.diameter_mm)
            points["p"] += list(exp.pressure)
            points["marker"] += [marker] * k
            points["line"] += [color] * k
            points["fill"] += ["white" if r else color for r in exp.reconstructed]
            points["label"] += [f"{exp.label}{', diameter reconstructed from eq. 22' if r else ''}"
                                for r in exp.reconstructed]
        self.experiments = ColumnDataSource(points, name="experiments")
        self._data_top = max(points["p"])
        ends = [np.array([e.diameter_mm.min(), e.diameter_mm.max()]) for e in exps]
        fig.multi_line(ends, [e.slope * x + e.intercept for e, x in zip(exps, ends, strict=True)],
                       line_color=colors, line_width=2)
        fig.multi_line("xs", "ys", source=self.model, line_color="color", line_width=3,
                       line_dash="dash")
        pts = fig.scatter("d", "p", source=self.experiments, marker="marker", size=11,
                          fill_color="fill", line_color="line", line_width=2)
        marks = fig.scatter("d", "p", source=self.markers, marker="diamond", size=20,
                            fill_color="color", line_color="black", line_width=1.5)
        fig.add_tools(
            HoverTool(renderers=[pts], tooltips=[("", "@label"), ("D", "@d{0.0} mm"),
                                                 ("Pₙ", "@p{0,0} Pa")]),
            HoverTool(renderers=[marks], tooltips=[("", "@label")]),
        )
        self.note = Label(x=-10, y=10, x_units="screen", y_units="screen", text="",
                          text_align="right", text_font_size="14px", text_color="#333333",
                          background_fill_color="white", background_fill_alpha=0.8)
        fig.add_layout(self.note)
        rows = []
        for exp, color, marker in zip(exps, colors, self.MARKERS, strict=False):
            swatches = [marker_swatch(marker, color), line_swatch(color, 2)]
            if len(rows) < len(self.COLORS) - 1:  # the model draws the two Li grain sizes
                swatches.append(line_swatch(color, 3, "dashed"))
            rows.append((swatches, f"{exp.label}: {exp.fit_label}"))
        rows += [([line_swatch(GREY, 2, "dotted")], "Janssen, cylinder"),
                 ([marker_swatch("diamond", "black", BLUE)], "model at the current R / r_a"),
                 ([marker_swatch("triangle", GREEN, "white")], "Liu 2009, reconstructed D")]
        self.legend = legend_html(rows, "points: data · solid: fit · dashed: model (eq. 19)")
        self.figure = fig

    def show(self, lines: Sequence[SaturationLine], janssen: tuple[np.ndarray, np.ndarray],
             note: str) -> None:
        """Redraw the model lines (dashed), Janssen's line and the R / r_a markers."""
        rows = [(ln.label, ln.diameter_mm, ln.pressure, color, "dashed")
                for ln, color in zip(lines, self.COLORS, strict=False)]
        if len(janssen[0]):
            rows.append(("Janssen, cylinder", janssen[0], janssen[1], GREY, "dotted"))
        _update(self.model, xs=[_f32(r[1]) for r in rows], ys=[_f32(r[2]) for r in rows],
                label=[r[0] for r in rows], color=[r[3] for r in rows],
                dash=[r[4] for r in rows])
        _update(
            self.markers,
            d=[ln.marker_mm for ln in lines], p=[ln.marker_pressure for ln in lines],
            label=[f"{ln.label}: D = {ln.marker_mm:.1f} mm, Pₙ = {ln.marker_pressure:,.0f} Pa"
                   for ln in lines],
            color=list(self.COLORS[: len(lines)]),
        )
        pressures = [float(p) for ln in lines for p in ln.pressure]
        if lines:
            self.x.set(0.0, max(float(ln.diameter_mm[-1]) for ln in lines))
        self.y.fit(min(pressures, default=0.0), max([self._data_top, *pressures]))
        if self.note.text != note:
            self.note.text = note


class StatusBar:
    """One line of text under the plots, drawn on a canvas.

    A canvas, not HTML: changing the text of an HTML element makes the browser
    recompute the style of the whole page before the plots can paint, which costs tens
    of milliseconds on every redraw. The same source carries the scene's URL query, so
    that the address bar follows the picture without a round trip (see
    :meth:`follow_address_bar`).
    """

    def __init__(self) -> None:
        # ``redraw`` counts the pictures drawn, so that a browser can tell a new one.
        self.source = ColumnDataSource(dict(x=[0.0], y=[0.5], text=[""], query=[""],
                                            redraw=[0]), name="status")
        fig = figure(height=30, sizing_mode="stretch_width", toolbar_location=None,
                     x_range=Range1d(0.0, 1.0), y_range=Range1d(0.0, 1.0),
                     min_border=0, outline_line_color=None, name="status-bar")
        fig.axis.visible = False
        fig.grid.visible = False
        fig.text("x", "y", text="text", source=self.source, text_font_size="15px",
                 text_baseline="middle", text_color="#333333", x_offset=10)
        self.figure = fig

    @property
    def text(self) -> str:
        return self.source.data["text"][0]

    def show(self, text: str, query: str) -> None:
        self.source.data.update(text=[text], query=[query],
                                redraw=[self.source.data["redraw"][0] + 1])

    def follow_address_bar(self) -> None:
        """Keep ``?query`` of the page's address in step with the scene on screen.

        ``replaceState``: a drag must not fill the browser's history with every step.
        """
        # After the paint, not before it: the address bar can wait a quarter second.
        write = CustomJS(args=dict(source=self.source), code="""
            clearTimeout(window._granpack_address);
            window._granpack_address = setTimeout(() => {
                const query = source.data.query[0];
                if (query && window.location.search !== "?" + query)
                    window.history.replaceState(window.history.state, "", "?" + query);
            }, 250);
        """)
        self.source.js_on_change("data", write)

    def send_address(self) -> None:
        """Send the scene's query again: the first picture is drawn before the page
        exists, so its query reaches the address bar only this way."""
        self.source.data.update(query=list(self.source.data["query"]))
