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

The rows are those of ``granpack.network`` (eq. 5 for border particles, eq. 7 for
internal ones). The coefficients are formed from ``cos(theta) = r_m / (r_i + r_{i+1})``
by the addition theorems instead of trigonometric calls: the same numbers to rounding,
at a fraction of the cost for K x layers angles.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .geometry import LIMIT_TOLERANCE, Column2D
from .network import LOADS, _check_top_load, _overflow_error, top_distribution
from .validation import ModelLimitError, check_choice, check_int

#: Largest ensemble.
MAX_PACKINGS = 1_000_000
#: Largest K x layers: the radii, the curves and the tension flags are kept for every
#: packing and layer, about 17 bytes per entry (340 MB at this limit).
MAX_ENTRIES = 20_000_000
#: Probabilities of the band's lower and upper curves.
BAND = (0.05, 0.95)

#: Coefficients held per block of rows, entries of (rows, K) arrays: bounds the working
#: memory whatever the depth, and is large enough to amortise numpy's call overhead.
_BLOCK_ENTRIES = 1 << 15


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
    """Refuse the ensemble if any packing is at or past a limit of the model.

    The limits are ``Column2D.check``'s, evaluated for every packing at once (theta is
    largest where r_i + r_{i+1} is); an offending packing is rebuilt as a Column2D so
    that the message is the model's own, prefixed by which packing it is.
    """
    pair = radii[:, :-1] + radii[:, 1:]
    theta_max = np.degrees(np.arccos(column.r_m / pair.max(axis=1)))
    theta_min = np.degrees(np.arccos(column.r_m / pair.min(axis=1)))
    bad = (theta_max + column.eps >= 90.0 - LIMIT_TOLERANCE) | (
        column.phi >= theta_min + column.eps - LIMIT_TOLERANCE
    )
    if not bad.any():
        return
    k = int(np.argmax(bad))
    seed = int(seeds[k])
    try:
        dataclasses.replace(column, seed=seed)
    except ModelLimitError as exc:
        raise ModelLimitError(f"packing {k} of the ensemble (seed {seed}): {exc}") from None
    raise ModelLimitError(  # pragma: no cover - the two checks evaluate the same formula
        f"packing {k} of the ensemble (seed {seed}) is at a limit of the model"
    )


@dataclass(frozen=True)
class _Rows:
    """Coefficients of a block of rows for all packings, each (rows, K) (see _rows)."""

    h: np.ndarray  # an internal particle's gain on the sum of its loads, eq. (7)
    k: np.ndarray  # its gain on their difference, eq. (7)
    w_in: np.ndarray  # an internal particle's weight on each support, N
    # Border particles, (odd rows, K): the rows under the (m+1)-layers only.
    p_b: np.ndarray  # its contact below per unit contact above, eq. (5)
    w_b: np.ndarray  # its weight on the contact below, N
    wall_gain: np.ndarray  # wall force per unit contact above, eq. (5)
    wall_load: np.ndarray  # wall force from its own weight, N
    sin_dn: np.ndarray  # sin(theta + eps) of the row: vertical part of a contact force
    weight: np.ndarray  # layer weight, N


def _rows(radii: np.ndarray, column: Column2D, start: int, stop: int) -> _Rows:
    """Coefficients of rows ``start..stop-1`` for packings with ``radii`` (layers + 1, K).

    The coefficients of ``network._blocks``: an internal particle loaded by F1, F2 hands
    on h (F1 + F2) +- k (F2 - F1) + w / (2 sin dn), with h = sin(up) / (2 sin dn) and
    k = cos(up) / (2 cos dn), up = theta_up + eps, dn = theta_dn + eps (eq. 7); eq. (5)
    gives the border coefficients with the divisor sin(dn + phi). Every one is formed
    from the same sine and cosine of each angle, so that the forces balance to rounding
    even where k grows like 1 / cos(dn) (theta + eps -> 90 degrees).
    """
    lo = max(start - 1, 0)
    r = radii[lo : stop + 1]  # (rows [+1 above], K): layer radii from lo to stop
    cos_t = column.r_m / (r[:-1] + r[1:])
    sin_t = np.sqrt((1.0 - cos_t) * (1.0 + cos_t))
    if start == 0:  # the top row has no row above; any angle will do for its unused gains
        cos_t = np.concatenate([cos_t[:1], cos_t])
        sin_t = np.concatenate([sin_t[:1], sin_t])
    ce, se = math.cos(column.eps_rad), math.sin(column.eps_rad)
    cp, sp = math.cos(column.phi_rad), math.sin(column.phi_rad)
    s = sin_t * ce + cos_t * se  # sin(theta + eps)
    c = cos_t * ce - sin_t * se  # cos(theta + eps)
    s_up, c_up, s_dn, c_dn = s[:-1], c[:-1], s[1:], c[1:]
    # Particle weights of layers start..stop-1, N (Column2D.particle_weights).
    r_layer = r[1:-1] if start > 0 else r[:-1]
    w = (column.density * math.pi * column.disc_thickness * column.g) * r_layer**2
    sum_ud = s_up * c_dn + c_up * s_dn  # sin(up + dn)
    # Border particles, eq. (5): only the (m+1)-layers have them, rows 1, 3, 5, ...
    odd = slice(1 - start % 2, None, 2)
    inv_b = 1.0 / (s_dn[odd] * cp + c_dn[odd] * sp)  # 1 / sin(dn + phi)
    w_b = w[odd] * inv_b
    counts = column.m + (np.arange(start, stop) % 2)
    return _Rows(
        h=0.5 * s_up / s_dn,
        k=0.5 * c_up / c_dn,
        w_in=0.5 * w / s_dn,
        p_b=(s_up[odd] * cp - c_up[odd] * sp) * inv_b,
        w_b=w_b * cp,
        wall_gain=sum_ud[odd] * inv_b,
        wall_load=w_b * c_dn[odd],
        sin_dn=s_dn,
        weight=counts[:, None] * w,
    )


