"""The widget of each parameter, linked both ways to the explorer, and its guard.

Each parameter gets the control :data:`CONTROLS` names for it, labelled and bounded by the
parameter itself; a control sends its value to :meth:`Explorer.request`, and the
parameter sends back what the picture was drawn with, so a refused value snaps back to
the last good one. A value the parameter or Bokeh's typed property refuses is said in
the explorer's own words and the control is put back (:func:`guard`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import panel as pn
import param
from bokeh.model import Model

from . import serving
from .explorer import Explorer
from .panel_workarounds import (
    Live,
    LiveButtons,
    LiveFloatSlider,
    LiveIntInput,
    LiveIntSlider,
)
from .scene import SOLIDS, WALL_TYPES

PROJECTOR_CSS = """
:host { --base-font: 16px; }
.bk-input-group label, label, .bk-slider-title { font-size: 16px; font-weight: 600; }
input, select, .bk-btn { font-size: 16px !important; }
"""

#: The control of every parameter of the Scene and the ensemble's settings, in the
#: order of the sidebar. Sliders also take typed values up to the parameter's bounds.
CONTROLS = {
    "phi": "slider", "eps": "slider", "m": "slider", "layers": "slider",
    "load": "buttons", "magnitude": "slider", "spread": "slider", "seed": "number",
    "grain_mm": "slider", "density": "slider", "r_ratio": "slider", "compare": "buttons",
    "ensemble": "checkbox", "packings": "slider",
    "dem": "checkbox", "protocol": "buttons", "fit_eps": "checkbox",
    "silo_D": "slider", "silo_height": "slider", "solid": "buttons", "wall": "buttons",
    "silo_rho": "slider",
}
#: The silo's controls sit in its own tab, beside its plot, not in the sidebar.
SILO_CONTROLS = ("silo_D", "silo_height", "solid", "wall", "silo_rho")
#: Button labels of the choices, label -> value.
CHOICES = {"load": {"none": "none", "uniform": "uniform", "point": "point"},
           "compare": {"none": "none", "other loads": "loads", "other widths": "widths"},
           "protocol": {"mobilised": "mobilised", "as poured": "poured"},
           "solid": {name: name for name in SOLIDS}, "wall": {w: w for w in WALL_TYPES}}


def control(owner: param.Parameterized, name: str) -> pn.widgets.Widget:
    """The control of parameter ``name`` of ``owner``, showing its value."""
    p = type(owner).param[name]
    kind, value = CONTROLS[name], getattr(owner, name)
    common: dict[str, Any] = dict(stylesheets=[PROJECTOR_CSS], css_classes=[f"control-{name}"])
    if kind == "checkbox":
        return pn.widgets.Checkbox(label=p.label, value=value, margin=(12, 10, 4, 10), **common)
    common["sizing_mode"] = "stretch_width"
    if kind in ("buttons", "number"):  # sliders have no help text in Panel 1.9
        common["description"] = p.doc
    if kind == "buttons":
        return LiveButtons(options=CHOICES[name], value=value, color="primary",
                           variant="outline", **common)
    lo, hi = p.bounds
    if kind == "number":
        # The browser holds whole numbers exactly only up to 2**53 - 1.
        return LiveIntInput(label=p.label, value=value, start=lo, end=min(hi, 2**53 - 1),
                            **common)
    soft_lo, soft_hi = p.get_soft_bounds()
    if isinstance(p, param.Integer):
        return LiveIntSlider(label=p.label, value=value, start=soft_lo, end=soft_hi,
                             fixed_start=lo, fixed_end=hi, **common)
    return LiveFloatSlider(label=p.label, value=value, start=soft_lo, end=soft_hi,
                           step=p.step, fixed_start=lo, fixed_end=hi, **common)


def parts(widget: pn.widgets.Widget) -> list[pn.widgets.Widget]:
    """A control and the live widgets inside it (the slider and box of an editable one)."""
    inner = [w for w in widget.select(pn.widgets.Widget) if isinstance(w, Live)]
    return [widget, *(w for w in inner if w is not widget)]


def control_of(model: Model) -> str | None:
    """The parameter whose control holds the Bokeh ``model``, or None."""
    doc = model.document
    if doc is None:
        return None
    for root in doc.models:
        for css in getattr(root, "css_classes", None) or ():
            if css.startswith("control-") and (root is model or model in root.references()):
                return css[len("control-"):]
    return None


def link(explorer: Explorer, widget: pn.widgets.Widget, name: str) -> None:
    owner = explorer.owner(name)

    def send(event: param.parameterized.Event) -> None:
        with pn.io.hold():  # every change of one redraw goes to the browser in one message
            if not explorer.request(name, event.new):
                widget.value = getattr(owner, name)  # show what the picture uses

    def receive(event: param.parameterized.Event) -> None:
        # The parameter's value now, not the event's: a refused value has been put back
        # by the time this runs, and the control must show the value that was drawn.
        widget.value = getattr(owner, name)

    widget.param.watch(send, "value")
    owner.param.watch(receive, name)


def put_back(widget: pn.widgets.Widget, value: object) -> None:
    """Make the browser's copy of ``widget`` show ``value`` again."""
    if isinstance(widget, pn.widgets.RadioButtonGroup) or widget.value == value:
        widget.param.trigger("value")  # the server holds it; the browser does not
    else:
        widget.value = value


def guard(explorer: Explorer,
           controls: dict[str, pn.widgets.Widget]) -> Callable[[Model, str, object], None]:
    """Have the explorer refuse, in its own words, what the controls' parameters or
    Bokeh's typed properties refused, and put the control back to the picture's value.

    Returns the handler for values Bokeh refused (``serving.attach``).
    """
    def refuse(name: str, value: object) -> None:
        with pn.io.hold():
            explorer.request(name, value)  # says why, naming the range
            for part in parts(controls[name]):
                put_back(part, getattr(explorer.owner(name), name))

    for name, widget in controls.items():
        for part in parts(widget):
            if isinstance(part, Live):
                part.on_refused = lambda w, events, name=name: refuse(
                    name, events.get("value", next(iter(events.values()), None)))

    def bokeh_refused(model: Model, attr: str, value: object) -> None:
        name = control_of(model)
        if name in controls:
            # A value Bokeh refused is never applied, even if the parameter would take it
            # (a button group's ``active: "uniform"``): only said and put back.
            with pn.io.hold():
                explorer.refuse(name, value)
                for part in parts(controls[name]):
                    put_back(part, getattr(explorer.owner(name), name))
            serving.resend(model, attr)
    return bokeh_refused
