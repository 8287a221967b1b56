"""The paper's Fig. 3: every grain at its position, every contact a segment between centres.

Positions go out as float32 in mm, forces as float32 in N. A new friction angle
re-sends the forces alone, never the positions: those are re-sent only when the
packing's key changes. What the browser can make, it makes: each force's colour and line
width (the colour scale's top is f_max), a hovered contact's row and place (from its
index), a grain's fill (from a 0 or 1, base or grain). So a redraw sends one array of the
contacts, not three, and a new packing their ends alone (a class's Wi-Fi carries every
student's redraws).

A tall column drawn whole would be a sliver a few pixels wide: the map then shows a
window of its top, and a narrow overview beside it holds the whole column, with a box
the user drags to move the window.
"""

from __future__ import annotations

import numpy as np
import panel as pn
from bokeh.models import (
    Circle,
    ColumnDataSource,
    CustomJS,
    CustomJSHover,
    CustomJSTransform,
    GlyphRenderer,
    HoverTool,
    Image,
    LinearColorMapper,
    Range1d,
    RangeTool,
    Scatter,
    Segment,
)
from bokeh.palettes import Inferno256
from bokeh.plotting import figure

from ..bokeh_css import ROW_LEGEND
from ..export import contact_forces_csv
from ..solution import ContactForces, Packing, Solution
from .base import MM, NARROW, View, f32, ints, styled_figure, update_source
from .legend import Legend, Line, Marker, Scale

#: Strong chains dark, weak ones pale: the paper's Fig. 3 draws strong chains black.
FORCE_PALETTE = tuple(reversed(Inferno256[:232]))
#: Tension has a colour of its own, outside the force palette.
TENSION_COLOR = "#0a84d8"
WALL_COLOR = "#2b2b2b"
GRAIN_FILL, GRAIN_LINE, BASE_FILL = "#ecebe6", "#929292", "#8f8f8f"
LOAD_COLOR = "#1b7f3b"
MIN_WIDTH, MAX_WIDTH = 0.4, 5.0  # px: contact line width at f = 0 and at f = f_max
TENSION_WIDTH = 2.5  # px
#: On a narrow screen (a phone) the map takes the screen's width and a height of its own.
NARROW_MAP = f"@media {NARROW} {{ :host {{ width: 100% !important; height: 640px !important; }} }}"
NARROW_WIDTH = f"@media {NARROW} {{ :host {{ width: 100% !important; }} }}"
WALL_WIDTH, LOAD_WIDTH = 5.0, 3.0  # px
#: The main map shows a window of the column this many times as high as it is wide: a
#: tall column drawn whole would be a sliver a few pixels wide. The overview beside it
#: holds the whole column, and the box on it, which the user drags, marks the window.
WINDOW_ASPECT = 2.2
#: A column up to this much taller than the window is drawn whole, without an overview
#: (60 layers of 10 grains still read well whole).
WHOLE_UP_TO = 2.5
#: The map's x range follows its y range and its size on screen, so that a grain stays
#: round (one mm is as many pixels across as up), centred on the overview's x range,
#: which is the column's width.
KEEP_ASPECT = """
const w = fig.inner_width, h = fig.inner_height;
if (!(w > 0 && h > 0)) return;
const span = (y.end - y.start) * w / h, centre = 0.5 * (col.start + col.end);
const start = centre - 0.5 * span, end = centre + 0.5 * span;
if (Math.abs(x.start - start) > 1e-9 * span || Math.abs(x.end - end) > 1e-9 * span)
  x.setv({start: start, end: end});
"""
OVERVIEW_WIDTH = 80  # px
#: The map's narrowest width beside the tabs, px: the flex basis it grows from.
MAP_MIN_WIDTH = 330


def line_widths(fn: np.ndarray) -> np.ndarray:
    """Line width of each contact, px, from f / f_max: tension at least mid-width, so
    that a contact about to open is seen however weak it is (:data:`LINE_WIDTHS_JS` in
    the browser)."""
    width = MIN_WIDTH + (MAX_WIDTH - MIN_WIDTH) * np.abs(fn)
    return np.where(fn < 0.0, np.maximum(width, TENSION_WIDTH), width)


