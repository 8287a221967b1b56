"""The paper's Fig. 4 and 5: base pressure against column height, with the ensemble band."""

from __future__ import annotations

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, HoverTool, NumeralTickFormatter

from ..solution import BaseCurves, EnsembleCurve, Solution
from .base import (
    BLUE,
    GREEN,
    GREY,
    ORANGE,
    StickyRange,
    f32,
    ints,
    legend_html,
    line_swatch,
    styled_figure,
    svg,
    title_html,
    titled_plot,
    update_source,
)

#: The ensemble (fidelity level 4): its mean curve and its 5-95 % band.
ENSEMBLE_COLOR, BAND_ALPHA = "#cc79a7", 0.3
COMPARE_COLORS = ("#9ecae1", "#6baed6", "#4292c6", "#2171b5", "#08519c")
NETWORK = "force network"
MEANFIELD = "mean field (eq. 12, 2-D)"
JANSSEN = "Janssen slab (K = 1 − sin ε)"
SATURATION = "saturation (mean field)"
#: The curves: label -> colour, width, dash.
CURVE_STYLES = {
    NETWORK: (BLUE, 3.5, "solid"),
    MEANFIELD: (ORANGE, 3.0, "dashdot"),
    JANSSEN: (GREEN, 3.0, "dotted"),
    SATURATION: (GREY, 2.0, "dashed"),
}


class BaseCurvePlot:
    """Base pressure against the number of layers: the network, the 2-D mean field,
    Janssen's slab, the saturation level, compared curves and the ensemble's band."""

    title = title_html("Base pressure against column height (Fig. 4, 5)")
    legend = legend_html(
        [([line_swatch(c, w, d)], label) for label, (c, w, d) in CURVE_STYLES.items()]
        + [([line_swatch(COMPARE_COLORS[1], 2), line_swatch(COMPARE_COLORS[3], 2)],
            "compared curves, labelled"),
           ([line_swatch(ENSEMBLE_COLOR, 3, "dashed"),
             svg(f'<rect x="2" y="2" width="30" height="10" fill="{ENSEMBLE_COLOR}" '
                 f'fill-opacity="{BAND_ALPHA}"/>')],
            "ensemble of K packings, when on: mean and 5-95 % band")]
    )

    def __init__(self) -> None:
        self.curves = ColumnDataSource(dict(xs=[], ys=[], label=[], color=[], width=[],
                                            dash=[]), name="curves")
        self.texts = ColumnDataSource(dict(x=[], y=[], text=[]), name="curve-labels")
        self.x = StickyRange("curve-x")
        self.y = StickyRange("curve-y")
        fig = styled_figure("base-curve", "column height (layers)", "base pressure (Pa)",
                            x_range=self.x.range, y_range=self.y.range)
        fig.yaxis.formatter = NumeralTickFormatter(format="0,0")
        # The ensemble's band under every curve; both renderers are hidden while it is
        # off, so that they cost the browser nothing then.
        self.band = ColumnDataSource(dict(x=[], low=[], high=[], mean=[]), name="ensemble")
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
        self._curves: BaseCurves | None = None
        self._ensemble: EnsembleCurve | None = None
        self._panel: pn.Column | None = None

    def __panel__(self) -> pn.Column:
        if self._panel is None:
            self._panel = titled_plot(self.title, self.figure,
                                      pn.pane.HTML(self.legend, width=290, margin=(30, 6)))
        return self._panel

    def line(self, label: str) -> np.ndarray:
        """The pressures of one curve as the browser has them (for tests), Pa."""
        return np.asarray(self.curves.data["ys"][list(self.curves.data["label"]).index(label)])

    def update(self, solution: Solution) -> None:
        """Show the solution's curves and its ensemble; what did not change is not re-sent."""
        if solution.curves is not self._curves:
            self._curves = solution.curves
            self._show_curves(solution.curves)
        if solution.ensemble is not self._ensemble:
            self._ensemble = ensemble = solution.ensemble
            if ensemble is None or ensemble.done == 0:
                self._clear_ensemble()
            else:
                self._show_ensemble(ensemble)

    def _show_ensemble(self, ensemble: EnsembleCurve) -> None:
        layers = np.arange(1, ensemble.mean.size + 1, dtype=np.int32)
        update_source(self.band, x=layers, low=f32(ensemble.low), high=f32(ensemble.high),
                      mean=f32(ensemble.mean))
        self._band.visible = self._mean.visible = True
        self.y.fit(float(ensemble.low.min()), float(ensemble.high.max()))

    def _clear_ensemble(self) -> None:
        self._band.visible = self._mean.visible = False
        update_source(self.band, x=[], low=[], high=[], mean=[])

    def _show_curves(self, curves: BaseCurves) -> None:
        n = ints(curves.layers)
        last = int(curves.layers[-1])
        rows = []  # drawn in order: compared curves underneath, the network on top
        for i, (label, p) in enumerate(curves.compare):
            rows.append((label, n, p, (COMPARE_COLORS[-1 - i % len(COMPARE_COLORS)], 2.0,
                                       "solid")))
        if curves.saturation is not None:
            rows.append((SATURATION, [int(curves.layers[0]), last],
                         np.array([curves.saturation] * 2), CURVE_STYLES[SATURATION]))
        for label, p in ((JANSSEN, curves.janssen), (MEANFIELD, curves.meanfield),
                         (NETWORK, curves.network)):
            rows.append((label, n, p, CURVE_STYLES[label]))
        update_source(self.curves, xs=[r[1] for r in rows], ys=[f32(r[2]) for r in rows],
                      label=[r[0] for r in rows], color=[r[3][0] for r in rows],
                      width=f32([r[3][1] for r in rows]), dash=[r[3][2] for r in rows])
        self.x.set(0.0, float(last + max(1, last // 50)))
        self.y.fit(min(float(np.min(r[2])) for r in rows),
                   max(float(np.max(r[2])) for r in rows))
        texts = [(last, float(p[-1]), label) for label, p in curves.compare]
        if curves.saturation is None:
            texts.append((last, 0.93 * self.y.range.end,
                          "no saturation without wall friction (φ = 0)"))
        else:
            texts.append((last, curves.saturation, f"saturation {curves.saturation:,.0f} Pa"))
        update_source(self.texts, x=f32([t[0] for t in texts]), y=f32([t[1] for t in texts]),
                      text=[t[2] for t in texts])
