"""The status line: what was computed, by which fidelity level, and how long it took.

Plain HTML text, so that it wraps and can be selected and copied. It is a small
component (``ReactiveHTML``, whose scripts need no module loader in the browser; see
``app.a11y``) whose script sets the text of its one element in place: a Panel HTML pane
would replace its content and have Bokeh lay out the whole page again before the plots
can paint, tens of milliseconds on every redraw. A data source, with no view of its
own, carries the same text, the scene's URL query, so that the address bar follows the
picture without a round trip (:meth:`follow_address_bar`), and a count of the pictures
drawn, by which a browser can tell a new one.
"""

from __future__ import annotations

from typing import ClassVar

import panel as pn
import param
from bokeh.models import ColumnDataSource, CustomJS, Div
from panel.reactive import ReactiveHTML

from ..describe import sentence
from ..solution import EnsembleCurve, Solution


def duration(seconds: float) -> str:
    """A duration as a person reads it in a status line: 0.3 ms, 42 ms, 1.4 s."""
    if seconds >= 1.0:
        return f"{seconds:.1f} s"
    ms = 1e3 * seconds
    return f"{ms:.1f} ms" if ms < 10 else f"{ms:.0f} ms"


def ensemble_status(curve: EnsembleCurve | None) -> str:
    """The ensemble's part of the status line ("" while it is off)."""
    if curve is None:
        return ""
    if curve.done == 0:
        return f", ensemble of {curve.total} packings: waiting"
    if curve.complete:
        return f", ensemble of {curve.total} packings {duration(curve.seconds)}"
    return (f", ensemble {curve.done} of {curve.total} packings "
            f"({100 * curve.done // curve.total} %)")


def status_text(solution: Solution) -> str:
    """Say what was drawn and how long it took, in few words: the line is on the first
    screen (each level's own time is in ``Solution.timings`` and the benchmarks)."""
    contacts = solution.contacts
    tension = contacts.tension
    # Tension is said whenever there is any: there the model no longer holds.
    strain = (f" · {tension:,} contacts in tension (blue): the model no longer holds there"
              if tension else "")
    image = contacts.packing.segments is None
    return (
        f"{1e3 * solution.seconds:.0f} ms{ensemble_status(solution.ensemble)} · "
        f"{contacts.forces.size:,} contacts{' (drawn as an image)' if image else ''} · "
        f"f_max = {contacts.f_max:.3g} N{strain}"
    )


def levels_text(solution: Solution) -> str:
    """Each fidelity level drawn and its time: what the status line shows on hover (the
    map and the blue curve are the network's)."""
    return ", ".join(f"{name} {duration(t)}" for name, t in solution.timings.items())


class StatusText(ReactiveHTML):
    """A line of selectable text that the browser updates in place; ``detail`` shows on
    hover (each level's time)."""

    text = param.String("")
    detail = param.String("")

    # A live region: a screen reader says each new status once the picture is drawn.
    # The text is set as text, never as markup: a refusal quotes what was typed.
    _template = ('<div id="line" class="status-text" role="status" aria-live="polite">'
                 '</div>')
    _scripts: ClassVar[dict[str, str]] = {
        "render": "line.textContent = data.text; line.title = data.detail",
        "text": "line.textContent = data.text",
        "detail": "line.title = data.detail",
    }
    _stylesheets: ClassVar[list[str]] = [""":host { display: block; }
      .status-text { font-size: 15px; line-height: 1.3; color: #333; user-select: text;
                     overflow-wrap: anywhere; max-height: 2.6em; overflow-y: auto; }"""]


class PlotSentence(ReactiveHTML):
    """What a picture shows, in one sentence, for a screen reader: kept out of sight
    (the picture says it to the eye), updated in place like the status line."""

    text = param.String("")

    _template = '<p id="line" class="plot-sentence"></p>'
    _scripts: ClassVar[dict[str, str]] = {
        "render": "line.textContent = data.text",
        "text": "line.textContent = data.text",
    }
    # Read by screen readers, not drawn: the usual visually-hidden pattern.
    _stylesheets: ClassVar[list[str]] = [""":host { position: absolute !important;
      width: 1px; height: 1px; overflow: hidden; clip-path: inset(50%);
      white-space: nowrap; margin: 0; }"""]


class StatusBar:
    """A line of text under the plots, and the scene's query for the address bar."""

    def __init__(self) -> None:
        self.source = ColumnDataSource(dict(x=[0.0], y=[0.5], text=[""], query=[""],
                                            redraw=[0]), name="status")
        # The source's holder in the document: never shown, never painted. A hidden Div
        # that names it among its tags, not a plot: no ranges, scales, renderer or glyph
        # to build for every session (one model where a bare Plot took 11).
        self.holder = Div(visible=False, tags=[self.source], name="status-bar")
        self.line = StatusText(sizing_mode="stretch_width", margin=(2, 10),
                               css_classes=["status-line"])
        self._panel: pn.Column | None = None
        #: The sentence under each picture, by view key (:meth:`sentence_of`).
        self.sentences: dict[str, PlotSentence] = {}
        self._solution: Solution | None = None

    def sentence_of(self, key: str) -> PlotSentence:
        """The sentence of view ``key``, kept current by :meth:`update`."""
        if key not in self.sentences:
            self.sentences[key] = PlotSentence(margin=0, css_classes=[f"sentence-{key}"])
            if self._solution is not None:
                self.sentences[key].text = sentence(key, self._solution)
        return self.sentences[key]

    def __panel__(self) -> pn.Column:
        if self._panel is None:
            self._panel = pn.Column(self.line, pn.pane.Bokeh(self.holder, visible=False),
                                    sizing_mode="stretch_width", margin=0)
        return self._panel

    @property
    def text(self) -> str:
        return self.source.data["text"][0]

    def update(self, solution: Solution) -> None:
        """Say what ``solution`` shows, and put its scene in the address bar."""
        text = status_text(solution)
        self.source.data.update(text=[text], query=[solution.query],
                                redraw=[self.source.data["redraw"][0] + 1])
        # One update, not two: Panel styles the model anew at each (about 0.3 ms).
        self.line.param.update(text=text, detail=levels_text(solution))
        self._solution = solution
        for key, said in self.sentences.items():
            words = sentence(key, solution)
            if said.text != words:
                said.text = words

    def follow_address_bar(self) -> None:
        """Keep ``?query`` of the page's address in step with the scene on screen.

        ``replaceState``: a drag must not fill the browser's history with every step.
        """
        # After the paint, not before it: the address bar can wait a quarter second.
        write = CustomJS(args=dict(source=self.source), code="""
            clearTimeout(window._granpack_address);
            window._granpack_address = setTimeout(() => {
                const query = source.data.query[0];
                if (query && window.location.search !== "?" + query)
                    window.history.replaceState(window.history.state, "", "?" + query);
            }, 250);
        """)
        self.source.js_on_change("data", write)

    def send_address(self) -> None:
        """Send the scene's query again: the first picture is drawn before the page
        exists, so its query reaches the address bar only this way."""
        self.source.data.update(query=list(self.source.data["query"]))
