"""A lesson on the page: a bar above the pictures that steps through the lesson's scenes.

Each step shows its title, one or two sentences and a question; the pictures stay dimmed
until the student picks an answer and presses "Show me", which scrolls a screen too
short for both (a projector's, in presenter mode) down to the pictures, the answer kept
in sight. "Back" and "Next" (and the Left and Right arrow keys, unless a slider, a text
field or a tab has the focus) step through; the address bar holds
``?lesson=<key>&step=<n>``, then only the values a student moved off the step's scene,
so each step has its own link. The presenter toggle (``app/presenter.py``) sits in the
page's header, beside the door into each lesson and out of it (:class:`LessonPlace`).
"""

from __future__ import annotations

import html
from collections.abc import Callable
from typing import Any

import panel as pn
from bokeh.models import CustomJS

from . import serving
from .a11y import DIMMED_CLASS
from .bokeh_css import FLEXBOX_INNER, LESSON_BUTTON, PROJECTOR_CSS
from .explorer import Explorer
from .lesson import Lesson, LessonError, Step, lesson_titles, load_lesson
from .links import LessonLink
from .presenter import Presenter, figures_of
from .views.base import NARROW, NARROW_GROW

#: The pictures while the student predicts: there, but too faint to read. Marked
#: ``DIMMED_CLASS`` too, so that the page makes them inert (``app.a11y``): neither the
#: keyboard nor a screen reader reaches the answer before the eye does.
DIMMED = {"opacity": "0.12", "filter": "blur(4px)", "pointer-events": "none"}
SHOWN = {"opacity": "1", "filter": "none", "pointer-events": "auto"}
#: On a narrow screen the pictures' box lends its parts to the page's flex box
#: (``display: contents``, ``app.page.NARROW_ORDER``) and draws nothing itself, so its
#: style dims nothing there: each of its parts (inside the box's item wrappers, drawn
#: as nothing too) is dimmed instead.
NARROW_DIMMED = (f"@media {NARROW} {{ :host(.{DIMMED_CLASS}) {FLEXBOX_INNER} > * > * {{ "
                 + " ".join(f"{k}: {v} !important;" for k, v in DIMMED.items()) + " } }")
#: On a phone a lesson's tabs, which hold each step's view, come right after the force
#: map, before the controls (``app.page.NARROW_ORDER``): there the step's plot was 1.8
#: screens down, under every slider.
STEP_VIEW_NEXT = f"@media {NARROW} {{ :host {{ order: 0 !important; }} }}"
BAR_STYLE = {"background": "#eef5ec", "border": "2px solid #7db36f", "border-radius": "6px"}
#: On a narrow screen (a phone) the page is one flex box of its parts: the bar is a row
#: of it, as wide as the screen within its margins and as tall as its parts, each as
#: tall as its words (a share of the bar's height, they would be none of it).
NARROW_BAR = (f"@media {NARROW} {{ :host {{ width: calc(100% - 20px) !important; "
              "height: auto !important; max-height: none !important; "
              "flex: 0 0 auto !important; }} }}")


#: The page's scripts' helpers: every element, into the shadow roots Bokeh draws in;
#: the first of them of a class; whether the browser asks for reduced motion.
PAGE_JS = """
const allDeep = (root, out = []) => {
  for (const el of root.querySelectorAll("*")) {
    out.push(el);
    if (el.shadowRoot) allDeep(el.shadowRoot, out);
  }
  return out;
};
const ofClass = (name) => allDeep(document).find(
  (el) => el.classList && el.classList.contains(name)) || null;
const still = window.matchMedia("(prefers-reduced-motion: reduce)").matches;
"""
#: Installed on the page once it is drawn: the Left and Right arrow keys press the
#: lesson's Back and Next buttons (a click is what the room's server takes from a page),
#: unless the focus is where arrows mean something else (a slider, a text field, a
#: list, a tab) or a modifier is held.
ARROW_KEYS = PAGE_JS + """
const busy = () => {
  let el = document.activeElement;
  while (el && el.shadowRoot && el.shadowRoot.activeElement) el = el.shadowRoot.activeElement;
  if (!el || el === document.body) return false;
  const role = el.getAttribute("role") || "";
  return el.matches("input, textarea, select, [contenteditable]") ||
         ["slider", "tab", "spinbutton", "listbox", "textbox"].includes(role) ||
         el.classList.contains("noUi-handle");
};
const press = (event) => {
  if (event.altKey || event.ctrlKey || event.metaKey || event.shiftKey || busy()) return;
  const name = {ArrowRight: "lesson-next", ArrowLeft: "lesson-back"}[event.key];
  if (!name) return;
  const host = ofClass(name);
  const button = host && (host.shadowRoot || host).querySelector("button");
  if (!button) return;
  event.preventDefault();
  if (!button.disabled) button.click();
};
if (window._granpackArrows) window.removeEventListener("keydown", window._granpackArrows);
window._granpackArrows = press;
window.addEventListener("keydown", press);
"""


