"""Equilibrium of a solved network: of every particle, and of the column as a whole.

These are checks, not part of the solve: they recompute every force on every particle
from the particle centres and the solved magnitudes, so that a wrong coefficient in the
sweep shows up as a residual. Tests call them on random scenes; the app can quote them.
"""

from __future__ import annotations

import math

import numpy as np

from .loads import top_distribution
from .network import Network2D


def contact_directions(net: Network2D) -> tuple[np.ndarray, np.ndarray]:
    """Unit vector (x, y) of the force each contact puts on its lower particle, (layers, 2m).

    The line of centres from the upper to the lower particle, turned by eps towards the
    downward vertical (eq. 6, 8).
    """
    x0, y0, x1, y1 = net.column.contact_segments()
    angle = np.arctan2(y1 - y0, x1 - x0)
    angle += np.where(x1 > x0, -net.column.eps_rad, net.column.eps_rad)
    return np.cos(angle), np.sin(angle)


def particle_residuals(net: Network2D) -> np.ndarray:
    """Net force on every particle, N, shape (particles, 2), in the order of
    ``Column2D.particles``: contacts above and below, walls, weight and top load.

    Zero to rounding for a correct solve.
    """
    col = net.column
    n, m = col.layers, col.m
    starts = np.concatenate(([0], np.cumsum(col.counts)))
    res = np.zeros((starts[-1], 2))
    ux, uy = contact_directions(net)
    fx, fy = net.forces * ux, net.forces * uy
    upper, lower = col.contact_ends()
    rows = np.arange(n)[:, None]
    up_index = starts[rows] + upper
    np.add.at(res[:, 0], up_index, -fx)  # the lower particle pushes the upper one back
    np.add.at(res[:, 1], up_index, -fy)
    inner = rows[:-1, 0]
    low_index = starts[inner + 1][:, None] + lower[:-1]  # the last row rests on the base
    np.add.at(res[:, 0], low_index, fx[:-1])
    np.add.at(res[:, 1], low_index, fy[:-1])
    odd = np.arange(1, n, 2)
    cphi, sphi = math.cos(col.phi_rad), math.sin(col.phi_rad)
    left, right = starts[odd], starts[odd + 1] - 1
    res[left, 0] += net.wall_forces[odd, 0] * cphi
    res[left, 1] += net.wall_forces[odd, 0] * sphi
    res[right, 0] -= net.wall_forces[odd, 1] * cphi
    res[right, 1] += net.wall_forces[odd, 1] * sphi
    res[:, 1] -= np.repeat(col.particle_weights, col.counts)
    res[: m, 1] -= top_distribution(m, net.load_type) * net.top_load
    return res


def column_residual(net: Network2D) -> np.ndarray:
    """Vertical balance of the column down to each layer, N, shape (layers,):
    ``vertical_load - (top_load + cumsum(weights) - cumsum(wall_friction))``.
    """
    expected = net.top_load + np.cumsum(net.weights) - np.cumsum(net.wall_friction)
    return net.vertical_load - expected


def force_scale(net: Network2D) -> float:
    """A force against which residuals are measured, N: the largest contact, wall or
    applied force of the scene (never zero, so a relative residual is always defined)."""
    candidates = (
        np.abs(net.forces).max(initial=0.0),
        np.abs(net.wall_forces).max(initial=0.0),
        float(net.vertical_load.max(initial=0.0)),
        net.top_load,
    )
    return max(*candidates, np.finfo(float).tiny)
