"""The explorer's page: controls, presets, the pictures, the notice and status lines.

The page and ``controls.py`` are the only parts that know about widgets and the address
bar: the controls of the parameters come from ``controls.py``, laid out here with the
pictures. The address bar holds the scene on screen, so a copied link opens the same
picture.
"""

from __future__ import annotations

import html
from collections.abc import Callable
from functools import partial
from typing import Any

import panel as pn
import param
from bokeh.document import Document
from bokeh.events import ButtonClick
from bokeh.models import Button as BokehButton
from bokeh.models import Div as BokehDiv
from bokeh.models import Row as BokehRow
from panel.io.state import set_curdoc

from . import serving
from .a11y import PICTURES_CLASS, Access
from .about import gloss, help_text
from .bokeh_css import FLEXBOX_INNER, NARROW_TABS, PRIMARY_BUTTON, WRAP_BUTTONS
from .controls import (
    CONTROLS,
    FIG7_CONTROLS,
    HELP_ABOVE,
    PROJECTOR_CSS,
    SILO_CONTROLS,
    WholeNumberBox,
    control,
    guard,
    link,
)
from .deferred import Later, folded_card
from .dem_runner import DemRunner
from .explorer import Explorer
from .helptip import help_pane, label_pane
from .lessonbar import LessonPlace, arrow_keys
from .links import lesson_link, scene_from_query
from .made_ahead import MadeAhead
from .scene import Scene, SessionSettings
from .solve import Solver, refusal
from .views import Views
from .views.base import GROWN_WHEN_STACKED, PICTURES_BOX
from .views.saturation import SaturationPlot
from .views.silo import SiloPlot

NOTICE_STYLE = {
    "refused": "background:#fff3cd;border:2px solid #d39e00;color:#4d3800;",
    "caption": "background:#e7f1fb;border:2px solid #7fb0dd;color:#123a5e;",
    # Nothing to say: no words on the first screen, only the line's room kept.
    "idle": "border:2px solid transparent;",
}
#: Shown when the server is gone (stopped, restarted, the network lost): the page no
#: longer answers, and only a reload opens a new session.
DISCONNECTED = ("The explorer has lost its server: nothing you change is drawn any more. "
                "Reload the page once the server is running again.")

def _notice_html(explorer: Explorer) -> str:
    if explorer.message:
        kind, text = "refused", explorer.message
    elif explorer.caption:
        kind, text = "caption", explorer.caption
    else:
        kind, text = "idle", ""
    text = gloss(text)
    # A fixed height, so that a message never moves the plots; a long one scrolls.
    return (f'<div class="notice notice-{kind}" style="{NOTICE_STYLE[kind]}padding:2px 10px;'
            f'border-radius:6px;font-size:16px;line-height:1.3;max-height:{NOTICE_PX - 4}px;'
            f'overflow-y:auto;">{html.escape(text)}</div>')


#: The notice line's height, px: one line of text, two and more scroll within it.
NOTICE_PX = 34


#: The page fills the window on a wide screen; on a narrow one it grows and scrolls.
NARROW = "(max-width: 980px)"
PAGE_CSS = f":host {{ height: 100vh; }} @media {NARROW} {{ :host {{ height: auto; }} }}"
NARROW_CSS = f"@media {NARROW} {{ :host {{ height: auto !important; }} }}"
#: On a phone the page is one column whose first picture is on the first screen: the
#: main column and the pictures' flex box hand their parts to the body's flex box
#: (``display: contents``, on the host and on the flex box's inner element), which
#: shows the notice and the force map first, the controls next (``order: 1``), then
#: the tabs (``order: 2``).
NARROW_ORDER = (f"@media {NARROW} {{ :host {{ display: contents !important; }} "
                f"{FLEXBOX_INNER} {{ display: contents !important; }} }}")
NARROW_FULL = (f"@media {NARROW} {{ :host {{ width: 100% !important; flex: 0 0 auto "
               "!important; }} }}")
#: The notice keeps its height there, in a row of the body's flex box.
NARROW_NOTICE = (f"@media {NARROW} {{ :host {{ width: calc(100% - 20px) !important; "
                 f"flex: 0 0 auto !important; min-height: {NOTICE_PX}px; }} }}")
