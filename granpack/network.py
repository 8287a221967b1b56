"""The 2-D force network: one resolution rule, applied layer by layer (paper eq. 1-11).

Every particle adds up what loads it (the contacts from the layer above, its weight,
and on the top layer the external load) and resolves that vector onto its two supports:
its two contacts below, or, for a border particle, its one contact below and the wall.
With fully mobilised friction every contact force acts at theta + eps to the horizontal
and a wall force at phi above it (eq. 4, 6, 8). Written out this is eq. (5) for border
particles and eq. (7) for internal ones; ``granpack.reference`` does it particle by
particle and is the test oracle for the vectorised sweep here.

Numbering (MODEL-NOTES section 1). Row ``i`` holds the 2m contacts under layer ``i``,
left to right. Under an m-layer (even ``i``) contacts ``2j`` and ``2j + 1`` are particle
``j``'s lower-left and lower-right supports. Under an (m+1)-layer (odd ``i``) particle
``j`` rests on contacts ``2j - 1`` and ``2j``; the border particles ``0`` and ``m`` rest
on contacts ``0`` and ``2m - 1`` and on the walls.

The column is statically determinate from the top down, so one sweep gives the base
load of every column height at once. The forces are linear in the loads: a solve keeps
the response to the weights and to a unit top load apart, and a new top load for the
same column is an array operation (``Network2D.with_top_load``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .geometry import Column2D
from .validation import check_choice, check_real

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
    """Coefficients of a run of rows: new = cross * old[partner] + own * old + load."""

    start: int
    cross: np.ndarray  # (..., rows, 2m)
    own: np.ndarray  # (..., rows, 2m)
    load: np.ndarray  # (..., rows, 2m): force from the particle's own weight, N
    wall_gain: np.ndarray  # (..., rows): wall force per unit force on the border contact above
    wall_load: np.ndarray  # (..., rows): wall force from a border particle's own weight, N
    sin_contact: np.ndarray  # (..., rows): sin(theta_i + eps)


def _blocks(
    theta: np.ndarray, particle_weight: np.ndarray, m: int, phi: float, eps: float,
    dense: bool = False,
) -> Iterator[_Block]:
    """Yield the coefficients of eq. (5) and (7) block by block.

    ``theta`` and ``particle_weight`` have shape (..., layers): radians and N. Leading
    axes are independent packings. Row i's particles are layer i's, loaded by row i - 1.
    """
    n = theta.shape[-1]
    per_row = (2 * m + 1) ** 2 if dense else 2 * m * math.prod(theta.shape[:-1])
    step = max(1, _BLOCK_ENTRIES // per_row)
    for start in range(0, n, step):
        stop = min(n, start + step)
        t_dn = theta[..., start:stop]
        # The top layer has no contacts above; any angle will do for its (unused) gains.
        t_up = theta[..., max(start - 1, 0) : stop - 1]
        if start == 0:
            t_up = np.concatenate([theta[..., :1], t_up], axis=-1)
        w = particle_weight[..., start:stop]
        up, dn = t_up + eps, t_dn + eps
        # Internal particle, eq. (7): gamma1 = gamma2 = theta_up, gamma3 = gamma4 = theta_dn.
        div = np.sin(2.0 * dn)
        alpha = np.sin(up + dn) / div
        beta = np.sin(t_up - t_dn) / div
        w_in = w * np.cos(dn) / div
        # Border particle, eq. (5).
        div_b = np.sin(dn + phi)
        p_b = np.sin(up - phi) / div_b
        w_b = w * math.cos(phi) / div_b

        shape = (*t_dn.shape, 2 * m)
        cross = np.broadcast_to(alpha[..., None], shape).copy()
        own = np.broadcast_to(beta[..., None], shape).copy()
        load = np.broadcast_to(w_in[..., None], shape).copy()
        odd = (np.arange(start, stop) % 2).astype(bool)
        for end in (0, -1):
            cross[..., odd, end] = 0.0
            own[..., odd, end] = p_b[..., odd]
            load[..., odd, end] = w_b[..., odd]
        # Wall force Fb on each border particle, eq. (5): a gain on the border contact
        # above plus a part from the particle's own weight. Even layers touch no wall.
        wall_gain = np.where(odd, np.sin(up + dn) / div_b, 0.0)
        wall_load = np.where(odd, w * np.cos(dn) / div_b, 0.0)
        yield _Block(start, cross, own, load, wall_gain, wall_load, np.sin(dn))


def _sweep_stencil(block: _Block, perms, prev: np.ndarray, out: np.ndarray,
                   load: np.ndarray, gravity: np.ndarray) -> None:
    """Propagate ``prev`` (..., 2m) through the rows of ``block`` into ``out`` (..., rows, 2m).

    Elementwise over the leading (packing) axes: the way to sweep many packings at once.
    ``load`` (..., rows, 2m) is each state's force from its weight and the top load.
    """
    cross, own = block.cross, block.own
    for r in range(out.shape[-2]):
        row = out[..., r, :]
        np.multiply(own[..., r, :], prev, out=row)
        row += cross[..., r, :] * prev[..., perms[(block.start + r) % 2]]
        row += load[..., r, :]
        prev = row


def _sweep_dense(block: _Block, perms, prev: np.ndarray, out: np.ndarray,
                 load: np.ndarray, gravity: np.ndarray) -> None:
    """Same as :func:`_sweep_stencil` for one packing, one small matrix product per row.

    Row r is ``[f, g] @ T_r`` with the (2m+1)-square transfer matrix T_r of eq. (5) and
    (7); the last entry of the state carries the weight scale g, so the weight term
    rides in T_r's last row. One call per row instead of five pays for the O(m^2) work
    while m is small (see ``DENSE_MAX_M``).
    """
    rows, k = out.shape[-2], out.shape[-1] + 1
    first = 0
    if block.start == 0:  # nothing above the top row: it is its load (weight + top load)
        out[..., 0, :] = load[..., 0, :]
        prev, first = out[..., 0, :], 1
    mats = np.zeros((rows, k, k))
    c = np.arange(k - 1)
    for parity in (0, 1):
        r = np.arange((parity - block.start) % 2, rows, 2)[:, None]
        mats[r, c, c] = block.own[r, c]
        mats[r, perms[parity], c] += block.cross[r, c]
        mats[r, k - 1, c] = block.load[r, c]
    mats[:, k - 1, k - 1] = 1.0
    state = np.empty((*prev.shape[:-1], k))
    state[..., :-1], state[..., -1] = prev, gravity
    buf = np.empty((rows, *state.shape))
    for mat, row in zip(list(mats[first:]), list(buf[first:]), strict=True):
        np.dot(state, mat, out=row)
        state = row
    out[..., first:, :] = np.moveaxis(buf[first:, ..., :-1], 0, -2)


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
        rows = block.cross.shape[-2]
        sl = slice(block.start, block.start + rows)
        out = forces[..., sl, :] if keep_forces else np.empty((*batch, rows, 2 * m))
        load = block.load * gravity[..., None, None]
        if block.start == 0:
            # The external load on top particle j is resolved like its weight:
            # top_j cos(td) / sin(2 td) on each of its two supports (eq. 7, F1 = F2 = 0).
            gain = 0.5 / np.sin(theta[..., :1] + eps)
            load[..., 0, :] += np.repeat(top, 2, axis=-1) * gain
        sweep(block, perms, state, out, load, gravity)
        above = np.concatenate([state[..., None, :], out[..., :-1, :]], axis=-2)
        own_weight = block.wall_load * gravity[..., None]
        wall[..., sl, 0] = block.wall_gain * above[..., 0] + own_weight
        wall[..., sl, 1] = block.wall_gain * above[..., -1] + own_weight
        vertical[..., sl] = out.sum(axis=-1) * block.sin_contact
        tension[..., sl] = (out < 0.0).any(axis=-1)
        state = out[..., -1, :].copy()
    return forces, vertical, wall, tension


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
        return own + self.top_load * unit if self.top_load else own.copy()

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
