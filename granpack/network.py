"""The 2-D force network: one resolution rule, applied layer by layer (paper eq. 1-11).

Every particle adds up what loads it (the contacts from the layer above, its weight,
and on the top layer the external load) and resolves that vector onto its two supports:
its two contacts below, or, for a border particle, its one contact below and the wall.
With fully mobilised friction every contact force acts at theta + eps to the horizontal
and a wall force at phi above it (eq. 4, 6, 8). Written out this is eq. (5) for border
particles and eq. (7) for internal ones; ``granpack.reference`` does it particle by
particle and is the test oracle for the vectorised sweep here.

Numbering (docs/model.md section 1). Row ``i`` holds the 2m contacts under layer ``i``,
left to right. Under an m-layer (even ``i``) contacts ``2j`` and ``2j + 1`` are particle
``j``'s lower-left and lower-right supports. Under an (m+1)-layer (odd ``i``) particle
``j`` rests on contacts ``2j - 1`` and ``2j``; the border particles ``0`` and ``m`` rest
on contacts ``0`` and ``2m - 1`` and on the walls.

The column is statically determinate from the top down, so one sweep gives the base
load of every column height at once. The forces are linear in the loads: a solve keeps
the response to the weights and to a unit top load apart, and a new top load for the
same column is an array operation (``Network2D.with_top_load``).

Precision. Every particle balances to rounding of its own forces, up to the limits of
the model (``_blocks``). Near theta + eps = 90 degrees the forces themselves are
ill-conditioned: one rounding of the angles moves them by 1 / sin(2 (theta + eps)), so
relative to the largest force they are good to 4 n u / sin(2 (theta_max + eps)) over n
layers (u = 2**-52): 6 digits by this bound for 24 layers 1e-6 degrees from the limit,
8 measured (tests/test_stability.py, benchmarks/fidelity.py).
Tension that grows past double precision is refused (ModelLimitError), never inf or nan.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .geometry import Column2D
from .validation import ModelLimitError, check_choice, check_real

LOADS = ("none", "uniform", "point")

#: Largest number of contact forces a full solve will hold (8 bytes each, three copies).
MAX_STORED_CONTACTS = 100_000_000

#: Coefficients held per block of rows: enough to amortise numpy's call overhead, few
#: enough that memory stays bounded whatever the number of layers.
_BLOCK_ENTRIES = 1 << 19


def top_distribution(m: int, load: str) -> np.ndarray:
    """Share of a unit top load carried by each of the m top particles, shape (m,).

    "uniform" spreads it evenly; "point" puts it on the central particle, or half on
    each of the two central ones when m is even, so that a symmetric column stays
    symmetric; "none" carries nothing.
    """
    load = check_choice("load", load, LOADS)
    share = np.zeros(m)
    if load == "uniform":
        share[:] = 1.0 / m
    elif load == "point":
        if m % 2:
            share[m // 2] = 1.0
        else:
            share[m // 2 - 1 : m // 2 + 1] = 0.5
    return share


def _row_permutations(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Index of each contact's cross partner under even and under odd layers.

    A particle resolves its load onto its two supports; the force on one support takes
    the major share (alpha, eq. 3) from the contact above on the opposite side and the
    minor share (beta) from the one on its own side. Under an even layer the pairs are
    (2j, 2j + 1); under an odd layer (2j - 1, 2j), and contacts 0 and 2m - 1 belong
    to the border particles, whose other support is the wall.
    """
    c = np.arange(2 * m)
    even = c ^ 1
    odd = c.copy()
    odd[1:-1] = c[1:-1].reshape(m - 1, 2)[:, ::-1].ravel() if m > 1 else c[1:-1]
    return even, odd


