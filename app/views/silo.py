"""A silo in real units: vertical pressure against depth, kPa and m, for an engineer's
what-if. The model's 3-D mean field beside Janssen with K from EN 1991-4 and from Jaky,
for a bulk solid of EN 1991-4 Annex E; depth runs down, as in a silo.

The engineer's answer comes first, as a headline above the plot: the floor pressure by
EN 1991-4 (Janssen's p_v with the standard's K_m, docs/model.md section 3) in large
type, Janssen with Jaky's K and the model as comparisons, the bulk density as a number
in kg/m^3, and which grains fill the model (EN 1991-4 gives no grain size or
grain-to-grain friction, so the model takes the sidebar's). The silo's controls come
under the plot (``app.page``)."""

from __future__ import annotations

import html

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, HoverTool, NumeralTickFormatter, glyphs

from granpack.silo import WALL_NAMES

from ..export import silo_csv
from ..solution import SiloCurves, Solution
from .base import (
    BLUE,
    GREEN,
    GREY_LINE,
    ORANGE,
    StickyRange,
    View,
    f32,
    styled_figure,
    titled_plot,
    update_source,
)
from .legend import Legend, Line

KPA = 1e-3  # Pa -> kPa, as engineers read silo pressures
MODEL = "model (3-D mean field, eq. 12-15)"
EN = "Janssen, K = K_m of EN 1991-4"
JAKY = "Janssen, K = 1 − sin φ_im (Jaky)"
FRICTIONLESS = "no wall friction, ρ g z"
STYLES = {MODEL: (BLUE, 3.5, "solid"), EN: (GREEN, 3.0, "dashed"),
          JAKY: (ORANGE, 3.0, "dotted"), FRICTIONLESS: (GREY_LINE, 2.0, "solid")}


