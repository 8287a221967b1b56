"""The one sweep of the force network: eq. (5) and (7), row by row, for any packings.

Every particle adds up what loads it and resolves that vector onto its two supports
(docs/model.md section 1). Row ``i`` holds the 2m contacts under layer ``i``. Under an
m-layer (even ``i``) particle ``j`` rests on contacts ``2j`` and ``2j + 1``; under an
(m+1)-layer (odd ``i``) on ``2j - 1`` and ``2j``, and the border particles ``0`` and
``m`` rest on contacts ``0`` and ``2m - 1`` and on the walls. The contacts above a
particle carry the same indices as its supports, one row up.

Sum and difference form. Eq. (7) with gamma1 = gamma2 = theta_up, gamma3 = gamma4 =
theta_dn and up = theta_up + eps, dn = theta_dn + eps gives alpha = sin(up + dn) /
sin(2 dn) and beta = sin(up - dn) / sin(2 dn). As theta + eps -> 90 degrees both grow
like 1 / sin(2 dn) with opposite signs while their sum stays of order one: applied as
alpha F2 + beta F1 they would cancel and lose the vertical balance. So an internal
particle loaded by F1, F2 hands on

    F3 = h (F1 + F2) + k (F2 - F1) + w_in,   F4 = h (F1 + F2) - k (F2 - F1) + w_in,

h = (alpha + beta) / 2 = sin(up) / (2 sin dn), k = (alpha - beta) / 2 = cos(up) /
(2 cos dn), w_in = w cos(dn) / sin(2 dn): the sum of its loads passes on with gain O(1)
and only their difference with the large gain k. A border particle hands on
p_b F + w_b and leans on the wall with gain_w F + load_w (eq. 5, divisor sin(dn + phi)).
Every coefficient is formed from one sine and one cosine of each angle, taken from
``cos(theta) = r_m / (r_i + r_{i+1})`` by the addition theorems.

Packings and load states. The kernel sweeps K packings (one radius array each), each
under S load states (an external load on the top particles and a scale of the weights):
one packing under its weights and under a unit top load is K = 1, S = 2
(``Network2D.with_top_load`` combines the two); an ensemble is K packings, S = 1.

It is compiled with numba: the loops below are the model written out once, run at
compiled speed for one packing and for a million, without a second, vectorised copy.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numba import njit

from .checks import ModelLimitError

#: Slot of a row whose forces are not kept.
NOT_KEPT = -1


@njit(cache=True, nogil=True)
def sweep(radii, r_m, weight_per_r2, trig, top, gravity, slot, forces, vertical, walls,
          tension, residual, overflow):  # pragma: no cover - compiled; tested through callers
    """Sweep every packing and load state down the column, writing into the outputs.

    Parameters (arrays are float64 unless said)
    ----------
    radii : (K, layers + 1)
        Layer radii of each packing, m; the last is the base layer's.
    r_m : float
        Half the distance between neighbouring centres in a layer, m.
    weight_per_r2 : float
        A particle's weight over its radius squared, density pi thickness g, N/m^2.
    trig : (4,)
        cos(eps), sin(eps), cos(phi), sin(phi).
    top : (S, m)
        External load on each top particle in each state, N.
    gravity : (S,)
        Scale of the weights in each state (1: weighed, 0: weightless).
    slot : (layers,) int64
        Where row i's forces go in ``forces``' row axis, or NOT_KEPT.
    forces : (K, S, kept, 2m)
        Out: the contact forces of the kept rows, N.
    vertical : (K, S, layers)
        Out: the load passed down by each layer, N: sin(dn) times its contacts' sum.
    walls : (K, S, layers, 2)
        Out: the left and right wall force on each layer's border particles, N (eq. 5);
        0 on the m-layers, which touch no wall.
    tension : (K, S, layers) bool
        Out: whether the row holds a negative (tensile) contact force.
    residual : (K, S)
        Out: the largest vertical-balance residual of the column (load under a layer
        minus top load plus weights minus wall friction above it), relative to the
        largest vertical, wall or top force.
    overflow : (K, S) int64
        Out: the first row whose forces are not finite (tension past double precision),
        or -1.
    """
    K, n1 = radii.shape
    n = n1 - 1
    S, m = top.shape
    ce, se, cp, sp = trig[0], trig[1], trig[2], trig[3]
    state = np.empty(2 * m)
    new = np.empty(2 * m)
    for p in range(K):
        for s in range(S):
            g = gravity[s]
            carried = 0.0
            scale = 0.0
            for j in range(m):
                carried += top[s, j]
            scale = abs(carried)
            worst = 0.0
            overflow[p, s] = -1
            s_up = 0.0
            c_up = 0.0
            for i in range(n):
                c_t = r_m / (radii[p, i] + radii[p, i + 1])
                s_t = math.sqrt((1.0 - c_t) * (1.0 + c_t))
                s_dn = s_t * ce + c_t * se  # sin(theta + eps)
                c_dn = c_t * ce - s_t * se  # cos(theta + eps)
                w = g * weight_per_r2 * radii[p, i] ** 2
                w_in = 0.5 * w / s_dn
                left = 0.0
                right = 0.0
                if i == 0:
                    # The top particles resolve their weight and the external load
                    # alike: (w + top_j) cos(dn) / sin(2 dn) on each support (eq. 7).
                    for j in range(m):
                        f = w_in + 0.5 * top[s, j] / s_dn
                        new[2 * j] = f
                        new[2 * j + 1] = f
                else:
                    odd = i % 2
                    h = 0.5 * s_up / s_dn
                    k = 0.5 * c_up / c_dn
                    for j in range(m - odd):
                        a = 2 * j + odd
                        t = h * (state[a] + state[a + 1]) + w_in
                        d = k * (state[a + 1] - state[a])
                        new[a] = t + d
                        new[a + 1] = t - d
                    if odd:
                        # Border particles, eq. (5): the contact below and the wall.
                        inv_b = 1.0 / (s_dn * cp + c_dn * sp)  # 1 / sin(dn + phi)
                        p_b = (s_up * cp - c_up * sp) * inv_b  # sin(up - phi) / ...
                        w_b = w * cp * inv_b
                        gain_w = (s_up * c_dn + c_up * s_dn) * inv_b  # sin(up + dn) / ...
                        load_w = w * c_dn * inv_b
                        e = 2 * m - 1
                        left = gain_w * state[0] + load_w
                        right = gain_w * state[e] + load_w
                        new[0] = p_b * state[0] + w_b
                        new[e] = p_b * state[e] + w_b
                total = 0.0
                low = new[0]
                for c in range(2 * m):
                    total += new[c]
                    if new[c] < low:
                        low = new[c]
                down = total * s_dn
                vertical[p, s, i] = down
                walls[p, s, i, 0] = left
                walls[p, s, i, 1] = right
                tension[p, s, i] = low < 0.0
                if overflow[p, s] < 0 and not (math.isfinite(down) and math.isfinite(left)
                                               and math.isfinite(right)):
                    overflow[p, s] = i
                r = slot[i]
                if r >= 0:
                    for c in range(2 * m):
                        forces[p, s, r, c] = new[c]
                # Vertical balance, eq. (4) summed over the layers: load under a layer
                # = top load + weights - wall friction above it.
                carried += w * (m + i % 2) - sp * (left + right)
                worst = max(worst, abs(down - carried))
                scale = max(scale, abs(down), abs(left), abs(right))
                s_up = s_dn
                c_up = c_dn
                state, new = new, state
            residual[p, s] = worst / scale if scale > 0.0 else 0.0


def run(column, radii: np.ndarray, top: np.ndarray, gravity: np.ndarray,
        keep: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Sweep packings of ``column`` (its m, r_m, angles and material) through :func:`sweep`.

    ``radii`` (K, layers + 1) m; ``top`` (S, m) N; ``gravity`` (S,); ``keep`` the rows
    (0-based, increasing) whose contact forces to keep, None for none. Returns the
    outputs of :func:`sweep` by name: ``forces`` (K, S, len(keep), 2m), ``vertical``,
    ``walls``, ``tension``, ``residual`` and ``overflow``.
    """
    K, n = radii.shape[0], radii.shape[1] - 1
    S, m = top.shape
    slot = np.full(n, NOT_KEPT, dtype=np.int64)
    kept = 0 if keep is None else len(keep)
    if kept:
        slot[keep] = np.arange(kept)
    out = dict(
        forces=np.empty((K, S, kept, 2 * m)),
        vertical=np.empty((K, S, n)),
        walls=np.empty((K, S, n, 2)),
        tension=np.empty((K, S, n), dtype=np.bool_),
        residual=np.empty((K, S)),
        overflow=np.empty((K, S), dtype=np.int64),
    )
    trig = np.array([math.cos(column.eps_rad), math.sin(column.eps_rad),
                     math.cos(column.phi_rad), math.sin(column.phi_rad)])
    weight_per_r2 = column.density * math.pi * column.disc_thickness * column.g
    sweep(np.ascontiguousarray(radii, dtype=float), float(column.r_m), weight_per_r2, trig,
          np.ascontiguousarray(top, dtype=float), np.ascontiguousarray(gravity, dtype=float),
          slot, out["forces"], out["vertical"], out["walls"], out["tension"], out["residual"],
          out["overflow"])
    return out