#: The class of the answer's words, once shown.
SAID_CLASS = "lesson-said"
#: px: the answer's least height once shown, one line of its words.
ANSWER_MIN_PX = 24
#: Run in the browser when "Show me" is pressed: once the server's answer is on the page,
#: and on a screen too short for the bar and the pictures (a projector's 1280 x 720 in
#: presenter mode, a phone), scroll down until the pictures' plots end on screen, but
#: never past the answer's first line. Two frames after the answer came, so that its
#: lines have pushed the pictures down; after 10 s without it, nothing.
SHOW_PICTURES = PAGE_JS + f'const SAID = "{SAID_CLASS}";' + """
const place = () => {
  const answer = ofClass("lesson-answer");
  const bottoms = allDeep(document).filter((el) => el.tagName === "CANVAS")
    .map((c) => c.getBoundingClientRect()).filter((r) => r.width > 0 && r.height > 0)
    .map((r) => r.bottom);
  if (!answer || !bottoms.length) return;
  const by = Math.min(Math.max(...bottoms) + 8 - window.innerHeight,
                      answer.getBoundingClientRect().top - 8);
  if (by > 1) window.scrollBy({top: by, behavior: still ? "auto" : "smooth"});
};
const start = Date.now();
const wait = () => {
  if (ofClass(SAID)) requestAnimationFrame(() => requestAnimationFrame(place));
  else if (Date.now() - start < 10000) setTimeout(wait, 50);
};
wait();
"""
#: Run in the browser when "Back" or "Next" is pressed (by a click or an arrow key): a
#: page scrolled down to a step's pictures goes back to the top, to the next question.
TO_QUESTION = PAGE_JS + """
if (window.scrollY > 0) window.scrollTo({top: 0, behavior: still ? "auto" : "smooth"});
"""


def arrow_keys() -> None:
    """Let the Left and Right arrow keys of the session's page step the lesson (outside
    a served session, nothing)."""
    doc = serving.session_document()
    if doc is not None:
        doc.js_on_event("document_ready", CustomJS(code=ARROW_KEYS))