NARROW_THIRD = f"@media {NARROW} {{ :host {{ order: 2; }} }}"
#: A control capped in width beside others takes a phone's whole width, alone in its row.
NARROW_UNCAPPED = f"@media {NARROW} {{ :host {{ max-width: none !important; }} }}"
#: On a narrow screen the tabs and their content are as tall as what they hold: a
#: height or maximum height taken from the window would let the text under a plot
#: run over it.
NARROW_GROW = (f"@media {NARROW} {{ :host {{ height: auto !important; "
               "max-height: none !important; }} }}")
#: The status line under the controls, all of it (``app.views.status``'s text).
WHOLE_STATUS = ".status-text { max-height: none !important; overflow-y: visible !important; }"
#: The controls folded under "more" until asked for, and those folded with the fit.
FOLDED = ("spread", "seed", "grain_mm", "density", "r_ratio", "compare")
FOLDED_FIT = ("fit_eps",)
#: The settings shown only while what they set is on, by the switch and the test of its
#: value: the load's size, K of the ensemble, the DEM's walls.
SHOWN_WITH: dict[str, tuple[str, Callable[[Any], bool]]] = {
    "magnitude": ("load", lambda load: load != "none"),
    "packings": ("ensemble", bool),
    "protocol": ("dem", bool),
}
#: The view of the fit's result (app.views.fit), shown among the controls.
FIT = "fit"
SIDEBAR_WIDTH = 260  # px; the about texts open over it (app.about.SHEET_CSS)
SIDEBAR_CSS = (f"@media {NARROW} {{ :host {{ width: 100% !important; height: auto !important;"
               " max-height: none !important; order: 1; }} }}")
#: The page's <head>: a phone then lays it out at its own width, not at 980 px.
VIEWPORT = ('{% block preamble %}{{ super() }}<meta name="viewport" '
            'content="width=device-width, initial-scale=1">{% endblock %}')


def _meta_viewport() -> None:
    doc = serving.session_document()
    if doc is not None:
        doc.template = VIEWPORT  # Panel extends its own page template with it


#: The page's title, in the browser's tab.
TITLE = "granpack explorer: grains in a column"


def serve_into(doc: Document) -> None:
    """Build the explorer's page into ``doc``, a served session's new document, with
    Panel's current document set to it (``session_build.py`` does it on a worker): the
    page of its link made ahead if there is one (:data:`AHEAD`), else made now."""
    configure()
    page, ahead = AHEAD.page(session_query())
    page.made_ahead = ahead  # said in the session's log line
    bind_page(page).server_doc(doc, title=TITLE, location=False)


#: What a page that was never built says.
NOT_BUILT = "<p role='alert'>This page was not prepared in time. Please reload it.</p>"


def frame_into(doc: Document) -> None:
    """What the page's HTML needs before the page is built into ``doc`` (Panel's current
    document): its extensions, template and title, and a root in the page's place, with
    the roots Panel adds beside it (the notifications').

    Neither has Panel's address-bar model (``location=False``): the page keeps its
    address itself (``StatusBar.follow_address_bar``), and Panel's would parse the link's
    values as numbers first, and fail on one of 20,000 digits.

    The frame is never shown, but for a websocket that reaches a room's process after
    that process gave up waiting for it (``session_build.py``): then it asks for a reload."""
    configure()
    _meta_viewport()
    pn.Column(pn.pane.HTML(NOT_BUILT), sizing_mode="stretch_both").server_doc(
        doc, title=TITLE, location=False)


def configure() -> None:
    """Load Panel's extensions for a served page, with fonts sized for a projector."""
    # Bokeh widgets read their font size from this variable, through their shadow roots.
    # No signatures rewritten for an editor's completion at every page (a few ms each).
    pn.extension(design="native", global_css=[":root { --bokeh-font-size: 16px; }"],
                 disconnect_notification=DISCONNECTED, apply_signatures=False)


def widget_label(explorer: Explorer, name: str) -> str:
    """The label of parameter ``name``, as its control shows it."""
    return type(explorer.owner(name)).param[name].label


