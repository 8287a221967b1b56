"""The widget of each parameter, linked both ways to the explorer, and its guard.

Each parameter gets the control :data:`CONTROLS` names for it, labelled by the parameter
itself; a control sends its value to :meth:`Explorer.request`, and the parameter sends
back what the picture was drawn with, so a refused value snaps back to the last good
one. The parameter is the only bound: a slider spans its soft bounds and its box takes
any number, and what the parameter refuses is said in the explorer's own words and the
control put back. In a served session the message guard asks :class:`ControlGuard`
first, so that no value a widget would refuse ever reaches Panel (:func:`guard`).

Only public Panel and Bokeh widgets: an editable slider is Bokeh's ``Slider`` and
``Spinner`` under a label, linked through their ``on_change`` (:class:`EditableSlider`);
the other controls are Panel's widgets, linked through ``param.watch``.
"""

from __future__ import annotations

from typing import Any

import panel as pn
import param
from bokeh.document import Document
from bokeh.model import Model
from bokeh.models import Div, Slider, Spinner
from bokeh.models import Row as BokehRow

from . import serving
from .about import help_text
from .bokeh_css import NUMBER_BOX, PROJECTOR_CSS, SLIDER_BOX
from .explorer import Explorer
from .helptip import HELP_CSS, labelled
from .scene import SOLIDS, WALL_TYPES, Dem3DSettings, Scene, SiloSettings

__all__ = ["CHOICES", "CONTROLS", "FIG7_CONTROLS", "HELP_ABOVE", "PROJECTOR_CSS",
           "SILO_CONTROLS",
           "ControlGuard", "EditableSlider", "control", "control_names", "control_of",
           "controls_in", "guard", "link", "parts", "put_back"]

#: px: the width of a slider's number box: five digits in its bold 16 px type ("1000"
#: and "22.5" take 40-45 px, "10000" 56 px).
BOX_PX = 58

#: The control of every parameter of the Scene and the ensemble's settings, in the
#: order of the sidebar. Sliders also take typed values up to the parameter's bounds.
CONTROLS = {
    "phi": "slider", "eps": "slider", "m": "slider", "layers": "slider",
    "load": "buttons", "magnitude": "slider", "spread": "slider", "seed": "number",
    "grain_mm": "slider", "density": "slider", "r_ratio": "slider", "compare": "buttons",
    "ensemble": "checkbox", "packings": "slider",
    "dem": "checkbox", "protocol": "buttons", "dem3d": "checkbox", "fit_eps": "checkbox",
    "silo_D": "slider", "silo_height": "slider", "solid": "buttons", "wall": "buttons",
    "silo_rho": "slider",
}
#: The silo's controls sit in its own tab, beside its plot, not in the sidebar.
SILO_CONTROLS = SiloSettings.names()
#: The 3-D DEM's switch sits in the Fig. 7 tab, over the plot its point is drawn on.
FIG7_CONTROLS = Dem3DSettings.names()
#: The controls whose help opens over their label, not under it: the silo's, under its
#: plot, near the screen's bottom edge.
HELP_ABOVE = frozenset(SILO_CONTROLS)
#: Button labels of the choices, label -> value; each group in one line of the sidebar
#: ("other loads" and "other widths" pushed the last past its edge).
CHOICES = {"load": {name: name for name in Scene.param["load"].objects},
           "compare": {"none": "none", "loads": "loads", "widths": "widths"},
           "protocol": {"mobilised": "mobilised", "as poured": "poured"},
           "solid": {name: name for name in SOLIDS}, "wall": {w: w for w in WALL_TYPES}}