@dataclass(frozen=True)
class _Block:
    """Coefficients of a run of rows, per row (..., rows) unless noted.

    An internal particle with loads F1, F2 from above hands on
    F3 = h (F1 + F2) + k (F2 - F1) + w_in, F4 = h (F1 + F2) - k (F2 - F1) + w_in:
    eq. (7) with alpha = h + k, beta = h - k, written in the sum and difference of its
    loads (see ``_blocks``). A border particle hands on p_b F + w_b (eq. 5).
    """

    start: int
    h: np.ndarray  # sin(up) / (2 sin(dn)): what the pair's sum of loads passes on
    k: np.ndarray  # cos(up) / (2 cos(dn)): what the pair's difference of loads passes on
    w_in: np.ndarray  # force on each support from an internal particle's weight, N
    p_b: np.ndarray  # border particle: contact below per unit contact above (0 on even rows)
    w_b: np.ndarray  # border particle: contact below from its own weight, N (0 on even rows)
    load: np.ndarray  # (..., rows, 2m): force from the particle's own weight, N (dense: 1 row)
    wall_gain: np.ndarray  # wall force per unit force on the border contact above
    wall_load: np.ndarray  # wall force from a border particle's own weight, N
    sin_contact: np.ndarray  # sin(theta_i + eps)


