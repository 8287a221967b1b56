"""The status line: what was computed, by which fidelity level, and how long it took.

Drawn on a canvas, not as HTML: changing the text of an HTML element makes the browser
recompute the style of the whole page before the plots can paint, which costs tens of
milliseconds on every redraw. The same source carries the scene's URL query, so that
the address bar follows the picture without a round trip (:meth:`follow_address_bar`).
"""

from __future__ import annotations

import panel as pn
from bokeh.models import ColumnDataSource, CustomJS, Range1d
from bokeh.plotting import figure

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
    """Say what was drawn, by which fidelity level, and how long each took."""
    contacts = solution.contacts
    tension = contacts.tension
    strain = (f"{tension:,} contacts in tension (blue): the model no longer holds there"
              if tension else "no contact in tension")
    # Each fidelity level and its time; the map and the blue curve are the network's.
    levels = ", ".join(f"{name} {duration(t)}" for name, t in solution.timings.items())
    image = contacts.packing.segments is None
    return (
        f"Computed in {1e3 * solution.seconds:.0f} ms"
        f"{f' ({levels}{ensemble_status(solution.ensemble)})' if levels else ''} · "
        f"{solution.scene['m']} × {solution.scene['layers']} column, "
        f"{contacts.forces.size:,} contacts{' (drawn as an image)' if image else ''} · "
        f"f_max = {contacts.f_max:.3g} N · {strain}"
    )


class StatusBar:
    """One line of text under the plots, and the scene's query for the address bar."""

    def __init__(self) -> None:
        # ``redraw`` counts the pictures drawn, so that a browser can tell a new one.
        self.source = ColumnDataSource(dict(x=[0.0], y=[0.5], text=[""], query=[""],
                                            redraw=[0]), name="status")
        fig = figure(height=30, sizing_mode="stretch_width", toolbar_location=None,
                     x_range=Range1d(0.0, 1.0), y_range=Range1d(0.0, 1.0),
                     min_border=0, outline_line_color=None, name="status-bar")
        fig.axis.visible = False
        fig.grid.visible = False
        fig.text("x", "y", text="text", source=self.source, text_font_size="15px",
                 text_baseline="middle", text_color="#333333", x_offset=10)
        self.figure = fig
        self._panel: pn.pane.Bokeh | None = None

    def __panel__(self) -> pn.pane.Bokeh:
        if self._panel is None:
            self._panel = pn.pane.Bokeh(self.figure, sizing_mode="stretch_width", height=30,
                                        margin=(0, 10))
        return self._panel

    @property
    def text(self) -> str:
        return self.source.data["text"][0]

    def update(self, solution: Solution) -> None:
        """Say what ``solution`` shows, and put its scene in the address bar."""
        self.source.data.update(text=[status_text(solution)], query=[solution.query],
                                redraw=[self.source.data["redraw"][0] + 1])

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
