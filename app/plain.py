"""The explorer drawn the plain way: new HoloViews objects on every redraw.

This is the baseline that ``benchmarks/latency.py`` measures the explorer against: the
same controls, the same :class:`Explorer` and the same numbers, but each redraw builds
its three plots anew (as ``pn.bind`` returning HoloViews elements would) instead of
updating ColumnDataSources in place, and the map always draws every contact.
``panel serve app app/plain.py`` serves it at /plain beside the explorer at /app.
"""

from __future__ import annotations

import time

import holoviews as hv
import numpy as np
import panel as pn
from explorer import Explorer, Picture
from page import build_page, configure
from views import BLUE, FORCE_PALETTE, GREEN, GREY, ORANGE, SaturationPlot

hv.extension("bokeh", logo=False)

MM = 1e3


def force_map(picture: Picture) -> hv.Overlay:
    """Every particle and every contact of the picture, as new HoloViews elements."""
    column = picture.network.column
    forces = picture.network.forces
    f_max = float(np.abs(forces).max()) or 1.0
    x, y, r, _ = column.particles
    x0, y0, x1, y1 = (a.ravel() * MM for a in column.contact_segments())
    fn = forces.ravel() / f_max
    grains = hv.Points((x * MM, y * MM, r * MM), vdims=["r"]).opts(
        radius="r", color="#ecebe6", line_color="#a3a3a3")
    contacts = hv.Segments((x0, y0, x1, y1, forces.ravel(), fn, 0.4 + 4.6 * np.abs(fn)),
                           vdims=["force", "fn", "lw"]).opts(
        color="fn", cmap=list(FORCE_PALETTE), clim=(0.0, 1.0), line_width="lw",
        colorbar=True, tools=["hover"])
    walls = hv.Segments(([0.0, column.width * MM], [0.0, 0.0], [0.0, column.width * MM],
                         [column.height * MM] * 2)).opts(color="#2b2b2b", line_width=5)
    return (walls * grains * contacts).opts(
        data_aspect=1, responsive=True, title="Contact forces", xlabel="x (mm)",
        ylabel="height (mm)")


def base_curves(picture: Picture) -> hv.Overlay:
    c = picture.curves
    curves = [hv.Curve((c.layers, c.network), "layers", "base pressure (Pa)",
                       label="force network").opts(color=BLUE, line_width=3),
              hv.Curve((c.layers, c.meanfield), label="mean field").opts(color=ORANGE),
              hv.Curve((c.layers, c.janssen), label="Janssen slab").opts(color=GREEN)]
    curves += [hv.Curve((c.layers, p), label=label) for label, p in c.compare]
    if c.saturation is not None:
        curves.append(hv.HLine(c.saturation).opts(color=GREY, line_dash="dashed"))
    return hv.Overlay(curves).opts(responsive=True, title="Base pressure", tools=["hover"])


def saturation(picture: Picture, plot: SaturationPlot) -> hv.Overlay:
    items = []
    for line, color in zip(picture.lines, SaturationPlot.COLORS, strict=False):
        items.append(hv.Curve((line.diameter_mm, line.pressure), "D (mm)", "Pn (Pa)",
                              label=line.label).opts(color=color, line_dash="dashed"))
        items.append(hv.Scatter([(line.marker_mm, line.marker_pressure)]).opts(
            color=color, marker="diamond", size=18))
    points = plot.experiments.data
    items.append(hv.Scatter((points["d"], points["p"], points["line"]), vdims=["p", "c"])
                 .opts(color="c", size=10))
    d, p = picture.janssen_3d
    items.append(hv.Curve((d, p), label="Janssen").opts(color=GREY, line_dash="dotted"))
    return hv.Overlay(items).opts(responsive=True, title="Saturation pressure")


class PlainExplorer(Explorer):
    """The explorer with every redraw building new HoloViews objects."""

    def _show(self, picture: Picture) -> None:
        start = time.perf_counter()
        if not hasattr(self, "panes"):
            self.panes = (pn.pane.HoloViews(sizing_mode="stretch_height", width=420),
                          pn.pane.HoloViews(sizing_mode="stretch_both"),
                          pn.pane.HoloViews(sizing_mode="stretch_both"))
        self.panes[0].object = force_map(picture)
        self.panes[1].object = base_curves(picture)
        self.panes[2].object = saturation(picture, self.saturation)
        self._report(picture, picture.seconds + time.perf_counter() - start)


if __name__.startswith("bokeh"):
    configure()
    build_page(explorer_type=PlainExplorer, plots=lambda e: e.panes).servable(
        title="granpack explorer, drawn the plain way")
