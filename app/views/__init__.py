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
from .dem import DemMap
from .distribution import DistributionPlot
from .fit import FitText
from .forcemap import ForceMap
from .overlay import CurveOverlay
from .saturation import SaturationPlot
from .status import StatusBar

__all__ = ["BaseCurvePlot", "CurveOverlay", "DemMap", "DistributionPlot", "FitText",
           "ForceMap", "SaturationPlot", "StatusBar", "View", "Views"]


@dataclass
class Views:
    """The pictures of one page, and the status line drawn after them."""

    forcemap: View = field(default_factory=ForceMap)
    basecurve: View = field(default_factory=BaseCurvePlot)
    saturation: View = field(default_factory=SaturationPlot)
    status: StatusBar = field(default_factory=StatusBar)
    dem: View = field(default_factory=DemMap)
    distribution: View = field(default_factory=DistributionPlot)
    fit: View = field(default_factory=FitText)
    #: The model's limit, the DEM's points and a fit on the base-pressure plot; only on
    #: a plot with a figure of its own.
    overlay: View | None = None

    def __post_init__(self) -> None:
        if self.overlay is None and isinstance(self.basecurve, BaseCurvePlot):
            self.overlay = CurveOverlay(self.basecurve)

    @property
    def pictures(self) -> tuple[View, ...]:
        """The views that draw the solution on figures of their own, in the order they
        are updated."""
        return (self.forcemap, self.basecurve, self.saturation, self.dem, self.distribution)

    @property
    def extras(self) -> tuple[View, ...]:
        """What draws on another view's figure or as text, updated after the pictures."""
        return (self.fit,) if self.overlay is None else (self.overlay, self.fit)

    def update(self, solution: Solution) -> None:
        """Update every picture (not the status line, which says how long they took)."""
        for view in (*self.pictures, *self.extras):
            view.update(solution)