def _blocks(
    theta: np.ndarray, particle_weight: np.ndarray, m: int, phi: float, eps: float,
    dense: bool = False,
) -> Iterator[_Block]:
    """Yield the coefficients of eq. (5) and (7) block by block.

    ``theta`` and ``particle_weight`` have shape (..., layers): radians and N. Leading
    axes are independent packings. Row i's particles are layer i's, loaded by row i - 1.

    Eq. (7) with gamma1 = gamma2 = theta_up, gamma3 = gamma4 = theta_dn and
    up = theta_up + eps, dn = theta_dn + eps gives alpha = sin(up + dn) / sin(2 dn) and
    beta = sin(up - dn) / sin(2 dn). As theta + eps -> 90 degrees both grow like
    1 / sin(2 dn) with opposite signs, while their sum sin(up) / sin(dn) stays of order
    one: applied as alpha F2 + beta F1 they would cancel and lose the vertical balance.
    So the rows carry h = (alpha + beta) / 2 = sin(up) / (2 sin dn) and
    k = (alpha - beta) / 2 = cos(up) / (2 cos dn), every coefficient formed from one
    sine and cosine of each angle: the sum of a pair's loads then passes on with gain
    O(1) and only their difference with the large gain k.
    """
    n = theta.shape[-1]
    per_row = (2 * m + 1) ** 2 if dense else 2 * m * math.prod(theta.shape[:-1])
    step = max(1, _BLOCK_ENTRIES // per_row)
    cos_phi, sin_phi = math.cos(phi), math.sin(phi)
    for start in range(0, n, step):
        stop = min(n, start + step)
        dn = theta[..., start:stop] + eps
        s_dn, c_dn = np.sin(dn), np.cos(dn)
        # The top layer has no contacts above; any angle will do for its (unused) gains.
        lo = max(start - 1, 0)
        s_up = np.concatenate([s_dn[..., :1], s_dn[..., :-1]], axis=-1) if start == 0 else (
            np.sin(theta[..., lo : stop - 1] + eps))
        c_up = np.concatenate([c_dn[..., :1], c_dn[..., :-1]], axis=-1) if start == 0 else (
            np.cos(theta[..., lo : stop - 1] + eps))
        w = particle_weight[..., start:stop]
        # Internal particle, eq. (7).
        h = s_up / (2.0 * s_dn)
        k = c_up / (2.0 * c_dn)
        w_in = w / (2.0 * s_dn)  # w cos(dn) / sin(2 dn)
        # Border particle, eq. (5): sin(dn + phi), sin(up - phi), only on odd rows.
        odd = (np.arange(start, stop) % 2).astype(bool)
        inv_b = np.where(odd, 1.0 / (s_dn * cos_phi + c_dn * sin_phi), 0.0)
        p_b = (s_up * cos_phi - c_up * sin_phi) * inv_b
        w_b = w * cos_phi * inv_b
        # Per contact for the stencil; the dense sweep takes the weights from its transfer
        # matrices and needs the top row's alone (for the top load).
        rows = 1 if dense else stop - start
        load = np.broadcast_to(w_in[..., :rows, None], (*dn.shape[:-1], rows, 2 * m)).copy()
        for end in (0, -1):
            load[..., odd[:rows], end] = w_b[..., :rows][..., odd[:rows]]
        # Wall force Fb on each border particle, eq. (5): a gain on the border contact
        # above plus a part from the particle's own weight. Even layers touch no wall.
        wall_gain = (s_up * c_dn + c_up * s_dn) * inv_b  # sin(up + dn) / sin(dn + phi)
        wall_load = w * c_dn * inv_b
        yield _Block(start, h, k, w_in, p_b, w_b, load, wall_gain, wall_load, s_dn)


def _sweep_stencil(block: _Block, perms, prev: np.ndarray, out: np.ndarray,
                   load: np.ndarray, gravity: np.ndarray) -> None:
    """Propagate ``prev`` (..., 2m) through the rows of ``block`` into ``out`` (..., rows, 2m).

    Elementwise over the leading (packing) axes: the way to sweep many packings at once.
    ``load`` (..., rows, 2m) is each state's force from its weight and the top load.
    Contact c and its partner p(c) under the same particle give
    h (F_c + F_p) + k (F_p - F_c); a border contact is its own partner, with h = p_b / 2.
    """
    shape = out.shape[-2:]
    h = np.broadcast_to(block.h[..., None], (*block.h.shape, shape[-1])).copy()
    k = np.broadcast_to(block.k[..., None], h.shape).copy()
    odd = ((block.start + np.arange(shape[0])) % 2).astype(bool)
    for end in (0, -1):
        h[..., odd, end] = 0.5 * block.p_b[..., odd]
        k[..., odd, end] = 0.0
    for r in range(shape[0]):
        row = out[..., r, :]
        partner = prev[..., perms[(block.start + r) % 2]]
        np.multiply(h[..., r, :], prev + partner, out=row)
        row += k[..., r, :] * (partner - prev)
        row += load[..., r, :]
        prev = row


def _pairs(m: int, parity: int) -> tuple[np.ndarray, np.ndarray]:
    """First and second contacts of the pairs under one particle: (2j, 2j + 1) under an
    m-layer (parity 0), (2j - 1, 2j) under an (m+1)-layer (parity 1, borders apart)."""
    a = np.arange(parity, 2 * m - parity, 2)
    return a, a + 1


def _pair_view(x: np.ndarray, m: int, parity: int) -> np.ndarray:
    """``x`` (..., 2m) seen as (..., pairs, 2): the two contacts under each particle."""
    return x[..., parity : 2 * m - parity].reshape(*x.shape[:-1], m - parity, 2)


def _to_pairs(forces: np.ndarray, m: int, parity: int) -> np.ndarray:
    """Contact forces (..., 2m) in the pair basis of a row of ``parity``: at a pair's
    first contact the sum of its two forces, at its second their difference (second
    minus first); a border contact keeps its force."""
    x = forces.copy()
    f, p = _pair_view(forces, m, parity), _pair_view(x, m, parity)
    np.add(f[..., 0], f[..., 1], out=p[..., 0])
    np.subtract(f[..., 1], f[..., 0], out=p[..., 1])
    return x


def _from_pairs(x: np.ndarray, m: int, parity: int) -> np.ndarray:
    """Inverse of :func:`_to_pairs`."""
    forces = x.copy()
    p, f = _pair_view(x, m, parity), _pair_view(forces, m, parity)
    np.subtract(p[..., 0], p[..., 1], out=f[..., 0])
    np.add(p[..., 0], p[..., 1], out=f[..., 1])
    f *= 0.5
    return forces


@functools.lru_cache(maxsize=64)
def _templates(m: int, parity: int) -> tuple[np.ndarray, np.ndarray]:
    """Transfer matrix of a row of ``parity`` per unit coefficient, for each of
    (h, k, w_in, p_b, w_b, 1): the positions in the flattened (2m+1)-square matrix
    where any of them is nonzero, and their values there, (6, positions).

    A row maps the state in its own pair basis (plus the weight scale g last) to the
    state in the next row's pair basis: T = sum over the coefficients of the coefficient
    times its template. Entries are 0, +-1 and +-2, so T is formed exactly.
    """
    size = 2 * m + 1
    g = size - 1
    a, b = _pairs(m, parity)
    into = np.zeros((6, size, size))  # from this row's pair basis to contact forces
    into[0, a, a] = into[0, a, b] = 1.0  # h (F1 + F2) on both supports
    into[1, b, a], into[1, b, b] = 1.0, -1.0  # +- k (F2 - F1)
    into[2, g, a] = into[2, g, b] = 1.0  # w_in g
    if parity:
        ends = np.array([0, 2 * m - 1])
        into[3, ends, ends] = 1.0  # p_b F
        into[4, g, ends] = 1.0  # w_b g
    into[5, g, g] = 1.0  # g carries on
    onto = np.eye(size)  # from contact forces to the next row's pair basis
    a2, b2 = _pairs(m, 1 - parity)
    onto[a2, a2], onto[b2, a2], onto[a2, b2] = 1.0, 1.0, -1.0
    flat = (into @ onto).reshape(6, size * size)
    where = np.flatnonzero(np.any(flat != 0.0, axis=0))
    return where, flat[:, where]


def _sweep_dense(block: _Block, perms, prev: np.ndarray, out: np.ndarray,
                 load: np.ndarray, gravity: np.ndarray) -> None:
    """Same as :func:`_sweep_stencil` for one packing, one small matrix product per row.

    The state is a row's pair basis (``_to_pairs``) with the weight scale g as its last
    entry, and row r is ``state @ T_r`` with the (2m+1)-square transfer matrix T_r of
    eq. (5) and (7) into the next row's pair basis; the weight rides in T_r's last row.
    One call per row instead of seven pays for the O(m^2) work while m is small (see
    ``DENSE_MAX_M``).
    """
    rows, size = out.shape[-2], out.shape[-1] + 1
    m = (size - 1) // 2
    first = 0
    if block.start == 0:  # nothing above the top row: it is its load (weight + top load)
        out[..., 0, :] = load[..., 0, :]
        prev, first = out[..., 0, :], 1
    coefs = np.stack([block.h, block.k, block.w_in, block.p_b, block.w_b, np.ones(rows)],
                     axis=-1)
    mats = np.zeros((rows, size * size))
    for parity in (0, 1):
        r = slice((parity - block.start) % 2, None, 2)
        where, values = _templates(m, parity)
        # A sum of at most two nonzero terms per entry; einsum, not BLAS, at this size.
        mats[r, where] = np.einsum("rt,tu->ru", coefs[r], values)
    mats = mats.reshape(rows, size, size)
    state = np.empty((*prev.shape[:-1], size))
    state[..., :-1] = _to_pairs(prev, m, (block.start + first) % 2)
    state[..., -1] = gravity
    buf = np.empty((rows, *state.shape))
    for mat, row in zip(list(mats[first:]), list(buf[first:]), strict=True):
        np.dot(state, mat, out=row)
        state = row
    # Row r's state is in row r + 1's pair basis.
    for parity in (0, 1):
        r = slice(first + (parity - block.start - first - 1) % 2, None, 2)
        out[..., r, :] = np.moveaxis(_from_pairs(buf[r, ..., :-1], m, parity), 0, -2)


#: Largest m for which one packing is swept with dense transfer matrices.
DENSE_MAX_M = 40


def _solve(theta, particle_weight, m, phi, eps, top, gravity, keep_forces):
    """Sweep every state through the column; return forces (or None), vertical, walls.

    ``top`` (..., m) is each state's external load on the top particles, N, and
    ``gravity`` (...,) scales its weights. Returns the contact forces (..., layers, 2m)
    if ``keep_forces`` (else None), the vertical load (..., layers) and the magnitudes
    of the left and right wall forces (..., layers, 2), all in N, and whether each
    row holds a negative (tensile) contact force (..., layers).
    """
    n = theta.shape[-1]
    batch = np.broadcast_shapes(theta.shape[:-1], top.shape[:-1], gravity.shape)
    perms = _row_permutations(m)
    dense = theta.ndim == 1 and m <= DENSE_MAX_M
    sweep = _sweep_dense if dense else _sweep_stencil
    forces = np.empty((*batch, n, 2 * m)) if keep_forces else None
    vertical = np.empty((*batch, n))
    wall = np.empty((*batch, n, 2))
    tension = np.empty((*batch, n), dtype=bool)
    state = np.zeros((*batch, 2 * m))  # no contacts above the top layer
    for block in _blocks(theta, particle_weight, m, phi, eps, dense):
        rows = block.h.shape[-1]
        sl = slice(block.start, block.start + rows)
        out = forces[..., sl, :] if keep_forces else np.empty((*batch, rows, 2 * m))
        load = block.load * gravity[..., None, None]
        if block.start == 0:
            # The external load on top particle j is resolved like its weight:
            # top_j cos(td) / sin(2 td) on each of its two supports (eq. 7, F1 = F2 = 0).
            gain = 0.5 / np.sin(theta[..., :1] + eps)
            load[..., 0, :] += np.repeat(top, 2, axis=-1) * gain
        # Growing tension can overflow; it is refused below, never returned as inf.
        with np.errstate(over="ignore", invalid="ignore"):
            sweep(block, perms, state, out, load, gravity)
            above = np.concatenate([state[..., None, :], out[..., :-1, :]], axis=-2)
            own_weight = block.wall_load * gravity[..., None]
            wall[..., sl, 0] = block.wall_gain * above[..., 0] + own_weight
            wall[..., sl, 1] = block.wall_gain * above[..., -1] + own_weight
            vertical[..., sl] = out.sum(axis=-1) * block.sin_contact
        tension[..., sl] = (out < 0.0).any(axis=-1)
        finite = np.isfinite(out).all(axis=-1) & np.isfinite(wall[..., sl, :]).all(axis=-1)
        if not finite.all():
            bad = ~finite.reshape(-1, rows).all(axis=0)
            raise _overflow_error(block.start + int(np.argmax(bad)), tension[..., : sl.stop])
        state = out[..., -1, :].copy()
    return forces, vertical, wall, tension


def _overflow_error(layer: int, tension: np.ndarray) -> ModelLimitError:
    """The refusal for contact forces beyond double precision from ``layer`` (0-based) on.

    They only get there through tensile contacts, whose forces can grow without bound
    layer after layer; ``tension`` (..., rows from the top) marks the rows holding one.
    """
    pulled = tension.reshape(-1, tension.shape[-1]).any(axis=0)[: layer + 1]
    where = (f"; contacts pull from layer {int(np.argmax(pulled)) + 1} on, where a "
             f"cohesionless packing would open" if pulled.any() else "")
    return ModelLimitError(
        f"the contact forces exceed double precision (1.8e308 N) at layer {layer + 1}{where}: "
        f"tension grows without bound there, past what the model can hold"
    )


class Network2D:
    """The solved force network of a :class:`Column2D` under one top load.

    Attributes (all in newtons)
    ---------------------------
    forces : (layers, 2m)
        Contact force magnitudes under each layer, left to right; the last row is what
        the column puts on its base.
    vertical_load : (layers,)
        Total vertical force passed from each layer to the next: the base load of a
        column that deep (the paper's Fig. 4 and 5).
    wall_forces : (layers, 2)
        Magnitude of the wall force on the left and right border particle of each layer,
        acting at phi above the horizontal, into the column (0 on even layers).
    wall_friction : (layers,)
        Total vertical wall force on each layer, sin(phi) times the two wall forces.
    weights : (layers,)
        Weight of each layer.
    top_load : float
        Total external load on the top layer.
    tension : bool (layers, 2m)
        Contacts whose resolved force is negative: a cohesionless contact would open
        there, and the model no longer holds.

    ``vertical_load == top_load + cumsum(weights) - cumsum(wall_friction)`` to rounding.
    """

    def __init__(self, column: Column2D, load: str, top_load: float, parts: dict) -> None:
        self.column = column
        self.load = load
        self.top_load = top_load
        self._parts = parts  # weight response and unit-load response, kept apart

    def _combine(self, name: str) -> np.ndarray:
        own, unit = self._parts[name]
        if not self.top_load:
            return own.copy()
        with np.errstate(over="ignore", invalid="ignore"):
            out = own + self.top_load * unit
        largest_own, largest_unit = self._parts["largest"]
        if largest_own + self.top_load * largest_unit > 1e300 and not np.isfinite(out).all():
            own_f, unit_f = self._parts["forces"]
            with np.errstate(over="ignore", invalid="ignore"):
                pulled = (own_f + self.top_load * unit_f < 0.0).any(axis=-1)
            finite = np.isfinite(out.reshape(out.shape[0], -1)).all(axis=1)
            raise _overflow_error(int(np.argmin(finite)), pulled)
        return out

    @cached_property
    def forces(self) -> np.ndarray:
        return self._combine("forces")

    @cached_property
    def vertical_load(self) -> np.ndarray:
        return self._combine("vertical")

    @cached_property
    def wall_forces(self) -> np.ndarray:
        return self._combine("wall")

    @cached_property
    def wall_friction(self) -> np.ndarray:
        return math.sin(self.column.phi_rad) * self.wall_forces.sum(axis=1)

    @property
    def weights(self) -> np.ndarray:
        return self.column.weights

    @cached_property
    def tension(self) -> np.ndarray:
        return self.forces < 0.0

    @property
    def base_pressure(self) -> np.ndarray:
        """Mean pressure on the base of a column that deep, Pa: vertical load / (width t)."""
        return self.vertical_load / (self.column.width * self.column.disc_thickness)

    def with_top_load(self, top_load: float) -> Network2D:
        """The same column under another total top load, N, without a new solve."""
        top_load = _check_top_load(self.load, top_load)
        return Network2D(self.column, self.load, top_load, self._parts)


def _check_top_load(load: str, top_load: float) -> float:
    top_load = check_real("top_load", top_load, 0.0, 1e12, unit="N")
    if load == "none" and top_load != 0.0:
        raise ValueError(f"top_load must be 0 with load='none'; got {top_load:g} N")
    return top_load


def solve_network(column: Column2D, load: str = "none", top_load: float = 0.0) -> Network2D:
    """Solve the force network of ``column`` under an external top load.

    Parameters
    ----------
    column : Column2D
        The packing.
    load : {"none", "uniform", "point"}
        How the external load sits on the m top particles: not at all, spread evenly,
        or on the central particle (the two central ones, half each, for even m).
    top_load : float
        Total external load, N, in [0, 1e12]; must be 0 for ``load="none"``.

    Returns
    -------
    Network2D
        Forces by eq. (5) (border particles) and eq. (7) (internal ones), row by row.
    """
    if not isinstance(column, Column2D):
        raise TypeError(f"column must be a Column2D; got {type(column).__name__}")
    load = check_choice("load", load, LOADS)
    top_load = _check_top_load(load, top_load)
    contacts = column.layers * column.contacts_per_row
    if contacts > MAX_STORED_CONTACTS:
        raise ValueError(
            f"layers * 2m must be at most {MAX_STORED_CONTACTS:.0e} contacts to keep every "
            f"force; got {contacts:.3g}. Use base_curve() for the base load alone."
        )
    share = top_distribution(column.m, load)
    # State 0: the weights alone; state 1: a unit top load, weightless.
    top = np.stack([np.zeros(column.m), share])
    gravity = np.array([1.0, 0.0])
    forces, vertical, wall, _ = _solve(
        column.theta, column.particle_weights, column.m, column.phi_rad, column.eps_rad,
        top, gravity, keep_forces=True,
    )
    parts = {
        "forces": (forces[0], forces[1]),
        "vertical": (vertical[0], vertical[1]),
        "wall": (wall[0], wall[1]),
    }
    # The largest magnitudes of both responses: with_top_load checks for overflow only
    # where a top load could reach it.
    parts["largest"] = tuple(
        max(float(np.abs(part[i]).max(initial=0.0)) for part in parts.values()) for i in (0, 1)
    )
    return Network2D(column, load, top_load, parts)


@dataclass(frozen=True)
class BaseCurve:
    """The base load of every column height, without the contact forces (N).

    ``vertical_load`` and ``wall_friction`` have shape (layers,), as in
    :class:`Network2D`; ``tension_rows`` marks the rows with a negative contact force.
    """

    column: Column2D
    top_load: float
    vertical_load: np.ndarray
    wall_friction: np.ndarray
    tension_rows: np.ndarray


def base_curve(column: Column2D, load: str = "none", top_load: float = 0.0) -> BaseCurve:
    """The base-pressure curve of ``column`` in O(m) working memory, whatever its depth.

    Sweeps the same rows as :func:`solve_network` (eq. 5, 7) block by block and keeps
    only each row's vertical load, wall friction and whether it holds a tensile contact.
    Parameters and units as :func:`solve_network`.
    """
    if not isinstance(column, Column2D):
        raise TypeError(f"column must be a Column2D; got {type(column).__name__}")
    load = check_choice("load", load, LOADS)
    top_load = _check_top_load(load, top_load)
    top = top_distribution(column.m, load)[None, :] * top_load
    _, vertical, wall, tension = _solve(
        column.theta, column.particle_weights, column.m, column.phi_rad, column.eps_rad,
        top, np.ones(1), keep_forces=False,
    )
    friction = math.sin(column.phi_rad) * wall[0].sum(axis=-1)
    return BaseCurve(column, top_load, vertical[0], friction, tension[0])
