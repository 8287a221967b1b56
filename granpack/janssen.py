"""Janssen (1895): the continuum reference for the silo effect (docs/model.md section 3).

A column of bulk density ``rho`` whose wall carries a friction ``mu_w`` times the lateral
pressure ``K sigma_v`` obeys ``d sigma_v / dz = rho g - mu_w K sigma_v / L`` with ``L`` the
hydraulic radius (section area over wetted perimeter): ``D / 4`` for a cylinder of
diameter ``D``, ``W / 2`` for a 2-D slab of width ``W`` between two walls. With a top
surcharge ``P0`` and ``x = mu_w K z / L``,

    sigma_v(z) = rho g z (1 - exp(-x)) / x + P0 exp(-x),

which saturates at ``rho g L / (mu_w K)``: linear in the diameter with no intercept, where
the discrete model's eq. (19) ``P_n = A R + B r_a`` has the particle-size term ``B r_a``.

SI units throughout: m, kg/m^3, Pa, m/s^2; angles of the K helpers in degrees.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from .checks import check_array, check_choice, check_real
from .constants import STANDARD_GRAVITY

GEOMETRIES = ("cylinder", "slab")

#: Largest lateral pressure ratio accepted. Janssen's filling state lies between the
#: active and the at-rest state, both K <= 1; EN 1991-4 raises the at-rest value by
#: 1.1, so 1.1 (its value at eps = 0) is the largest K either helper below returns.
K_MAX = 1.1

_MAX_DENSITY = 1e5  # kg/m^3, well above any bulk solid
_MAX_SIZE = 1e3  # m, diameter or width
_MAX_G = 100.0  # m/s^2

# Golden-section settings of fit_janssen_k: a geometric scan finds the basin of the
# least-squares minimum, the golden section then narrows it to rounding.
_SCAN_POINTS = 257
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
_FIT_RTOL = 1e-13
_FIT_MAXITER = 200


def _hydraulic_radius(size: float, geometry: str) -> float:
    # Section area over wetted perimeter: pi D^2/4 / (pi D) for a cylinder; per unit
    # depth W / 2 for a slab, whose two walls both carry friction.
    return size / 4.0 if geometry == "cylinder" else size / 2.0


def _check_geometry_inputs(
    D: object, rho: object, mu_w: object, geometry: object, g: object, *, mu_positive: bool
) -> tuple[float, float, float, str, float]:
    geom = check_choice("geometry", geometry, GEOMETRIES)
    size = check_real("D", D, 0.0, _MAX_SIZE, lo_open=True, unit="m")
    density = check_real("rho", rho, 0.0, _MAX_DENSITY, lo_open=True, unit="kg/m^3")
    mu = check_real("mu_w", mu_w, 0.0, math.inf, lo_open=mu_positive, hi_open=True)
    grav = check_real("g", g, 0.0, _MAX_G, unit="m/s^2")
    return size, density, mu, geom, grav


def _check_k(K: object) -> float:
    return check_real("K", K, 0.0, K_MAX, lo_open=True)


def _sigma(
    z: np.ndarray, L: float, rho: float, mu: float, K: float, P0: float, g: float
) -> np.ndarray:
    """Janssen's sigma_v for validated inputs; may hold inf where the inputs overflow."""
    c = mu * K
    with np.errstate(over="ignore", under="ignore", invalid="ignore", divide="ignore"):
        # z * c first, then / L: z = 0 then gives x = 0 even when c / L would overflow.
        x = z * c / L
        small = x <= 1.0
        # Below x = 1: rho g z * (-expm1(-x) / x), exact hydrostatics at x = 0 (no 0/0)
        # and full precision for tiny x. Above: the saturation form, finite for any x.
        ratio = np.divide(-np.expm1(-x), x, out=np.ones_like(x), where=x > 0.0)
        hydro = rho * g * z * ratio
        if c > 0.0:
            sat = (rho * g * (L / c)) * -np.expm1(-x)
        else:
            sat = hydro
        return np.where(small, hydro, sat) + P0 * np.exp(-x)


def _finite_or_raise(result: np.ndarray, what: str) -> None:
    if not np.all(np.isfinite(result)):
        raise ValueError(f"{what} overflows double precision: the inputs are too large")