def _linked_control(explorer: Explorer, widgets: dict[str, pn.widgets.Widget],
                    name: str) -> pn.viewable.Viewable:
    """The control of ``name``, linked both ways and kept in ``widgets``; a button group
    gets its label above it (Panel draws none), a number box its label with its help."""
    widgets[name] = widget = control(explorer.owner(name), name)
    link(explorer, widget, name)
    if isinstance(widget, pn.widgets.Checkbox):
        words = help_text(name)
        return widget if words is None else pn.Row(widget, help_pane(words, widget.label),
                                                   sizing_mode="stretch_width")
    if not isinstance(widget, pn.widgets.RadioButtonGroup | WholeNumberBox):
        return widget
    # Its help on demand beside the label, not under the buttons; a number box's label
    # with it, in place of the box's own, whose "?" opened on hover only.
    words = help_text(name) or type(explorer.owner(name)).param[name].doc
    box = isinstance(widget, WholeNumberBox)
    label = label_pane(widget_label(explorer, name) + (":" if box else ""), words,
                       bold=not box, above=name in HELP_ABOVE, margin=(4, 0, 0, 10),
                       sizing_mode="stretch_width")
    return pn.Column(label, widget, sizing_mode="stretch_width")


def shown_with(make: Callable[[], pn.viewable.Viewable], owner: param.Parameterized,
               switch: str, on: Callable[[Any], bool] = bool) -> pn.Column:
    """A place for the item ``make`` returns (an editable slider's whole layout) that
    shows it only while ``on`` holds of ``owner``'s parameter ``switch``. It is made and
    put on the page the first time it is shown (:class:`Later`): a session that never
    switches it on never makes it."""
    place = pn.Column(sizing_mode="stretch_width", margin=0)

    def made() -> list[pn.viewable.Viewable]:
        item = make()
        shown = getattr(item, "layout", item)
        owner.param.watch(lambda e: setattr(shown, "visible", on(e.new)), switch)
        return [item]

    Later(place, owner, switch, on, make=made)
    return place


def _sidebar(explorer: Explorer, widgets: dict[str, pn.widgets.Widget]) -> pn.Column:
    items: list[pn.viewable.Viewable] = []
    position: dict[str, int] = {}  # where each control's item starts
    # What matters less at first is folded, so that the controls that change the
    # picture most stand alone on the first screen; a setting is shown only while what
    # it sets is on (the load's size, K of the ensemble, the DEM's walls): fewer words on
    # the first screen, the same controls. Either is made when first shown.
    folded = [name for name in CONTROLS if name in FOLDED]
    fit = [name for name in CONTROLS if name in FOLDED_FIT]
    for name in CONTROLS:
        if name in SILO_CONTROLS or name in FIG7_CONTROLS or name in folded + fit:
            continue
        position[name] = len(items)
        if name in SHOWN_WITH:
            switch, on = SHOWN_WITH[name]
            items.append(shown_with(partial(_linked_control, explorer, widgets, name),
                                    explorer.owner(switch), switch, on))
        else:
            items.append(_linked_control(explorer, widgets, name))
        if name == "eps":
            items.append(_limits(explorer))
    # The ensemble's progress, shown while it runs.
    progress = pn.indicators.Progress(value=0, max=100, visible=False, height=16,
                                      sizing_mode="stretch_width", margin=(0, 10),
                                      css_classes=["ensemble-progress"])

    def follow(*_: param.parameterized.Event) -> None:
        progress.value = explorer.progress
        progress.visible = explorer.settings.ensemble and explorer.progress < 100

    explorer.param.watch(follow, "progress")
    explorer.settings.param.watch(follow, "ensemble")
    items.insert(position["dem"], progress)
    # The DEM's progress, shown while it runs, right under its switch.
    dem_progress = pn.indicators.Progress(value=0, max=100, visible=False, height=16,
                                          sizing_mode="stretch_width", margin=(0, 10),
                                          css_classes=["dem-progress"])

    def follow_dem(*_: param.parameterized.Event) -> None:
        dem_progress.value = explorer.dem_progress
        dem_progress.visible = explorer.dem_running

    explorer.param.watch(follow_dem, ["dem_progress", "dem_running"])
    items.insert(position["dem"] + 2, dem_progress)

    def made(names: list[str], *more: Callable[[], list[pn.viewable.Viewable]]
             ) -> Callable[[], list[pn.viewable.Viewable]]:
        return lambda: [*(_linked_control(explorer, widgets, n) for n in names),
                        *(part for extra in more for part in extra())]

    for title, make, css in (("Fit to data", made(fit, partial(_fit_controls, explorer)),
                              "fit-controls"),
                             ("More controls", made(folded), "more-controls")):
        items.append(folded_card(make, title=title, sizing_mode="stretch_width",
                                 margin=(6, 6), css_classes=[css], stylesheets=[PROJECTOR_CSS]))
    return pn.Column(*items, width=SIDEBAR_WIDTH, scroll=True, sizing_mode="stretch_height",
                     margin=(0, 6), stylesheets=[SIDEBAR_CSS], css_classes=["sidebar"])


