"""The 2-D column: layers, radii, stacking angles and particle positions (paper section 3.1).

Conventions (docs/model.md section 1):

- Layers are numbered 0..n-1 from the top here (the paper's 1..n). Even layers hold
  ``m`` particles and touch no wall; odd layers hold ``m + 1`` and their two end
  particles are the border particles that lean on the walls.
- Centres of neighbours in a layer are ``2 r_m`` apart; neighbouring layers are offset
  by ``r_m``. The left wall is at ``x = 0``, the right one at ``x = 2 (m + 1) r_m``.
- The base under the bottom layer acts as one more layer of the same stacking, with a
  radius drawn like the others, so ``radii`` has ``layers + 1`` entries and the last
  one is the base's. Heights ``y`` are measured up from the centres of that base layer.
- The stacking angle of row ``i`` (the contacts between layer ``i`` and ``i + 1``)
  satisfies ``cos(theta_i) = r_m / (r_i + r_{i+1})``: 60 degrees for equal radii.
"""

from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass
from functools import cached_property

import numpy as np

from .checks import ModelLimitError, check_int, check_real, shown
from .constants import GLASS_DENSITY, MIN_GRAIN_SIZE, STANDARD_GRAVITY

#: Largest relative radius spread: below 0.5 every pair of neighbouring layers still
#: meets (r_i + r_{i+1} > r_m); 0.4 keeps stacking angles above 44 degrees.
MAX_SPREAD = 0.4
MAX_M = 100_000
#: Angles closer than this to a limit of the model count as on it, degrees: a stacking
#: angle of 60 degrees comes out of arccos as 60 + 1e-14, and phi = 60 must still be
#: refused against it.
LIMIT_TOLERANCE = 1e-9
MAX_LAYERS = 10_000_000


def check_limits(theta_min: float, theta_max: float, eps: float, phi: float) -> None:
    """Refuse stacking angles and friction at or past the limits of the model, degrees.

    The one statement of the limits (docs/model.md section 1), for a column, for each
    packing of an ensemble and for the 3-D model's mean angle alike.

    Raises
    ------
    ModelLimitError
        If ``theta_max + eps >= 90`` (to within ``LIMIT_TOLERANCE``): the two supports
        of an internal particle become parallel (eq. 7's divisor sin(gamma3 + gamma4 +
        2 eps) vanishes); or if ``phi >= theta_min + eps``: a border particle would pass
        a negative force on (eq. 5's sin(theta_i + eps - phi), eq. 11's p <= 0).
    """
    if theta_max + eps >= 90.0 - LIMIT_TOLERANCE:
        raise ModelLimitError(
            f"theta + eps must stay below 90 degrees (the supports of a particle become "
            f"parallel); this packing has theta up to {theta_max:.6g} degrees, so eps "
            f"must be below {90.0 - theta_max:.6g}; got eps = {shown(eps, 90.0 - theta_max)}"
        )
    low = theta_min + eps
    if phi >= low - LIMIT_TOLERANCE:
        raise ModelLimitError(
            f"phi must stay below theta + eps = {low:.6g} degrees (else a border particle "
            f"pulls on its neighbour, eq. 5); got phi = {shown(phi, low)}"
        )


