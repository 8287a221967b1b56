"""A cylinder of spheres: the 3-D column of section 3.2 as grains, for the 3-D DEM.

The container of :class:`~granpack.meanfield.MeanField3D` (radius R, mean grain radius
r_a, wall friction phi, grain friction eps, eq. 12-20) filled with a given number of
spheres. SI units: m, kg/m^3, m/s^2; angles in degrees.
"""

from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass
from functools import cached_property
from typing import Any

import numpy as np

from .checks import check_int, check_real
from .constants import GLASS_DENSITY, MIN_GRAIN_SIZE, STANDARD_GRAVITY
from .meanfield import MeanField3D

#: Largest relative radius spread: radii lie in r_a [1 - spread, 1 + spread].
MAX_SPREAD = 0.4
#: Most spheres a cylinder holds: hours of work on two cores.
MAX_SPHERES = 100_000
#: Smallest R / r_a: a narrower tube holds one sphere above another, no packing.
MIN_RATIO = 2.0


@dataclass(frozen=True)
class Cylinder:
    """A vertical cylinder of radius ``R`` on a flat base, to be filled with spheres.

    Parameters
    ----------
    R : float
        Container radius, m, in (0, 1].
    r_a : float
        Mean sphere radius, m, in [1e-6, R / 2]: R / r_a at least ``MIN_RATIO``. The
        mean-field model of it (:meth:`meanfield`) needs R / r_a at least 1 + sqrt(3)
        (eq. 18) and refuses a narrower one.
    phi : float
        Wall friction angle, degrees, in [0, 90): grain-wall Coulomb coefficient tan(phi).
    eps : float
        Grain-grain friction angle, degrees, in [0, 90): coefficient tan(eps).
    spheres : int, keyword
        Spheres poured in all, in [1, ``MAX_SPHERES``].
    spread : float, keyword
        Radii uniform in [r_a (1 - spread), r_a (1 + spread)], so their mean is r_a; in
        [0, 0.4]. 0 gives equal spheres.
    density : float, keyword
        Grain material density, kg/m^3 (default 2500, glass), in (0, 1e5].
    seed : int, keyword
        Seed of the radii and of the pouring positions, in [0, 2**63 - 1].
    g : float, keyword
        Gravitational acceleration, m/s^2 (default 9.81), in (0, 100].
    """

    R: float
    r_a: float
    phi: float
    eps: float
    _: KW_ONLY
    spheres: int
    spread: float = 0.0
    density: float = GLASS_DENSITY
    seed: int = 0
    g: float = STANDARD_GRAVITY

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "R", check_real("R", self.R, 0.0, 1.0, lo_open=True, unit="m"))
        set_(self, "r_a", check_real("r_a", self.r_a, MIN_GRAIN_SIZE,
                                     self.R / MIN_RATIO, unit="m (at most R / 2)"))
        set_(self, "phi", check_real("phi", self.phi, 0.0, 90.0, hi_open=True, unit="degrees"))
        set_(self, "eps", check_real("eps", self.eps, 0.0, 90.0, hi_open=True, unit="degrees"))
        set_(self, "spheres", check_int("spheres", self.spheres, 1, MAX_SPHERES))
        set_(self, "spread", check_real("spread", self.spread, 0.0, MAX_SPREAD))
        set_(self, "density", check_real("density", self.density, 0.0, 1e5, lo_open=True,
                                         unit="kg/m^3"))
        set_(self, "seed", check_int("seed", self.seed, 0, 2**63 - 1))
        set_(self, "g", check_real("g", self.g, 0.0, 100.0, lo_open=True, unit="m/s^2"))

    @cached_property
    def radii(self) -> np.ndarray:
        """Radius of each sphere in pouring order, m, shape (spheres,)."""
        if self.spread == 0.0:
            return np.full(self.spheres, self.r_a)
        lo, hi = self.r_a * (1.0 - self.spread), self.r_a * (1.0 + self.spread)
        return np.random.default_rng(self.seed).uniform(lo, hi, self.spheres)

    @cached_property
    def masses(self) -> np.ndarray:
        """Mass of each sphere, kg: density 4/3 pi r^3."""
        return self.density * (4.0 / 3.0) * math.pi * self.radii**3

    @property
    def weight(self) -> float:
        """Weight of all the spheres, N."""
        return float(self.masses.sum() * self.g)

    @property
    def base_area(self) -> float:
        """Area of the base, m^2: pi R^2. Base pressure = base load / area."""
        return math.pi * self.R**2

    def meanfield(self, **kwargs: Any) -> MeanField3D:
        """The 3-D mean-field model (eq. 12-20) of this container and grain size.

        Keywords go to :class:`MeanField3D` (theta, k_r, k_n, rho, approx); g is the
        cylinder's.
        """
        if "g" in kwargs:
            raise TypeError(f"meanfield takes g from the cylinder (g = {self.g:g} m/s^2); "
                            f"make the Cylinder with g={kwargs['g']!r} instead")
        return MeanField3D(self.R, self.r_a, self.phi, self.eps, g=self.g, **kwargs)