def _fit_controls(explorer: Explorer) -> list[pn.viewable.Viewable]:
    """Fit the network to the DEM on screen or to an uploaded curve file."""
    common: dict[str, Any] = dict(stylesheets=[PROJECTOR_CSS], sizing_mode="stretch_width",
                                  margin=(4, 10))
    to_dem = pn.widgets.Button(label="Fit φ to the DEM", css_classes=["fit-dem"],
                               color="primary", **common)
    upload = pn.widgets.FileInput(accept=".csv,.txt", multiple=False,
                                  css_classes=["fit-file"], **common)
    clear = pn.widgets.Button(label="Clear the fit", css_classes=["fit-clear"], **common)

    def fit_dem(event: param.parameterized.Event) -> None:
        with pn.io.hold():
            explorer.fit_dem()

    def fit_file(*events: param.parameterized.Event) -> None:
        # The browser sends a file's name after its contents, in a message of its own:
        # the contents are fitted at once, and again under the name once it arrives.
        data = upload.value
        if not data:
            return
        text = data.decode("utf-8", "replace") if isinstance(data, bytes) else str(data)
        with pn.io.hold():
            explorer.fit_file(text, upload.filename or "the file")

    def clear_fit(event: param.parameterized.Event) -> None:
        with pn.io.hold():
            explorer.clear_fit()

    to_dem.on_click(fit_dem)
    upload.param.watch(fit_file, ["value", "filename"])
    clear.on_click(clear_fit)
    label = label_pane("Fit to a curve file", "A CSV file with a column fill_layers or "
                       "depth_m, and a column base_load_N or pressure_Pa.",
                       margin=(6, 4, 0, 10), sizing_mode="stretch_width")
    return [to_dem, label, upload, clear]


#: The model's limits are shown once ε or φ is past this share of its own limit.
LIMITS_NEAR = 0.7


def _limits_html(explorer: Explorer) -> str:
    limits = explorer.solution.limits if explorer.solution is not None else {}
    drawn = explorer.good
    if not limits or (drawn["eps"] < LIMITS_NEAR * limits["eps_max"]
                      and drawn["phi"] < LIMITS_NEAR * limits["phi_max"]):
        return ""
    return ('<div class="limits" style="font-size:13px;color:#7a4b00;background:#fff8e6;'
            'border:1px solid #f0d9a0;border-radius:4px;padding:2px 6px">'
            f"Holds for ε &lt; {limits['eps_max']:.1f}°, "
            f"φ &lt; {limits['phi_max']:.1f}°</div>")


def _limits(explorer: Explorer) -> pn.pane.HTML:
    """The model's limits on ε and φ for the packing on screen, once the scene nears
    them and before they bite."""
    pane = pn.pane.HTML(_limits_html(explorer), sizing_mode="stretch_width",
                        margin=(0, 12, 6, 12), css_classes=["model-limits"])

    def follow(*_: param.parameterized.Event) -> None:
        text = _limits_html(explorer)
        if pane.object != text:  # new text only when the packing's limits moved
            pane.object = text

    explorer.param.watch(follow, "drawn")
    return pane


def _silo_controls(explorer: Explorer,
                   widgets: dict[str, pn.widgets.Widget]) -> list[pn.viewable.Viewable]:
    """The silo's controls, beside its plot: the parts of a wrapping flex box."""
    items: list[pn.viewable.Viewable] = []
    for name in SILO_CONTROLS:
        items.append(_linked_control(explorer, widgets, name))
    note = pn.pane.HTML("<div class='help' style='font-size:13px;color:#555'>The grains' "
                        "diameter and ε are the column's, on the left.</div>",
                        margin=(4, 12), sizing_mode="stretch_width")
    # The bulk solids' buttons wrap on a phone rather than widen the page.
    widgets["solid"].stylesheets = [*widgets["solid"].stylesheets, WRAP_BUTTONS]
    for name, item in zip(SILO_CONTROLS, items, strict=True):  # side by side, as fit
        # As wide as they can be up to a phone's width, never wider than the screen (the
        # five solids' buttons in one line: at 1280 px the wall's go under them). A
        # slider is drawn by its layout: sized on the slider itself, each stayed a row.
        wide = 470 if name == "solid" else 215
        drawn = getattr(item, "layout", item)
        drawn.sizing_mode = "stretch_width"
        drawn.styles = {"flex": f"1 1 {wide}px", "max-width": f"{wide}px"}
        drawn.stylesheets = [*drawn.stylesheets, NARROW_UNCAPPED]  # a phone's whole width
    return [*items, note]


