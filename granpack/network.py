"""The 2-D force network of one packing: every contact force, or the base curve alone.

Every particle adds up what loads it (the contacts from the layer above, its weight,
and on the top layer the external load) and resolves that vector onto its two supports:
its two contacts below, or, for a border particle, its one contact below and the wall.
With fully mobilised friction every contact force acts at theta + eps to the horizontal
and a wall force at phi above it (eq. 4, 6, 8). Written out this is eq. (5) for border
particles and eq. (7) for internal ones, swept row by row by ``granpack.sweep`` (the one
kernel, shared with the ensemble); ``granpack.reference`` does it particle by particle
and is the test oracle.

The column is statically determinate from the top down, so one sweep gives the base
load of every column height at once. The forces are linear in the loads: a solve keeps
the response to the weights and to a unit top load apart (two load states of the same
packing in one sweep), and a new top load for the same column is an array operation
(``Network2D.with_top_load``).

Precision. Every particle balances to rounding of its own forces, up to the limits of
the model. Near theta + eps = 90 degrees the forces themselves are ill-conditioned: one
rounding of the angles moves them by 1 / sin(2 (theta + eps)), so relative to the
largest force they are good to 4 n u / sin(2 (theta_max + eps)) over n layers
(u = 2**-52): 6 digits by this bound for 24 layers 1e-6 degrees from the limit, 8
measured (tests/test_stability.py, benchmarks/fidelity.py). Tension that grows past
double precision is refused (ModelLimitError), never inf or nan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from . import sweep
from .checks import check_choice
from .geometry import Column2D
from .loads import LOADS, check_top_load, top_distribution

#: Largest number of contact forces a full solve will hold (8 bytes each, three copies).
MAX_STORED_CONTACTS = 100_000_000


def first_tension(tension_rows: np.ndarray) -> int:
    """Rows from the top that hold with every contact compressive: the index of the
    first row with a tensile contact, or the number of rows if there is none."""
    rows = np.asarray(tension_rows)
    return int(np.argmax(rows)) if rows.any() else int(rows.size)


class Network2D:
    """The solved force network of a :class:`Column2D` under one top load: every
    border particle balanced by eq. (5), every internal one by eq. (7).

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
    valid_layers : int
        Layers from the top that hold with every contact compressive (all of them
        unless some contact is in tension): below them the model no longer holds.
    load_type : str
        How the external load sits on the top layer: "none", "uniform" or "point".

    ``vertical_load == top_load + cumsum(weights) - cumsum(wall_friction)`` to rounding.
    """

    def __init__(self, column: Column2D, load_type: str, top_load: float, parts: dict) -> None:
        self.column = column
        self.load_type = load_type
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
            raise sweep.overflow_error(int(np.argmin(finite)), pulled)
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

    @cached_property
    def valid_layers(self) -> int:
        return first_tension(self.tension.any(axis=1))

    @property
    def base_pressure(self) -> np.ndarray:
        """Mean pressure on the base of a column that deep, Pa: vertical load / base area
        (ModelLimitError past double precision, which only tension reaches)."""
        return sweep.base_pressure(self.vertical_load, self.column.base_area,
                                   lambda: self.tension.any(axis=1))

    def with_top_load(self, top_load: float) -> Network2D:
        """The same column under another total top load, N, without a new solve."""
        top_load = check_top_load(self.load_type, top_load)
        return Network2D(self.column, self.load_type, top_load, self._parts)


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
    load, top_load = _check_inputs(column, load, top_load)
    contacts = column.layers * column.contacts_per_row
    if contacts > MAX_STORED_CONTACTS:
        raise ValueError(
            f"layers * 2m must be at most {MAX_STORED_CONTACTS:.0e} contacts to keep every "
            f"force; got {contacts:.3g}. Use base_curve() for the base load alone."
        )
    # State 0: the weights alone; state 1: a unit top load, weightless.
    top = np.stack([np.zeros(column.m), top_distribution(column.m, load)])
    out = _run(column, top, np.array([1.0, 0.0]), np.arange(column.layers))
    forces, vertical, wall = out["forces"][0], out["vertical"][0], out["walls"][0]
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
    """The base load of every column height, without the contact forces (N): the same
    rows of eq. (5) and (7) as :class:`Network2D`, each row's vertical load eq. (8)'s sum.

    ``vertical_load`` and ``wall_friction`` have shape (layers,), as in
    :class:`Network2D`; ``tension_rows`` marks the rows with a negative contact force,
    and ``valid_layers`` counts the rows above the first of them.
    """

    column: Column2D
    top_load: float
    vertical_load: np.ndarray
    wall_friction: np.ndarray
    tension_rows: np.ndarray

    @property
    def valid_layers(self) -> int:
        return first_tension(self.tension_rows)

    @property
    def base_pressure(self) -> np.ndarray:
        """Base pressure of a column that deep, Pa: vertical load / base area
        (ModelLimitError past double precision, which only tension reaches)."""
        return sweep.base_pressure(self.vertical_load, self.column.base_area,
                                   lambda: self.tension_rows)


def base_curve(column: Column2D, load: str = "none", top_load: float = 0.0) -> BaseCurve:
    """The base-pressure curve of ``column`` in O(m) working memory, whatever its depth.

    Sweeps the same rows as :func:`solve_network` (eq. 5, 7) block by block and keeps
    only each row's vertical load, wall friction and whether it holds a tensile contact.
    Parameters and units as :func:`solve_network`.
    """
    load, top_load = _check_inputs(column, load, top_load)
    top = top_distribution(column.m, load)[None, :] * top_load
    out = _run(column, top, np.ones(1), None)
    friction = math.sin(column.phi_rad) * out["walls"][0, 0].sum(axis=-1)
    return BaseCurve(column, top_load, out["vertical"][0, 0], friction, out["tension"][0, 0])


def _check_inputs(column: Column2D, load: str, top_load: float) -> tuple[str, float]:
    if not isinstance(column, Column2D):
        raise TypeError(f"column must be a Column2D; got {type(column).__name__}")
    load = check_choice("load", load, LOADS)
    return load, check_top_load(load, top_load)


def _run(column: Column2D, top: np.ndarray, gravity: np.ndarray,
         keep: np.ndarray | None) -> dict[str, np.ndarray]:
    """One packing (``column`` itself) under the load states ``top``, ``gravity``."""
    out = sweep.run(column, column.radii[None, :], top, gravity, keep)
    bad = out["overflow"][0]
    if (bad >= 0).any():
        layer = int(bad[bad >= 0].min())
        raise sweep.overflow_error(layer, out["tension"][0, :, : layer + 1])
    return out