class LessonBar:
    """The lesson's bar for one page: ``pictures`` is what is dimmed until "Show me",
    ``show_view`` opens a view's tab by its key."""

    def __init__(self, explorer: Explorer, lesson: Lesson, step: int,
                 pictures: pn.viewable.Viewable, show_view: Callable[[str], None],
                 presenter: Presenter) -> None:
        self.explorer, self.lesson, self.pictures = explorer, lesson, pictures
        self.show_view, self.presenter = show_view, presenter
        self.index = step
        self.chosen: str | None = None
        self.revealed = False
        self._pictures_style = dict(pictures.styles or {})
        pictures.stylesheets = [*pictures.stylesheets, NARROW_DIMMED]
        common: dict[str, Any] = dict(margin=(4, 4), stylesheets=[LESSON_BUTTON])
        self.back = pn.widgets.Button(label="Back", css_classes=["lesson-back"], **common)
        self.next = pn.widgets.Button(label="Next", color="primary",
                                      css_classes=["lesson-next"], **common)
        self.show = pn.widgets.Button(label="Show me", color="success",
                                      css_classes=["lesson-show"], disabled=True, **common)
        self.back.on_click(lambda e: self.go(self.index - 1))
        self.next.on_click(lambda e: self.go(self.index + 1))
        self.show.on_click(lambda e: self.reveal())
        self.heading = pn.pane.HTML("", css_classes=["lesson-heading"], margin=(2, 8),
                                    styles={"flex": "1 1 300px"})
        self.words = pn.pane.HTML("", css_classes=["lesson-words"], margin=(0, 8),
                                  sizing_mode="stretch_width", stylesheets=[NARROW_GROW])
        self.choices = pn.FlexBox(flex_wrap="wrap", sizing_mode="stretch_width",
                                  css_classes=["lesson-choices"], stylesheets=[NARROW_GROW])
        self.answer = pn.pane.HTML("", css_classes=["lesson-answer"], margin=(0, 8),
                                   sizing_mode="stretch_width", stylesheets=[NARROW_GROW])
        self.show.js_on_click(code=SHOW_PICTURES)
        for button in (self.back, self.next):
            button.js_on_click(code=TO_QUESTION)
        self.panel = pn.Column(
            pn.FlexBox(self.heading, self.back, self.next, flex_wrap="wrap",
                       align_items="center", sizing_mode="stretch_width",
                       stylesheets=[NARROW_GROW]),
            self.words, self.choices, self.answer,
            sizing_mode="stretch_width", margin=(4, 10), styles=BAR_STYLE,
            css_classes=["lesson"], stylesheets=[NARROW_BAR],
        )
        self._show_step()

    @property
    def step(self) -> Step:
        return self.lesson.steps[self.index]

    def go(self, index: int) -> None:
        """Open step ``index`` (0-based); past either end nothing happens."""
        if not 0 <= index < len(self.lesson.steps) or index == self.index:
            return
        with pn.io.hold():
            self.index = index
            self._show_step()
            self.apply()

    def apply(self) -> None:
        """Set the step's scene and settings, and show its view."""
        step, settings = self.step, self.explorer.settings
        with pn.io.hold():
            # What the step switches off goes off before its scene: the last step's DEM
            # (or ensemble) is never started on this step's column, nor refused on it.
            settings.param.update(**{k: v for k, v in step.settings.items()
                                     if v is False and getattr(settings, k)})
            self.explorer.scene.param.update(**step.scene)
            settings.param.update(**step.settings)
            self.show_view(step.view)

    def close(self) -> None:
        """Show the pictures, and take the bar's dimming off them (the browser keeps a
        style it was sent until another value comes: they are set shown, not unset)."""
        self._dim(False)
        self.pictures.stylesheets = [c for c in self.pictures.stylesheets if c != NARROW_DIMMED]

    def choose(self, choice: str) -> None:
        """The student's prediction: one of the step's choices."""
        self.chosen = choice
        for button in self.choices:
            button.color = "primary" if button.label == choice else "default"
        self.show.disabled = False

    def _dim(self, dimmed: bool) -> None:
        """Dim the pictures (and mark them inert) or show them."""
        self.pictures.styles = {**self._pictures_style, **(DIMMED if dimmed else SHOWN)}
        kept = [c for c in self.pictures.css_classes if c != DIMMED_CLASS]
        self.pictures.css_classes = [*kept, DIMMED_CLASS] if dimmed else kept

    def reveal(self) -> None:
        """Show the picture, and whether the prediction was right."""
        if self.chosen is None:
            return
        self.revealed = True
        right = self.chosen == self.step.answer
        mark = "Right." if right else f"Not quite: {html.escape(self.step.answer)}."
        with pn.io.hold():
            self._dim(False)
            self._say(f"<div class='{SAID_CLASS}' style='font-size:17px;color:#1d3b17'>"
                      f"<b>{mark}</b> {html.escape(self.step.reveal)}</div>")

    def _say(self, words: str) -> None:
        """Put ``words`` under the choices (or none), and have the page laid out again.
        BokehJS lays its plots out again when a layout property changes, not when a
        text's lines push them down: without the answer's least height, which changes
        with it, the plots under the bar kept their taller canvases, drawn over the
        legends under them."""
        self.answer.object = words
        self.answer.min_height = ANSWER_MIN_PX if words else None

    def _show_step(self) -> None:
        step, n = self.step, len(self.lesson.steps)
        self.chosen, self.revealed = None, False
        self.heading.object = (
            f"<div style='font-size:15px;color:#3a5a33'>{html.escape(self.lesson.title)}"
            f" · step {self.index + 1} of {n}</div>"
            f"<div class='lesson-title' style='font-size:21px;font-weight:700;"
            f"color:#1d2b3a'>{html.escape(step.title)}</div>")
        self.words.object = (
            f"<div style='font-size:17px;line-height:1.35'>{html.escape(step.text)}<br>"
            f"<b>Predict:</b> {html.escape(step.question)}</div>")
        buttons = []
        for choice in step.choices:
            button = pn.widgets.Button(label=choice, css_classes=["lesson-choice"],
                                       margin=(4, 4), stylesheets=[LESSON_BUTTON])
            button.on_click(lambda e, c=choice: self.choose(c))
            buttons.append(button)
        self.show.disabled = True
        self.choices.objects = [*buttons, self.show]
        self._say("")
        self.back.disabled = self.index == 0
        self.next.disabled = self.index == n - 1
        self._dim(True)
        self.address()

    def address(self) -> None:
        """The address bar: the lesson and step, presenter mode, and only the values
        moved off the step's scene."""
        lead = {"lesson": self.lesson.key, "step": str(self.index + 1)}
        if self.presenter.on:
            lead["presenter"] = "1"
        self.explorer.address_lead = lead
        self.explorer.address_base = self.step.query()
        self.explorer.readdress()


