"""What the explorer shows of one scene, as plain numbers: the :class:`Solution`.

``solve.Solver.solve`` makes it from granpack's results; each view's ``update`` reads
it and nothing else. There is no Panel or Bokeh here, and no computing: SI units (m, N,
Pa) unless a name says otherwise. Parts are immutable and a new Solution that keeps a
part keeps the same object (``dataclasses.replace``), so a view can tell in O(1) that
its part did not change. A part that was not computed is None, so the Solution can grow
parts (another force map, a force distribution) without touching the views that do not
draw them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from granpack.saturation import SaturationView


@dataclass(frozen=True)
class Packing:
    """Where the grains and contacts of a force map are, m; fixed by ``key``.

    ``segments`` are the contacts' end points ``x0, y0, x1, y1``, each (rows, contacts),
    or None where the map is a grid of forces instead: then only the base layer's
    grains are given, and ``grid`` is the grid's ``x, y, width, height``.
    """

    key: tuple
    x: np.ndarray
    y: np.ndarray
    r: np.ndarray
    base: np.ndarray  # bool: the grains of the base layer the column stands on
    segments: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None
    grid: tuple[float, float, float, float] | None
    width: float  # between the walls
    bottom: float  # lowest point of the base layer
    top: float  # highest point of the top layer
    top_x: np.ndarray  # centres of the top layer's grains
    r_m: float  # the nominal grain radius: the scale of the map's marks


@dataclass(frozen=True)
class ContactForces:
    """The paper's Fig. 3: contact forces of one packing under one load."""

    packing: Packing
    forces: np.ndarray  # (rows, contacts), N: row i is under layer i
    top_loads: np.ndarray  # (grains of the top layer,), N: the external load on each
    tension: int  # contacts in tension

    @property
    def f_max(self) -> float:
        """The largest contact force, N."""
        return float(np.abs(self.forces).max())


@dataclass(frozen=True)
class BaseCurves:
    """The paper's Fig. 4 and 5: base pressures, Pa, against column height in layers."""

    layers: np.ndarray
    network: np.ndarray
    meanfield: np.ndarray
    janssen: np.ndarray
    saturation: float | None  # None: no saturation (no wall friction)
    compare: tuple[tuple[str, np.ndarray], ...] = ()


@dataclass(frozen=True)
class Experiment:
    """Measured saturation pressures against container diameter, and their fitted line."""

    label: str
    diameter: np.ndarray  # m
    pressure: np.ndarray  # Pa
    reconstructed: np.ndarray  # bool: points the paper does not print
    fit_label: str
    fit_diameter: np.ndarray  # the fitted line's two ends, m
    fit_pressure: np.ndarray  # Pa


@dataclass(frozen=True)
class EnsembleCurve:
    """The ensemble's base-pressure statistics over the packings solved so far.

    ``mean``, ``low`` and ``high`` are the mean and the 5 % and 95 % quantiles of the
    base pressure under each layer, Pa, (layers,), empty while none is solved;
    ``seconds`` is the wall time since the request. ``done == total`` once every
    packing is in.
    """

    done: int
    total: int
    mean: np.ndarray
    low: np.ndarray
    high: np.ndarray
    seconds: float
    tension: int  # packing rows holding a tensile contact

    @classmethod
    def waiting(cls, total: int) -> EnsembleCurve:
        """An ensemble asked for, none of its packings solved yet."""
        empty = np.zeros(0)
        return cls(0, total, empty, empty, empty, 0.0, 0)

    @property
    def complete(self) -> bool:
        return self.done == self.total


@dataclass(frozen=True)
class Solution:
    """Everything the views show for one scene."""

    scene: Mapping[str, Any]  # the scene's values, parameter name -> value
    query: str  # the scene as a URL query
    contacts: ContactForces
    curves: BaseCurves
    saturation: SaturationView  # the paper's Fig. 7, granpack's model lines
    experiments: tuple[Experiment, ...]
    #: Seconds each fidelity level took: "network", "mean field", "Janssen".
    timings: Mapping[str, float] = field(default_factory=dict)
    #: Seconds to solve; the explorer adds the time its views took to draw it.
    seconds: float = 0.0
    #: The ensemble of K packings while its view is on (level 4), else None.
    ensemble: EnsembleCurve | None = None