class SiloPlot(View):
    """Vertical pressure against depth in a silo: the model and Janssen twice. Its
    solution part is computed only while its tab is shown."""

    key = "silo"
    title = "Silo: vertical pressure against depth (EN 1991-4 solids)"
    tab = "Silo"
    order = 50
    parts = ("silo",)
    filename = "silo"
    while_shown = True

    def __init__(self) -> None:
        self.source = ColumnDataSource(dict(depth=[], model=[], en=[], jaky=[], none=[]),
                                       name="silo-curves")
        self.x = StickyRange("silo-x")
        self.y = StickyRange("silo-y")
        fig = styled_figure("silo", "vertical pressure p_v (kPa)", "depth below the top (m)",
                            x_range=self.x.range, y_range=self.y.range)
        fig.xaxis.formatter = NumeralTickFormatter(format="0,0")
        lines = []
        # The straight line the curves bend away from, under them; the x range is the
        # curves', so it runs out of the plot's right edge where they level off.
        for label, column in ((FRICTIONLESS, "none"), (JAKY, "jaky"), (EN, "en"),
                              (MODEL, "model")):
            color, width, dash = STYLES[label]
            line = glyphs.Line(x=column, y="depth", line_color=color, line_width=width,
                               line_dash=dash)
            lines.append(fig.add_glyph(self.source, line))
        fig.add_tools(HoverTool(renderers=[lines[-1]], mode="hline", tooltips=[
            ("depth", "@depth{0.00} m"), ("model", "@model{0,0.0} kPa"),
            ("Janssen, EN 1991-4 K", "@en{0,0.0} kPa"), ("Janssen, Jaky K", "@jaky{0,0.0} kPa"),
            ("no wall friction", "@none{0,0.0} kPa")]))
        legend = self._legend_of(None)
        self._legend = pn.pane.HTML(legend.html(), width=290)
        super().__init__(fig, legend)
        self.headline = pn.pane.HTML("", sizing_mode="stretch_width", margin=(2, 10),
                                     css_classes=["silo-headline"])

    def layout(self) -> pn.Column:
        return titled_plot([*self.heading(), self.headline], self.figure, self._legend,
                           legend_under=True)

    @staticmethod
    def density_words(silo: SiloCurves, *, short: bool = False) -> str:
        """The bulk density as a number, kg/m^3, and where it comes from (``short``:
        whose, not how)."""
        i = silo.inputs
        rho = i["rho_kg_m3"]
        if np.isclose(rho, i["own_rho_kg_m3"], rtol=1e-12):
            if short:
                return f"bulk density {rho:,.0f} kg/m³ ({i['solid']}'s own)"
            return (f"bulk density {rho:,.0f} kg/m³ ({i['solid']}'s own: EN 1991-4's "
                    f"{i['own_gamma_N_m3'] * KPA:.3g} kN/m³ over g)")
        return f"bulk density {rho:,.0f} kg/m³ (as set)"

    @classmethod
    def headline_of(cls, silo: SiloCurves) -> tuple[str, str]:
        """The floor pressure by EN 1991-4 as the large number, and the comparisons: as
        (number, sentence) in words. Short, so that the plot under it starts on a
        projector's first screen; the plot's legend says the rest (the unit weight, the
        wall's name) and the about text why the model takes the sidebar's grains."""
        i = silo.inputs
        en, jaky, model = (p[-1] * KPA for p in (silo.janssen_en, silo.janssen_jaky,
                                                 silo.model))
        number = f"{en:,.1f} kPa"
        said = (f"on the floor by EN 1991-4 (Janssen, K_m = {i['K_m']:.2f}): {i['solid']} "
                f"{i['height_m']:g} m deep in a {i['D_m']:g} m silo, wall {i['wall']} "
                f"(μ = {i['mu_w']:.2f}), {cls.density_words(silo, short=True)}. Jaky's "
                f"K = {i['K_jaky']:.2f} gives {jaky:,.1f} kPa; the model (eq. 12-15) "
                f"gives {model:,.1f} kPa with the sidebar's grains, "
                f"{i['grain_diameter_m'] * 1e3:.3g} mm across with ε = {i['eps_deg']:g}°.")
        return number, said

    @classmethod
    def _headline_html(cls, silo: SiloCurves) -> str:
        number, said = cls.headline_of(silo)
        return (f'<div class="silo-headline" style="line-height:1.3;color:#1d2b3a">'
                f'<span class="silo-floor" style="font-size:34px;font-weight:700;'
                f'margin-right:10px">{html.escape(number)}</span>'
                f'<span style="font-size:15px">{html.escape(said)}</span></div>')

    def csv_of(self, solution: Solution) -> str:
        return "" if solution.silo is None else silo_csv(solution.silo)

    @staticmethod
    def _legend_of(silo: SiloCurves | None) -> Legend:
        rows = [([Line(*STYLES[label])], label) for label in (MODEL, EN, JAKY, FRICTIONLESS)]
        if silo is None:
            return Legend.of(rows)
        i = silo.inputs
        number, _ = SiloPlot.headline_of(silo)
        note = (f"Floor pressure by EN 1991-4: {number}. "
                f"{i['solid']}, wall {i['wall']} ({WALL_NAMES[i['wall']]}): "
                f"γ = {i['gamma_N_m3'] * KPA:.3g} kN/m³, {SiloPlot.density_words(silo)}, "
                f"μ = {i['mu_w']:.2f}, K_m = {i['K_m']:.2f}, 1 − sin φ_im = "
                f"{i['K_jaky']:.2f}; model with the sidebar's "
                f"{i['grain_diameter_m'] * 1e3:.3g} mm grains, ε = {i['eps_deg']:g}°. "
                f"At the floor: model {silo.model[-1] * KPA:,.1f}, EN K "
                f"{silo.janssen_en[-1] * KPA:,.1f}, Jaky K {silo.janssen_jaky[-1] * KPA:,.1f}, "
                f"no wall friction {silo.frictionless[-1] * KPA:,.1f} kPa.")
        return Legend.of(rows, note)

    def draw(self, solution: Solution, changed: frozenset[str]) -> None:
        """Draw the solution's silo (it has one: see :attr:`View.while_shown`)."""
        silo = solution.silo
        assert silo is not None
        update_source(self.source, depth=f32(silo.depth), model=f32(silo.model * KPA),
                      en=f32(silo.janssen_en * KPA), jaky=f32(silo.janssen_jaky * KPA),
                      none=f32(silo.frictionless * KPA))
        top = max(float(np.max(p)) for p in (silo.model, silo.janssen_en, silo.janssen_jaky))
        self.x.fit(0.0, top * KPA)
        # Depth runs down from the top surface, as in the silo.
        self.y.set(float(silo.depth[-1]) * 1.02, 0.0)
        legend = self._legend_of(silo)
        self._legend.object = legend.html()
        self.headline.object = self._headline_html(silo)
        self.picture.show(legend)