@dataclass(frozen=True)
class Column2D:
    """A staggered column of discs between two walls, layer by layer.

    Parameters
    ----------
    m : int
        Particles in the narrow (even) layers, in [1, 100000]; the wide layers hold m + 1.
    layers : int
        Number of layers n, in [1, 1e7].
    phi : float
        Wall friction angle, degrees, in [0, 90); also below theta + eps (see ``check``).
    eps : float
        Internal (interparticle) friction angle, degrees, in [0, 90); theta + eps < 90.
    r_m : float, keyword
        Half the distance between neighbouring centres in a layer, m (default 7.5 mm,
        the paper's example), in [1e-6, 1].
    spread : float, keyword
        Relative radius range: layer radii are ``r_m (1 - spread u)`` with ``u``
        uniform in [0, 1), one draw per layer; in [0, 0.4]. 0 gives equal radii.
    seed : int, keyword
        Seed of the generator that draws the radii, in [0, 2**63 - 1].
    density : float, keyword
        Particle material density, kg/m^3 (default 2500, glass), in (0, 1e5].
    thickness : float or None, keyword
        Disc thickness, m; None (default) takes the nominal diameter 2 r_m, so a disc
        weighs as a glass cylinder the size of a bead. In [1e-6, 10].
    g : float, keyword
        Gravitational acceleration, m/s^2 (default 9.81), in [0, 100]. 0 gives the
        weightless column of the paper's eq. (1)-(3).
    """

    m: int
    layers: int
    phi: float
    eps: float
    _: KW_ONLY
    r_m: float = 7.5e-3
    spread: float = 0.0
    seed: int = 0
    density: float = GLASS_DENSITY
    thickness: float | None = None
    g: float = STANDARD_GRAVITY

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "m", check_int("m", self.m, 1, MAX_M))
        set_(self, "layers", check_int("layers", self.layers, 1, MAX_LAYERS))
        set_(self, "phi", check_real("phi", self.phi, 0.0, 90.0, hi_open=True, unit="degrees"))
        set_(self, "eps", check_real("eps", self.eps, 0.0, 90.0, hi_open=True, unit="degrees"))
        set_(self, "r_m", check_real("r_m", self.r_m, MIN_GRAIN_SIZE, 1.0, unit="m"))
        set_(self, "spread", check_real("spread", self.spread, 0.0, MAX_SPREAD))
        set_(self, "seed", check_int("seed", self.seed, 0, 2**63 - 1))
        set_(
            self,
            "density",
            check_real("density", self.density, 0.0, 1e5, lo_open=True, unit="kg/m^3"),
        )
        if self.thickness is not None:
            set_(
                self,
                "thickness",
                check_real("thickness", self.thickness, MIN_GRAIN_SIZE, 10.0, unit="m"),
            )
        set_(self, "g", check_real("g", self.g, 0.0, 100.0, unit="m/s^2"))
        self.check()

    # -- the limits of the model (docs/model.md section 1, "Where the model stops") --------

    def check(self) -> None:
        """Refuse a packing at or past the limits of the model.

        Raises
        ------
        ModelLimitError
            If some row's ``theta_i + eps`` reaches 90 degrees or ``phi`` reaches it
            (:func:`check_limits`).
        """
        limits = self.limits()
        check_limits(limits["theta_min"], limits["theta_max"], self.eps, self.phi)

    def limits(self) -> dict[str, float]:
        """The model's limits for this packing, degrees (docs/model.md section 1).

        ``theta_min`` and ``theta_max``, the flattest and steepest stacking angles;
        ``eps_max = 90 - theta_max`` (theta + eps < 90 at the steepest contact, eq. 7)
        and ``phi_max = theta_min + eps`` (phi < theta + eps at the flattest, eq. 5):
        the bounds :func:`check_limits` holds eps and phi strictly below.
        """
        theta = np.degrees(self.theta)
        lo, hi = float(theta.min()), float(theta.max())
        return {"theta_min": lo, "theta_max": hi, "eps_max": 90.0 - hi,
                "phi_max": lo + self.eps}

    # -- derived geometry ------------------------------------------------------------------

    @property
    def phi_rad(self) -> float:
        """Wall friction angle, radians."""
        return math.radians(self.phi)

    @property
    def eps_rad(self) -> float:
        """Internal friction angle, radians."""
        return math.radians(self.eps)

    @property
    def disc_thickness(self) -> float:
        """Disc thickness used for weights, m."""
        return 2.0 * self.r_m if self.thickness is None else self.thickness

    @property
    def width(self) -> float:
        """Distance between the walls, m: 2 (m + 1) r_m."""
        return 2.0 * (self.m + 1) * self.r_m

    @property
    def base_area(self) -> float:
        """Area of the base, m^2: width times disc thickness. Base pressure = load / area."""
        return self.width * self.disc_thickness

    @property
    def contacts_per_row(self) -> int:
        """Contacts between two neighbouring layers: 2 m."""
        return 2 * self.m

    @cached_property
    def radii(self) -> np.ndarray:
        """Radius of each layer's particles, m, shape (layers + 1,); the last is the base's."""
        n = self.layers + 1
        if self.spread == 0.0:
            return np.full(n, self.r_m)
        u = np.random.default_rng(self.seed).random(n)
        return self.r_m * (1.0 - self.spread * u)

    @cached_property
    def theta(self) -> np.ndarray:
        """Stacking angle of each row of contacts, radians, shape (layers,)."""
        r = self.radii
        return np.arccos(self.r_m / (r[:-1] + r[1:]))

    @cached_property
    def counts(self) -> np.ndarray:
        """Particles in each layer, shape (layers,): m on even layers, m + 1 on odd ones."""
        return self.m + (np.arange(self.layers) % 2)

    @cached_property
    def particle_weights(self) -> np.ndarray:
        """Weight of one particle of each layer, N, shape (layers,)."""
        r = self.radii[:-1]
        return self.density * math.pi * r**2 * self.disc_thickness * self.g

    @cached_property
    def weights(self) -> np.ndarray:
        """Weight of each layer, N, shape (layers,)."""
        return self.counts * self.particle_weights

    @cached_property
    def heights(self) -> np.ndarray:
        """Height of each layer's centres above the base layer's centres, m, shape (layers,)."""
        r = self.radii
        rise = (r[:-1] + r[1:]) * np.sin(self.theta)
        return np.cumsum(rise[::-1])[::-1]

    @property
    def height(self) -> float:
        """Height of the top of the column above the base layer's centres, m."""
        return float(self.heights[0] + self.radii[0])

    @cached_property
    def depths(self) -> np.ndarray:
        """Depth of the bottom of each layer below the top of the column, m, (layers,):
        ``height - (heights - radii[:-1])``, 2 r_0 for the top layer. The depth at which
        ``base_pressure[i]`` of a network is the pressure on a base under layer i.

        Geometric, unlike the slab's depth rule (``granpack.slab``), which places each
        row by the mass above it.
        """
        return self.height - (self.heights - self.radii[:-1])

    @property
    def contact_grid(self) -> tuple[float, float, float, float]:
        """The rectangle ``(x, y, width, height)``, m, that holds the contacts as a grid
        of ``layers`` rows and 2m columns, one cell per contact.

        Contact c of every row has its midpoint at ``x = (c + 1.5) r_m``: the centre of
        cell c when 2m cells of width r_m run from ``x = r_m`` to ``(2m + 1) r_m``. The
        rows span ``y`` from the base layer's centres (0) up to the top layer's
        (``heights[0]``), row 0 at the top.
        """
        return (self.r_m, 0.0, self.contacts_per_row * self.r_m, float(self.heights[0]))

    def layer_x(self, i: int) -> np.ndarray:
        """Centres of layer ``i``'s particles, m from the left wall."""
        count = self.m + (i % 2)
        return self.r_m * (2.0 * np.arange(count) + 2.0 - (i % 2))

    @cached_property
    def particles(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Every particle as flat arrays ``(x, y, radius, layer)``: m, m, m and index.

        Layers run from the top; within a layer, particles run left to right.
        """
        layer = np.repeat(np.arange(self.layers), self.counts)
        starts = np.concatenate(([0], np.cumsum(self.counts)[:-1]))
        j = np.arange(layer.size) - starts[layer]
        odd = layer % 2
        x = self.r_m * (2.0 * j + 2.0 - odd)
        return x, self.heights[layer], self.radii[layer], layer

    def contact_ends(self) -> tuple[np.ndarray, np.ndarray]:
        """Which particles each contact joins, as indices within their layers, (layers, 2m).

        Returns ``(upper, lower)``: contact ``c`` of row ``i`` joins particle ``upper[i, c]``
        of layer ``i`` to particle ``lower[i, c]`` of layer ``i + 1`` (the base layer for
        the last row). Under an even layer contact c joins c // 2 to (c + 1) // 2; under
        an odd layer (c + 1) // 2 to c // 2.
        """
        c = np.arange(2 * self.m)
        odd = (np.arange(self.layers) % 2)[:, None].astype(bool)
        upper = np.where(odd, (c + 1) // 2, c // 2)
        lower = np.where(odd, c // 2, (c + 1) // 2)
        return upper, lower

    def contact_segments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """End points of every contact as arrays of shape (layers, 2m): ``x0, y0, x1, y1``, m.

        Row ``i`` holds the contacts under layer ``i``, left to right; ``(x0, y0)`` is the
        upper particle's centre, ``(x1, y1)`` the lower one's. Under the bottom layer the
        lower ends are the centres of the base layer, at height 0.
        """
        upper, lower = self.contact_ends()
        odd = (np.arange(self.layers) % 2)[:, None]
        x0 = self.r_m * (2.0 * upper + 2.0 - odd)
        x1 = self.r_m * (2.0 * lower + 1.0 + odd)
        y_lower = np.append(self.heights[1:], 0.0)
        shape = upper.shape
        y0 = np.broadcast_to(self.heights[:, None], shape)
        y1 = np.broadcast_to(y_lower[:, None], shape)
        return x0, y0, x1, y1
