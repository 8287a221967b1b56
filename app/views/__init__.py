"""The explorer's pictures: each a small class with ``update(solution)``, built once.

A view reads only the :class:`~app.solution.Solution` it is given and computes no
physics. :class:`Views` is the set one page shows; the plain-drawing baseline
(``app.plain``) swaps in views of its own.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..solution import Solution
from .base import View
from .basecurve import BaseCurvePlot
from .forcemap import ForceMap
from .saturation import SaturationPlot
from .status import StatusBar

__all__ = ["BaseCurvePlot", "ForceMap", "SaturationPlot", "StatusBar", "View", "Views"]


@dataclass
class Views:
    """The pictures of one page, and the status line drawn after them."""

    forcemap: View = field(default_factory=ForceMap)
    basecurve: View = field(default_factory=BaseCurvePlot)
    saturation: View = field(default_factory=SaturationPlot)
    status: StatusBar = field(default_factory=StatusBar)

    @property
    def pictures(self) -> tuple[View, ...]:
        """The views that draw the solution, in the order they are updated."""
        return (self.forcemap, self.basecurve, self.saturation)

    def update(self, solution: Solution) -> None:
        """Update every picture (not the status line, which says how long they took)."""
        for view in self.pictures:
            view.update(solution)
