"""The force network written particle by particle: the test oracle and the speed baseline.

Nothing here is vectorised or clever. Each particle's supports are found from the
particle centres themselves (not from the stacking-angle formula), every contact force
is turned by eps off the line of centres towards the downward vertical (full friction,
eq. 6 and 8), the wall pushes at phi above the horizontal into the column (eq. 4), and
the particle's load is resolved onto its two supports by :func:`resolve`. That is the
rule of the paper's section 2 as a physicist would write it on a blackboard; the
vectorised sweep in ``granpack.network`` must agree with it to rounding.
"""

from __future__ import annotations

import math

import numpy as np

from .geometry import Column2D
from .loads import top_distribution


def resolve(
    load: tuple[float, float], d1: tuple[float, float], d2: tuple[float, float]
) -> tuple[float, float]:
    """Magnitudes ``(F1, F2)`` of two supports along unit vectors ``d1``, ``d2`` that hold
    a particle against ``load`` (N): ``F1 d1 + F2 d2 + load = 0`` (Cramer's rule).

    This is the one rule behind eq. (1)-(3), (5) and (7).
    """
    det = d1[0] * d2[1] - d1[1] * d2[0]
    f1 = (-load[0] * d2[1] + load[1] * d2[0]) / det
    f2 = (-load[1] * d1[0] + load[0] * d1[1]) / det
    return f1, f2


def contact_direction(upper: tuple[float, float], lower: tuple[float, float],
                      eps: float) -> tuple[float, float]:
    """Unit vector of the force an upper particle puts on a lower one it touches.

    The line of centres, turned by ``eps`` (radians) towards the downward vertical.
    """
    dx, dy = lower[0] - upper[0], lower[1] - upper[1]
    angle = math.atan2(dy, dx)  # in (-pi, 0): pointing down
    angle += -eps if dx > 0 else eps
    return math.cos(angle), math.sin(angle)


def solve_reference(column: Column2D, load: str = "none",
                    top_load: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Contact forces (layers, 2m) and wall forces (layers, 2), N, one particle at a time."""
    m, n, eps, phi = column.m, column.layers, column.eps_rad, column.phi_rad
    share = top_distribution(m, load) * top_load
    heights = [*column.heights.tolist(), 0.0]
    weights = column.particle_weights
    forces = np.zeros((n, 2 * m))
    walls = np.zeros((n, 2))
    # incoming[j]: (force, unit direction) pairs acting on particle j of the current layer.
    incoming: list[list[tuple[float, tuple[float, float]]]] = [[] for _ in range(m)]
    ends_up, ends_lo = column.contact_ends()
    for i in range(n):
        xs, xs_below = column.layer_x(i), column.layer_x(i + 1)
        for j, x in enumerate(xs):
            here = (float(x), heights[i])
            lx, ly = 0.0, -float(weights[i])
            if i == 0:
                ly -= float(share[j])
            for f, (ux, uy) in incoming[j]:
                lx, ly = lx + f * ux, ly + f * uy
            # Supports: the contacts below on either side (contact index, lower particle),
            # or the wall where a border particle has none on that side.
            if i % 2 == 0:
                below = [(2 * j, j), (2 * j + 1, j + 1)]
            else:
                below = [(2 * j - 1, j - 1) if j > 0 else None,
                         (2 * j, j) if j < m else None]
            dirs = []
            for side, b in enumerate(below):
                if b is None:
                    dirs.append((math.cos(phi), math.sin(phi)) if side == 0
                                else (-math.cos(phi), math.sin(phi)))
                else:
                    centre = (float(xs_below[b[1]]), heights[i + 1])
                    ux, uy = contact_direction(here, centre, eps)
                    dirs.append((-ux, -uy))  # the lower particle pushes back
            f_left, f_right = resolve((lx, ly), dirs[0], dirs[1])
            for side, (b, f) in enumerate(zip(below, (f_left, f_right), strict=True)):
                if b is None:
                    walls[i, side] = f
                else:
                    forces[i, b[0]] = f
        # Hand each contact force on to the particle below it.
        incoming = [[] for _ in range(len(xs_below))]
        for c in range(2 * m):
            up = (float(xs[ends_up[i, c]]), heights[i])
            lo = (float(xs_below[ends_lo[i, c]]), heights[i + 1])
            incoming[ends_lo[i, c]].append((forces[i, c], contact_direction(up, lo, eps)))
    return forces, walls


def solve_exact(column: Column2D, load: str = "none", top_load: float = 0.0,
                digits: int = 50) -> np.ndarray:
    """Contact forces (layers, 2m), N, of eq. (5) and (7) in ``digits``-digit arithmetic,
    from the column's own (double) radii and angles: what the network would give
    without rounding. Needs mpmath (the ``test`` extra); slow, for checking digits."""
    import mpmath  # only the precision checks need it

    with mpmath.workdps(digits):
        mpf = mpmath.mpf
        m, n = column.m, column.layers
        r = [mpf(float(x)) for x in column.radii]
        eps, phi = mpmath.radians(mpf(column.eps)), mpmath.radians(mpf(column.phi))
        theta = [mpmath.acos(mpf(column.r_m) / (r[i] + r[i + 1])) for i in range(n)]
        weight = [mpf(column.density) * mpmath.pi * r[i] ** 2 * mpf(column.disc_thickness)
                  * mpf(column.g) for i in range(n)]
        share = [mpf(float(s)) * mpf(top_load) for s in top_distribution(m, load)]
        rows = []
        for i in range(n):
            dn = theta[i] + eps
            if i == 0:
                rows.append([(weight[0] + share[j // 2]) / (2 * mpmath.sin(dn))
                             for j in range(2 * m)])
                continue
            up, prev = theta[i - 1] + eps, rows[-1]
            div = mpmath.sin(2 * dn)
            alpha = mpmath.sin(up + dn) / div
            beta = mpmath.sin(theta[i - 1] - theta[i]) / div
            w_in = weight[i] * mpmath.cos(dn) / div
            row = [None] * (2 * m)
            first = i % 2  # pairs (2j, 2j + 1) under m-layers, (2j - 1, 2j) under m+1
            for a in range(first, 2 * m - first, 2):
                row[a] = beta * prev[a] + alpha * prev[a + 1] + w_in
                row[a + 1] = alpha * prev[a] + beta * prev[a + 1] + w_in
            if first:
                div_b = mpmath.sin(dn + phi)
                for end in (0, 2 * m - 1):
                    row[end] = (prev[end] * mpmath.sin(up - phi)
                                + weight[i] * mpmath.cos(phi)) / div_b
            rows.append(row)
        return np.array([[float(f) for f in row] for row in rows])