class EditableSlider(pn.viewable.Viewer):
    """A slider over ``start``..``end`` with a box beside it to type any value in.

    ``value`` is the control's: set from either part, it moves both, and the slider's
    range grows to hold a value typed past it (and shrinks back to ``start``..``end``).

    The slider and its box are Bokeh's own widgets (``Slider``, ``Spinner``) in one
    ``pn.pane.Bokeh``, linked by their ``on_change``; Panel's widgets of them would each
    wrap the same Bokeh model. A move then reaches the explorer in the one callback
    Bokeh calls, not through Panel's queue of widget events, its count of busy events
    and its edit of every parameter of the widget (``assets/serving.md``).
    """

    value = param.Parameter(default=None, doc="The value shown, in the parameter's units.")
    disabled = param.Boolean(False, doc="Whether both parts are greyed out.")

    def __init__(self, *, integer: bool, label: str, value: float, start: float, end: float,
                 step: float | None = None, css_classes: list[str] | None = None,
                 stylesheets: list[str] | None = None, help: str | None = None,
                 help_above: bool = False) -> None:
        super().__init__(value=value)
        self.start, self.end = start, end
        sheets = list(stylesheets or [])
        # Panel's steps: 1 for whole numbers, 0.1 where the parameter names none.
        step = 1 if integer else (0.1 if step is None else step)
        self.slider = Slider(start=start, end=end, value=value, step=step, show_value=False,
                             sizing_mode="stretch_width", margin=(0, 8, 0, 0), align="center",
                             stylesheets=sheets)
        # The box beside the slider, not beside the label: a long label ("Internal
        # friction ε (°):") left it too narrow for its value.
        # A box of whole numbers takes a fraction typed in too, for the parameter to
        # refuse in its words ("m must be a whole number"): in Bokeh's "int" mode the
        # box itself went back to its value and nothing said why.
        self.box = Spinner(value=value, step=step, mode="float", margin=0, align="center",
                           width=BOX_PX, css_classes=["slider-edit"],
                           stylesheets=[NUMBER_BOX, SLIDER_BOX, *sheets])
        # The label wraps when longer than its row, its "?" after it (the bulk density's
        # "?" was once pushed out of the silo's row, out of sight).
        # Its words open over the label under a picture (the silo's), near the screen's
        # bottom edge.
        self.label = Div(text=labelled(f"{label}:", help, above=help_above),
                         margin=(0, 0, 2, 0), sizing_mode="stretch_width",
                         stylesheets=[HELP_CSS])
        # Each pane is its Bokeh model alone on the page (a pane wraps its model in a
        # row only at a page's root).
        parts = [pn.pane.Bokeh(self.label, sizing_mode="stretch_width", margin=0),
                 pn.pane.Bokeh(BokehRow(self.slider, self.box, sizing_mode="stretch_width"),
                               sizing_mode="stretch_width", margin=0)]
        self.layout = pn.Column(*parts, css_classes=list(css_classes or []),
                                sizing_mode="stretch_width", margin=(2, 10))
        self.layout.control = self  # found again from the page (controls_in)
        for part in (self.slider, self.box):
            part.on_change("value", self._from_part)
        self.param.watch(self._to_parts, "value")
        self.param.watch(self._disable, "disabled")

    def _from_part(self, attr: str, old: Any, new: Any) -> None:
        if new == self.value:  # the other part, set from here: nothing to send
            return
        with serving.held_in(self.slider.document):
            # the other part and the redraw reach the browser together
            self.value = new

    def _to_parts(self, event: param.parameterized.Event) -> None:
        value = event.new
        if value is None:
            return
        with pn.io.hold():
            self.slider.update(start=min(self.start, value), end=max(self.end, value),
                               value=value)
            self.box.value = value

    def _disable(self, event: param.parameterized.Event) -> None:
        self.slider.disabled = self.box.disabled = event.new

    def __panel__(self) -> pn.Column:
        return self.layout


class WholeNumberBox(pn.widgets.FloatInput):
    """A number box for a whole-number parameter (the seed) that sends a typed fraction
    on, for the parameter to refuse in its words ("seed must be a whole number"): Panel's
    ``IntInput`` is Bokeh's "int" mode, where the box itself went back to its value and
    nothing said why. The message guard refuses a fraction before the box holds it."""

    step = param.Number(default=1)


def control(owner: param.Parameterized, name: str) -> pn.widgets.Widget | EditableSlider:
    """The control of parameter ``name`` of ``owner``, showing its value; its help
    (:data:`app.about.HELP`) opens on demand, as a tooltip."""
    p = type(owner).param[name]
    kind, value = CONTROLS[name], getattr(owner, name)
    common: dict[str, Any] = dict(stylesheets=[PROJECTOR_CSS], css_classes=[f"control-{name}"])
    words = help_text(name)
    if kind == "checkbox":
        # Panel's Checkbox has no description: the page puts its help beside it.
        return pn.widgets.Checkbox(label=p.label, value=value, margin=(8, 10, 2, 10),
                                   **common)
    if kind == "slider":
        soft_lo, soft_hi = p.get_soft_bounds()
        return EditableSlider(integer=isinstance(p, param.Integer), label=p.label,
                              value=value, start=soft_lo, end=soft_hi,
                              step=None if isinstance(p, param.Integer) else p.step,
                              help=words, help_above=name in HELP_ABOVE, **common)
    # A button group's and a number box's help: the page's, beside the label it gives.
    common["sizing_mode"] = "stretch_width"
    if kind == "buttons":
        return pn.widgets.RadioButtonGroup(options=CHOICES[name], value=value, color="primary",
                                           variant="outline", **common)
    # No bounds of the box's own: the parameter refuses, in its words (ControlGuard).
    # No label either: the page puts it above the box with its help (app.helptip).
    common["stylesheets"] = [*common["stylesheets"], NUMBER_BOX]
    return WholeNumberBox(value=value, **common)


