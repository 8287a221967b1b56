"""The mean-field model of section 3.2 applied to the 2-D column (the m / m+1 stacking).

The paper's eq. (12) for the 2-D column of ``granpack.geometry``: under a narrow layer
(m particles, no wall) the load passes on whole and gains the layer's weight; under a
wide layer (m + 1 particles) the two border particles pass their share on attenuated by
p q and their own weight by q (eq. 10-11, exact for a border particle). The mean-field
step is to give each of the 2m contacts above a wide layer the same share Q_i / (2m),
so the border rate of the load is eta_Q = 1 / m and that of the weight eta_W = 2 / (m + 1):

    Q_{i+1} = (1 - (1 - p_i q_i) / m) Q_i + W_i - 2 (1 - q_i) w_i      (wide layer i)
    Q_{i+1} = Q_i + W_i                                             (narrow layer i)

with W_i the layer weight, w_i one particle's, and p_i, q_i from the stacking angles
of the rows above and below (eq. 11). It is what the network would give if the load
were spread evenly across each layer; the network itself shows how far it is not.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .geometry import Column2D
from .validation import ModelLimitError, check_real


def meanfield_coefficients(column: Column2D) -> tuple[np.ndarray, np.ndarray]:
    """Per-layer ``(a_i, c_i)`` of Q_{i+1} = a_i Q_i + c_i for ``column`` (c_i in N)."""
    theta, eps, phi = column.theta, column.eps_rad, column.phi_rad
    theta_up = np.concatenate([theta[:1], theta[:-1]])
    tan_phi = math.tan(phi)
    p = 1.0 - tan_phi / np.tan(theta_up + eps)  # eq. (11)
    q = 1.0 - tan_phi / (np.tan(theta + eps) + tan_phi)
    wide = (np.arange(column.layers) % 2).astype(bool)
    a = np.where(wide, 1.0 - (1.0 - p * q) / column.m, 1.0)
    c = column.weights - np.where(wide, 2.0 * (1.0 - q) * column.particle_weights, 0.0)
    return a, c


def meanfield_curve(column: Column2D, top_load: float = 0.0) -> np.ndarray:
    """Vertical load under each layer by the 2-D mean-field recursion, N, shape (layers,).

    ``top_load`` is the total external load on the top layer, N, in [0, 1e12]. Comparable
    with ``Network2D.vertical_load``; with phi = 0 the two are equal.
    """
    q = check_real("top_load", top_load, 0.0, 1e12, unit="N")
    a, c = meanfield_coefficients(column)
    out = np.empty(column.layers)
    for i, (a_i, c_i) in enumerate(zip(a.tolist(), c.tolist(), strict=True)):
        q = a_i * q + c_i
        out[i] = q
    return out


def meanfield_saturation(column: Column2D) -> float:
    """Saturation load of the 2-D mean-field column with equal radii, N.

    The fixed point, taken under a wide layer, of the two-layer step of
    :func:`meanfield_curve`, using the column's nominal geometry (first two layers).
    """
    a, c = meanfield_coefficients(column if column.layers >= 2 else replace(column, layers=2))
    if a[1] >= 1.0:
        raise ModelLimitError(
            "without wall friction (phi = 0) the load grows without bound: no saturation"
        )
    # Narrow layer (a = 1, c0) then wide layer (a1, c1): Q -> a1 (Q + c0) + c1.
    return float((a[1] * c[0] + c[1]) / (1.0 - a[1]))
