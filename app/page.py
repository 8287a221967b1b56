"""The explorer's page: controls, presets, the three plots, the notice and status lines.

The page is the only part that knows about widgets and the address bar. A control sends
its value to :meth:`Explorer.request`; the scene sends back what the picture was drawn
with, so a refused value snaps back to the last good one. The address bar holds the
scene that is on screen, so a copied link opens the same picture.
"""

from __future__ import annotations

import html
from collections.abc import Callable
from functools import partial
from typing import Any

import panel as pn
import param
import serving
from bokeh.model import Model
from explorer import VIEW_PARAMS, EnsembleView, Explorer, Scene, scene_from_query

PROJECTOR_CSS = """
:host { --base-font: 16px; }
.bk-input-group label, label, .bk-slider-title { font-size: 16px; font-weight: 600; }
input, select, .bk-btn { font-size: 16px !important; }
"""

NOTICE_STYLE = {
    "refused": "background:#fff3cd;border:2px solid #d39e00;color:#4d3800;",
    "caption": "background:#e7f1fb;border:2px solid #7fb0dd;color:#123a5e;",
    "hint": "background:#f5f5f2;border:2px solid #e0e0da;color:#4a4a4a;",
}
HINT = ("Drag a slider or type a value: the pictures redraw at once. "
        "The buttons above show the paper's figures.")

#: Which control each parameter gets; sliders also take typed values up to the bounds.
SLIDERS = ("phi", "eps", "m", "layers", "magnitude", "spread", "r_ratio")
CHOICES = {"load": {"none": "none", "uniform": "uniform", "point": "point"},
           "compare": {"none": "none", "other loads": "loads", "other widths": "widths"}}


class _Live:
    """Handle a change from the browser at once, and answer it in one message.

    Panel 1.9 waits 50 ms after a slider moves before it handles the move, to gather
    the moves of a drag; the explorer needs no such wait, since moves that arrive while
    a redraw runs are gathered anyway and only the last one is drawn. And it sends each
    change the handling makes (the number box beside a slider, then the redraw) as a
    message of its own; held, they go to the browser together, to be painted together.
    """

    _debounce = 5

    #: Told of a value this widget's own parameters refused, (widget, {property: value}):
    #: a value sent straight over the websocket, past what the control would send.
    on_refused: Callable[[pn.widgets.Widget, dict[str, Any]], None] | None = None

    def _process_events(self, events: dict[str, Any]) -> None:
        with pn.io.hold():
            try:
                super()._process_events(events)
            except (TypeError, ValueError, IndexError, KeyError):
                if self.on_refused is None:
                    raise
                self.on_refused(self, events)


class _LiveFloatSlider(_Live, pn.widgets.FloatSlider):
    pass


class _LiveIntSlider(_Live, pn.widgets.IntSlider):
    pass


class _LiveFloatInput(_Live, pn.widgets.FloatInput):
    pass


class _LiveIntInput(_Live, pn.widgets.IntInput):
    pass


class _LiveButtons(_Live, pn.widgets.RadioButtonGroup):
    pass


class LiveFloatSlider(pn.widgets.EditableFloatSlider):
    """A slider with a box to type a value in, handled as soon as it moves."""

    _slider_widget = _LiveFloatSlider
    _input_widget = _LiveFloatInput


class LiveIntSlider(pn.widgets.EditableIntSlider):
    """The whole-number :class:`LiveFloatSlider`."""

    _slider_widget = _LiveIntSlider
    _input_widget = _LiveIntInput


def _control(scene: Scene | EnsembleView, name: str) -> pn.widgets.Widget:
    p = type(scene).param[name]
    value = getattr(scene, name)
    common: dict[str, Any] = dict(sizing_mode="stretch_width", stylesheets=[PROJECTOR_CSS],
                                  css_classes=[f"control-{name}"])
    if name in ("seed", *CHOICES):  # the other controls have no help text in Panel 1.9
        common["description"] = p.doc
    if name in CHOICES:
        return _LiveButtons(options=CHOICES[name], value=value,
                                           button_type="primary", button_style="outline",
                                           **common)
    lo, hi = p.bounds
    soft_lo, soft_hi = p.get_soft_bounds()
    if name == "seed":
        # The browser holds whole numbers exactly only up to 2**53 - 1.
        return _LiveIntInput(name=p.label, value=value, start=lo, end=min(hi, 2**53 - 1),
                             **common)
    if isinstance(p, param.Integer):
        return LiveIntSlider(name=p.label, value=value, start=soft_lo,
                                            end=soft_hi, fixed_start=lo, fixed_end=hi,
                                            **common)
    return LiveFloatSlider(name=p.label, value=value, start=soft_lo,
                                          end=soft_hi, step=p.step, fixed_start=lo,
                                          fixed_end=hi, **common)