def parts(widget: pn.widgets.Widget | EditableSlider) -> list[pn.widgets.Widget | Model]:
    """The widgets a control is made of: a Panel widget, or the Bokeh slider and box of
    an editable slider."""
    if isinstance(widget, EditableSlider):
        return [widget.slider, widget.box]
    return [widget]


def controls_in(page: pn.viewable.Viewable) -> dict[str, pn.widgets.Widget | EditableSlider]:
    """The control of each parameter on ``page``, by its css class."""
    found: dict[str, Any] = {}
    for item in page.select():
        for css in getattr(item, "css_classes", None) or ():
            if css.startswith("control-"):
                found[css.removeprefix("control-")] = getattr(item, "control", item)
    return found


def control_names(doc: Document) -> dict[str, str]:
    """The parameter of each Bokeh model in ``doc`` that a control holds, by model id."""
    names: dict[str, str] = {}
    for root in doc.models:
        # lookup, not getattr: a model without the property (a data source, a range)
        # raised an AttributeError spelled out with close matches, 10-40 us each.
        if root.lookup("css_classes", raises=False) is None:
            continue
        for css in root.css_classes:
            if css.startswith("control-"):
                name = css.removeprefix("control-")
                names[root.id] = name
                names.update((m.id, name) for m in root.references())
    return names


def control_of(model: Model) -> str | None:
    """The parameter whose control holds the Bokeh ``model``, or None."""
    doc = model.document
    return None if doc is None else control_names(doc).get(model.id)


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


def put_back(widget: pn.widgets.Widget | Model, value: object) -> None:
    """Make the browser's copy of ``widget`` (a part of a control) show ``value`` again."""
    if isinstance(widget, Model):  # an editable slider's part: Bokeh's own widget
        if widget.value == value:
            serving.resend(widget, "value")  # the server holds it; the browser does not
        else:
            widget.value = value
        return
    if isinstance(widget, pn.widgets.RadioButtonGroup) or widget.value == value:
        widget.param.trigger("value")  # the server holds it; the browser does not
    else:
        widget.value = value


#: Properties by which a control sends its value.
VALUES = ("value", "value_throttled")


class ControlGuard:
    """What a page's controls take, and what to do with what they do not.

    :meth:`takes` bounds a value sent for a slider or number box by its parameter
    (``Scene.check``); calling the guard with a refused value has the explorer say why,
    applies nothing, and puts the control back.
    """

    def __init__(self, explorer: Explorer,
                 controls: dict[str, pn.widgets.Widget | EditableSlider]) -> None:
        self.explorer, self.controls = explorer, controls
        self._names: dict[str, str | None] = {}  # Bokeh model id -> parameter

    def name_of(self, model: Model) -> str | None:
        # One walk of the document names every control's models: a control made since
        # the last walk (a folded card opened) has models of new ids, and walks again.
        if model.id not in self._names and model.document is not None:
            self._names.update(control_names(model.document))
            self._names.setdefault(model.id, None)
        return self._names.get(model.id)

    def takes(self, model: Model, attr: str, value: object) -> bool:
        name = self.name_of(model) if attr in VALUES else None
        if name not in self.controls or CONTROLS[name] not in ("slider", "number"):
            return True
        try:
            type(self.explorer.owner(name)).check(name, value)
        except (TypeError, ValueError):
            return False
        return True

    def __call__(self, model: Model, attr: str, value: object) -> None:
        name = self.name_of(model)
        if name not in self.controls:
            return
        # A value refused here is never applied, even if the parameter would take it
        # (a button group's ``active: "uniform"``): only said and put back.
        with pn.io.hold():
            self.explorer.refuse(name, value)
            for part in parts(self.controls[name]):
                put_back(part, getattr(self.explorer.owner(name), name))
        serving.resend(model, attr)


def guard(explorer: Explorer,
          controls: dict[str, pn.widgets.Widget | EditableSlider]) -> ControlGuard:
    """The handler of values the message guard refused for ``controls``, and the bounds
    it refuses them by (``serving.attach``)."""
    return ControlGuard(explorer, controls)
