"""P(f): contact forces over their mean at that depth, the model's and the DEM's, with
the q-model and the exponential tail that real packings show."""

from __future__ import annotations

import html

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, MultiLine, Quad

from ..solution import Solution
from .base import (
    BLUE,
    GREY,
    ORANGE,
    View,
    f32,
    styled_figure,
    titled_plot,
    update_source,
)
from .legend import Box, Legend, Line

DEM_COLOR = "#d55e00"
#: What no slider changes, in plain words (granpack's measured figures).
FINDING = ("Equal discs give a flat box of forces within about ±7 % of the mean, a "
           "radius spread of 0.1 within about ±10 %, and no setting of the model gives "
           "the broad distribution seen in the DEM and in experiments.")
Q_MODEL = "q-model 4 f e^(−2f) (Coppersmith et al. 1996)"
TAIL = "exponential tail 1.5 e^(−1.5f) (Mueth, Jaeger, Nagel 1998)"


class DistributionPlot(View):
    """Histograms of f = F / <F> of the model (deepest half of the column) and of the
    DEM, and the two reference densities."""

    key = "distribution"
    title = "Force distribution P(f), f = force / its mean at that depth"
    tab = "P(f)"
    order = 40
    parts = ("distribution",)
    filename = "force-distribution"
    legend = Legend.of([
        ([Box(BLUE)], "force network (this scene)"),
        ([Box(DEM_COLOR)], "real grains (DEM), when run"),
        ([Line(ORANGE, 3, "dashed")], Q_MODEL),
        ([Line(GREY, 3, "dotted")], TAIL),
    ])

    def __init__(self) -> None:
        self.bars = ColumnDataSource(dict(left=[], right=[], top=[], color=[]),
                                     name="distribution-bars")
        self.references = ColumnDataSource(dict(xs=[], ys=[], color=[], dash=[]),
                                           name="distribution-references")
        fig = styled_figure("distribution", "f = F / ⟨F⟩", "P(f)", x_range=(0.0, 4.0),
                            y_axis_type="log", y_range=(1e-3, 30.0))
        fig.add_glyph(self.bars, Quad(left="left", right="right", top="top", bottom=1e-3,
                                      fill_color="color", fill_alpha=0.45, line_color="color"))
        fig.add_glyph(self.references, MultiLine(xs="xs", ys="ys", line_color="color",
                                                 line_width=3, line_dash="dash"))
        super().__init__(fig, self.legend)
        self.note = pn.pane.HTML("", margin=(0, 10), sizing_mode="stretch_width",
                                 css_classes=["distribution-note"])

    def layout(self) -> pn.Column:
        return pn.Column(
            titled_plot(self.heading(), self.figure,
                        pn.pane.HTML(self.legend.html(), width=290)),
            self.note, sizing_mode="stretch_both")

    def draw(self, solution: Solution, changed: frozenset[str]) -> None:
        """Show the solution's P(f)."""
        d = solution.distribution
        if d is None:
            update_source(self.bars, left=[], right=[], top=[], color=[])
            self.note.object = self._note("")
            return
        parts = [(d.edges, d.density, BLUE)]
        if d.dem_edges is not None and d.dem_density is not None:
            parts.append((d.dem_edges, d.dem_density, DEM_COLOR))
        left = np.concatenate([e[:-1] for e, _, _ in parts])
        right = np.concatenate([e[1:] for e, _, _ in parts])
        top = np.concatenate([p for _, p, _ in parts])
        colors = [c for e, _, c in parts for _ in range(e.size - 1)]
        keep = top > 0.0  # a log axis: empty bins are not drawn
        update_source(self.bars, left=f32(left[keep]), right=f32(right[keep]),
                      top=f32(top[keep]), color=[c for c, k in zip(colors, keep, strict=True)
                                                 if k])
        if not self.references.data["xs"]:
            positive = d.f > 0.0
            update_source(self.references, xs=[f32(d.f[positive])] * 2,
                          ys=[f32(d.q_model[positive]), f32(d.tail[positive])],
                          color=[ORANGE, GREY], dash=["dashed", "dotted"])
        self.note.object = self._note(d.note)

    @staticmethod
    def _note(scene: str) -> str:
        return (f'<div class="distribution-note" style="font-size:15px;line-height:1.3">'
                f'{html.escape(FINDING)} {html.escape(scene)}</div>')
