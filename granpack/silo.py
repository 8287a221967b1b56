"""A silo in real units: the model's base pressure beside Janssen's, for a named solid.

For an engineer's what-if: a cylinder of diameter D (m) filled to a height H (m) with a
bulk solid of EN 1991-4 Annex E (Table E.1, shipped as ``granpack/datasets/
en1991_annex_e.csv`` with its source) against a wall of type D1, D2 or D3.

- **Janssen** (docs/model.md section 3), ``p_v(z) = (gamma D / (4 K mu)) (1 - exp(-4 K
  mu z / D))``, with the solid's mean wall friction mu_m for the wall type and two
  lateral pressure ratios: Jaky's ``1 - sin(phi_im)`` from the solid's mean internal
  friction angle, and the standard's own K_m. These are the mean values of the table,
  not the characteristic combinations of the standard's load cases.
- **The model** (eq. 12-15, ``MeanField3D``): the same container and wall friction
  (phi = atan(mu_m)), grains of a given diameter and the grain-to-grain friction angle
  eps. eps is the friction of one contact between two grains; phi_im of the table is
  the friction angle of the bulk, which also holds the grains' interlocking, and is not
  eps (the model's theta + eps < 90 degrees would refuse wheat's 30 degrees outright
  for equal discs). The model's pressure is defined at whole layers; its depths are
  those layers', r_m / k_n apart.

Pressures in Pa, depths in m; the bulk density is the solid's upper unit weight over g
unless given.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from .checks import check_choice, check_int, check_real
from .constants import STANDARD_GRAVITY
from .data import DATASETS
from .janssen import janssen_pressure, janssen_saturation
from .meanfield import MeanField3D

WALL_TYPES = ("D1", "D2", "D3")
#: What each wall type is (EN 1991-4 Table 4.1).
WALL_NAMES = {"D1": "low friction (polished, e.g. stainless steel)",
              "D2": "smooth (mild carbon steel, smooth concrete)",
              "D3": "rough (rough concrete, corroded steel)"}
_KN = 1e3  # N per kN


@dataclass(frozen=True)
class BulkSolid:
    """One row of EN 1991-4 Table E.1: unit weights in N/m^3, angles in degrees."""

    name: str
    gamma_lower: float
    gamma_upper: float
    repose: float
    phi_im: float
    a_phi: float
    K_m: float
    a_K: float
    mu_m: dict[str, float]
    a_mu: float
    C_op: float

    @property
    def K_jaky(self) -> float:
        """Jaky's lateral pressure ratio 1 - sin(phi_im)."""
        return 1.0 - math.sin(math.radians(self.phi_im))

    def bulk_density(self, g: float = STANDARD_GRAVITY) -> float:
        """The upper unit weight as a density, kg/m^3 (g in m/s^2)."""
        return self.gamma_upper / g


@cache
def bulk_solids() -> dict[str, BulkSolid]:
    """The solids of EN 1991-4 Table E.1 shipped with granpack, by name."""
    path = DATASETS / "en1991_annex_e.csv"
    with path.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(ln for ln in fh if ln.strip() and not ln.startswith("#")))
    out = {}
    for row in rows:
        value = {k: float(v) for k, v in row.items() if k != "solid"}
        out[row["solid"]] = BulkSolid(
            name=row["solid"], gamma_lower=value["gamma_l_kN_m3"] * _KN,
            gamma_upper=value["gamma_u_kN_m3"] * _KN, repose=value["phi_r_deg"],
            phi_im=value["phi_im_deg"], a_phi=value["a_phi"], K_m=value["K_m"],
            a_K=value["a_K"], mu_m={w: value[f"mu_m_{w}"] for w in WALL_TYPES},
            a_mu=value["a_mu"], C_op=value["C_op"],
        )
    return out