def _sweep(column: Column2D, radii: np.ndarray, top: np.ndarray, seeds: np.ndarray):
    """Sweep all packings down the column at once.

    ``radii`` (layers + 1, K), m; ``top`` (m,) external load on each top particle, N;
    ``seeds`` (K,) name the packings in a refusal.
    The state is held contacts-major, (2m, K), so that every operation runs over the
    packings contiguously and the two supports of every particle are strided views.
    Returns the vertical load (layers, K), N, whether each row of each packing has a
    tensile contact (layers, K), and each packing's largest column residual relative
    to its largest vertical, wall or top force (K,).
    """
    m, n = column.m, column.layers
    K = radii.shape[1]
    ends = slice(None, None, 2 * m - 1)  # contacts 0 and 2m - 1, as a view
    vertical = np.empty((n, K))
    tension = np.empty((n, K), dtype=bool)
    state, new = np.empty((2 * m, K)), np.empty((2 * m, K))
    total, difference = np.empty((m, K)), np.empty((m, K))  # per pair of supports
    low = np.empty(K)
    total_top = float(top.sum())
    carried = np.full(K, total_top)  # top load + weights - wall friction so far, N
    worst = np.zeros(K)
    scale = np.full(K, max(total_top, np.finfo(float).tiny))
    step = max(1, _BLOCK_ENTRIES // K)
    for start in range(0, n, step):
        stop = min(n, start + step)
        c = _rows(radii, column, start, stop)
        first_odd = 1 - start % 2
        above = np.empty(((stop - start - first_odd + 1) // 2, 2, K))  # border inputs, N
        # Growing tension can overflow; it is refused below, never returned as inf.
        with np.errstate(over="ignore", invalid="ignore"):
            for i in range(stop - start):
                row = start + i
                if row == 0:
                    # The top particles resolve their weight and the external load alike:
                    # top_j cos(dn) / sin(2 dn) = top_j / (2 sin dn) on each support (eq. 7).
                    new[:] = c.w_in[0] + np.repeat(top, 2)[:, None] * (0.5 / c.sin_dn[0])
                else:
                    # m-layer: m internal particles on pairs (2j, 2j + 1); (m+1)-layer: pairs
                    # (2j - 1, 2j) inside and a border particle at each end.
                    odd = row % 2
                    pairs = m - odd
                    if pairs:
                        first = slice(odd, 2 * m - odd, 2)
                        second = slice(odd + 1, 2 * m - odd, 2)
                        t, d = total[:pairs], difference[:pairs]
                        np.add(state[first], state[second], out=t)
                        np.subtract(state[second], state[first], out=d)
                        t *= c.h[i]
                        t += c.w_in[i]
                        d *= c.k[i]
                        np.add(t, d, out=new[first])
                        np.subtract(t, d, out=new[second])
                    if odd:
                        b = i // 2
                        above[b] = state[ends]
                        np.multiply(above[b], c.p_b[b], out=new[ends])
                        new[ends] += c.w_b[b]
                np.add.reduce(new, axis=0, out=vertical[row])
                vertical[row] *= c.sin_dn[i]
                np.minimum.reduce(new, axis=0, out=low)
                np.less(low, 0.0, out=tension[row])
                state, new = new, state
            # Wall forces of the border particles, eq. (5), and their vertical friction.
            walls = c.wall_gain[:, None] * above + c.wall_load[:, None]
            friction = np.zeros((stop - start, K))
            friction[first_odd::2] = math.sin(column.phi_rad) * walls.sum(axis=1)
        block = vertical[start:stop]
        finite = np.isfinite(block) & np.isfinite(friction)
        if not finite.all():
            k = int(np.argmax(~finite.all(axis=0)))
            error = _overflow_error(start + int(np.argmin(finite[:, k])), tension[:stop, k])
            raise ModelLimitError(f"packing {k} of the ensemble (seed {seeds[k]}): {error}")
        # Vertical balance of the block, eq. (4) summed over the layers (Network2D's
        # identity): load under a layer = top load + weights - wall friction above it.
        expected = carried + np.cumsum(c.weight - friction, axis=0)
        np.maximum(worst, np.abs(block - expected).max(axis=0), out=worst)
        np.maximum(scale, np.abs(block).max(axis=0), out=scale)
        np.maximum(scale, np.abs(walls).max(axis=(0, 1), initial=0.0), out=scale)
        carried = expected[-1]
    return vertical, tension, worst / scale


class Ensemble:
    """The base curves of K seeded packings of one column, and their statistics.

    Attributes
    ----------
    column : Column2D
        The template: every packing shares its m, layers, angles, r_m, spread and
        material; packing k has ``seed = seeds[k]``.
    load, top_load : str, float
        How the external load sits on the top layer, and its total, N.
    seeds : (K,) int
        Seed of each packing, ``column.seed + arange(K)`` unless given.
    vertical_load : (K, layers)
        Vertical load under each layer of each packing, N (``Network2D.vertical_load``).
    tension_rows : bool (K, layers)
        Rows holding a negative (tensile) contact force, where the model stops holding.
    residual : (K,)
        Each packing's largest vertical-balance residual, relative to its largest
        vertical, wall or top force (``equilibrium.column_residual``).
    mean, low, high : (layers,)
        Mean vertical load over the packings and its 5 % and 95 % quantiles, N
        (linear interpolation between order statistics).
    """

    def __init__(self, column: Column2D, load: str, top_load: float, seeds: np.ndarray,
                 vertical: np.ndarray, tension: np.ndarray, residual: np.ndarray) -> None:
        self.column = column
        self.load = load
        self.top_load = top_load
        self.seeds = seeds
        self._vertical = vertical  # (layers, K): each layer's K values side by side
        self.tension_rows = tension.T
        self.residual = residual
        self.mean = vertical.mean(axis=1)
        self.low, self.high = np.quantile(vertical, BAND, axis=1)

    @property
    def K(self) -> int:
        """Number of packings."""
        return int(self.seeds.size)

    @property
    def vertical_load(self) -> np.ndarray:
        return self._vertical.T

    @property
    def tension(self) -> np.ndarray:
        """Whether each packing holds a tensile contact anywhere, (K,)."""
        return self.tension_rows.any(axis=1)

    def quantile(self, q: float | np.ndarray) -> np.ndarray:
        """Quantile(s) ``q`` in [0, 1] of the vertical load over the packings, N."""
        return np.quantile(self._vertical, q, axis=1)

    @cached_property
    def _area(self) -> float:
        return self.column.width * self.column.disc_thickness

    @property
    def base_pressure(self) -> np.ndarray:
        """Base pressure of every packing, Pa, (K, layers): vertical load / (width t)."""
        return self.vertical_load / self._area

    @property
    def mean_pressure(self) -> np.ndarray:
        """Mean base pressure, Pa, (layers,)."""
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
                   *, seed: int | None = None) -> Ensemble:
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

    Returns
    -------
    Ensemble
        Per-packing base curves (eq. 5, 7 swept row by row), their mean and 5-95 %
        band, tension flags and per-packing equilibrium residuals.

    Raises
    ------
    ModelLimitError
        If some packing is at or past a limit of the model (``Column2D.check``); the
        message names the packing and its seed.
    """
    if not isinstance(column, Column2D):
        raise TypeError(f"column must be a Column2D; got {type(column).__name__}")
    K = check_int("K", K, 1, MAX_PACKINGS)
    load = check_choice("load", load, LOADS)
    top_load = _check_top_load(load, top_load)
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
    seeds = packing_seeds(seed0, K)
    radii = ensemble_radii(column, seeds)
    _check_packings(column, seeds, radii)
    top = top_distribution(column.m, load) * top_load
    # Layer-major from here on: each layer's K radii side by side, as the sweep uses them.
    vertical, tension, residual = _sweep(column, np.ascontiguousarray(radii.T), top, seeds)
    return Ensemble(column, load, top_load, seeds, vertical, tension, residual)