def _fig7_controls(explorer: Explorer,
                   widgets: dict[str, pn.widgets.Widget]) -> list[pn.viewable.Viewable]:
    """The 3-D DEM's switch over Fig. 7, and its progress beside it while it runs: the
    parts of a row."""
    items = [_linked_control(explorer, widgets, name) for name in FIG7_CONTROLS]
    progress = pn.indicators.Progress(value=0, max=100, visible=False, height=16,
                                      width=160, margin=(14, 10, 0, 10),
                                      css_classes=["dem3d-progress"])

    def follow(*_: param.parameterized.Event) -> None:
        progress.value = explorer.dem3d_progress
        progress.visible = explorer.dem3d_running

    explorer.param.watch(follow, ["dem3d_progress", "dem3d_running"])
    follow()
    return [*items, progress]


def preset_titles(explorer: Explorer) -> dict[str, str]:
    """Each preset button's hover title (its figure's), by the button's CSS class: the
    page's access layer gives the buttons their titles (``Access.titles``)."""
    return {f"preset-{key}": preset["title"] for key, preset in explorer.presets.items()}


#: The preset buttons wrap in their row, as the header's parts do in the header.
PRESETS_ROW_CSS = ":host { flex-wrap: wrap; }"
#: The header: a Panel row that wraps (a Panel FlexBox, a component of Panel's own
#: template, costs a page about 5 ms more to make and send).
HEADER_CSS = ":host { flex-wrap: wrap; align-items: flex-start; }"


def _header(explorer: Explorer) -> pn.Row:
    # The presets are Bokeh's own buttons in one row of Bokeh's: as Panel's buttons,
    # each with its hover title, they cost a page 10-16 ms more of models and messages.
    buttons = []
    for key, preset in explorer.presets.items():
        # "Fig." once before the buttons, each button its figure's number.
        button = BokehButton(label=preset["label"].removeprefix("Fig. "),
                             button_type="primary", css_classes=[f"preset-{key}"],
                             stylesheets=[PROJECTOR_CSS, PRIMARY_BUTTON], margin=(3, 3))
        button.on_click(partial(_apply_preset, explorer, key))
        buttons.append(button)
    # "Fig." in the buttons' row: where the row wraps under the title, it goes with them.
    fig = BokehDiv(text="<b style='font-size:16px'>Fig.</b>", margin=(10, 2, 0, 4))
    presets = pn.pane.Bokeh(BokehRow(fig, *buttons, stylesheets=[PRESETS_ROW_CSS]), margin=0)
    # The page's one heading; the model it draws is named in the pictures' about texts.
    title = pn.pane.HTML(
        "<h1 style='font-size:22px;font-weight:700;color:#1d2b3a;margin:0'"
        " title='force chains, wall friction and the silo effect: the discrete packing "
        "model of Jiang, Wu, Sun, Xie and Yang'>Grains in a column</h1>",
        margin=(6, 10), styles={"flex": "1 1 220px"},
    )
    # The buttons wrap under the title where the screen is narrow.
    return pn.Row(title, presets, sizing_mode="stretch_width", stylesheets=[HEADER_CSS],
                  styles={"border-bottom": "1px solid #ddd"})


def _apply_preset(explorer: Explorer, key: str, event: ButtonClick) -> None:
    with serving.held_in(event.model.document if event.model is not None else None):
        explorer.apply_preset(key)


def _open_link(query: dict[str, str], views: Views | None,
               solver: Solver | None) -> tuple[Explorer, str]:
    """The explorer of a link, and the note that says what was changed: a link always
    opens a picture. The nearest valid scene is found without solving (a solve per step
    of the search would take seconds); should the model still refuse to solve it (say
    forces past double precision deep in a long column), the default scene is shown."""
    scene, note = scene_from_query(query, refusal)
    try:
        explorer = Explorer(scene, views=views, solver=solver)
    except (TypeError, ValueError) as exc:  # ModelLimitError is a ValueError
        explorer = Explorer(Scene(), views=views, solver=solver)
        note = (f"{note} " if note else "") + (
            f"The model could not draw the scene of this link ({exc}); this is the "
            "default scene instead.")
    settings, notes = SessionSettings.from_query(query)
    if notes:
        note = (f"{note} " if note else "") + "Settings kept: " + "; ".join(notes) + "."
    explorer.settings.param.update(**settings)
    return explorer, note


