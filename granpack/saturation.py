"""Saturation pressure against container diameter (the paper's Fig. 7), as lines.

Eq. (19), ``P_n = A R + B r_a``, is a straight line in the diameter D = 2 R for given
grains (an identity with the exact delta of eq. 18, tested in tests/test_meanfield.py),
so its two ends draw it: the narrowest container eq. (18) accepts and the widest one
asked for. Janssen's saturation ``rho g D / (4 mu_w K)`` is a line through the origin.
Fig. 7 is a line chart of this 3-D formula, not a 3-D picture.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .checks import check_int, check_real
from .constants import MIN_GRAIN_SIZE
from .data import SaturationData
from .fitting import Fit, fit_meanfield3d
from .geometry import Column2D
from .janssen import janssen_saturation, k_jaky
from .meanfield import MeanField3D, narrowest_radius

#: The grains of Li et al. 2010: 3 mm and 5 mm beads (diameters), as mean radii r_a, m.
GRAIN_RADII = {"3 mm grains": 1.5e-3, "5 mm grains": 2.5e-3}
#: Widest container of the default view, m: the experiments span 21 to 104 mm.
DEFAULT_MAX_DIAMETER = 0.11
#: Points along a fitted line of :func:`fit_wall_friction`.
FIT_POINTS = 24


@dataclass(frozen=True)
class SaturationLine:
    """Eq. (19) for one grain size: diameters (m) and saturation pressures (Pa) of its
    two ends, and the point of the container ``R = r_ratio r_a`` asked for."""

    label: str
    r_a: float
    diameter: np.ndarray
    pressure: np.ndarray
    at_diameter: float
    at_pressure: float


@dataclass(frozen=True)
class SaturationView:
    """The model's lines, Janssen's line (diameter m, pressure Pa, K from Jaky), the
    coefficient B of eq. (20) (Pa/m, of the last grain size: it does not depend on r_a)
    and a sentence on what B means. Without wall friction there is nothing to draw:
    ``lines`` is empty, B is None and ``note`` says why."""

    lines: tuple[SaturationLine, ...]
    janssen_diameter: np.ndarray
    janssen_pressure: np.ndarray
    B: float | None
    note: str


NO_SATURATION = ("no saturation without wall friction (φ = 0): the base pressure grows "
                 "without bound, in the model and in Janssen's formula alike")


def saturation_lines(column: Column2D, r_ratio: float,
                     grain_radii: Mapping[str, float] | None = None,
                     D_max: float = DEFAULT_MAX_DIAMETER) -> SaturationView:
    """Fig. 7 for the friction and stacking of ``column`` (``MeanField3D.from_column``).

    ``r_ratio`` is R / r_a of the container to mark, in (1, 1000]; ``grain_radii`` maps a
    label to a mean grain radius r_a, m (default :data:`GRAIN_RADII`); ``D_max`` is the
    widest diameter drawn, m, in (0, 100], widened to hold the marked containers.
    Raises ModelLimitError (the model's own message) if the marked container is narrower
    than eq. (18) allows.
    """
    r_ratio = check_real("r_ratio", r_ratio, 1.0, 1000.0, lo_open=True)
    D_max = check_real("D_max", D_max, 0.0, 100.0, lo_open=True, unit="m")
    if grain_radii is not None and not (isinstance(grain_radii, Mapping) and grain_radii):
        kind = ValueError if isinstance(grain_radii, Mapping) else TypeError
        raise kind(f"grain_radii must map at least one label to a mean grain radius, m; "
                   f"got {grain_radii!r}")
    radii = {label: check_real(f"grain_radii[{label!r}]", r_a, MIN_GRAIN_SIZE, 1e3, unit="m")
             for label, r_a in (GRAIN_RADII if grain_radii is None else grain_radii).items()}
    # The marked containers are refused here if eq. (18) refuses them, friction or not.
    marked = {label: MeanField3D.from_column(column, r_ratio * r_a, r_a)
              for label, r_a in radii.items()}
    if column.phi == 0.0:
        return SaturationView((), np.zeros(0), np.zeros(0), None, NO_SATURATION)
    d_max = max(D_max, 1.05 * 2.0 * r_ratio * max(radii.values()))
    lines = []
    for label, at in marked.items():
        d = np.array([2.0 * narrowest_radius(at.r_a, at.r_m), d_max])
        p = np.array([MeanField3D.from_column(column, x / 2.0, at.r_a).saturation_pressure
                      for x in d])
        lines.append(SaturationLine(label, at.r_a, d, p, 2.0 * at.R, at.saturation_pressure))
    d = np.array([min(line.diameter[0] for line in lines), d_max])
    k, mu = k_jaky(column.eps), math.tan(column.phi_rad)
    janssen = np.array([janssen_saturation(x, at.rho, mu, k, g=at.g) for x in d])
    b = at.coefficients[1]
    trend = "rises" if b > 0 else "falls" if b < 0 else "does not change"
    note = f"model Pₙ = A R + B r_a: B = {b / 1e3:+.1f} kPa/m, Pₙ {trend} with grain size"
    return SaturationView(tuple(lines), d, janssen, b, note)


def model_over_points(data: SaturationData, phi: float = 15.0, eps: float = 15.0, *,
                      r_a: float | None = None, **kwargs: Any) -> np.ndarray:
    """Eq. (19)'s saturation pressure over each measured one, (rows,).

    The honest measure of the paper's validation: with the paper's example friction
    (phi = eps = 15 degrees), a 1500 kg/m^3 bulk and equal discs, eq. (19) lies 2.1 to
    3.6 times above the Li 2010 points and, with 1.5 mm grains, 2.0 to 2.4 times above
    Liu 2009's. ``data`` is a ``granpack.data.SaturationData``; ``r_a`` (m) is the mean
    grain radius, taken from the data's particle sizes (diameters) unless given (Liu
    2009 gives none); other keywords go to :class:`MeanField3D`.
    """
    if r_a is None:
        if data.particle_size_m is None:
            raise ValueError(f"{data.source} gives no particle size: pass r_a, m")
        radii = data.particle_size_m / 2.0
    else:
        radii = np.full(len(data), check_real("r_a", r_a, 0.0, 1.0, lo_open=True, unit="m"))
    model = [MeanField3D(d / 2.0, a, phi, eps, **kwargs).saturation_pressure
             for d, a in zip(data.diameter_m, radii, strict=True)]
    return np.asarray(model) / data.pressure_pa


@dataclass(frozen=True)
class FrictionFit:
    """Eq. (19) with the wall friction fitted to measured saturation pressures.

    ``phi`` is the fitted wall friction angle and ``eps`` the internal one held, degrees;
    ``rms`` the root-mean-square misfit, Pa; ``diameter`` (m) runs evenly over the
    data's diameters and ``pressure`` (Pa) is eq. (19) there with the fitted phi;
    ``fit`` is the whole least-squares result (``granpack.fitting.Fit``).
    """

    phi: float
    eps: float
    rms: float
    diameter: np.ndarray
    pressure: np.ndarray
    fit: Fit


def fit_wall_friction(data: SaturationData, *, r_a: float, eps: float = 15.0,
                      phi: float = 15.0, points: int = FIT_POINTS) -> FrictionFit:
    """Fit phi of eq. (19) (the 3-D model's saturation, eq. 15 with eq. 18) to ``data``.

    ``data`` is a ``granpack.data.SaturationData`` (its ``diameter_m`` and
    ``pressure_pa``); ``r_a`` the mean grain radius, m, in (0, 1); ``eps`` the internal
    friction held, degrees; ``phi`` the starting wall friction, degrees (default: the
    paper's 15 for both); ``points`` the points along the fitted line, in [2, 10000].
    The fitted angle is an effective parameter: how far the model must be pushed to
    pass through the points (``fitting.fit_meanfield3d``).
    """
    r_a = check_real("r_a", r_a, 0.0, 1.0, lo_open=True, unit="m")
    points = check_int("points", points, 2, 10_000)
    fit = fit_meanfield3d(data.diameter_m, data.pressure_pa, r_a=r_a, vary="phi", phi=phi,
                          eps=eps)
    fitted = fit.params["phi"]
    d = np.linspace(data.diameter_m.min(), data.diameter_m.max(), points)
    p = np.array([MeanField3D(x / 2.0, r_a, fitted, eps).saturation_pressure for x in d])
    return FrictionFit(fitted, float(eps), fit.rms, d, p, fit)
