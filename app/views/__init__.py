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
from .fig7fit import Fig7Fit
from .fit import FitText
from .forcemap import ForceMap
from .overlay import CurveOverlay
from .saturation import SaturationPlot
from .silo import SiloPlot
from .status import StatusBar

__all__ = ["BaseCurvePlot", "CurveOverlay", "DemMap", "DistributionPlot", "Fig7Fit",
           "FitText", "ForceMap", "SaturationPlot", "StatusBar", "View", "Views"]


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
    #: A silo in real units; its solution part is there only while its tab is shown.
    silo: View = field(default_factory=SiloPlot)
    #: The model's limit, the DEM's points and a fit on the base-pressure plot; only on
    #: a plot with a figure of its own.
    overlay: View | None = None
    #: Fig. 7's model with fitted friction, on the saturation plot's figure.
    fig7fit: View | None = None

    def __post_init__(self) -> None:
        if self.overlay is None and isinstance(self.basecurve, BaseCurvePlot):
            self.overlay = CurveOverlay(self.basecurve)
        if self.fig7fit is None and isinstance(self.saturation, SaturationPlot):
            self.fig7fit = Fig7Fit(self.saturation)

    @property
    def pictures(self) -> tuple[View, ...]:
        """The views that draw the solution on figures of their own, in the order they
        are updated."""
        return (self.forcemap, self.basecurve, self.saturation, self.dem, self.distribution,
                self.silo)

    @property
    def extras(self) -> tuple[View, ...]:
        """What draws on another view's figure or as text, updated after the pictures."""
        return tuple(v for v in (self.overlay, self.fig7fit, self.fit) if v is not None)

    def update(self, solution: Solution) -> None:
        """Update every picture (not the status line, which says how long they took)."""
        for view in (*self.pictures, *self.extras):
            view.update(solution)
