"""The distribution P(f) of contact forces normalised by their local mean.

``f = F / <F>``, where the mean is taken where the forces are comparable: over one row of
contacts of the network (all rows of a column carry the same total vertical load only in
the saturated part, and the load grows with depth above it), or over a horizontal band of
a DEM packing. The normalised forces of all rows (and of all packings of an ensemble) are
pooled and histogrammed as a probability density over f.

Reference curves to compare with, each a density on [0, inf) with mean 1:

- :func:`q_model`: Coppersmith, Liu, Majumdar, Narayan, Nagel and Witten, "Model for
  force fluctuations in bead packs", Phys. Rev. E 53, 4673 (1996): with the load shared
  at random between N supports, P(f) = N^N / (N - 1)! f^(N-1) exp(-N f); 4 f exp(-2 f) for
  two supports, as in this 2-D column.
- :func:`exponential_tail`: the exponential beta exp(-beta f) of the large forces at the
  boundary of a 3-D packing, beta ~ 1.5 (Mueth, Jaeger and Nagel, "Force distribution in
  a granular medium", Phys. Rev. E 57, 3164, 1998).
- :func:`mueth_jaeger_nagel`: that paper's full fit, a (1 - b exp(-f^2)) exp(-beta f).

Tension. A negative force (a contact that would open, docs/model.md section 1) is kept:
it counts in the mean of its row, lies inside the histogram's range, and is counted in
``ForceDistribution.tension``.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from scipy.special import erfcx

from .checks import check_array, check_int, check_real
from .contactkinds import GRAIN_GRAIN, KINDS, check_kinds
from .ensemble import Ensemble
from .network import Network2D

if TYPE_CHECKING:  # granpack.dem needs pymunk, which P(f) of a network does not
    from .dem import DemRun

DEFAULT_BINS = 50
MAX_BINS = 10_000
#: A DEM packing spanning fewer bands than this is normalised by its global mean: a band
#: is about one grain high, and a few bands hold too few contacts for a local mean.
SHALLOW_BANDS = 4
#: Largest number of forces pooled.
MAX_FORCES = 100_000_000


@dataclass(frozen=True, eq=False)
class ForceDistribution:
    """P(f) of normalised contact forces, from :func:`force_distribution`.

    Attributes
    ----------
    edges : ndarray, (bins + 1,)
        Bin edges in f (no unit: force over its local mean).
    density : ndarray, (bins,)
        Probability density P(f) in each bin: ``sum(density * diff(edges)) == 1``.
    f : ndarray
        Every pooled normalised force (read-only).
    mean : float
        Mean of f: 1 to rounding, since every group is normalised by its own mean.
    spread : float
        Standard deviation of f (population, ddof = 0).
    half_width : float
        ``max |f - 1|``: the half-width of the box that holds every force.
    tension : int
        Number of forces below 0 (contacts in tension).
    tension_fraction : float
        ``tension / contacts``.
    contacts : int
        Number of forces pooled.
    groups : int
        Number of rows or bands normalised separately (1 for the global mean).
    normalisation : {"row", "band", "global"}
        What each force was divided by the mean of.
    """

    edges: np.ndarray
    density: np.ndarray
    f: np.ndarray
    mean: float
    spread: float
    half_width: float
    tension: int
    tension_fraction: float
    contacts: int
    groups: int
    normalisation: str


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    a.setflags(write=False)
    return a


def _select_rows(rows: object, n: int) -> np.ndarray:
    """Row indices: the deepest half by default, else a slice or whole numbers in [0, n)."""
    if rows is None:
        return np.arange(n // 2, n)
    if isinstance(rows, slice):
        idx = np.arange(n)[rows]
    else:
        arr = np.atleast_1d(np.asarray(rows))
        if arr.dtype == bool or arr.dtype.kind not in "iu":
            raise TypeError(f"rows must be None, a slice or whole numbers in [0, {n - 1}]; "
                            f"got {rows!r}")
        if arr.ndim != 1 or (arr.size and (arr.min() < 0 or arr.max() >= n)):
            raise ValueError(f"rows must be whole numbers in [0, {n - 1}]; got {rows!r}")
        idx = arr.astype(np.int64)
    if idx.size == 0:
        raise ValueError(f"rows selects no row of the {n}; got {rows!r}")
    return idx


def _scale(forces: np.ndarray) -> float:
    """The largest magnitude of ``forces`` (1 if all are 0): sums are formed over forces
    divided by it, for a sum of forces near 1.8e308 N overflowed to inf, and every f to 0."""
    return float(np.max(np.abs(forces), initial=0.0)) or 1.0


def _layered(forces: np.ndarray, rows: object) -> tuple[np.ndarray, int]:
    """f of a (K, rows, contacts) array, each row of each packing over its own mean."""
    if forces.shape[-1] == 0 or forces.shape[-2] == 0 or forces.shape[0] == 0:
        raise ValueError(f"source must hold at least one row of contacts; got shape "
                         f"{forces.shape}")
    sel = forces[:, _select_rows(rows, forces.shape[1]), :]
    scale = _scale(sel)
    mean = (sel / scale).mean(axis=-1, keepdims=True) * scale
    bad = np.argwhere(mean[..., 0] <= 0.0)
    if bad.size:
        k, r = (int(v) for v in bad[0])
        row = int(_select_rows(rows, forces.shape[1])[r])
        where = f"row {row}" + (f" of packing {k}" if forces.shape[0] > 1 else "")
        raise ValueError(
            f"{where} has a mean contact force of {float(mean[k, r, 0]):g} N; f = F / <F> "
            f"needs a positive mean in every row used (choose rows)"
        )
    return (sel / mean).ravel(), sel.shape[0] * sel.shape[1]


def _dem(contacts: Mapping, band: float | None) -> tuple[np.ndarray, int, str]:
    """f of a DEM run's grain-grain contacts, over the mean of their horizontal band.

    ``contacts`` as ``granpack.dem`` makes them: ``kind`` holds the codes of
    ``granpack.contactkinds``; only ``GRAIN_GRAIN`` contacts count (walls and base not).

    A contact sits at the mean height of its two centres. Bands are ``band`` high (by
    default the largest vertical extent |y1 - y0| of a grain-grain contact: at most the
    largest grain diameter, about 0.87 of it in a hexagonal packing), laid from the
    lowest contact up, the top band taking the remainder (1 to 2 bands high). A packing
    spanning fewer than ``SHALLOW_BANDS`` bands is normalised by its global mean.
    """
    missing = [k for k in ("normal", "y0", "y1", "kind") if k not in contacts]
    if missing:
        raise ValueError(f"source.contacts must hold 'normal' (N), 'y0', 'y1' (m) and "
                         f"'kind'; missing {missing}")
    normal = check_array("contacts['normal']", contacts["normal"], unit="N")
    y0 = check_array("contacts['y0']", contacts["y0"], unit="m")
    y1 = check_array("contacts['y1']", contacts["y1"], unit="m")
    kind = check_kinds("contacts['kind']", contacts["kind"])
    if not (normal.ndim == 1 and normal.shape == y0.shape == y1.shape == kind.shape):
        raise ValueError(
            f"contacts['normal'], ['y0'], ['y1'] and ['kind'] must be 1-D of equal length; "
            f"got shapes {normal.shape}, {y0.shape}, {y1.shape}, {kind.shape}"
        )
    grain = kind == GRAIN_GRAIN
    if not grain.any():
        found = [KINDS[k] for k in np.unique(kind)]
        raise ValueError(f"source.contacts holds no grain-grain contact (kind code "
                         f"{GRAIN_GRAIN}); got kinds {found}")
    force, height = normal[grain], 0.5 * (y0[grain] + y1[grain])
    if band is None:
        width = float(np.max(np.abs(y1[grain] - y0[grain])))
    else:
        width = check_real("band", band, 0.0, 1e3, lo_open=True, unit="m")
    span = float(height.max() - height.min())
    scale = _scale(force)
    if width == 0.0 or span < SHALLOW_BANDS * width:
        mean = float((force / scale).mean()) * scale
        if mean <= 0.0:
            raise ValueError(f"the grain-grain contacts have a mean normal force of "
                             f"{mean:g} N; f = F / <F> needs a positive mean")
        return force / mean, 1, "global"
    # Band numbers as floats, and only the bands that hold a contact counted: a band of
    # 1e-9 m over a metre's column made a billion empty bands (2 GB), 1e-300 m overflowed.
    last = span // width - 1.0
    band_of = np.minimum((height - height.min()) // width, last)
    bands, index = np.unique(band_of, return_inverse=True)
    mean = np.bincount(index, weights=force / scale) / np.bincount(index) * scale
    bad = np.flatnonzero(~(mean > 0.0))
    if bad.size:
        b = int(bad[0])
        lo = height.min() + float(bands[b]) * width
        raise ValueError(
            f"the band {lo:g} .. {lo + width:g} m has a mean normal force of {mean[b]:g} N; "
            f"f = F / <F> needs a positive mean in every band (give a wider band)"
        )
    return force / mean[index], int(bands.size), "band"


def force_distribution(
    source: Network2D | Ensemble | npt.ArrayLike | DemRun,
    *,
    rows: slice | npt.ArrayLike | None = None,
    bins: int | npt.ArrayLike = DEFAULT_BINS,
    band: float | None = None,
) -> ForceDistribution:
    """The distribution P(f) of contact forces over their local mean, f = F / <F>.

    Parameters
    ----------
    source : Network2D, array_like or DEM run
        - a :class:`Network2D`: its ``forces`` (layers, 2m), N; each row of contacts is
          divided by its own mean;
        - an array of forces, N, (rows, contacts), or (K, rows, contacts) for K packings
          (an ensemble): each row of each packing over its own mean;
        - an :class:`~granpack.ensemble.Ensemble`: the forces of every row it kept
          (``solve_ensemble(..., keep_rows=...)``), ``kept_forces``, as such an array;
        - a :class:`~granpack.dem.DemRun` as ``granpack.dem.simulate`` makes it (or any
          object whose ``contacts`` is a mapping of the same 1-D arrays: ``normal`` (N),
          ``y0``, ``y1`` (heights of the two centres, m) and ``kind``, the integer codes
          of ``granpack.contactkinds``); only grain-grain contacts are used, each over
          the mean of its horizontal band (see ``band``).
    rows : None, slice or array_like of int, keyword
        Rows of contacts used (0 = under the top layer), for the layered sources. None
        (default) takes the deepest half, ``rows n // 2 .. n - 1``: there the column is
        past the top's influence and the rows are alike, so pooling them is meaningful.
        Must be None for a DEM run.
    bins : int or array_like, keyword
        Number of equal bins over ``[min f, max f]`` (in [1, 10000], default 50), or the
        bin edges (1-D, increasing, covering every f: a force outside them is refused, not
        dropped).
    band : float or None, keyword
        DEM only: height of the bands, m, in (0, 1000]. None takes the largest vertical
        extent of a grain-grain contact, about one grain diameter. A packing spanning
        fewer than ``SHALLOW_BANDS`` bands is normalised by its global mean instead.

    Returns
    -------
    ForceDistribution
        Edges, density, the pooled f, their mean (1), spread, half-width, tension count.

    Raises
    ------
    TypeError, ValueError
        The source is of no known kind, holds nan or inf, a row (or band) used has a mean
        force <= 0, or ``rows``, ``bins`` or ``band`` is invalid (the message names it).
    """
    if hasattr(source, "contacts") and not isinstance(source, Network2D):
        contacts = source.contacts
        if not isinstance(contacts, Mapping):
            raise TypeError(f"source.contacts must be a mapping of arrays; got "
                            f"{type(contacts).__name__}")
        if rows is not None:
            raise ValueError("rows must be None for a DEM run: its contacts are not in rows")
        f, groups, how = _dem(contacts, band)
    else:
        if band is not None:
            raise ValueError("band applies to a DEM run only; the rows of a network or an "
                             "array are normalised each by its own mean")
        if isinstance(source, Ensemble):
            if rows is not None:
                raise ValueError("rows must be None for an ensemble: it holds the rows it "
                                 "kept (solve_ensemble's keep_rows chooses them)")
            if source.kept_forces.shape[1] == 0:
                raise ValueError("the ensemble kept no row's forces: solve it with "
                                 "keep_rows, e.g. solve_ensemble(column, K, keep_rows=[10])")
            forces, rows = source.kept_forces, slice(None)  # every row it kept
        else:
            forces = source.forces if isinstance(source, Network2D) else source
        arr = check_array("source", forces, unit="N")
        if arr.ndim not in (2, 3):
            raise ValueError(f"source must be forces of shape (rows, contacts) or (K, rows, "
                             f"contacts); got shape {arr.shape}")
        if arr.size > MAX_FORCES:
            raise ValueError(f"source must hold at most {MAX_FORCES:.0e} forces; got "
                             f"{arr.size:.3g}")
        f, groups = _layered(arr[None] if arr.ndim == 2 else arr, rows)
        how = "row"
    return _histogram(f, bins, groups, how)


def _histogram(f: np.ndarray, bins: object, groups: int, how: str) -> ForceDistribution:
    lo, hi = float(f.min()), float(f.max())
    if isinstance(bins, numbers.Integral) and not isinstance(bins, bool | np.bool_):
        count = check_int("bins", bins, 1, MAX_BINS)
        if hi == lo:  # every force equal to its mean: a unit-wide bin around f = 1
            lo, hi = lo - 0.5, hi + 0.5
        edges = np.linspace(lo, hi, count + 1)
    else:
        edges = check_array("bins", bins)
        if edges.ndim != 1 or edges.size < 2 or not np.all(np.diff(edges) > 0.0):
            raise ValueError(f"bins must be a whole number in [1, {MAX_BINS}] or increasing "
                             f"edges (at least 2); got {bins!r}")
        if lo < edges[0] or hi > edges[-1]:
            raise ValueError(f"bins must cover every f, which spans [{lo:g}, {hi:g}]; the "
                             f"edges span [{edges[0]:g}, {edges[-1]:g}]")
    counts, edges = np.histogram(f, bins=edges)
    density = counts / (f.size * np.diff(edges))
    tension = int(np.count_nonzero(f < 0.0))
    return ForceDistribution(
        edges=_readonly(edges),
        density=_readonly(density),
        f=_readonly(f),
        mean=float(f.mean()),
        spread=float(f.std()),
        half_width=float(np.max(np.abs(f - 1.0))),
        tension=tension,
        tension_fraction=tension / f.size,
        contacts=int(f.size),
        groups=groups,
        normalisation=how,
    )


# -- reference curves ------------------------------------------------------------------------


def _density_out(f: np.ndarray, values: np.ndarray) -> float | np.ndarray:
    out = np.where(f >= 0.0, values, 0.0)
    return float(out) if out.ndim == 0 else out


def q_model(f: npt.ArrayLike, supports: int = 2) -> float | np.ndarray:
    """The q-model's P(f) (Coppersmith et al., Phys. Rev. E 53, 4673, 1996).

    ``P(f) = N^N / (N - 1)! f^(N - 1) exp(-N f)`` for N supports per grain, with q uniform:
    ``4 f exp(-2 f)`` for the default N = 2 (a grain on two grains, as in this 2-D
    column). Normalised on [0, inf), mean 1; 0 for f < 0.

    Parameters
    ----------
    f : float or array_like
        Force over its mean (no unit), finite.
    supports : int
        N, in [1, 100].

    Returns
    -------
    float or ndarray
        P(f), shaped like ``f``.
    """
    x = check_array("f", f)
    n = check_int("supports", supports, 1, 100)
    y = np.maximum(x, 0.0)
    with np.errstate(under="ignore", divide="ignore"):
        if n == 1:  # f^0 = 1, also at f = 0
            values = np.exp(-y)
        else:  # in logs: N^N / (N - 1)! overflows for large N; log(0) = -inf gives 0
            log_norm = n * math.log(n) - math.lgamma(n)
            values = np.exp(log_norm + (n - 1) * np.log(y) - n * y)
    return _density_out(x, values)


def exponential_tail(f: npt.ArrayLike, beta: float = 1.5) -> float | np.ndarray:
    """The normalised exponential ``beta exp(-beta f)`` on [0, inf) (0 for f < 0).

    The large-force tail measured at the boundary of a 3-D bead pack, beta ~ 1.5 (Mueth,
    Jaeger and Nagel, Phys. Rev. E 57, 3164, 1998); its mean is 1 / beta.

    Parameters
    ----------
    f : float or array_like
        Force over its mean (no unit), finite.
    beta : float
        Decay rate, in (0, 100].
    """
    x = check_array("f", f)
    b = check_real("beta", beta, 0.0, 100.0, lo_open=True)
    with np.errstate(under="ignore"):
        return _density_out(x, b * np.exp(-b * np.maximum(x, 0.0)))


def mueth_jaeger_nagel(f: npt.ArrayLike, b: float = 0.75,
                       beta: float = 1.5) -> float | np.ndarray:
    """Mueth, Jaeger and Nagel's fit ``a (1 - b exp(-f^2)) exp(-beta f)`` (PRE 57, 3164).

    Nearly flat below the mean, exponential above; ``a`` normalises it on [0, inf):
    ``1 / a = 1 / beta - b (sqrt(pi) / 2) erfcx(beta / 2)`` (a = 3.03 for the paper's
    b = 0.75, beta = 1.5). 0 for f < 0.

    Parameters
    ----------
    f : float or array_like
        Force over its mean (no unit), finite.
    b : float
        Depth of the dip at small f, in [0, 1].
    beta : float
        Decay rate, in (0, 100].
    """
    x = check_array("f", f)
    b = check_real("b", b, 0.0, 1.0)
    beta = check_real("beta", beta, 0.0, 100.0, lo_open=True)
    a = 1.0 / (1.0 / beta - b * 0.5 * math.sqrt(math.pi) * float(erfcx(beta / 2.0)))
    with np.errstate(under="ignore"):
        y = np.maximum(x, 0.0)
        return _density_out(x, a * (1.0 - b * np.exp(-y * y)) * np.exp(-beta * y))
