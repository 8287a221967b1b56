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
        """The model's largest contact force, N: the top of its map's colour scale,
        whatever else is shown (the DEM's map has a scale of its own)."""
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
    #: Layers from the top that hold with every contact compressive
    #: (``Network2D.valid_layers``); below, the model no longer holds.
    valid_layers: int | None = None
    #: Without friction (water-like): the top load and all the weight above, Pa.
    hydrostatic: np.ndarray | None = None
    #: Depth of the bottom of each layer below the top of the column, m.
    depth: np.ndarray | None = None
    #: The load on top ("none", "uniform", "point"): "compare other loads" needs one.
    load: str = "none"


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
    #: Fewest packings still valid at any depth (``Ensemble.valid_count``), or None.
    fewest_valid: int | None = None

    @classmethod
    def waiting(cls, total: int) -> EnsembleCurve:
        """An ensemble asked for, none of its packings solved yet."""
        empty = np.zeros(0)
        return cls(0, total, empty, empty, empty, 0.0, 0)

    @property
    def complete(self) -> bool:
        return self.done == self.total


@dataclass(frozen=True)
class DemContacts:
    """A DEM run's contacts and discs at its last fill, m and N, for a force map."""

    x0: np.ndarray
    y0: np.ndarray
    x1: np.ndarray
    y1: np.ndarray
    normal: np.ndarray  # N, >= 0
    kind: np.ndarray  # codes of granpack.contactkinds.KINDS
    disc_x: np.ndarray
    disc_y: np.ndarray
    disc_r: np.ndarray
    width: float  # between the walls
    top: float  # top of the highest disc

    @property
    def f_max(self) -> float:
        return float(self.normal.max()) if self.normal.size else 0.0


@dataclass(frozen=True)
class DemCurve:
    """Real grains: the base pressure of a 2-D DEM of the scene's column at each fill."""

    protocol: str  # "mobilised" or "poured"
    fills: np.ndarray  # layers poured at each measurement
    pressure: np.ndarray  # Pa, on the same base area as the model's curve
    settled: np.ndarray  # bool: the fill met the settling rule
    contacts: DemContacts
    seconds: float  # the run's own time, s
    #: One line: how far the model's base load lies from the DEM's.
    summary: str


@dataclass(frozen=True)
class DemStatus:
    """Real grains asked for and not shown yet: a run on its way, or refused."""

    protocol: str  # "mobilised" or "poured"
    fills: tuple[int, ...]  # layers poured at each measurement
    done: int  # fills measured so far
    #: Why the DEM of the scene is not run (in words), or None while it runs.
    refused: str | None = None


@dataclass(frozen=True)
class SliceContacts:
    """A 3-D DEM run's contacts in a vertical slice through the cylinder's axis, projected
    onto it (``granpack.axialslice``), and the spheres the plane cuts, m and N: s across
    the cylinder (walls at -R and +R), z up from the base."""

    s0: np.ndarray
    z0: np.ndarray
    s1: np.ndarray
    z1: np.ndarray
    normal: np.ndarray  # N, >= 0
    kind: np.ndarray  # codes of granpack.contactkinds.KINDS
    sphere_s: np.ndarray
    sphere_z: np.ndarray
    sphere_r: np.ndarray  # the cross-section's radius
    R: float
    top: float  # top of the highest sphere
    half_width: float  # of the slab about the plane
    #: Which run it is, in words: the scene's, or the shipped one shown until then.
    label: str
    #: The same in a few words, for the line over the picture.
    title: str = ""

    @property
    def f_max(self) -> float:
        return float(self.normal.max()) if self.normal.size else 0.0


@dataclass(frozen=True)
class Dem3DCurve:
    """Real grains in 3-D: the saturation pressure of a small cylinder matching the scene,
    beside eq. (19) for the same container, grains and bulk density."""

    D: float  # container diameter, m
    r_a: float  # mean sphere radius, m
    pressure: float  # Pa: Janssen's exponential fitted to the run, extrapolated
    model: float  # Pa: eq. (19) for the same cylinder
    spheres: int
    seconds: float  # the run's own time, s
    #: One line: how far eq. (19) lies from the DEM.
    summary: str
    #: What the run was and how its saturation was estimated, in words.
    details: str
    slice: SliceContacts


@dataclass(frozen=True)
class Dem3DStatus:
    """Real grains in 3-D asked for and not shown yet: a run on its way, or refused."""

    spheres: int  # poured in all
    fills: tuple[int, ...]  # spheres poured at each measurement
    done: int  # fills measured so far
    #: Why the 3-D DEM of the scene is not run (in words), or None while it runs.
    refused: str | None = None


