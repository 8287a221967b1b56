"""The force network of K random packings at once: mean base curve and its spread.

Fidelity level 4. A column of "slightly different dimensions" (paper section 1, 3.1)
has one radius per layer, drawn at random; its base-pressure curve depends on the draw.
An ensemble solves the same column for K seeded draws and reports the mean curve and a
5-95 % band. All K packings go through one sweep of the rows, the packings side by side
in the last axis of every array, so the cost per contact force is a few numpy
operations shared by the whole ensemble, not a Python loop over packings.

Seeds. Packing ``k`` (0 <= k < K) is drawn exactly as ``Column2D.radii`` draws it with
``seed = seed0 + k``: ``r_m (1 - spread u)`` with ``u = default_rng(seed0 + k).random
(layers + 1)``. So packing 0 of an ensemble of ``column`` is ``column`` itself, and any
packing can be taken out and solved alone (``Ensemble.packing(k)``, ``solve_network``).
NumPy's SeedSequence hashes each integer seed, so neighbouring seeds give independent
streams; two ensembles share packings only where their seed ranges overlap (seeds
``s`` and ``s + K`` give disjoint ensembles of K).

The rows are those of ``granpack.network``, swept by the same kernel
(``granpack.sweep``, eq. 5 for border particles, eq. 7 for internal ones): one packing
of an ensemble is bit for bit its own ``solve_network``.

Where the model stops. A packing whose contacts go into tension at some depth no longer
obeys the model below it (docs/model.md section 1). Each packing's ``valid_layers``
counts the layers above its first tensile contact; the mean and the band at a depth are
taken over the packings still valid there, and ``valid_count`` says how many they are.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from functools import cached_property

import numpy as np

from . import sweep
from .checks import ModelLimitError, check_array, check_choice, check_int
from .geometry import Column2D, check_limits
from .loads import LOADS, check_top_load, top_distribution
from .network import first_tension

#: Largest ensemble.
MAX_PACKINGS = 1_000_000
#: Largest K x layers: the radii, the curves and the tension flags are kept for every
#: packing and layer, about 17 bytes per entry (340 MB at this limit).
MAX_ENTRIES = 20_000_000
#: Probabilities of the band's lower and upper curves.
BAND = (0.05, 0.95)

def packing_seeds(seed: int, K: int) -> np.ndarray:
    """Seeds of the K packings of an ensemble started at ``seed``: ``seed + arange(K)``."""
    return seed + np.arange(K, dtype=np.int64)


def ensemble_radii(column: Column2D, seeds: np.ndarray) -> np.ndarray:
    """Layer radii of each packing, m, shape (K, layers + 1), by the rule of
    ``Column2D.radii`` with one generator per packing (the last column is the base's)."""
    K, n = len(seeds), column.layers + 1
    if column.spread == 0.0:
        return np.full((K, n), column.r_m)
    u = np.empty((K, n))
    # One generator per packing is what makes each packing a Column2D of its own; only
    # the draws loop over packings, the solve does not.
    for row, s in zip(u, seeds.tolist(), strict=True):
        np.random.default_rng(s).random(out=row)
    return column.r_m * (1.0 - column.spread * u)


def _check_packings(column: Column2D, seeds: np.ndarray, radii: np.ndarray) -> None:
    """Refuse the ensemble if any packing is at or past a limit of the model
    (``geometry.check_limits``), naming the first such packing and its seed."""
    pair = radii[:, :-1] + radii[:, 1:]
    # theta is largest where r_i + r_{i+1} is, smallest where it is smallest.
    theta_max = np.degrees(np.arccos(column.r_m / pair.max(axis=1)))
    theta_min = np.degrees(np.arccos(column.r_m / pair.min(axis=1)))
    for k in range(len(seeds)):
        try:
            check_limits(float(theta_min[k]), float(theta_max[k]), column.eps, column.phi)
        except ModelLimitError as exc:
            raise ModelLimitError(
                f"packing {k} of the ensemble (seed {int(seeds[k])}): {exc}") from None


class Ensemble:
    """The base curves of K seeded packings of one column (each solved by eq. 5 and 7),
    and their statistics.

    Attributes
    ----------
    column : Column2D
        The template: every packing shares its m, layers, angles, r_m, spread and
        material; packing k has ``seed = seeds[k]``.
    load_type, top_load : str, float
        How the external load sits on the top layer, and its total, N.
    seeds : (K,) int
        Seed of each packing, ``column.seed + arange(K)`` unless given.
    vertical_load : (K, layers)
        Vertical load under each layer of each packing, N (``Network2D.vertical_load``),
        below ``valid_layers`` too: that part is outside the model.
    tension_rows : bool (K, layers)
        Rows holding a negative (tensile) contact force, where the model stops holding.
    valid_layers : (K,) int
        Layers from the top of each packing that hold with every contact compressive.
    residual : (K,)
        Each packing's largest vertical-balance residual, relative to its largest
        vertical, wall or top force (``equilibrium.column_residual``).
    mean, low, high : (layers,)
        Mean vertical load and its 5 % and 95 % quantiles, N (linear interpolation
        between order statistics), over the packings still valid at each depth; nan
        where ``valid_count`` is 0, so that no number stands where no packing holds.
    valid_count : (layers,) int
        Packings still valid at each depth: those whose ``valid_layers`` reach below it.
    kept_rows, kept_forces : (R,) int, (K, R, 2m)
        Rows whose contact forces were kept (``solve_ensemble(keep_rows=...)``) and
        those forces, N; empty unless asked for.
    """

    def __init__(self, column: Column2D, load_type: str, top_load: float, seeds: np.ndarray,
                 vertical: np.ndarray, tension: np.ndarray, residual: np.ndarray,
                 kept_rows: np.ndarray | None = None,
                 kept_forces: np.ndarray | None = None) -> None:
        self.column = column
        self.load_type = load_type
        self.top_load = top_load
        self.seeds = seeds
        self.vertical_load = vertical
        self.tension_rows = tension
        self.residual = residual
        self.kept_rows = np.zeros(0, dtype=int) if kept_rows is None else kept_rows
        self.kept_forces = (np.zeros((len(seeds), 0, column.contacts_per_row))
                            if kept_forces is None else kept_forces)
        self.valid_layers = np.array([first_tension(row) for row in tension], dtype=int)
        depth = np.arange(column.layers)
        valid = depth[None, :] < self.valid_layers[:, None]
        self.valid_count = valid.sum(axis=0)
        if valid.all():
            self.mean = vertical.mean(axis=0)
            self.low, self.high = np.quantile(vertical, BAND, axis=0)
        else:
            held = np.where(valid, vertical, np.nan)
            some = self.valid_count > 0
            self.mean = np.full(column.layers, np.nan)
            self.low, self.high = np.full(column.layers, np.nan), np.full(column.layers, np.nan)
            self.mean[some] = np.nanmean(held[:, some], axis=0)
            self.low[some], self.high[some] = np.nanquantile(held[:, some], BAND, axis=0)

    @property
    def K(self) -> int:
        """Number of packings."""
        return int(self.seeds.size)

    @property
    def tension(self) -> np.ndarray:
        """Whether each packing holds a tensile contact anywhere, (K,)."""
        return self.tension_rows.any(axis=1)

    def quantile(self, q: float | np.ndarray) -> np.ndarray:
        """Quantile(s) ``q`` in [0, 1] of the vertical load over the packings still valid
        at each depth, N; nan where none is."""
        arr = np.asarray(q)
        if arr.dtype == bool or arr.dtype.kind not in "iuf":
            raise TypeError(f"q must be a quantile in [0, 1] or an array of them; got {q!r}")
        check_array("q", arr, 0.0, 1.0)
        held = np.where(np.arange(self.column.layers)[None, :] < self.valid_layers[:, None],
                        self.vertical_load, np.nan)
        out = np.full((*np.shape(q), self.column.layers), np.nan)
        some = self.valid_count > 0
        out[..., some] = np.nanquantile(held[:, some], q, axis=0)
        return out

    @cached_property
    def _area(self) -> float:
        return self.column.base_area

    @property
    def base_pressure(self) -> np.ndarray:
        """Base pressure of every packing, Pa, (K, layers): vertical load / base area
        (ModelLimitError past double precision, which only tension reaches)."""
        return sweep.base_pressure(self.vertical_load, self._area, lambda: self.tension_rows)

    @property
    def mean_pressure(self) -> np.ndarray:
        """Mean base pressure over the packings valid at each depth, Pa, (layers,)."""
        return self.mean / self._area

    @property
    def band_pressure(self) -> tuple[np.ndarray, np.ndarray]:
        """The 5 % and 95 % quantiles of the base pressure, Pa, each (layers,)."""
        return self.low / self._area, self.high / self._area

    def packing(self, k: int) -> Column2D:
        """Packing ``k`` as a Column2D of its own (solve it alone with solve_network)."""
        k = check_int("k", k, 0, self.K - 1)
        return dataclasses.replace(self.column, seed=int(self.seeds[k]))


def solve_ensemble(column: Column2D, K: int, load: str = "none", top_load: float = 0.0,
                   *, seed: int | None = None,
                   keep_rows: Sequence[int] | None = None) -> Ensemble:
    """Solve the force network of K random packings of ``column`` in one sweep.

    Parameters
    ----------
    column : Column2D
        The template packing: m, layers, phi, eps, r_m, spread, material and g.
    K : int
        Number of packings, in [1, 1e6]; K x layers at most 2e7.
    load : {"none", "uniform", "point"}
        How the external load sits on the top particles (as in ``solve_network``).
    top_load : float
        Total external load, N, in [0, 1e12]; 0 for ``load="none"``.
    seed : int or None, keyword
        Seed of packing 0; packing k uses ``seed + k`` (module docstring). None takes
        ``column.seed``, so that packing 0 is ``column``. ``seed + K - 1`` must stay
        within Column2D's seed range [0, 2**63 - 1].
    keep_rows : sequence of int or None, keyword
        Rows (0-based from the top, each in [0, layers)) whose contact forces to keep
        for every packing (``Ensemble.kept_forces``), at most 64; None keeps none.

    Returns
    -------
    Ensemble
        Per-packing base curves (eq. 5, 7 swept row by row), their mean and 5-95 %
        band over the valid packings, tension flags and per-packing residuals.

    Raises
    ------
    ModelLimitError
        If some packing is at or past a limit of the model (``Column2D.check``), or its
        tension grows past double precision; the message names the packing and its seed.
    """
    if not isinstance(column, Column2D):
        raise TypeError(f"column must be a Column2D; got {type(column).__name__}")
    K = check_int("K", K, 1, MAX_PACKINGS)
    load = check_choice("load", load, LOADS)
    top_load = check_top_load(load, top_load)
    seed0 = column.seed if seed is None else check_int("seed", seed, 0, 2**63 - 1)
    if seed0 > 2**63 - K:
        raise ValueError(
            f"seed + K - 1 must stay within [0, 2**63 - 1] (the seed of the last packing); "
            f"got seed = {seed0}, K = {K}"
        )
    if K * column.layers > MAX_ENTRIES:
        raise ValueError(
            f"K * layers must be at most {MAX_ENTRIES:.0e} (each packing's curve is kept); "
            f"got {K} * {column.layers} = {K * column.layers:.3g}"
        )
    keep = _check_rows(keep_rows, column.layers)
    seeds = packing_seeds(seed0, K)
    radii = ensemble_radii(column, seeds)
    _check_packings(column, seeds, radii)
    top = top_distribution(column.m, load)[None, :] * top_load
    out = sweep.run(column, radii, top, np.ones(1), keep)
    bad = out["overflow"][:, 0]
    if (bad >= 0).any():
        k = int(np.argmax(bad >= 0))
        raise sweep.overflow_error(int(bad[k]), out["tension"][k, 0, : bad[k] + 1],
                                   f"packing {k} of the ensemble (seed {seeds[k]}): ")
    return Ensemble(column, load, top_load, seeds, out["vertical"][:, 0], out["tension"][:, 0],
                    out["residual"][:, 0], keep, out["forces"][:, 0])


#: Most rows whose forces an ensemble keeps.
MAX_KEPT_ROWS = 64


def _check_rows(rows: Sequence[int] | None, layers: int) -> np.ndarray | None:
    if rows is None:
        return None
    if isinstance(rows, str | bytes) or not isinstance(rows, Sequence | np.ndarray):
        raise TypeError(f"keep_rows must be a sequence of rows in [0, {layers - 1}] (e.g. "
                        f"[{layers // 2}]); got {rows!r}")
    picked = sorted({check_int("keep_rows", r, 0, layers - 1) for r in rows})
    if len(picked) > MAX_KEPT_ROWS:
        raise ValueError(f"keep_rows must name at most {MAX_KEPT_ROWS} rows; got {len(picked)}")
    return np.array(picked, dtype=int)


def merge(parts: Sequence[Ensemble]) -> Ensemble:
    """One ensemble from ensembles of the same column, load and top load (chunks of
    packings solved apart), packings in the order given; statistics over them all."""
    parts = list(parts)
    if not parts or not all(isinstance(e, Ensemble) for e in parts):
        raise TypeError("parts must be a non-empty sequence of Ensemble")
    first = parts[0]
    for e in parts[1:]:
        if (e.column, e.load_type, e.top_load) != (first.column, first.load_type,
                                                   first.top_load) or not np.array_equal(
                e.kept_rows, first.kept_rows):
            raise ValueError("parts must share their column, load, top load and kept rows")
    if len(parts) == 1:
        return first
    cat = np.concatenate
    return Ensemble(first.column, first.load_type, first.top_load,
                    cat([e.seeds for e in parts]), cat([e.vertical_load for e in parts]),
                    cat([e.tension_rows for e in parts]), cat([e.residual for e in parts]),
                    first.kept_rows, cat([e.kept_forces for e in parts]))
