"""Stand-ins for three small model functions that granpack does not offer yet.

ADAPTERS: each function below belongs in granpack and is a thin composition of what
granpack already offers. They live here only so that the explorer can draw its
comparison curves now; when granpack grows the function named in a docstring, the call
in ``explorer.py`` switches to it and the function here goes.
"""

from __future__ import annotations

import math

import numpy as np

from granpack import Column2D
from granpack.janssen import janssen_pressure, k_jaky


def base_area(column: Column2D) -> float:
    """Area of the column's base, m^2: width times disc thickness.

    Wanted in granpack as ``Column2D.base_area``: the divisor that
    ``Network2D.base_pressure`` already uses, needed here for the mean-field curve,
    the compared curves (``BaseCurve``) and the top surcharge, so that every curve
    of the base-pressure plot is in Pa by the same rule.
    """
    return column.width * column.disc_thickness


def janssen_slab_curve(column: Column2D, top_load: float) -> np.ndarray:
    """Janssen's slab pressure under each layer of ``column``, Pa, shape (layers,).

    Wanted in granpack as ``granpack.janssen.janssen_column(column, top_load)``.
    The slab is the column's own: width W = ``column.width``, mu_w = tan(phi),
    K = Jaky's 1 - sin(eps), rho the column's bulk density (its weight over
    W * height * thickness, over g). Row k sits at the depth that holds the weight of
    layers 0..k at that density, so that without wall friction Janssen's curve is
    exactly the network's: top load plus the weight above, per area. ``top_load`` in N.
    """
    area = base_area(column)
    weight_above = np.cumsum(column.weights)
    total = float(weight_above[-1])
    if column.g == 0.0:
        return np.full(column.layers, top_load / area)
    rho = total / (column.g * area * column.height)
    depth = column.height * weight_above / total
    return np.asarray(
        janssen_pressure(
            depth, column.width, rho, math.tan(column.phi_rad), k_jaky(column.eps),
            P0=top_load / area, geometry="slab", g=column.g,
        )
    )


def meanfield3d_inputs(column: Column2D) -> dict[str, float]:
    """Keywords of ``granpack.MeanField3D`` that carry the friction and stacking of ``column``.

    Wanted in granpack as ``MeanField3D.from_column(column, R, r_a)``. Gives phi and
    eps (degrees), the mean stacking angle theta (degrees) and k_r = r_m / (mean
    particle radius); use as ``MeanField3D(R, r_a, **meanfield3d_inputs(column))``.
    """
    return dict(
        phi=column.phi,
        eps=column.eps,
        theta=math.degrees(float(np.mean(column.theta))),
        k_r=column.r_m / float(np.mean(column.radii)),
    )