@dataclass(frozen=True)
class Distribution:
    """P(f): contact forces over their mean at that depth, as a density, and references."""

    edges: np.ndarray  # bin edges of the model's histogram, f
    density: np.ndarray
    spread: float  # standard deviation of f
    dem_edges: np.ndarray | None  # the DEM's histogram, when a DEM run is shown
    dem_density: np.ndarray | None
    dem_spread: float | None
    f: np.ndarray  # where the reference curves are drawn
    q_model: np.ndarray  # 4 f exp(-2 f), Coppersmith et al. 1996
    tail: np.ndarray  # 1.5 exp(-1.5 f), Mueth, Jaeger and Nagel 1998
    note: str  # what the scene's P(f) shows, in words


@dataclass(frozen=True)
class FitCurve:
    """The network fitted to a measured base-load curve (the DEM's or a file's)."""

    source: str  # "DEM (mobilised walls)" or the file's name
    layers: np.ndarray  # fills of the points
    data: np.ndarray  # Pa
    model_layers: np.ndarray  # the fitted network's curve, every layer
    model: np.ndarray  # Pa
    params: Mapping[str, float]  # degrees
    stderr: Mapping[str, float] | None  # degrees; None when not determined
    rms: float  # Pa
    text: str  # the fitted values in words, with the effective-parameter note


@dataclass(frozen=True)
class SiloCurves:
    """Vertical pressure against depth in a silo, m and Pa: the model (3-D mean field)
    and Janssen with K from Jaky and from EN 1991-4, for one bulk solid and wall type,
    and rho g depth, the pressure with no wall friction."""

    depth: np.ndarray
    model: np.ndarray
    janssen_jaky: np.ndarray
    janssen_en: np.ndarray
    frictionless: np.ndarray
    #: The inputs as used, for the legend and the file: name -> value (SI, degrees).
    inputs: Mapping[str, Any]
    #: Each curve's limit for an endless fill, Pa: "model", "jaky", "en".
    saturation: Mapping[str, float]


@dataclass(frozen=True)
class Fig7Fits:
    """Eq. (19) with friction fitted to the measured saturation pressures, and how far
    the model lies from the points with the paper's friction and fitted."""

    lines: tuple[tuple[str, np.ndarray, np.ndarray], ...]  # label, D (m), Pa
    text: str


@dataclass(frozen=True)
class Solution:
    """Everything the views show for one scene."""

    scene: Mapping[str, Any]  # the scene's values, parameter name -> value
    query: str  # the scene as a URL query
    contacts: ContactForces
    curves: BaseCurves
    #: The paper's Fig. 7, granpack's model lines; None until a view built draws them.
    saturation: SaturationView | None
    experiments: tuple[Experiment, ...]
    #: Seconds each fidelity level took: "network", "mean field", "Janssen".
    timings: Mapping[str, float] = field(default_factory=dict)
    #: Seconds to solve; the explorer adds the time its views took to draw it.
    seconds: float = 0.0
    #: The ensemble of K packings while its view is on (level 4), else None.
    ensemble: EnsembleCurve | None = None
    #: Real grains: the DEM of the scene's column, once run, else None.
    dem: DemCurve | None = None
    #: Real grains asked for but not shown yet (running, or refused), else None.
    dem_status: DemStatus | None = None
    #: P(f) of the scene's contact forces (and of the DEM's); None until its view is built.
    distribution: Distribution | None = None
    #: The network fitted to the DEM or to an uploaded curve, else None.
    fit: FitCurve | None = None
    #: Fig. 7's model with friction fitted to the experiments, else None.
    fig7_fits: Fig7Fits | None = None
    #: The model's limits for the packing on screen, degrees: theta_min, theta_max
    #: (its stacking angles), eps_max (theta + eps < 90), phi_max (phi < theta + eps).
    limits: Mapping[str, float] = field(default_factory=dict)
    #: A silo in real units (EN 1991-4 solids), while its view is shown, else None.
    silo: SiloCurves | None = None
    #: Real grains in 3-D: the scene's cylinder, once run, else None.
    dem3d: Dem3DCurve | None = None
    #: Real grains in 3-D asked for but not shown yet (running, or refused), else None.
    dem3d_status: Dem3DStatus | None = None
    #: The slice of a shipped 3-D run, shown until the scene's own is run.
    dem3d_shipped: SliceContacts | None = None
