"""Words beside the pictures: an "about this picture" text for each view and a line of
help for each control, in plain words for a student.

The texts are Markdown files in ``app/texts``, one per view named by its key (formulas
in LaTeX, written out as MathML), or a view's own ``about_text``;
the help lines are here, keyed by parameter name, so that a control added to the Scene
without one is caught by a test.
"""

from __future__ import annotations

import html
import re
from functools import cache
from pathlib import Path

import latex2mathml.converter
import panel as pn

TEXTS = Path(__file__).with_name("texts")

#: What each control changes, and when it matters.
HELP = {
    "phi": "Friction between a grain and the wall. More wall friction: the walls carry "
           "more, the base pressure levels off lower and sooner. 0 is a frictionless wall "
           "(no silo effect). The model needs φ below θ + ε.",
    "eps": "Friction between two grains: each contact force leans ε off the line of "
           "centres. Not the soil-mechanics friction angle of the bulk (30-40°). The model "
           "needs θ + ε below 90°, where θ, the angle at which the grains stack, is 60° for "
           "equal grains: so ε stays below about 30°.",
    "m": "Grains in the narrow layers: the column's width. A wider column has less wall "
         "per grain and saturates higher.",
    "layers": "How many layers are poured: the column's height. The base-pressure plot "
              "shows every height up to this one.",
    "load": "What presses on the top layer: nothing, every top grain (uniform), or the "
            "central one (point).",
    "magnitude": "The load on each loaded top grain, in weights of one grain. Matters only "
                 "with a load on top.",
    "spread": "How much the grains' radii differ, layer by layer: 0 gives equal grains and "
              "a regular packing.",
    "seed": "Which random draw of radii: another seed, another packing. Matters only with "
            "a radius spread above 0.",
    "r_ratio": "3-D picture only: the container's radius in grain radii. Marks the point "
               "on each model line of Fig. 7; the model needs at least 2.73 (more "
               "with a radius spread).",
    "grain_mm": "The grains' diameter, mm. Sets the column's size in metres, the weight of "
                "a grain and so every force and pressure.",
    "density": "The density of the grains' material (glass 2500 kg/m³): scales every "
               "weight, force and pressure.",
    "compare": "Draw the same column under other loads (needs a load on top) or at other "
               "widths, on the base-pressure plot.",
    "ensemble": "Solve K packings with seeds seed, seed + 1, …: their mean and the band "
                "holding 90 % of them. Matters only with a radius spread above 0.",
    "packings": "How many packings the ensemble solves. Matters only with the ensemble on.",
    "dem3d": "Pour a small cylinder of spheres like the scene's (R / r_a, grain diameter, "
             "φ, ε, spread, density) in a 3-D simulation of real grains with the walls "
             "slid until their friction is used: its saturation pressure goes on Fig. 7 "
             "beside eq. (19), and its contact forces into the Real grains tab. Up to "
             "R / r_a about 8.6 and grains of 1 mm or more; a few seconds to half a "
             "minute.",
    "silo_D": "The silo's inner diameter: the wider the silo, the less wall per tonne of "
              "fill, and the higher the pressure it levels off at.",
    "silo_height": "How deep the silo is filled; the plot runs from the top surface down.",
    "solid": "A bulk solid of EN 1991-4 Annex E: its unit weight, wall friction and K.",
    "wall": "The wall's surface: D1 polished, D2 smooth, D3 rough; it sets μ.",
    "silo_rho": "Bulk density of the fill; 0 takes the solid's own (its upper unit weight "
                "over g).",
}


@cache
def text(view: str) -> str | None:
    """The "about this picture" Markdown of a view, from ``app/texts/<view>.md``; None
    for a view without one."""
    path = TEXTS / f"{view}.md"
    return path.read_text(encoding="utf-8") if path.is_file() else None


#: A formula: ``$$...$$`` shown on a line of its own, or ``$...$`` within a sentence.
MATH = re.compile(r"\$\$(.+?)\$\$|(?<![$\\])\$(?!\$)(.+?)(?<![$\\])\$(?!\$)", re.DOTALL)


@cache
def typeset(markdown: str) -> str:
    """``markdown`` with each formula in LaTeX (``$$...$$`` displayed, ``$...$``
    inline) written as MathML, which the browser draws itself (MathML Core: Chromium
    109, Firefox and Safari); no script typesets it on the page."""
    def mathml(match: re.Match[str]) -> str:
        display, inline = match.groups()
        return latex2mathml.converter.convert(
            (display if display is not None else inline).strip(),
            display="block" if display is not None else "inline")
    return MATH.sub(mathml, markdown)


#: The about text opens as a sheet over the controls' column, below the page's header:
#: it neither moves nor covers the picture it explains. On a phone, where the picture
#: comes first and the page is one column, it opens in place under its title.
SHEET_CSS = """
details.about > summary { cursor: pointer; color: #0b5cad; font-weight: 600; }
details.about > .sheet { position: fixed; top: 48px; left: 0; bottom: 0; width: 272px;
  overflow-y: auto; background: #fff; border-right: 3px solid #7fb0dd; z-index: 1000;
  box-shadow: 4px 0 14px rgba(0, 0, 0, 0.18); padding: 4px 16px 16px; box-sizing: border-box; }
details.about .close { float: right; font-size: 16px; margin: 6px 0; }
details.about > .sheet { max-width: 100vw; }
mjx-container { min-width: 0 !important; max-width: 100% !important; overflow-x: auto;
  overflow-y: hidden; }
@media (max-width: 980px) { details.about > .sheet { position: static; width: auto;
  box-shadow: none; border: 1px solid #ccc; } }
"""


def about(view: str, body: str | None = None, title: str = "") -> pn.pane.Markdown:
    """The about text of a view (``body``, or its file), folded under "About" until
    asked for: an HTML <details>, so opening it asks nothing of the server, shown as a
    side sheet (:data:`SHEET_CSS`) with a button that closes it."""
    body = body if body is not None else text(view)
    if body is None:
        raise ValueError(f"view {view!r} has no about text: no {TEXTS / view}.md")
    named = html.escape(f"About this picture: {title}" if title else "About this picture")
    body = (f'<details class="about"><summary aria-label="{named}">About</summary>'
            '<div class="sheet" role="region" aria-label="' + named + '">'
            '<button type="button" class="close" '
            'onclick="this.closest(\'details\').open = false">Close</button>\n\n'
            + typeset(body) + "\n\n</div></details>")
    return pn.pane.Markdown(body, sizing_mode="stretch_width", margin=(2, 6),
                            styles={"font-size": "15px"}, stylesheets=[SHEET_CSS],
                            css_classes=[f"about-{view}"])


def help_text(name: str) -> str | None:
    """What the control of ``name`` changes, and when it matters; None without help."""
    return HELP.get(name)


#: Words of granpack's messages that the page never shows, and what they mean.
GLOSSARY = (
    ("theta", "theta is θ, the angle at which the grains stack, 60° for equal grains"),
    ("eps", "eps is ε, the friction between two grains"),
    ("phi", "phi is φ, the friction between a grain and the wall"),
    ("delta", "delta = (R − r_a) / r_m is the container's radius in grain radii, less one"),
)


def gloss(message: str) -> str:
    """``message`` with the meaning of each model word it uses that the page does not."""
    notes = [meaning for word, meaning in GLOSSARY if word in message]
    return f"{message} ({'; '.join(notes)}.)" if notes else message
