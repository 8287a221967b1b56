"""Effective parameters: the friction angles (or Janssen's K) that best fit a measured curve.

Three fits share one result, :class:`Fit`, and one minimiser,
``scipy.optimize.least_squares`` (trust-region reflective, inside box bounds):

- :func:`fit_network`: phi and/or eps of the 2-D network (eq. 5, 7) to a base-load curve,
  base load (N) against the fill height in layers (the paper's Fig. 4 and 5).
- :func:`fit_meanfield3d`: phi and/or eps of the 3-D mean field to saturation pressures
  (Pa) against the container diameter (eq. 15 with eq. 18, i.e. eq. 19-20): the
  paper's comparison with Li et al. 2010 and Liu et al. 2009 (section 3.3).
- :func:`fit_janssen`: Janssen's lateral pressure ratio K to a pressure-depth curve
  (docs/model.md section 3).

A fitted angle is an *effective* parameter: the value with which the model reproduces
the data best, which need not be the friction angle measured on the material.

The search stays strictly inside the model's limits (docs/model.md section 1, "Where the
model stops"): phi < theta + eps and theta + eps < 90 degrees. Default bounds keep a
margin of ``LIMIT_MARGIN`` degrees from them; bounds a caller gives are refused if any
corner of their box lies on or past a limit, so the search never steps past one. (A
network whose tension overflows double precision is still refused mid-search, by the
network's own ModelLimitError; nothing is caught.)

Uncertainty. Standard errors come from the Jacobian J of the residuals at the optimum,
``cov = (J^T J)^-1 s^2`` with ``s^2 = sum(residual^2) / (points - parameters)``. They are
local (linearised) errors and assume the optimum lies inside the bounds; ``at_bound``
names any parameter that ended on a bound. When J^T J is singular (a parameter does not
change the curve, e.g. phi for a column one layer deep) or there are no more points
than parameters, the errors are not determined: ``Fit.determined`` is False and
``stderr`` and ``correlation`` are None rather than inf or nan.

phi and eps together. Where every row has the same stacking angle theta (the network of
equal discs, and the 3-D mean field always) the model holds the two angles only in
``tan(phi) / tan(theta + eps) = 1 - p`` (eq. 11): the data fix that ratio, not the pair,
and the fit reports it as not determined, with the ratio in ``notes``. With a radius
spread each row has its own theta and the pair is determined, if strongly correlated.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.optimize import least_squares

from .constants import STANDARD_GRAVITY
from .geometry import Column2D
from .janssen import GEOMETRIES, K_MAX, janssen_pressure, janssen_saturation
from .meanfield import MeanField3D
from .network import base_curve
from .validation import ModelLimitError, check_array, check_choice, check_real

#: The angles a fit may vary, degrees.
ANGLES = ("phi", "eps")
#: Distance kept from the model's limits by the default bounds, degrees.
LIMIT_MARGIN = 1e-4
#: Smallest K searched: a lower bound of 0 is open, since K = 0 would carry no load to
#: the wall at all and ``janssen_pressure`` refuses it.
K_FLOOR = 1e-6
#: Largest number of points fitted.
MAX_POINTS = 100_000
#: Keywords of MeanField3D that ``fit_meanfield3d`` passes on unchanged.
MEANFIELD_KEYWORDS = ("theta", "k_r", "k_n", "rho", "g")

# Termination tolerances of least_squares (relative); well above rounding, so that
# exact data converge to their parameters to ~1e-10 without stalling.
_TOL = 1e-12
# J^T J counts as singular below this ratio of smallest to largest singular value of J:
# J is a finite-difference (3-point) Jacobian, good to ~1e-10 relative, and a curve that
# depends on one combination of two parameters gives ~1e-10 here, a real fit > 1e-4.
_RANK_RTOL = 1e-6
# An optimum this close to a bound, relative to the box's width, is on it.
_BOUND_RTOL = 1e-8
# Starting points scanned for K (geometric): Janssen's curve responds to K relatively.
_K_SCAN = 17


@dataclass(frozen=True)
class JanssenModel:
    """Janssen's silo with a fitted K: what :func:`fit_janssen` returns as ``Fit.model``.

    Attributes
    ----------
    width : float
        Cylinder diameter D, or slab width W, m.
    rho : float
        Bulk density, kg/m^3.
    mu_w : float
        Wall friction coefficient.
    K : float
        Lateral pressure ratio, in (0, 1.1].
    P0 : float
        Top surcharge, Pa.
    geometry : {"cylinder", "slab"}
        Section shape.
    g : float
        Gravitational acceleration, m/s^2.
    """

    width: float
    rho: float
    mu_w: float
    K: float
    P0: float = 0.0
    geometry: str = "cylinder"
    g: float = STANDARD_GRAVITY

    def pressure(self, z: npt.ArrayLike) -> float | np.ndarray:
        """Vertical pressure at depth ``z`` (m), Pa: ``janssen.janssen_pressure``."""
        return janssen_pressure(z, self.width, self.rho, self.mu_w, self.K, self.P0,
                                self.geometry, g=self.g)

    @property
    def saturation(self) -> float:
        """Saturation pressure ``rho g L / (mu_w K)``, Pa (``janssen.janssen_saturation``)."""
        return janssen_saturation(self.width, self.rho, self.mu_w, self.K, self.geometry,
                                  g=self.g)


@dataclass(frozen=True, eq=False)
class Fit:
    """The result of :func:`fit_network`, :func:`fit_meanfield3d` or :func:`fit_janssen`.

    Attributes
    ----------
    kind : {"network", "meanfield3d", "janssen"}
        Which fit made it.
    params : dict
        Fitted value of each varied parameter: "phi", "eps" in degrees, "K" (no unit).
    stderr : dict or None
        Standard error of each fitted parameter, same units, from ``(J^T J)^-1 s^2``;
        None when not ``determined``.
    correlation : float or None
        Correlation coefficient of the two fitted parameters (in [-1, 1]; near +-1 the
        data fix only a combination of them); None for one parameter or when not
        ``determined``.
    determined : bool
        False when the errors cannot be computed: J^T J is singular to rounding (a
        parameter leaves the curve unchanged) or there are no more points than parameters.
    at_bound : tuple of str
        The parameters that ended on a bound of the search; their best value may lie
        outside it, and their stderr is not meaningful.
    bounds : dict
        The box searched, name -> (lo, hi), units as ``params``.
    x : ndarray
        Where the data are: fills (layers), diameters (m) or depths (m).
    data : ndarray
        The measured values fitted, ``unit``.
    curve : ndarray
        The fitted model at ``x``, ``unit``.
    residuals : ndarray
        ``curve - data``, ``unit``.
    rms : float
        Root-mean-square residual, ``unit``.
    unit : str
        "N" (network base load) or "Pa" (pressures).
    model : Column2D, MeanField3D or JanssenModel
        The fitted model: the Column2D of ``max(x)`` layers (network); the MeanField3D of
        the widest container (``dataclasses.replace(model, R=D / 2)`` gives any other);
        the :class:`JanssenModel`.
    success : bool
        Whether least_squares met a convergence criterion.
    message : str
        least_squares' account of how it stopped.
    nfev : int
        Evaluations of the model curve, the finite-difference (3-point) Jacobian's included.
    notes : tuple of str
        Anything the numbers alone do not say (a bound reached, tension in the fitted
        network, the errors not determined).
    """

    kind: str
    params: dict[str, float]
    stderr: dict[str, float] | None
    correlation: float | None
    determined: bool
    at_bound: tuple[str, ...]
    bounds: dict[str, tuple[float, float]]
    x: np.ndarray
    data: np.ndarray
    curve: np.ndarray
    residuals: np.ndarray
    rms: float
    unit: str
    model: Column2D | MeanField3D | JanssenModel
    success: bool
    message: str
    nfev: int
    notes: tuple[str, ...] = ()


# -- input checks ----------------------------------------------------------------------------


def _check_vary(vary: object, allowed: tuple[str, ...]) -> tuple[str, ...]:
    names = (vary,) if isinstance(vary, str) else vary
    if not isinstance(names, Iterable):
        raise TypeError(f"vary must name one or more of {allowed}; got {vary!r}")
    names = tuple(names)
    if not names:
        raise ValueError(f"vary must name at least one of {allowed}; got {vary!r}")
    for name in names:
        check_choice("vary", name, allowed)
    if len(set(names)) != len(names):
        raise ValueError(f"vary must not repeat a parameter; got {names}")
    # A fixed order, so that params, stderr and correlation do not depend on the caller's.
    return tuple(a for a in allowed if a in names)


def _check_bounds(bounds: object, vary: tuple[str, ...], lo: float, hi: float,
                  unit: str) -> dict[str, tuple[float, float]]:
    if bounds is None:
        return {}
    if not isinstance(bounds, Mapping):
        raise TypeError(f"bounds must map a parameter name to (lo, hi); got {bounds!r}")
    out = {}
    for name, pair in bounds.items():
        if name not in vary:
            raise ValueError(
                f"bounds names {name!r}, which is not varied; vary is {vary}"
            )
        if isinstance(pair, str | bytes) or not isinstance(pair, Iterable) or len(
                tuple(pair)) != 2:
            raise TypeError(f"bounds[{name!r}] must be a pair (lo, hi); got {pair!r}")
        a, b = (check_real(f"bounds[{name!r}]", v, lo, hi, hi_open=True, unit=unit)
                for v in pair)
        if not a < b:
            raise ValueError(f"bounds[{name!r}] must have lo < hi; got ({a:g}, {b:g})")
        out[name] = (a, b)
    return out


def _check_points(x_name: str, x: np.ndarray, y_name: str, y: np.ndarray,
                  parameters: int) -> None:
    if x.ndim != 1 or x.shape != y.shape:
        raise ValueError(
            f"{x_name} and {y_name} must be 1-D of equal length; got shapes {x.shape} and "
            f"{y.shape}"
        )
    if not parameters <= x.size <= MAX_POINTS:
        raise ValueError(
            f"{x_name} must hold between {parameters} (one per fitted parameter) and "
            f"{MAX_POINTS} points; got {x.size}"
        )


def _check_fills(fills: object, layers: int) -> np.ndarray:
    arr = np.asarray(fills)
    if arr.dtype == bool or arr.dtype.kind not in "iuf":
        raise TypeError(f"fills must be whole numbers of layers in [1, {layers}]; got {fills!r}")
    values = arr.astype(float)
    if not np.all(np.isfinite(values)) or np.any(values != np.round(values)):
        raise ValueError(f"fills must be whole numbers of layers in [1, {layers}]; got {fills!r}")
    if values.size and (values.min() < 1 or values.max() > layers):
        raise ValueError(
            f"fills must lie in [1, {layers}] (the column's layers); got "
            f"{values.min():g} .. {values.max():g}"
        )
    return values.astype(np.int64)


# -- the angle box -----------------------------------------------------------------------------


def _angle_box(vary: tuple[str, ...], user: dict[str, tuple[float, float]], phi: float,
               eps: float, theta_min: float, theta_max: float,
               phi_floor: float) -> dict[str, tuple[float, float]]:
    """The search box of (phi, eps), degrees: the caller's, or one just inside the limits.

    phi < theta_min + eps (eq. 5) and eps < 90 - theta_max (eq. 7). eps is set first:
    its lower end fixes how high phi may go.
    """
    box = dict(user)
    if "eps" in vary and "eps" not in box:
        # The largest phi the box must admit: the fixed one, or the caller's upper bound.
        phi_top = box["phi"][1] if "phi" in box else (None if "phi" in vary else phi)
        e_lo = 0.0 if phi_top is None else max(0.0, phi_top - theta_min + LIMIT_MARGIN)
        box["eps"] = (e_lo, 90.0 - theta_max - LIMIT_MARGIN)
    if "phi" in vary and "phi" not in box:
        e_lo = box["eps"][0] if "eps" in box else eps
        box["phi"] = (phi_floor, theta_min + e_lo - LIMIT_MARGIN)
    for name, (a, b) in box.items():
        if not a < b:
            raise ModelLimitError(
                f"no room to vary {name} inside the model's limits (phi < theta + eps, "
                f"theta + eps < 90 degrees): its range would be ({a:g}, {b:g}) degrees"
            )
    return box


def _check_corners(box: dict[str, tuple[float, float]], phi: float, eps: float,
                   build: Callable[[float, float], object]) -> None:
    """Build the model at every corner of the box; refuse the box if a corner fails.

    The limits are linear in (phi, eps), so a box whose corners are inside lies inside.
    """
    phis = box.get("phi", (phi, phi))
    epss = box.get("eps", (eps, eps))
    for p in phis:
        for e in epss:
            try:
                build(p, e)
            except ModelLimitError as exc:
                raise ModelLimitError(
                    f"bounds reach a limit of the model at phi = {p:g}, eps = {e:g} degrees: "
                    f"{exc}"
                ) from exc


# -- least squares and its errors --------------------------------------------------------------


def _errors(jac: np.ndarray, residual: np.ndarray, names: tuple[str, ...]
            ) -> tuple[dict[str, float] | None, float | None, str]:
    """Standard errors and correlation from the Jacobian at the optimum, or None and the
    reason ("" when determined) if there are no degrees of freedom or J^T J is singular."""
    points, p = jac.shape
    if points <= p:
        return None, None, (f"there are no more points ({points}) than fitted parameters "
                            f"({p}): the standard errors are not determined")
    s = np.linalg.svd(jac, compute_uv=False) if np.all(np.isfinite(jac)) else np.zeros(p)
    singular = (f"J^T J is singular to the Jacobian's precision: the curve does not change "
                f"with {names[0]} at these points" if p == 1 else
                f"J^T J is singular to the Jacobian's precision: the data fix only a "
                f"combination of {names}")
    if s[0] == 0.0 or s[-1] <= s[0] * _RANK_RTOL:
        return None, None, f"{singular}; the standard errors are not determined"
    _, s, vt = np.linalg.svd(jac, full_matrices=False)
    with np.errstate(over="ignore", invalid="ignore"):
        cov = (vt.T / s**2) @ vt  # (J^T J)^-1
        var = np.diag(cov) * (float(np.dot(residual, residual)) / (points - p))
    if not np.all(np.isfinite(cov)) or not np.all(np.isfinite(var)):
        return None, None, f"{singular}; the standard errors are not determined"
    stderr = {n: float(math.sqrt(v)) for n, v in zip(names, var, strict=True)}
    corr = None
    if p == 2:
        corr = float(np.clip(cov[0, 1] / math.sqrt(cov[0, 0] * cov[1, 1]), -1.0, 1.0))
    return stderr, corr, ""


def _ratio_note(phi: float, eps: float, theta: float) -> str:
    """Why phi and eps cannot both be fitted when every row has one stacking angle.

    Eq. (5) and (7) with equal angles, and eq. (11)-(15), involve phi and eps only through
    t = tan(phi) / tan(theta + eps) = 1 - p: internal particles pass on their load
    whatever eps (alpha + beta = 1 for equal angles), border ones in proportion
    (1 - t) / (1 + t), their weight 1 / (1 + t).
    """
    t = math.tan(math.radians(phi)) / math.tan(math.radians(theta + eps))
    return (f"with one stacking angle (theta = {theta:.6g} degrees) the model depends on phi "
            f"and eps only through tan(phi) / tan(theta + eps) = 1 - p (eq. 11): the fit "
            f"fixes that ratio, {t:.8g}, not the two angles; fix one of them")


def _frozen(values: np.ndarray) -> np.ndarray:
    arr = np.array(values, dtype=float)
    arr.setflags(write=False)
    return arr


def _least_squares(kind: str, residual: Callable[[np.ndarray], np.ndarray],
                   names: tuple[str, ...], start: dict[str, float],
                   box: dict[str, tuple[float, float]], x: np.ndarray, data: np.ndarray,
                   unit: str, model: Callable[[np.ndarray], object],
                   notes: Callable[[object], list[str]] | None = None) -> Fit:
    lo = np.array([box[n][0] for n in names])
    hi = np.array([box[n][1] for n in names])
    x0 = np.clip([start[n] for n in names], lo, hi)
    calls = [0]

    def counted(x: np.ndarray) -> np.ndarray:
        calls[0] += 1
        return residual(x)

    res = least_squares(counted, x0, bounds=(lo, hi), method="trf", jac="3-point",
                        x_scale="jac",
                        ftol=_TOL, xtol=_TOL, gtol=_TOL)
    fitted = model(res.x)
    fun = np.asarray(res.fun, dtype=float)
    stderr, corr, undetermined = _errors(np.atleast_2d(res.jac), fun, names)
    # trf keeps its iterates strictly inside the box: an optimum on a bound comes back a
    # hair inside it, so "on a bound" is within _BOUND_RTOL of the box's width.
    near = np.minimum(res.x - lo, hi - res.x) <= _BOUND_RTOL * (hi - lo)
    at_bound = tuple(n for n, a, b in zip(names, res.active_mask, near, strict=True)
                     if a != 0 or b)
    said = [] if notes is None else notes(fitted)
    if at_bound:
        said.append(f"{', '.join(at_bound)} ended on a bound of the search "
                    f"{ {n: box[n] for n in at_bound} }: the best value may lie beyond it")
    if undetermined:
        said.append(undetermined)
    if not res.success:
        said.append(f"least_squares did not converge: {res.message}")
    return Fit(
        kind=kind,
        params={n: float(v) for n, v in zip(names, res.x, strict=True)},
        stderr=stderr,
        correlation=corr,
        determined=not undetermined,
        at_bound=at_bound,
        bounds={n: box[n] for n in names},
        x=_frozen(x),
        data=_frozen(data),
        curve=_frozen(data + fun),
        residuals=_frozen(fun),
        rms=float(math.sqrt(np.mean(fun**2))),
        unit=unit,
        model=fitted,
        success=bool(res.success),
        message=str(res.message),
        nfev=calls[0],
        notes=tuple(said),
    )


# -- the three fits ------------------------------------------------------------------------


def fit_network(
    fills: npt.ArrayLike,
    base_load: npt.ArrayLike,
    column: Column2D,
    *,
    vary: str | Iterable[str] = ("phi",),
    bounds: Mapping[str, tuple[float, float]] | None = None,
    load: str = "none",
    top_load: float = 0.0,
) -> Fit:
    """Fit phi and/or eps of the 2-D network to a measured base-load curve.

    The model value at fill n is the vertical load under layer n of the column, i.e. the
    base load of a column n layers deep (eq. 5 and 7 swept top-down, docs/model.md
    section 1): ``base_curve(column_with_params, load, top_load).vertical_load[n - 1]``.
    One sweep of a column of ``max(fills)`` layers gives every fill; with radius spread,
    its radii are the first ones of ``column`` (same seed), so each fill sees the same
    packing as in ``column`` itself.

    Parameters
    ----------
    fills : array_like of int
        Column heights, layers, each in [1, column.layers]; repeats allowed.
    base_load : array_like
        Measured base load at each fill, N, each finite and >= 0.
    column : Column2D
        The packing: m, radii (r_m, spread, seed), density, thickness, g. Its phi and eps
        are the starting values of the varied angles and the values of the others.
    vary : str or sequence of {"phi", "eps"}
        The angles fitted (default phi alone).
    bounds : mapping or None
        name -> (lo, hi), degrees, for any varied angle. Default: phi in
        [0, theta_min + eps) and eps in [0, 90 - theta_max), each kept ``LIMIT_MARGIN``
        inside the limit (with both varied, phi stays below theta_min + the lower end of
        eps). A given box must lie strictly inside the limits at all its corners.
    load : {"none", "uniform", "point"}
        How the external load sits on the top particles (as ``solve_network``).
    top_load : float
        Total external load, N, in [0, 1e12]; 0 for ``load="none"``.

    Returns
    -------
    Fit
        ``params`` in degrees, ``curve`` and ``rms`` in N, ``model`` the fitted Column2D
        of ``max(fills)`` layers, ``x`` the fills.

    Raises
    ------
    TypeError, ValueError
        A parameter is not of the right kind or outside its range (the message names it):
        an unknown name in ``vary`` or ``bounds``, fills outside [1, column.layers],
        lengths that differ, nan or inf, fewer points than fitted parameters.
    ModelLimitError
        The bounds reach a limit of the model, or there is no room inside the limits.
    """
    if not isinstance(column, Column2D):
        raise TypeError(f"column must be a Column2D; got {type(column).__name__}")
    names = _check_vary(vary, ANGLES)
    user = _check_bounds(bounds, names, 0.0, 90.0, "degrees")
    n = _check_fills(fills, column.layers)
    target = check_array("base_load", base_load, 0.0, unit="N")
    _check_points("fills", n, "base_load", target, len(names))
    base = dataclasses.replace(column, layers=int(n.max()))
    theta = np.degrees(base.theta)
    box = _angle_box(names, user, column.phi, column.eps, float(theta.min()),
                     float(theta.max()), 0.0)
    _check_corners(box, column.phi, column.eps,
                   lambda p, e: dataclasses.replace(base, phi=p, eps=e))
    base_curve(base, load, top_load)  # refuses a bad load before the search
    rows = n - 1

    def build(x: np.ndarray) -> Column2D:
        return dataclasses.replace(base, **{k: float(v) for k, v in zip(names, x, strict=True)})

    def residual(x: np.ndarray) -> np.ndarray:
        return base_curve(build(x), load, top_load).vertical_load[rows] - target

    def notes(fitted: Column2D) -> list[str]:
        said = []
        if len(names) == 2 and float(np.ptp(theta)) == 0.0:
            said.append(_ratio_note(fitted.phi, fitted.eps, float(theta[0])))
        pulled = np.flatnonzero(base_curve(fitted, load, top_load).tension_rows)
        if pulled.size:
            said.append(f"the fitted network has contacts in tension from layer "
                        f"{pulled[0] + 1} on ({pulled.size} rows): a cohesionless packing "
                        f"would open there")
        return said

    start = {"phi": column.phi, "eps": column.eps}
    return _least_squares("network", residual, names, start, box, n.astype(float), target,
                          "N", build, notes)


def fit_meanfield3d(
    D: npt.ArrayLike,
    pressure: npt.ArrayLike,
    *,
    r_a: float,
    vary: str | Iterable[str] = ("phi",),
    phi: float = 15.0,
    eps: float = 15.0,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    approx: bool = False,
    **meanfield_kwargs: float,
) -> Fit:
    """Fit phi and/or eps of the 3-D mean field to saturation pressures against diameter.

    The model is ``MeanField3D(R=D / 2, r_a, phi, eps, approx=approx,
    **meanfield_kwargs).saturation_pressure``: eq. (15) with the border rate of eq. (18),
    i.e. ``P_n = A R + B r_a`` (eq. 19-20). Works on ``granpack.data.li2010().select(3)``
    (``diameter_m``, ``pressure_pa``), ``granpack.data.liu2009()`` or a user's points.

    Parameters
    ----------
    D : array_like
        Container diameters, m, each in (0, 2000]; every one wide enough for eq. (18),
        ``(D / 2 - r_a) / r_m >= sqrt(3)`` (``R / r_m`` with ``approx=True``).
    pressure : array_like
        Measured saturation pressures, Pa, each finite and >= 0, one per diameter.
    r_a : float, keyword
        Mean particle radius, m (half the particle size), in (0, 1000).
    vary : str or sequence of {"phi", "eps"}
        The angles fitted (default phi alone).
    phi, eps : float
        Wall and internal friction angles, degrees: starting values of the varied ones,
        fixed values of the others.
    bounds : mapping or None
        name -> (lo, hi), degrees. Default: phi in (0, theta + eps) (phi = 0 has no
        saturation, eq. 15) and eps in [0, 90 - theta), kept ``LIMIT_MARGIN`` inside.
    approx : bool
        The paper's delta = R / r_m in eq. (18) instead of (R - r_a) / r_m.
    **meanfield_kwargs
        ``theta`` (degrees), ``k_r``, ``k_n``, ``rho`` (kg/m^3), ``g`` (m/s^2), passed to
        :class:`MeanField3D` unchanged.

    Returns
    -------
    Fit
        ``params`` in degrees, ``curve`` and ``rms`` in Pa, ``x`` the diameters (m),
        ``model`` the fitted MeanField3D of the widest container.

    Raises
    ------
    TypeError, ValueError
        A parameter is not of the right kind or outside its range (the message names it).
    ModelLimitError
        A container is too narrow for eq. (18), or the bounds reach a limit of the model.
    """
    names = _check_vary(vary, ANGLES)
    user = _check_bounds(bounds, names, 0.0, 90.0, "degrees")
    unknown = sorted(set(meanfield_kwargs) - set(MEANFIELD_KEYWORDS))
    if unknown:
        raise TypeError(
            f"fit_meanfield3d passes only {MEANFIELD_KEYWORDS} on to MeanField3D; got "
            f"{', '.join(unknown)}"
        )
    diameters = check_array("D", D, 0.0, 2e3, lo_open=True, unit="m")
    target = check_array("pressure", pressure, 0.0, unit="Pa")
    _check_points("D", diameters, "pressure", target, len(names))
    radius = check_real("r_a", r_a, 0.0, 1e3, lo_open=True, hi_open=True, unit="m")
    phi = check_real("phi", phi, 0.0, 90.0, hi_open=True, unit="degrees")
    eps = check_real("eps", eps, 0.0, 90.0, hi_open=True, unit="degrees")
    theta = check_real("theta", meanfield_kwargs.get("theta", 60.0), 0.0, 90.0,
                       lo_open=True, hi_open=True, unit="degrees")
    widest = float(diameters.max())

    def one(D_m: float, p: float, e: float) -> MeanField3D:
        return MeanField3D(D_m / 2.0, radius, p, e, approx=approx, **meanfield_kwargs)

    box = _angle_box(names, user, phi, eps, theta, theta, LIMIT_MARGIN)
    # Saturation needs phi > 0 as well: a corner is checked for a finite P_sat too.
    _check_corners(box, phi, eps, lambda p, e: one(widest, p, e).saturation_pressure)
    start = {"phi": phi, "eps": eps}
    p0, e0 = (float(np.clip(start[k], *box[k])) if k in box else start[k] for k in ANGLES)
    for i, d in enumerate(diameters):  # the containers' own limit (eq. 18), by name
        try:
            one(float(d), p0, e0)
        except ModelLimitError as exc:
            raise ModelLimitError(f"D[{i}] = {d:g} m: {exc}") from exc

    def build(x: np.ndarray, D_m: float = widest) -> MeanField3D:
        values = dict(start, **{k: float(v) for k, v in zip(names, x, strict=True)})
        return one(D_m, values["phi"], values["eps"])

    def residual(x: np.ndarray) -> np.ndarray:
        model = np.array([build(x, float(d)).saturation_pressure for d in diameters])
        return model - target

    def notes(fitted: MeanField3D) -> list[str]:
        return [_ratio_note(fitted.phi, fitted.eps, theta)] if len(names) == 2 else []

    return _least_squares("meanfield3d", residual, names, start, box, diameters, target,
                          "Pa", build, notes)


def fit_janssen(
    depth: npt.ArrayLike,
    pressure: npt.ArrayLike,
    *,
    width: float,
    rho: float,
    mu_w: float,
    P0: float = 0.0,
    geometry: str = "cylinder",
    g: float = STANDARD_GRAVITY,
    bounds: tuple[float, float] = (0.0, K_MAX),
) -> Fit:
    """Fit Janssen's lateral pressure ratio K to a pressure-depth curve.

    Least squares of ``janssen_pressure(depth, width, rho, mu_w, K, P0, geometry) -
    pressure`` over K (docs/model.md section 3). A geometric scan of 17 values picks the
    starting K; least_squares then converges from it. The residual tells how closely the
    continuum can mimic a curve of the discrete model (eq. 12-15) at best.

    Parameters
    ----------
    depth : array_like
        Depths below the top surface, m, each in [0, inf); at least one above 0.
    pressure : array_like
        Vertical pressures there, Pa, each finite and >= 0; same shape as ``depth``.
    width : float, keyword
        Cylinder diameter D, or for ``geometry="slab"`` the slab width W, m, in (0, 1000].
    rho : float, keyword
        Bulk density, kg/m^3, in (0, 1e5].
    mu_w : float, keyword
        Wall friction coefficient, in (0, inf): at 0 the curve does not depend on K.
    P0 : float
        Top surcharge, Pa, in [0, inf).
    geometry : {"cylinder", "slab"}
        Section shape.
    g : float
        Gravitational acceleration, m/s^2, in [0, 100]; g and P0 not both 0.
    bounds : (float, float)
        The K searched, 0 <= lo < hi <= 1.1. A lower bound of 0 is open: the search
        starts at ``K_FLOOR`` = 1e-6.

    Returns
    -------
    Fit
        ``params["K"]``, ``curve`` and ``rms`` in Pa, ``x`` the depths (m), ``model`` a
        :class:`JanssenModel`; ``at_bound == ("K",)`` if K ended on a bound.

    Raises
    ------
    TypeError, ValueError
        A parameter is not a real number or is outside its range (the message names it),
        ``depth`` and ``pressure`` differ in shape, no depth is above 0, or the curve does
        not depend on K (g and P0 both 0).
    """
    geom = check_choice("geometry", geometry, GEOMETRIES)
    size = check_real("width", width, 0.0, 1e3, lo_open=True, unit="m")
    density = check_real("rho", rho, 0.0, 1e5, lo_open=True, unit="kg/m^3")
    mu = check_real("mu_w", mu_w, 0.0, math.inf, lo_open=True, hi_open=True)
    top = check_real("P0", P0, 0.0, math.inf, hi_open=True, unit="Pa")
    grav = check_real("g", g, 0.0, 100.0, unit="m/s^2")
    if isinstance(bounds, str | bytes) or not isinstance(bounds, Iterable) or len(
            tuple(bounds)) != 2:
        raise TypeError(f"bounds must be a pair (lo, hi) of K; got {bounds!r}")
    lo, hi = tuple(bounds)
    lo = check_real("bounds[0]", lo, 0.0, K_MAX, hi_open=True)
    hi = check_real("bounds[1]", hi, 0.0, K_MAX, lo_open=True)
    if not lo < hi:
        raise ValueError(f"bounds must have lo < hi, in [0, {K_MAX:g}]; got ({lo:g}, {hi:g})")
    lo = max(lo, K_FLOOR)
    if not lo < hi:
        raise ValueError(f"bounds[1] must be above K_FLOOR = {K_FLOOR:g}; got {hi:g}")
    z = check_array("depth", depth, 0.0, unit="m")
    target = check_array("pressure", pressure, 0.0, unit="Pa")
    if z.shape != target.shape:
        raise ValueError(
            f"depth and pressure must have the same shape; got {z.shape} and {target.shape}"
        )
    z, target = np.ravel(z), np.ravel(target)
    _check_points("depth", z, "pressure", target, 1)
    if not np.any(z > 0.0):
        raise ValueError("depth must hold at least one depth above 0 m: at z = 0 K has no effect")
    if grav == 0.0 and top == 0.0:
        raise ValueError("g and P0 are both 0: the pressure is 0 at every depth for any K")

    def build(x: np.ndarray) -> JanssenModel:
        return JanssenModel(size, density, mu, float(x[0]), top, geom, grav)

    def residual(x: np.ndarray) -> np.ndarray:
        return np.asarray(build(x).pressure(z)) - target

    scan = np.geomspace(lo, hi, _K_SCAN)
    costs = [float(np.dot(r, r)) for r in (residual(np.array([k])) for k in scan)]
    start = {"K": float(scan[int(np.argmin(costs))])}
    return _least_squares("janssen", residual, ("K",), start, {"K": (lo, hi)}, z, target,
                          "Pa", build)