#: :func:`line_widths` in the browser, of the forces in N (``xs``) and the colour
#: scale whose top is f_max (``scale``).
LINE_WIDTHS_JS = f"""
const top = scale.high > 0 ? scale.high : 1.0;
const out = new Float32Array(xs.length);
for (let i = 0; i < xs.length; i++) {{
  const fn = xs[i] / top;
  const width = {MIN_WIDTH} + {MAX_WIDTH - MIN_WIDTH} * Math.abs(fn);
  out[i] = fn < 0 ? Math.max(width, {TENSION_WIDTH}) : width;
}}
return out;
"""
#: The row (the layer it is under) or the place in its row of the hovered contact
#: (``$index``), counted from 1: contacts go row by row, ``per_row`` to a row.
CONTACT_AT_JS = """
const at = format == "row" ? Math.floor(value / per_row) : value % per_row;
return String(at + 1);
"""


#: The colour scale of the forces: the model's map and the DEM's each span it over their
#: own largest force, so that showing one never changes the other.
FORCE_SCALE = Scale(FORCE_PALETTE)


class ForceMap(View):
    """Contact forces as a map: a segment per contact whose width and colour follow
    f / f_max, tensile contacts in :data:`TENSION_COLOR`; or, where the packing gives a
    grid instead of segments, an image of the forces, one pixel per contact. It stands
    beside the tabs, not in one.
    """

    key = "forcemap"
    title = "Contact forces (Fig. 3)"
    order = 0
    parts = ("contacts",)
    filename = "contact-forces"
    legend = Legend.of([
        # The map's own scale (the DEM's map has its own): the status line gives f_max in N.
        ([FORCE_SCALE], "f / f_max"),
        ([Line(TENSION_COLOR, 4)], "tension (would open)"),
        ([Marker("inverted_triangle", LOAD_COLOR)], "load on top"),
    ])

    def __init__(self) -> None:
        self.grains = ColumnDataSource(dict(x=[], y=[], r=[], base=[]), name="particles")
        self.contacts = ColumnDataSource(
            dict(x0=[], y0=[], x1=[], y1=[], force=[]),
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

        # Fixed ranges, set from the packing: the window (y) is what the overview's box
        # moves, and a range tool needs a Range1d.
        fig = styled_figure("force-map", "x (mm)", "height (mm)", grid=False, min_width=260,
                            x_range=Range1d(0.0, 1.0, name="force-map-x"),
                            y_range=Range1d(0.0, 1.0, name="force-map-y"))
        fig.add_glyph(self.frame, Segment(x0="x0", y0="y0", x1="x1", y1="y1", line_color="color",
                                          line_width="width"))
        # The base layer, on which the column stands, is drawn darker than the grains: a
        # 0 or 1 a grain, mapped in the browser, not a colour's name a grain.
        base_or_grain = LinearColorMapper(palette=[GRAIN_FILL, BASE_FILL], low=0, high=1)
        fig.add_glyph(self.grains, Circle(
            x="x", y="y", radius="r", fill_color={"field": "base", "transform": base_or_grain},
            line_color=GRAIN_LINE, line_width=0.6))
        # Forces in N are mapped to colours from 0 to f_max (:meth:`draw` sets its top),
        # tension in a colour of its own; the segments and the image share the scale.
        # The image's renderers are made with the first packing drawn as an image.
        self.mapper = mapper = LinearColorMapper(palette=FORCE_PALETTE, low=0.0, high=1.0,
                                                 low_color=TENSION_COLOR, name="force-scale")
        self._image: GlyphRenderer | None = None
        self._over_image: GlyphRenderer | None = None
        widths = CustomJSTransform(args=dict(scale=mapper), v_func=LINE_WIDTHS_JS,
                                   name="force-widths")
        self._segments = fig.add_glyph(self.contacts, Segment(
            x0="x0", y0="y0", x1="x1", y1="y1",
            line_width={"field": "force", "transform": widths},
            line_color={"field": "force", "transform": mapper}))
        # The load arrows' heads are made with the first load drawn (_with_heads); their
        # hover is there from the start, hovering nothing until then: the toolbar keeps
        # its two hover tools in one button, where one alone goes under Bokeh's "more".
        self._heads: GlyphRenderer | None = None
        self._heads_hover = HoverTool(renderers=[], tooltips=[("load on grain", "@load{%.4g} N")],
                                      formatters={"@load": "printf"})
        # Which contact is hovered follows from its index: no column of rows to send.
        self._contact_at = CustomJSHover(args=dict(per_row=1), code=CONTACT_AT_JS,
                                         name="contact-at")
        fig.add_tools(
            HoverTool(renderers=[self._segments], line_policy="interp",
                      tooltips=[("force", "@force{%.4g} N"), ("under layer", "$index{row}"),
                                ("contact", "$index{contact}")],
                      formatters={"@force": "printf", "$index": self._contact_at}),
            self._heads_hover,
        )
        super().__init__(fig, self.legend)
        self.overview = self._overview(mapper)
        keep = CustomJS(args=dict(fig=fig, x=fig.x_range, y=fig.y_range,
                                  col=self.overview.x_range), code=KEEP_ASPECT)
        fig.js_on_change("inner_width", keep)
        fig.js_on_change("inner_height", keep)
        fig.y_range.js_on_change("start", keep)
        fig.y_range.js_on_change("end", keep)
        fig.js_on_event("reset", keep)
        self._overview_pane = pn.pane.Bokeh(self.overview, sizing_mode="stretch_height",
                                            width=OVERVIEW_WIDTH, visible=False)
        # The legend names only what the map draws: tension and a load when there are any.
        self.legend_pane = pn.pane.HTML(self.legend.only(self.legend.rows[0][1:]).html(),
                                        margin=(0, 10), sizing_mode="stretch_width",
                                        stylesheets=[ROW_LEGEND])

    def _overview(self, mapper: LinearColorMapper) -> figure:
        """The whole column, narrow, beside the map, with the map's window as a box.

        It draws from the map's own sources, so that it costs the browser no data."""
        over = figure(title=None, name="force-overview", width=OVERVIEW_WIDTH,
                      sizing_mode="stretch_height", toolbar_location=None, tools="",
                      min_border_left=4, min_border_right=4,
                      x_range=Range1d(0.0, 1.0, name="overview-x"),
                      y_range=Range1d(0.0, 1.0, name="overview-y"), visible=False,
                      x_axis_type=None, y_axis_type=None)  # no axes, and so no grids
        over.add_glyph(self.frame, Segment(x0="x0", y0="y0", x1="x1", y1="y1", line_color="color",
                                           line_width=1.5))
        self._over_segments = over.add_glyph(self.contacts, Segment(
            x0="x0", y0="y0", x1="x1", y1="y1", line_width=1.0,
            line_color={"field": "force", "transform": mapper}))
        window = RangeTool(y_range=self.figure.y_range)
        window.overlay.fill_color = "#0072b2"
        window.overlay.fill_alpha = 0.15
        window.overlay.line_color = "#0072b2"
        over.add_tools(window)
        return over

    def layout(self) -> pn.Column:
        # As wide as the pictures' row allows beside the tabs (at least MAP_MIN_WIDTH),
        # its legend in one or two lines under it, so the map takes the height.
        return pn.Column(
            *self.heading(stretch=False),
            pn.Row(pn.pane.Bokeh(self.figure, sizing_mode="stretch_both"),
                   self._overview_pane,
                   sizing_mode="stretch_both", stylesheets=[NARROW_WIDTH]),
            self.legend_pane,
            sizing_mode="stretch_both", min_width=MAP_MIN_WIDTH, min_height=480,
            styles={"flex": f"1 1 {MAP_MIN_WIDTH}px"}, stylesheets=[NARROW_MAP],
        )

    def csv_of(self, solution: Solution) -> str:
        return contact_forces_csv(solution.contacts, solution.scene)

    def draw(self, solution: Solution, changed: frozenset[str]) -> None:
        """Draw the solution's contact forces; re-send positions only if the packing moved."""
        part = solution.contacts
        packing = part.packing
        if packing.key != self._key:
            self._draw_packing(packing, part.forces.shape)
            self._key = packing.key
        forces = part.forces
        f_max = part.f_max
        self.mapper.high = f_max if f_max > 0.0 else 1.0  # the scale first, then the forces
        if packing.segments is not None:
            self.contacts.data.update(force=f32(forces.ravel()))
        else:
            # Image rows run bottom-up; the bottom row is the one on the base.
            self.image.data.update(image=[f32(forces[::-1])])
        self._draw_loads(part)
        rows = self.legend.rows
        drawn = self.legend.only([label for (_, label), shown in zip(
            rows, (True, bool((forces < 0.0).any()), bool((part.top_loads > 0.0).any())),
            strict=True) if shown])
        self.legend_pane.object = drawn.html()
        if self.picture is not None:
            self.picture.show(drawn)

    def _draw_packing(self, packing: Packing, shape: tuple[int, ...]) -> None:
        if packing.segments is not None:
            x0, y0, x1, y1 = packing.segments
            n = x0.size
            self._contact_at.args = dict(per_row=int(x0.shape[1]))
            self.contacts.data = dict(
                x0=f32(x0.ravel() * MM), y0=f32(y0.ravel() * MM),
                x1=f32(x1.ravel() * MM), y1=f32(y1.ravel() * MM),
                force=np.zeros(n, np.float32),
            )
            self.image.data = dict(image=[], x=[], y=[], dw=[], dh=[])
            self.mode = "segments"
        else:
            assert packing.grid is not None
            self._with_image()
            self.contacts.data = {k: np.zeros(0, np.float32) for k in self.contacts.data}
            x, y, dw, dh = (v * MM for v in packing.grid)
            self.image.data = dict(image=[np.zeros(shape, np.float32)], x=[x], y=[y],
                                   dw=[dw], dh=[dh])
            self.mode = "image"
        self.grains.data = dict(x=f32(packing.x * MM), y=f32(packing.y * MM),
                                r=f32(packing.r * MM), base=ints(packing.base))
        self._segments.visible = self._over_segments.visible = self.mode == "segments"
        if self._image is not None and self._over_image is not None:
            self._image.visible = self._over_image.visible = self.mode == "image"
        self._frame_window(packing)

    def _with_image(self) -> None:
        """The image's renderers on the map and the overview, and its hover, made the
        first time a packing is drawn as an image: a page that never draws one never
        sends them. Each goes where it is drawn: over the grains, under the contacts."""
        if self._image is not None:
            return

        def renderer() -> GlyphRenderer:
            return GlyphRenderer(data_source=self.image, glyph=Image(
                image="image", x="x", y="y", dw="dw", dh="dh", color_mapper=self.mapper))

        fig, over = self.figure, self.overview
        self._image, self._over_image = renderer(), renderer()
        fig.renderers = [*fig.renderers[:2], self._image, *fig.renderers[2:]]
        over.renderers = [*over.renderers[:1], self._over_image, *over.renderers[1:]]
        fig.add_tools(HoverTool(renderers=[self._image], tooltips=[("force", "@image{%.4g} N")],
                                formatters={"@image": "printf"}))

    def _with_heads(self) -> None:
        """The load arrows' heads, made (and hovered) the first time a load is drawn on
        top: a page whose column is never loaded never sends them. Over everything else."""
        if self._heads is not None:
            return
        self._heads = self.figure.add_glyph(self.loads, Scatter(
            x="x", y="y", marker="inverted_triangle", size=12, fill_color=LOAD_COLOR,
            line_color=LOAD_COLOR))
        self._heads_hover.renderers = [self._heads]

    def _frame_window(self, packing: Packing) -> None:
        """The map's ranges: the whole width, and the top of the column as high as
        :data:`WINDOW_ASPECT` widths; the overview's: the whole column."""
        width = packing.width * MM
        pad = 0.06 * width
        x0, x1 = -pad, width + pad
        bottom = packing.bottom * MM - pad
        top = (packing.top + 3.0 * packing.r_m) * MM + pad  # the load arrows above
        window = WINDOW_ASPECT * (x1 - x0)
        whole = top - bottom <= WHOLE_UP_TO * window
        start = bottom if whole else top - window
        for rng, lo, hi in ((self.figure.x_range, x0, x1), (self.figure.y_range, start, top),
                            (self.overview.x_range, x0, x1),
                            (self.overview.y_range, bottom, top)):
            if (rng.start, rng.end) != (lo, hi):
                rng.update(start=lo, end=hi, reset_start=lo, reset_end=hi)
        # A column drawn whole needs no overview: the map gets its width.
        self.overview.visible = self._overview_pane.visible = not whole

    def _draw_loads(self, part: ContactForces) -> None:
        packing = part.packing
        on = np.flatnonzero(part.top_loads > 0.0)
        x = packing.top_x[on] * MM
        top = packing.top * MM
        length = 2.5 * packing.r_m * MM
        head = top + 0.15 * length
        wall_top = top + 2 * packing.r_m * MM
        width = packing.width * MM
        update_source(
            self.frame,
            x0=f32(np.concatenate([[0.0, width], x])),
            y0=f32(np.concatenate([[packing.bottom * MM] * 2, np.full(on.size, top + length)])),
            x1=f32(np.concatenate([[0.0, width], x])),
            y1=f32(np.concatenate([[wall_top] * 2, np.full(on.size, head)])),
            color=[WALL_COLOR] * 2 + [LOAD_COLOR] * on.size,
            width=f32([WALL_WIDTH] * 2 + [LOAD_WIDTH] * on.size),
        )
        update_source(self.loads, x=f32(x), y=np.full(on.size, head, np.float32),
                      load=f32(part.top_loads[on]))
        if on.size:
            self._with_heads()