def _apply_preset(explorer: Explorer, key: str, event: param.parameterized.Event) -> None:
    with pn.io.hold():
        explorer.apply_preset(key)


def _link(explorer: Explorer, widget: pn.widgets.Widget, name: str) -> None:
    owner = explorer.view if name in VIEW_PARAMS else explorer.scene

    def send(event: param.parameterized.Event) -> None:
        with pn.io.hold():  # every change of one redraw goes to the browser in one message
            if not explorer.request(name, event.new):
                widget.value = getattr(owner, name)  # show what the picture uses

    def receive(event: param.parameterized.Event) -> None:
        # The scene's value now, not the event's: a refused value has been put back by
        # the time this runs, and the control must show the value that was drawn.
        widget.value = getattr(owner, name)

    widget.param.watch(send, "value")
    owner.param.watch(receive, name)


def _parts(widget: pn.widgets.Widget) -> list[pn.widgets.Widget]:
    """A control and the widgets inside it (the slider and the box of an editable one)."""
    inner = [getattr(widget, part, None) for part in ("_slider", "_value_edit")]
    return [widget, *(w for w in inner if isinstance(w, pn.widgets.Widget))]


def _put_back(widget: pn.widgets.Widget, value: object) -> None:
    """Make the browser's copy of ``widget`` show ``value`` again."""
    if isinstance(widget, pn.widgets.RadioButtonGroup) or widget.value == value:
        widget.param.trigger("value")  # the server holds it; the browser does not
    else:
        widget.value = value


def _guard(explorer: Explorer, controls: dict[str, pn.widgets.Widget]) -> Callable:
    """Have the explorer refuse, in its own words, what the controls' parameters or
    Bokeh's typed properties refused, and put the control back to the picture's value.

    Returns the handler for values Bokeh refused (``serving.attach``).
    """
    def refuse(name: str, value: object) -> None:
        with pn.io.hold():
            explorer.request(name, value)  # says why, naming the range
            owner = explorer.view if name in VIEW_PARAMS else explorer.scene
            for part in _parts(controls[name]):
                _put_back(part, getattr(owner, name))

    for name, widget in controls.items():
        for part in _parts(widget):
            if isinstance(part, _Live):
                part.on_refused = lambda w, events, name=name: refuse(
                    name, events.get("value", next(iter(events.values()), None)))

    def bokeh_refused(model: Model, attr: str, value: object) -> None:
        for name, widget in controls.items():
            if any(m is model for part in _parts(widget) for m, _ in part._models.values()):
                refuse(name, value)
                serving.resend(model, attr)
                return
    return bokeh_refused


def _ensemble_controls(explorer: Explorer,
                       widgets: dict[str, pn.widgets.Widget]) -> list[pn.viewable.Viewable]:
    """The ensemble view's switch, its K and its progress bar (fidelity level 4)."""
    p = EnsembleView.param["ensemble"]
    switch = pn.widgets.Checkbox(name=p.label, value=explorer.view.ensemble,
                                 stylesheets=[PROJECTOR_CSS], css_classes=["control-ensemble"],
                                 margin=(12, 10, 4, 10))
    widgets["ensemble"] = switch
    widgets["packings"] = packings = _control(explorer.view, "packings")
    for name in VIEW_PARAMS:
        _link(explorer, widgets[name], name)
    progress = pn.indicators.Progress(value=0, max=100, visible=False, height=16,
                                      sizing_mode="stretch_width", margin=(0, 10),
                                      css_classes=["ensemble-progress"])

    def follow(*_: param.parameterized.Event) -> None:
        progress.value = explorer.progress
        progress.visible = explorer.view.ensemble and explorer.progress < 100

    explorer.param.watch(follow, "progress")
    explorer.view.param.watch(follow, "ensemble")
    return [switch, packings, progress]


def _labelled(name: str, widget: pn.widgets.Widget) -> pn.Column:
    label = pn.pane.HTML(f"<b>{html.escape(Scene.param[name].label)}</b>",
                         styles={"font-size": "16px"}, margin=(6, 10, 0, 10))
    return pn.Column(label, widget, sizing_mode="stretch_width")


def _notice_html(explorer: Explorer) -> str:
    if explorer.message:
        kind, text = "refused", explorer.message
    elif explorer.caption:
        kind, text = "caption", explorer.caption
    else:
        kind, text = "hint", HINT
    # A fixed height, so that a message never moves the plots; a long one scrolls.
    return (f'<div class="notice notice-{kind}" style="{NOTICE_STYLE[kind]}padding:4px 12px;'
            f'border-radius:6px;font-size:17px;line-height:1.3;max-height:46px;'
            f'overflow-y:auto;">{html.escape(text)}</div>')


