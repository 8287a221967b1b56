"""Presenter mode: type and lines readable from the back of a room.

On a projector of 1280 x 720 seen from ten metres, the page's 14-16 px axis labels and
2 px curves are too small. Presenter mode (``?presenter=1``, or its toggle) sets every
figure's axis labels to :data:`AXIS_LABEL_PX` and tick labels to :data:`TICK_PX` (with
fewer of them across, :data:`X_TICKS`), makes
a figure tagged :data:`TALL_LABELS` at least :data:`MIN_HEIGHT_PX` tall and every figure's
frame at least :data:`LEFT_BORDER_PX` from its left edge, so that its labels fit, and
draws every line of fixed width :data:`LINE_GAIN` times as thick; off, each goes back to
what its view set. Widths that follow the data (the force map's contacts) keep their
meaning and are left alone.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

import panel as pn
import param
from bokeh.models import GlyphRenderer
from bokeh.plotting import figure

AXIS_LABEL_PX = 24
TICK_PX = 21
LINE_GAIN = 1.8
#: A figure's tag (Bokeh's ``tags``): its labels this large need :data:`MIN_HEIGHT_PX`.
TALL_LABELS = "tall-labels-in-presenter-mode"
#: px: the least height of a figure tagged :data:`TALL_LABELS` (the base-pressure plot's
#: frame, ticks and two-line x label need 362 px; in less, Bokeh draws its canvas past
#: the figure's box, over the legend under it). The force map sizes itself to its
#: column, and a least height of its own would cut its x label instead.
MIN_HEIGHT_PX = 365
#: Ticks a horizontal axis asks for (Bokeh's ``desired_num_ticks``, 6 by default): at
#: :data:`TICK_PX` the labels of a narrow picture (the DEM's maps, 200-300 px wide) ran
#: into each other.
X_TICKS = 3
#: Glyph properties of a fixed width (a number, not a column of the data), px.
WIDTHS = ("line_width",)
#: px: the least border left of a figure's frame. At :data:`AXIS_LABEL_PX` Bokeh gave
#: the 3-D slice's short ticks a 77 px border and drew the left edge of its rotated y
#: label past the canvas, cut off; wider ticks (the force map's) had room enough.
LEFT_BORDER_PX = 100


def figures_of(views: Iterable[Any]) -> list[figure]:
    """Every Bokeh figure the views draw on (each view's ``figure``, a map's overview)."""
    found: list[figure] = []
    for view in views:
        for name in ("figure", "overview"):
            fig = getattr(view, name, None)
            if isinstance(fig, figure) and fig.visible and fig not in found:
                found.append(fig)
    return found


class _State(param.Parameterized):
    on = param.Boolean(False, doc="Whether presenter mode is on.")


class Presenter:
    """Presenter mode for the figures that ``figures`` returns (called again on each
    change, so that views built later are restyled too)."""

    def __init__(self, figures: Callable[[], list[figure]], on: bool = False) -> None:
        self._figures = figures
        #: Each restyled model's own values, by id: what switching off puts back.
        self._saved: dict[tuple[int, str], Any] = {}
        self.state = _State(on=on)
        # A button, not a toggle: a click is what the room's server takes from a page.
        self.toggle = pn.widgets.Button(label="Presenter mode", css_classes=["presenter-toggle"],
                                        color="primary" if on else "default",
                                        margin=(3, 6))  # as high as the figures' buttons
        self.toggle.on_click(self._clicked)
        if on:
            self.apply()

    @property
    def on(self) -> bool:
        return self.state.on

    def _clicked(self, event: param.parameterized.Event) -> None:
        with pn.io.hold():
            self.state.on = not self.state.on
            self.toggle.color = "primary" if self.on else "default"
            self.apply()

    def apply(self) -> None:
        """Style every figure as the toggle says; a figure already styled is left as is."""
        for fig in self._figures():
            if TALL_LABELS in fig.tags:
                self._set(fig, "min_height", max(fig.min_height or 0, MIN_HEIGHT_PX))
            if fig.yaxis:
                self._set(fig, "min_border_left", max(fig.min_border_left or 0,
                                                      LEFT_BORDER_PX))
            for axis in fig.xaxis:
                if hasattr(axis.ticker, "desired_num_ticks"):
                    self._set(axis.ticker, "desired_num_ticks", X_TICKS)
            for axis in (*fig.xaxis, *fig.yaxis):
                self._set(axis, "axis_label_text_font_size", f"{AXIS_LABEL_PX}px")
                self._set(axis, "major_label_text_font_size", f"{TICK_PX}px")
                self._set(axis, "axis_line_width", None, gain=True)
                self._set(axis, "major_tick_line_width", None, gain=True)
            for renderer in fig.renderers:
                if not isinstance(renderer, GlyphRenderer):
                    continue
                # The views draw no selection or mute, so the glyph is all there is.
                for name in WIDTHS:
                    if isinstance(getattr(renderer.glyph, name, None), int | float):
                        self._set(renderer.glyph, name, None, gain=True)

    def _set(self, model: Any, name: str, value: Any, gain: bool = False) -> None:
        key = (id(model), name)
        if self.on:
            if key in self._saved:
                return
            own = getattr(model, name)
            self._saved[key] = own
            setattr(model, name, own * LINE_GAIN if gain else value)
        elif key in self._saved:
            setattr(model, name, self._saved.pop(key))
