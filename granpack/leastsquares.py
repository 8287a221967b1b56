"""The result of a fit and the least-squares machinery the fits share.

``granpack.fitting`` fits the network, the 3-D mean field and Janssen's K; this module
holds what they have in common: the :class:`Fit` they return, the checks of their
inputs and bounds, the standard errors from the Jacobian, and the one call of
``scipy.optimize.least_squares`` (see ``granpack.fitting`` for the method).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.optimize import least_squares

from .checks import ModelLimitError, check_choice, check_real
from .constants import STANDARD_GRAVITY
from .geometry import Column2D
from .janssen import janssen_pressure, janssen_saturation
from .meanfield import MeanField3D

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
K_SCAN = 17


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


def check_vary(vary: object, allowed: tuple[str, ...]) -> tuple[str, ...]:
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


def check_bounds(bounds: object, vary: tuple[str, ...], lo: float, hi: float,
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


def check_points(x_name: str, x: np.ndarray, y_name: str, y: np.ndarray,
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


def check_fills(fills: object, layers: int) -> np.ndarray:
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


def angle_box(vary: tuple[str, ...], user: dict[str, tuple[float, float]], phi: float,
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


def check_corners(box: dict[str, tuple[float, float]], phi: float, eps: float,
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


def ratio_note(phi: float, eps: float, theta: float) -> str:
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


#: Residuals up to this size keep their squares, and sums of many, inside double
#: precision (1.8e308).
_SQUARES_SAFE = 1e100


def least_squares_fit(kind: str, residual: Callable[[np.ndarray], np.ndarray],
                   names: tuple[str, ...], start: dict[str, float],
                   box: dict[str, tuple[float, float]], x: np.ndarray, data: np.ndarray,
                   unit: str, model: Callable[[np.ndarray], object],
                   notes: Callable[[object], list[str]] | None = None) -> Fit:
    lo = np.array([box[n][0] for n in names])
    hi = np.array([box[n][1] for n in names])
    x0 = np.clip([start[n] for n in names], lo, hi)
    calls = [0]
    # Residuals in the data's own scale where their squares would leave double precision:
    # of data near 1e200 they overflowed the cost to inf, which trf took for converged at
    # its start, and the rms to inf. The standard errors do not change with it (J and the
    # residuals scale alike); elsewhere the scale is 1, for trf's gradient tolerance is
    # absolute and stopped sooner on a rescaled problem.
    largest = max(float(np.max(np.abs(data), initial=0.0)),
                  float(np.max(np.abs(residual(x0)), initial=0.0)))
    scale = largest if _SQUARES_SAFE < largest < math.inf else 1.0

    def counted(x: np.ndarray) -> np.ndarray:
        calls[0] += 1
        return residual(x) / scale

    res = least_squares(counted, x0, bounds=(lo, hi), method="trf", jac="3-point",
                        x_scale="jac",
                        ftol=_TOL, xtol=_TOL, gtol=_TOL)
    fitted = model(res.x)
    scaled = np.asarray(res.fun, dtype=float)
    fun = scaled * scale
    stderr, corr, undetermined = _errors(np.atleast_2d(res.jac), scaled, names)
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
        rms=scale * float(math.sqrt(np.mean(scaled**2))),
        unit=unit,
        model=fitted,
        success=bool(res.success),
        message=str(res.message),
        nfev=calls[0],
        notes=tuple(said),
    )