def build_page(query: dict[str, str] | None = None, views: Views | None = None,
               solver: Solver | None = None, lazy: bool | None = None) -> pn.viewable.Viewable:
    """The whole explorer for one browser session: :func:`make_page`, then
    :func:`bind_page`.

    ``query`` is the link's scene (default: the session's URL query); ``views`` and
    ``solver`` let the plain-drawing baseline of ``plain.py`` reuse the page. ``lazy``
    (default: in a served session) builds a tab's views only when it is first shown.
    """
    lazy = lazy if lazy is not None else serving.session_document() is not None
    return bind_page(make_page(session_query() if query is None else query, views, solver,
                               lazy=lazy))


def session_query() -> dict[str, str]:
    """The URL query of the session being built (empty outside a served session)."""
    args = pn.state.session_args or {}
    return {k: v[0].decode("utf-8", "replace") for k, v in args.items() if v}


def make_page(query: dict[str, str], views: Views | None = None, solver: Solver | None = None,
              lazy: bool = True) -> pn.Column:
    """The explorer's page for the link ``query``, tied to no session yet: its explorer,
    first picture, controls and views. It reads nothing of Panel's current document, so
    it may be made before the tab that shows it opens (``app.made_ahead``).
    ``lazy``: a tab's views are built only when the tab is first shown."""
    if views is None and lazy:
        views = Views(lazy=True)
    lessoned = lesson_link(query)  # a lesson's step: its scene, under the link's values
    explorer, note = _open_link(lessoned.query, views, solver)
    explorer.message = " ".join(m for m in (lessoned.note, note, explorer.message) if m)
    widgets: dict[str, pn.widgets.Widget] = {}
    sidebar = _sidebar(explorer, widgets)
    fit_card = next(item for item in sidebar if "fit-controls" in item.css_classes)

    notice = pn.pane.HTML(_notice_html(explorer), sizing_mode="stretch_width", height=NOTICE_PX,
                          margin=(3, 10), css_classes=["notice-line"], stylesheets=[NARROW_NOTICE])

    def renotice(*_: param.parameterized.Event) -> None:
        notice.object = _notice_html(explorer)

    explorer.param.watch(renotice, ["message", "caption"])
    shown = explorer.views
    shown.status.follow_address_bar()

    # Controls of a tab's own, put on the page when the tab is first shown: the silo's
    # under its answer and plot, which then start on a projector's screen in a lesson
    # too (under the lesson's bar, above them, the plot was out of sight).
    silo_box = pn.FlexBox(flex_wrap="wrap", sizing_mode="stretch_width")
    # The 3-D DEM's switch is on the page at once, over Fig. 7: a link may have it on.
    fig7_box = pn.Row(*_fig7_controls(explorer, widgets), sizing_mode="stretch_width",
                      margin=0)
    above, below = {SaturationPlot.key: fig7_box}, {SiloPlot.key: silo_box}
    for key in below:
        # Until built, such a tab holds its view in a holder, the controls after it:
        # where the view's legend goes under its plot, the holder grows with them.
        holder = shown.holder(key)
        holder.stylesheets = [*holder.stylesheets, GROWN_WHEN_STACKED]
    tabs, keys = [], []
    for key, title, items in shown.tabs():
        items = [item for item in (above.get(key), *items, below.get(key))
                 if item is not None]
        # What a fit found goes under the fit's buttons, folded with them, so the plot
        # keeps its height and the first screen its few words.
        fitted = [item for item in items if getattr(item, "key", None) == FIT]
        items = [item for item in items if getattr(item, "key", None) != FIT]
        fit_card.later.add(*fitted)
        # On a phone the tab grows to hold the plot and the text under it.
        tabs.append((title, items[0] if len(items) == 1 else pn.Column(
            *items, sizing_mode="stretch_both", stylesheets=[NARROW_GROW])))
        keys.append(key)
    plots = pn.Tabs(
        *tabs, sizing_mode="stretch_both", min_height=540, dynamic=False,
        css_classes=["picture-tabs"],
        stylesheets=[PROJECTOR_CSS, NARROW_TABS, NARROW_GROW, NARROW_FULL, NARROW_THIRD,
                     PICTURES_BOX],
    )

    def show_fig7(event: param.parameterized.Event) -> None:
        if event.new.startswith("Fig. 7"):  # the preset of Fig. 7 shows its picture
            plots.active = keys.index(SaturationPlot.key)

    explorer.param.watch(show_fig7, "caption")
    silo_at = keys.index(SiloPlot.key)
    Later(silo_box, plots, "active", lambda active: active == silo_at,
          make=partial(_silo_controls, explorer, widgets))
    # A tab's views are built and drawn when it is first shown (lazy Views).
    plots.param.watch(lambda e: explorer.show_tab(keys[e.new]), "active")
    # The silo is computed only while its tab is shown.
    plots.param.watch(lambda e: explorer.show_silo(e.new == silo_at), "active")
    # Side by side on a wide screen, the tabs a little wider than the map; on a narrow
    # one (a phone) the map, the controls and the plots wrap into one column.
    plots.styles = {"flex": "1.3 1 480px", "min-width": "0"}
    beside = [part for view in shown.beside()
              for part in (view, shown.status.sentence_of(view.key))]
    pictures = pn.FlexBox(*beside, plots, flex_wrap="wrap", sizing_mode="stretch_both",
                          css_classes=[PICTURES_CLASS], stylesheets=[NARROW_CSS, NARROW_ORDER])
    # What was computed and how long it took is said under the controls, not over the
    # pictures: the pictures take the height.
    # There the line is as tall as its words: a region that scrolls would need a tab stop.
    shown.status.line.stylesheets = [*shown.status.line.stylesheets, WHOLE_STATUS]
    sidebar.append(shown.status)
    main = pn.Column(notice, pictures, sizing_mode="stretch_both",
                     styles={"flex": "1 1 640px", "min-width": "0"}, css_classes=["main"],
                     stylesheets=[NARROW_ORDER])
    body = pn.FlexBox(sidebar, main, flex_wrap="wrap", sizing_mode="stretch_both",
                      stylesheets=[NARROW_CSS])
    labels = {f"control-{name}": widget_label(explorer, name) for name in CONTROLS}
    labels["fit-file"] = "Curve file to fit (CSV)"
    page = pn.Column(_header(explorer), body,
                     Access(labels=labels, titles=preset_titles(explorer)),
                     sizing_mode="stretch_both",
                     stylesheets=[PAGE_CSS], css_classes=["page"])
    page.lessons = LessonPlace(lessoned, explorer, page[0], main, pictures, plots, keys)
    page.explorer = explorer  # for tests and benchmarks that drive the page
    page.controls = widgets  # each parameter's control made so far: those on the page
    return page