def overflow_error(layer: int, tension: np.ndarray, prefix: str = "",
                   what: str = "the contact forces exceed", unit: str = "N") -> ModelLimitError:
    """The refusal for contact forces (or ``what``, in ``unit``) beyond double precision
    from ``layer`` (0-based) on.

    They only get there through tensile contacts, whose forces can grow without bound
    layer after layer; ``tension`` (rows from the top) marks the rows holding one.
    """
    pulled = np.asarray(tension).reshape(-1, np.shape(tension)[-1]).any(axis=0)[: layer + 1]
    where = (f"; contacts pull from layer {int(np.argmax(pulled)) + 1} on, where a "
             f"cohesionless packing would open" if pulled.any() else "")
    return ModelLimitError(
        f"{prefix}{what} double precision (1.8e308 {unit}) at layer "
        f"{layer + 1}{where}: tension grows without bound there, past what the model can hold"
    )


def base_pressure(load: np.ndarray, area: float,
                  tension: Callable[[], np.ndarray]) -> np.ndarray:
    """``load / area``, Pa (loads in N by layer, last axis; area in m^2), refused
    (ModelLimitError) where it passes double precision: a force of 1e307 N, still
    finite, over a base of 5e-3 m^2 is. ``tension()`` marks the rows holding a tensile
    contact, as for :func:`overflow_error`; it is asked for only then (a network's
    forces under a new top load are not combined for its base pressure)."""
    with np.errstate(over="ignore"):
        p = np.asarray(load) / area
    finite = np.isfinite(p)
    if not finite.all():
        rows = finite.reshape(-1, p.shape[-1]).all(axis=0)
        raise overflow_error(int(np.argmin(rows)), tension(),
                             what="the base pressure exceeds", unit="Pa")
    return p