#: The class of the header's door into a lesson and out of it (an outlined button,
#: beside the figures' filled ones).
DOOR_CLASS = "lesson-door"


class LessonPlace:
    """A page's lesson: the header's door into each lesson and out of it, and the bar on
    top of ``main`` while a lesson is on. Both happen on the page, with no new session
    (each page a tab loads is built again, and counts under its address's cap until the
    room frees it). ``plots`` are the tabs of the views
    ``keys``; ``link`` is what the page's link asked for.

    One lesson's door says "Lesson" (the first screen holds few words; its bar gives
    its title); several doors say their titles. In a lesson the door reads "Leave the
    lesson": the explorer goes on at the scene on screen, and its address writes every
    value out (a lesson's address holds only those moved off its step).
    """

    def __init__(self, link: LessonLink, explorer: Explorer, header: pn.Row,
                 main: pn.Column, pictures: pn.viewable.Viewable, plots: pn.Tabs,
                 keys: list[str]) -> None:
        self.explorer, self.main, self.pictures = explorer, main, pictures
        self.plots, self.keys = plots, keys
        self.presenter = presenter = Presenter(
            lambda: figures_of(explorer.views.shown.values()), link.presenter)
        self.bar: LessonBar | None = None

        def restyle(*_: Any) -> None:  # views built later (a tab first opened) get the mode
            if presenter.on:
                presenter.apply()

        explorer.param.watch(restyle, "drawn")
        plots.param.watch(restyle, "active")
        self._titles = lesson_titles()
        if link.lesson is not None:
            self._titles[link.lesson.key] = link.lesson.title
        self.doors: dict[str, pn.widgets.Button] = {}
        for key in self._titles:
            door = pn.widgets.Button(color="primary", variant="outline",
                                     margin=(3, 6), css_classes=[DOOR_CLASS],
                                     stylesheets=[PROJECTOR_CSS])
            door.on_click(lambda e, key=key: self.toggle(key))
            # Entering, the arrow keys start to step the lesson, and the page goes up to it.
            door.js_on_click(code=ARROW_KEYS + TO_QUESTION.removeprefix(PAGE_JS))
            self.doors[key] = door
        # Beside the presenter's toggle: "Fig." stays with its buttons.
        header.extend([*self.doors.values(), presenter.toggle])
        presenter.state.param.watch(lambda e: self._address(), "on")
        if link.lesson is None:
            self._doors(None)
            self._address()
        else:  # the link's scene is the step's with the link's own values over it
            self.enter(link.lesson, link.step, apply=False)

    def toggle(self, key: str) -> None:
        """Open lesson ``key`` at its first step, or leave the lesson on."""
        if self.bar is not None:
            self.leave()
            return
        try:  # read again: the teacher may have changed it since the page was made
            lesson = load_lesson(key)
        except LessonError as exc:
            self.explorer.message = f"The lesson was refused ({exc})."
            return
        self.enter(lesson)

    def enter(self, lesson: Lesson, step: int = 0, apply: bool = True) -> None:
        """Put ``lesson``'s bar on top of the pictures at ``step`` (0-based); with
        ``apply``, set the step's scene."""
        with pn.io.hold():
            self.bar = bar = LessonBar(self.explorer, lesson, step, self.pictures,
                                       self._show_view, self.presenter)
            self.main.insert(0, bar.panel)
            self.plots.stylesheets = [*self.plots.stylesheets, STEP_VIEW_NEXT]
            if apply:
                bar.apply()
            else:
                self._show_view(bar.step.view)
            self._doors(lesson.key)

    def leave(self) -> None:
        """Take the bar away; the explorer goes on at the scene on screen."""
        bar, self.bar = self.bar, None
        if bar is None:
            return
        with pn.io.hold():
            self.main.remove(bar.panel)
            bar.close()
            self.plots.stylesheets = [c for c in self.plots.stylesheets
                                      if c != STEP_VIEW_NEXT]
            self.explorer.address_base = {}
            self._address()
            self._doors(None)

    def _doors(self, on: str | None) -> None:
        """Out of a lesson each door names its lesson; in lesson ``on`` its door reads
        "Leave the lesson", and the others hide."""
        for key, door in self.doors.items():
            door.visible = on is None or key == on
            if key == on:
                door.label = "Leave the lesson"
            else:
                door.label = ("Lesson" if len(self.doors) == 1
                              else f"Lesson: {self._titles[key]}")

    def _show_view(self, key: str) -> None:
        self.plots.active = self.keys.index(key)

    def _address(self) -> None:
        if self.bar is not None:
            self.bar.address()
            return
        self.explorer.address_lead = {"presenter": "1"} if self.presenter.on else {}
        self.explorer.readdress()