@dataclass(frozen=True)
class SiloPressures:
    """Vertical pressure against depth in one silo, three ways.

    Attributes
    ----------
    depth : (points,)
        Depths below the top surface, m: whole layers of the model's stacking.
    model, janssen_jaky, janssen_en : (points,)
        The model's base pressure of a fill that deep (eq. 12 closed form over the
        section), and Janssen's with K from Jaky and with the standard's K_m, Pa.
    frictionless : (points,)
        rho g depth, Pa: what the floor would carry with no wall friction (mu_w -> 0 of
        every curve), as under a fluid of the bulk density.
    saturation_model, saturation_jaky, saturation_en : float
        Their limits for an endless fill, Pa (eq. 15 and Janssen's).
    solid, wall, mu_w, phi, eps, rho, D, grain_diameter, layer_height
        The inputs as used: the solid, the wall type, its friction coefficient and
        angle (degrees), eps (degrees), the bulk density (kg/m^3), the diameter, the
        grain diameter and one layer's height (m).
    """

    depth: np.ndarray
    model: np.ndarray
    janssen_jaky: np.ndarray
    janssen_en: np.ndarray
    frictionless: np.ndarray
    saturation_model: float
    saturation_jaky: float
    saturation_en: float
    solid: BulkSolid
    wall: str
    mu_w: float
    phi: float
    eps: float
    rho: float
    D: float
    grain_diameter: float
    layer_height: float


def silo_pressures(D: float, height: float, solid: str = "wheat", wall: str = "D2", *,
                   grain_diameter: float = 5e-3, eps: float = 15.0,
                   rho: float | None = None, points: int = 201,
                   g: float = STANDARD_GRAVITY) -> SiloPressures:
    """The model's vertical pressure and Janssen's in a cylindrical silo.

    Parameters
    ----------
    D : float
        Inner diameter, m, in (0, 100].
    height : float
        Fill height, m, in (0, 200].
    solid : str
        A solid of EN 1991-4 Table E.1 (``bulk_solids()``): "default solid", "wheat",
        "maize", "sand" or "cement".
    wall : {"D1", "D2", "D3"}
        Wall type (module docstring); sets mu_m.
    grain_diameter : float, keyword
        Diameter of one grain, m, in (0, 0.1]; the container must be at least about
        2.7 grain diameters wide (eq. 18).
    eps : float, keyword
        Grain-to-grain friction angle, degrees, in [0, 30) (theta + eps < 90 for the
        model's equal-disc stacking, theta = 60).
    rho : float or None, keyword
        Bulk density, kg/m^3, in (0, 1e5]; None takes the solid's upper unit weight / g.
    points : int, keyword
        Depths from the top to the fill height, in [2, 10000].
    g : float, keyword
        Gravitational acceleration, m/s^2, in (0, 100].
    """
    D = check_real("D", D, 0.0, 100.0, lo_open=True, unit="m")
    height = check_real("height", height, 0.0, 200.0, lo_open=True, unit="m")
    solids = bulk_solids()
    solid = check_choice("solid", solid, tuple(solids))
    wall = check_choice("wall", wall, WALL_TYPES)
    d = check_real("grain_diameter", grain_diameter, 0.0, 0.1, lo_open=True, unit="m")
    eps = check_real("eps", eps, 0.0, 30.0, hi_open=True, unit="degrees")
    points = check_int("points", points, 2, 10_000)
    g = check_real("g", g, 0.0, 100.0, lo_open=True, unit="m/s^2")
    bulk = solids[solid]
    rho = bulk.bulk_density(g) if rho is None else check_real(
        "rho", rho, 0.0, 1e5, lo_open=True, unit="kg/m^3")
    mu = bulk.mu_m[wall]
    phi = math.degrees(math.atan(mu))
    model = MeanField3D(D / 2.0, d / 2.0, phi, eps, rho=rho, g=g)
    layer = model.r_m / model.k_n
    layers = np.unique(np.round(np.linspace(0.0, height, points) / layer))
    depth = layers * layer
    janssen = {K: np.asarray(janssen_pressure(depth, D, rho, mu, K, g=g))
               for K in (bulk.K_jaky, bulk.K_m)}
    # Every wall of the table has friction (mu_m > 0), so every curve saturates.
    sat = (model.saturation_pressure,
           *(janssen_saturation(D, rho, mu, K, g=g) for K in (bulk.K_jaky, bulk.K_m)))
    return SiloPressures(depth, model.pressure(layers), janssen[bulk.K_jaky],
                         janssen[bulk.K_m], rho * g * depth, *sat, solid=bulk, wall=wall,
                         mu_w=mu, phi=phi, eps=eps, rho=rho, D=D, grain_diameter=d,
                         layer_height=layer)