def bind_page(page: pn.Column) -> pn.Column:
    """Tie ``page`` (of :func:`make_page`) to the session being built, Panel's current
    document: the page's head, the address bar once the page is drawn, the lesson's
    arrow keys, the shared workers and the refusals (``serving.attach``). Outside a
    served session it does nothing."""
    explorer = page.explorer
    _meta_viewport()
    serving.when_drawn(explorer.views.status.send_address)
    if page.lessons.bar is not None:
        arrow_keys()
    serving.attach(explorer, page, on_refused=guard(explorer, page.controls))
    doc = serving.session_document()
    if doc is not None:  # the room's DEM worker process, its answers on this session
        explorer.dem_runner = DemRunner(serving.schedule_on(doc))
        explorer.dem3d_runner = DemRunner(serving.schedule_on(doc))
    return page


def make_page_apart(query: dict[str, str]) -> pn.Column:
    """:func:`make_page` with a document of no session as Panel's current one, on the
    build worker ahead of its tab as for a session being built.

    With none current, Panel reads Bokeh's, which the event loop's thread sets and
    unsets as it runs a session's callbacks: a page made ahead then read one session's
    document in one step and none in the next (``AttributeError: 'NoneType' object has
    no attribute 'session_context'``, now and then, in Panel's own reading of the
    link's arguments). Made with one of its own, the page reads the same in every step,
    and nothing of any session."""
    with set_curdoc(Document()):
        return make_page(query)


#: The page made ahead of its tab, on the build worker (``app.made_ahead``).
AHEAD = MadeAhead(make_page_apart)