def janssen_pressure(
    z: npt.ArrayLike,
    D: float,
    rho: float,
    mu_w: float,
    K: float,
    P0: float = 0.0,
    geometry: str = "cylinder",
    *,
    g: float = STANDARD_GRAVITY,
) -> float | np.ndarray:
    """Vertical pressure at depth ``z`` in a Janssen silo (docs/model.md section 3).

    ``sigma_v = (rho g L / (mu_w K)) (1 - exp(-x)) + P0 exp(-x)`` with
    ``x = mu_w K z / L``, ``L = D / 4`` (cylinder) or ``W / 2`` (slab). It is evaluated as
    ``rho g z (-expm1(-x) / x) + P0 exp(-x)``, so ``mu_w = 0`` gives exactly the
    hydrostatic ``rho g z + P0`` and large ``x`` stays finite. This is the continuum
    counterpart of the discrete closed form, eq. (13)-(15) of the paper.

    Parameters
    ----------
    z : float or array_like
        Depth below the top surface, m, each in [0, inf).
    D : float
        Cylinder diameter, or for ``geometry="slab"`` the slab width W, m, in (0, 1000].
    rho : float
        Bulk density, kg/m^3, in (0, 1e5].
    mu_w : float
        Wall friction coefficient tan(phi), in [0, inf); 0 is the frictionless wall.
    K : float
        Lateral pressure ratio sigma_h / sigma_v, in (0, 1.1] (see ``K_MAX``).
    P0 : float
        Surcharge on the top surface, Pa, in [0, inf).
    geometry : {"cylinder", "slab"}
        Section shape.
    g : float, keyword
        Gravitational acceleration, m/s^2 (default 9.81), in [0, 100].

    Returns
    -------
    float or ndarray
        sigma_v in Pa, a float for scalar ``z``, else an array shaped like ``z``.

    Raises
    ------
    TypeError, ValueError
        A parameter is not a real number or is outside its range (the message names it),
        or the result would overflow double precision.
    """
    size, density, mu, geom, grav = _check_geometry_inputs(
        D, rho, mu_w, geometry, g, mu_positive=False
    )
    k = _check_k(K)
    top = check_real("P0", P0, 0.0, math.inf, hi_open=True, unit="Pa")
    depth = check_array("z", z, 0.0, unit="m")
    sigma = _sigma(depth, _hydraulic_radius(size, geom), density, mu, k, top, grav)
    _finite_or_raise(sigma, "janssen_pressure")
    return float(sigma) if depth.ndim == 0 else sigma


def janssen_saturation(
    D: float,
    rho: float,
    mu_w: float,
    K: float,
    geometry: str = "cylinder",
    *,
    g: float = STANDARD_GRAVITY,
) -> float:
    """Janssen's saturation pressure, the limit of ``janssen_pressure`` as z -> inf.

    ``rho g D / (4 mu_w K)`` for a cylinder, ``rho g W / (2 mu_w K)`` for a slab
    (docs/model.md section 3): linear in D with no intercept, unlike the discrete model's
    eq. (19) ``P_n = A R + B r_a``.

    Parameters
    ----------
    D : float
        Cylinder diameter, or for ``geometry="slab"`` the slab width W, m, in (0, 1000].
    rho : float
        Bulk density, kg/m^3, in (0, 1e5].
    mu_w : float
        Wall friction coefficient tan(phi), in (0, inf): without wall friction the
        pressure never saturates.
    K : float
        Lateral pressure ratio, in (0, 1.1].
    geometry : {"cylinder", "slab"}
        Section shape.
    g : float, keyword
        Gravitational acceleration, m/s^2 (default 9.81), in [0, 100].

    Returns
    -------
    float
        Saturation pressure, Pa.

    Raises
    ------
    TypeError, ValueError
        A parameter is not a real number or is outside its range (the message names it),
        or ``mu_w K`` is so small that the result overflows.
    """
    size, density, mu, geom, grav = _check_geometry_inputs(
        D, rho, mu_w, geometry, g, mu_positive=True
    )
    k = _check_k(K)
    with np.errstate(over="ignore", divide="ignore"):
        sat = np.float64(density) * grav * _hydraulic_radius(size, geom) / (mu * k)
    if not math.isfinite(sat):
        raise ValueError("janssen_saturation overflows: mu_w * K is too small; use mu_w > 0")
    return float(sat)


def _check_angle(eps_deg: object) -> float:
    return math.radians(check_real("eps_deg", eps_deg, 0.0, 90.0, hi_open=True, unit="degrees"))


def k_jaky(eps_deg: float) -> float:
    """Jaky's at-rest lateral pressure ratio ``K = 1 - sin(eps)`` (docs/model.md section 3).

    Parameters
    ----------
    eps_deg : float
        Internal friction angle of the grains, degrees, in [0, 90).

    Returns
    -------
    float
        K, dimensionless, in (0, 1].
    """
    x = _check_angle(eps_deg)
    if x < 0.25 * math.pi:  # 1 - sin(x) >= 0.29: nothing cancels (and K(0) is 1 exactly)
        return 1.0 - math.sin(x)
    # Near 90 degrees 1 - sin(x) cancels to 0.0 (at 89.9999999), outside (0, 1] and
    # refused by Janssen; 2 sin^2(pi/4 - x/2) is the same, without the cancellation.
    return 2.0 * math.sin(0.25 * math.pi - 0.5 * x) ** 2


def k_en1991(eps_deg: float) -> float:
    """EN 1991-4 lateral pressure ratio ``K = 1.1 (1 - sin(eps))`` (docs/model.md section 3).

    The code's factor 1.1 on Jaky's value allows for the scatter of the at-rest state.

    Parameters
    ----------
    eps_deg : float
        Internal friction angle of the grains, degrees, in [0, 90).

    Returns
    -------
    float
        K, dimensionless, in (0, 1.1].
    """
    return 1.1 * k_jaky(eps_deg)
