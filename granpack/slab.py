"""Janssen's slab standing in for a 2-D column: the one continuum curve of a column.

Janssen (1895) in a slab of the column's width W between two walls (docs/model.md
section 3: W / 2 in place of a cylinder's D / 4), with wall friction mu_w = tan(phi),
K from Jaky's ``1 - sin(eps)`` unless given, and the column's own bulk density.

Depth rule. Row ``k`` (the contacts under layer ``k``) sits at the depth that holds the
mass of layers ``0..k`` at that bulk density, ``z_k = H M_k / M``, with H the column's
height, M its mass and M_k the mass down to layer k. So without wall friction Janssen's
``rho g z_k`` is exactly the weight above row k per base area: the slab and the network
carry the same load at every layer when nothing is lost to the walls, and any difference
between them with friction is the model's, not the bookkeeping's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .checks import check_real
from .geometry import Column2D
from .janssen import janssen_pressure, k_jaky
from .loads import MAX_TOP_LOAD


@dataclass(frozen=True)
class Slab:
    """The Janssen slab equivalent to a 2-D column.

    Attributes
    ----------
    depth : (layers,)
        Depth of each row of contacts, m, by the depth rule of the module docstring.
    width : float
        Distance between the walls, 2 (m + 1) r_m, m.
    rho : float
        Bulk density, kg/m^3: the column's mass over ``width x thickness x height``.
    mu_w : float
        Wall friction coefficient tan(phi).
    area : float
        Base area, width x disc thickness, m^2.
    """

    depth: np.ndarray
    width: float
    rho: float
    mu_w: float
    area: float


def slab(column: Column2D) -> Slab:
    """The Janssen slab of ``column`` (see :class:`Slab`)."""
    volume = math.pi * column.radii[:-1] ** 2 * column.disc_thickness * column.counts
    mass_above = np.cumsum(volume)  # the density cancels out of the depth rule
    height = column.height
    rho = column.density * float(mass_above[-1]) / (column.base_area * height)
    depth = height * mass_above / mass_above[-1]
    return Slab(depth, column.width, rho, math.tan(column.phi_rad), column.base_area)


def hydrostatic_pressure(column: Column2D, top_load: float = 0.0) -> np.ndarray:
    """The no-friction (water-like) base pressure under each layer of ``column``, Pa,
    (layers,): ``(top_load + weight of layers 0..i) / base_area``.

    What the base carries when nothing is lost to the walls: the network with phi = 0
    (eq. 5 and 7 pass every weight down) and, by the depth rule, Janssen's slab with
    mu_w = 0. ``top_load`` is the total load on the top layer, N, in [0, 1e12]. A
    pressure above this line would mean the walls push the grains down.
    """
    top_load = check_real("top_load", top_load, 0.0, MAX_TOP_LOAD, unit="N")
    return (top_load + np.cumsum(column.weights)) / column.base_area


def janssen_column(column: Column2D, top_load: float = 0.0, K: float | None = None) -> np.ndarray:
    """Janssen's base pressure under each layer of ``column``, Pa, shape (layers,): the
    paper's reference for the silo effect (Janssen 1895, its introduction), beside the
    model's eq. (5)-(7) and (12)-(15).

    ``sigma_v`` of the column's slab (:func:`slab`) at each row's depth, the top load
    (total, N, in [0, 1e12]) spread as a surcharge ``P0 = top_load / area``. ``K`` is the
    lateral pressure ratio; None takes Jaky's ``1 - sin(eps)``.
    """
    if not isinstance(column, Column2D):
        raise TypeError(f"column must be a Column2D; got {type(column).__name__}")
    top_load = check_real("top_load", top_load, 0.0, MAX_TOP_LOAD, unit="N")
    s = slab(column)
    k = k_jaky(column.eps) if K is None else K
    return np.asarray(janssen_pressure(s.depth, s.width, s.rho, s.mu_w, k, top_load / s.area,
                                       "slab", g=column.g))
