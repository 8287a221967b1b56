"""The external load on the top layer: where it sits and how large it is.

The top layer holds m particles (docs/model.md section 1). A load is "none", "uniform"
(spread evenly over the m top particles, Q0 = m f of eq. 13) or "point" (on the central
top particle, or half on each of the two central ones for even m, so that a symmetric
column stays symmetric). People count a load in grain weights: the weight of one
top-layer particle; :func:`top_load` turns that into newtons.
"""

from __future__ import annotations

import numpy as np

from .checks import check_choice, check_real
from .geometry import Column2D

LOADS = ("none", "uniform", "point")
#: Largest total top load the model takes, N.
MAX_TOP_LOAD = 1e12


def top_distribution(m: int, load: str) -> np.ndarray:
    """Share of a unit top load carried by each of the m top particles, shape (m,)."""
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


def check_top_load(load: str, top_load: float) -> float:
    """``top_load`` (N) if it is in [0, 1e12] and fits ``load`` (0 for "none")."""
    top_load = check_real("top_load", top_load, 0.0, MAX_TOP_LOAD, unit="N")
    if load == "none" and top_load != 0.0:
        raise ValueError(f"top_load must be 0 with load='none'; got {top_load:g} N")
    return top_load


def top_load(column: Column2D, load: str, grain_weights: float) -> float:
    """Total external load on the top layer, N, for a load counted in grain weights: the
    external load sum f of eq. (13)-(14), spread over the top (Fig. 3b, 4) or on its
    centre (Fig. 3c).

    ``grain_weights`` (>= 0) is the load on each loaded top particle in weights of one
    top-layer particle (``column.particle_weights[0]``): "uniform" loads all m of them,
    "point" one particle's worth (shared by the two central ones for even m).
    """
    if not isinstance(column, Column2D):
        raise TypeError(f"column must be a Column2D; got {type(column).__name__}")
    load = check_choice("load", load, LOADS)
    grain_weights = check_real("grain_weights", grain_weights, 0.0, 1e300)
    if load == "none":
        return 0.0
    grains = column.m if load == "uniform" else 1
    return grain_weights * grains * float(column.particle_weights[0])