def configure() -> None:
    """Load Panel's extensions for a served page, with fonts sized for a projector."""
    # Bokeh widgets read their font size from this variable, through their shadow roots.
    pn.extension(design="native", global_css=[":root { --bokeh-font-size: 16px; }"])
    serving.install_patch_guard()


def bokeh_plots(explorer: Explorer) -> tuple[pn.viewable.Viewable, ...]:
    """The explorer's own plots: Bokeh figures built once, updated in place, each with
    its title and legend as static HTML."""
    def titled(view: Any, **sizing: Any) -> pn.Column:
        return pn.Column(pn.pane.HTML(view.title, margin=(4, 10, 0, 10)),
                         pn.pane.Bokeh(view.figure, **sizing), **sizing)

    force_map = titled(explorer.map, sizing_mode="stretch_height", width=420)
    force_map.append(pn.pane.HTML(explorer.map.legend, margin=(0, 10)))
    plots = [force_map]
    for view in (explorer.curve, explorer.saturation):
        column = titled(view, sizing_mode="stretch_both")
        column[1] = pn.Row(column[1], pn.pane.HTML(view.legend, width=290, margin=(30, 6)),
                           sizing_mode="stretch_both")
        plots.append(column)
    return tuple(plots)


def build_page(
    query: dict[str, str] | None = None,
    explorer_type: type[Explorer] = Explorer,
    plots: Callable[[Explorer], tuple[pn.viewable.Viewable, ...]] = bokeh_plots,
) -> pn.viewable.Viewable:
    """The whole explorer for one browser session.

    ``query`` is the link's scene (default: the session's URL query); ``explorer_type``
    and ``plots`` let the plain-drawing baseline of ``plain.py`` reuse the page.
    """
    if query is None:
        args = pn.state.session_args or {}
        query = {k: v[0].decode("utf-8", "replace") for k, v in args.items() if v}
    scene, note = scene_from_query(query)
    explorer = explorer_type(scene)
    explorer.message = note

    controls, widgets = [], {}
    for name in Scene.param:
        if name == "name":
            continue
        widgets[name] = widget = _control(scene, name)
        _link(explorer, widget, name)
        controls.append(_labelled(name, widget) if name in CHOICES else widget)
        if name == "magnitude":
            magnitude = widget
    controls.extend(_ensemble_controls(explorer, widgets))
    magnitude.disabled = scene.load == "none"
    scene.param.watch(lambda e: setattr(magnitude, "disabled", e.new == "none"), "load")

    buttons = []
    for key, preset in explorer.presets.items():
        button = pn.widgets.Button(name=preset["label"], description=preset["title"],
                                   button_type="primary", css_classes=[f"preset-{key}"],
                                   stylesheets=[PROJECTOR_CSS], margin=(4, 4))
        button.on_click(partial(_apply_preset, explorer, key))
        buttons.append(button)

    notice = pn.pane.HTML(_notice_html(explorer), sizing_mode="stretch_width", height=58,
                          margin=(4, 10), css_classes=["notice-line"])
    status = pn.pane.Bokeh(explorer.status_bar.figure, sizing_mode="stretch_width",
                           height=30, margin=(0, 10))

    def renotice(*_: param.parameterized.Event) -> None:
        notice.object = _notice_html(explorer)

    explorer.param.watch(renotice, ["message", "caption"])
    explorer.status_bar.follow_address_bar()
    if pn.state.curdoc is not None and pn.state.curdoc.session_context is not None:
        pn.state.onload(explorer.status_bar.send_address)

    title = pn.pane.HTML(
        "<div style='font-size:26px;font-weight:700;color:#1d2b3a'>Grains in a column</div>"
        "<div style='font-size:15px;color:#44505c'>force chains, wall friction and the silo "
        "effect · discrete packing model of Jiang, Wu, Sun, Xie and Yang</div>",
        margin=(4, 10), width=720,
    )
    header = pn.Row(title, pn.Spacer(sizing_mode="stretch_width"),
                    pn.pane.HTML("<b style='font-size:16px'>Paper's figures:</b>",
                                 margin=(14, 4)), *buttons,
                    sizing_mode="stretch_width", styles={"border-bottom": "1px solid #ddd"})
    sidebar = pn.Column(*controls, width=330, scroll=True, sizing_mode="stretch_height",
                        margin=(0, 6))
    force_map, curve, saturation = plots(explorer)
    views = pn.Row(force_map, pn.Column(curve, saturation, sizing_mode="stretch_both"),
                   sizing_mode="stretch_both")
    main = pn.Column(notice, views, status, sizing_mode="stretch_both")
    page = pn.Column(header, pn.Row(sidebar, main, sizing_mode="stretch_both"),
                     sizing_mode="stretch_both", styles={"height": "100vh"})
    page.explorer = explorer  # for tests and benchmarks that drive the page
    serving.attach(explorer, page, on_refused=_guard(explorer, widgets))
    return page
