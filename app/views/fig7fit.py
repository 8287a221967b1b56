"""Fig. 7 with fitted friction: eq. (19) through the points, and how far it lies from them.

Drawn on the :class:`~app.views.saturation.SaturationPlot`'s own figure (dotted, in the
colour of the points it was fitted to); the words go under the plot.
"""

from __future__ import annotations

import html

import panel as pn
from bokeh.models import ColumnDataSource, MultiLine

from ..solution import Solution
from .base import MM, View, f32, update_source
from .legend import Legend, Line
from .saturation import COLORS, SaturationPlot

#: The fitted lines: Li 2010's 3 mm in its colour, Liu 2009's in its own.
FIT_COLORS = (COLORS[0], COLORS[2])


class Fig7Fit(View):
    """Eq. (19) with phi fitted to Li 2010 (3 mm) and to Liu 2009, and the distance."""

    key = "fig7fit"
    host = SaturationPlot
    order = 10
    parts = ("fig7_fits",)

    def __init__(self, plot: SaturationPlot) -> None:
        super().__init__()
        self.lines = ColumnDataSource(dict(xs=[], ys=[], color=[], label=[]),
                                      name="fig7-fits")
        plot.figure.add_glyph(self.lines, MultiLine(xs="xs", ys="ys", line_color="color",
                                                    line_width=3, line_dash="dotted"))
        self.picture = plot.picture  # its lines are on that figure, so in its PNG too
        self.pane = pn.pane.HTML("", sizing_mode="stretch_width", margin=(0, 10),
                                 css_classes=["fig7-fits"])

    def layout(self) -> pn.pane.HTML:
        return self.pane

    def draw(self, solution: Solution, changed: frozenset[str]) -> None:
        fits = solution.fig7_fits
        if fits is None:
            update_source(self.lines, xs=[], ys=[], color=[], label=[])
            self.pane.object = ""
            self.picture.show(Legend(), "fits")
            return
        colors = [FIT_COLORS[i % len(FIT_COLORS)] for i in range(len(fits.lines))]
        update_source(self.lines, xs=[f32(d * MM) for _, d, _ in fits.lines],
                      ys=[f32(p) for _, _, p in fits.lines], color=colors,
                      label=[label for label, _, _ in fits.lines])
        lines = [Line(c, 3, "dotted") for c in colors]
        swatches = " · ".join(f"{line.svg()} {html.escape(label)}"
                              for line, (label, _, _) in zip(lines, fits.lines, strict=True))
        self.picture.show(Legend.of([([line], label) for line, (label, _, _)
                                     in zip(lines, fits.lines, strict=True)], fits.text),
                          "fits")
        self.pane.object = (f'<div class="fig7-fits" style="font-size:15px;line-height:1.3">'
                            f'<div>{swatches}</div><div>{html.escape(fits.text)}</div></div>')
