"""The 3-D mean-field model: recursion, closed form, border rate and saturation (eq. 11-20).

Each layer carries the vertical load Q_i spread evenly over its N_T particles. The
border particles, a fraction eta of them, pass their share on attenuated by p q and
their weight by q (eq. 10-11); the internal ones pass theirs unchanged. Hence eq. (12):

    Q_{i+1} = (1 - (1 - p q) eta) Q_i + (1 - (1 - q) eta) Mc g,

with Mc = rho S r_m / k_n the mass of one layer (S the section, r_m / k_n the height of
one layer). Its closed form, derived from eq. (12) itself (the paper's eq. 13-14 carry
an exponent k_n H / r_m - 1 in the sum that does not match the recursion), is

    Q_n = a^n Q_0 + b Mc g (1 - a^n) / (1 - a),   a = 1 - (1 - p q) eta, b = 1 - (1 - q) eta,

evaluated through log1p / expm1 so that it keeps its digits for eta -> 0 and n -> 1e6.
"""

from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass
from typing import Any

import numpy as np

from .checks import ModelLimitError, check_int, check_real
from .constants import GLASS_BULK_DENSITY, MIN_GRAIN_SIZE, STANDARD_GRAVITY
from .geometry import Column2D, check_limits

SQRT3 = math.sqrt(3.0)


def attenuation(theta: float, eps: float, phi: float) -> tuple[float, float]:
    """The attenuation coefficients ``(p, q)`` of eq. (11) for a mean stacking angle.

    Parameters
    ----------
    theta, eps, phi : float
        Stacking angle, internal and wall friction angles, degrees. Needs
        ``theta + eps < 90`` and ``phi < theta + eps``.

    Returns
    -------
    p, q : float
        ``p = 1 - tan(phi) / tan(theta + eps)``, ``q = 1 - tan(phi) / (tan(theta + eps)
        + tan(phi))``; both in (0, 1], and 1 without wall friction.
    """
    theta = check_real("theta", theta, 0.0, 90.0, lo_open=True, hi_open=True, unit="degrees")
    eps = check_real("eps", eps, 0.0, 90.0, hi_open=True, unit="degrees")
    phi = check_real("phi", phi, 0.0, 90.0, hi_open=True, unit="degrees")
    check_limits(theta, theta, eps, phi)
    t, e, f = math.radians(theta), math.radians(eps), math.radians(phi)
    u, v = wall_losses(t, t, e, f)
    return 1.0 - float(u), 1.0 - float(v)


def wall_losses(theta_up: float | np.ndarray, theta_dn: float | np.ndarray, eps: float,
                phi: float) -> tuple[np.ndarray, np.ndarray]:
    """``(1 - p, 1 - q)`` of eq. (11), formed without the cancellation of 1 - p.

    ``theta_up`` is the stacking angle of the row above a border particle (it sets p),
    ``theta_dn`` that of the row below (it sets q); all angles in radians, arrays
    broadcast. ``1 - p = tan(phi) / tan(theta_up + eps)``,
    ``1 - q = tan(phi) / (tan(theta_dn + eps) + tan(phi))``. The one place eq. (11) is
    written: the 3-D model takes one mean angle for both, the 2-D mean field each row's.
    """
    tp = math.tan(phi)
    return tp / np.tan(np.add(theta_up, eps)), tp / (np.tan(np.add(theta_dn, eps)) + tp)


def border_rate(R: float, r_a: float, r_m: float, approx: bool = False) -> float:
    """Border rate eta = N_b / N_T of a layer in a cylinder, eq. (17)-(18).

    Parameters
    ----------
    R : float
        Container radius, m, in (0, 1e3].
    r_a : float
        Mean particle radius, m, in [1e-6, R).
    r_m : float
        Mean nominal radius (half the distance between neighbouring centres), m, in
        [1e-6, 1e3].
    approx : bool
        False: the section filling coefficient delta = (R - r_a) / r_m of eq. (18), with
        which eq. (19)-(20) are exact. True: the paper's approximation delta = R / r_m.

    Returns
    -------
    float
        ``eta = 6 / (sqrt(3) delta + 3)``, in (0, 1].

    Raises
    ------
    ModelLimitError
        If delta < sqrt(3): the container is too narrow for eq. (17) (eta would exceed 1).
    """
    return _border_rate(_delta(R, r_a, r_m, approx))


def _delta(R: float, r_a: float, r_m: float, approx: bool) -> float:
    R = check_real("R", R, 0.0, 1e3, lo_open=True, unit="m")
    r_a = check_real("r_a", r_a, MIN_GRAIN_SIZE, R, hi_open=True, unit="m")
    r_m = check_real("r_m", r_m, MIN_GRAIN_SIZE, 1e3, unit="m")
    if not isinstance(approx, bool):
        raise TypeError(f"approx must be True or False; got {approx!r}")
    delta = R / r_m if approx else (R - r_a) / r_m
    if delta < SQRT3 * (1.0 - 1e-12):  # a container of exactly delta = sqrt(3) may round below
        raise ModelLimitError(
            f"the section filling coefficient delta = {'R' if approx else '(R - r_a)'} / r_m "
            f"must be at least sqrt(3) = 1.732 (else the border rate eta exceeds 1, eq. 18); "
            f"got delta = {delta:.6g}"
        )
    return delta


def narrowest_radius(r_a: float, r_m: float, approx: bool = False) -> float:
    """The smallest container radius eq. (18) accepts, m: delta = sqrt(3).

    ``R = r_a + sqrt(3) r_m`` with the exact delta = (R - r_a) / r_m, ``sqrt(3) r_m``
    with the paper's delta = R / r_m (``approx``); r_a, r_m in m, each in [1e-6, 1e3],
    and R at most 1e3 m (ModelLimitError). Narrower containers would have a border rate
    above 1.
    """
    r_a = check_real("r_a", r_a, MIN_GRAIN_SIZE, 1e3, unit="m")
    r_m = check_real("r_m", r_m, MIN_GRAIN_SIZE, 1e3, unit="m")
    if not isinstance(approx, bool):
        raise TypeError(f"approx must be True or False; got {approx!r}")
    # One ulp wider, so that border_rate accepts the radius returned after rounding.
    R = float(np.nextafter((0.0 if approx else r_a) + SQRT3 * r_m, np.inf))
    if R > 1e3:  # the model's largest container (border_rate, MeanField3D)
        raise ModelLimitError(f"the narrowest container for r_a = {r_a:g} m, r_m = {r_m:g} m "
                              f"is R = {R:.6g} m, past the model's 1000 m")
    return R


def _border_rate(delta: float) -> float:
    return min(1.0, 6.0 / (SQRT3 * delta + 3.0))


def geometric_sum(x: float | np.ndarray, n: float | np.ndarray) -> np.ndarray:
    """``(1 - (1 - x)^n) / x`` for ``0 <= x <= 1``, stable as x -> 0 and for huge n.

    Equals ``sum_{j<n} (1 - x)^j``; its limit n at x = 0 is returned exactly there.
    """
    x, n = np.asarray(x, dtype=float), np.asarray(n, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        log_a = np.log1p(-x)  # -inf at x = 1, where (1 - x)^n = 0 for n >= 1
        out = -np.expm1(n * log_a) / x
    return np.where(x == 0.0, n, np.where(n == 0.0, 0.0, out))


@dataclass(frozen=True)
class MeanField3D:
    """The mean-field column of section 3.2 in a cylinder of radius R.

    Parameters
    ----------
    R : float
        Container radius, m, in (0, 1e3].
    r_a : float
        Mean particle radius, m, in [1e-6, R).
    phi, eps : float
        Wall and internal friction angles, degrees (eq. 11).
    theta : float, keyword
        Mean stacking angle, degrees, in (0, 90); default 60 (equal discs). Without
        ``k_n``, at least 0.2865 degrees, where k_n = 1 / (2 sin theta) reaches 100.
    k_r : float, keyword
        r_m / r_a, the nominal over the mean radius (eq. 20), in (0, 100]; default 1.
    k_n : float or None, keyword
        Layer-height constant: one layer is r_m / k_n high (eq. 13), in (0, 100]. None
        takes the stacking of the 2-D column, k_n = 1 / (2 sin theta).
    rho : float, keyword
        Bulk density of the grains, kg/m^3, in (0, 1e5]; default 1500 (glass beads).
    g : float, keyword
        Gravitational acceleration, m/s^2, in (0, 100]; default 9.81.
    approx : bool, keyword
        Use the paper's delta = R / r_m in the border rate instead of (R - r_a) / r_m.
    """

    R: float
    r_a: float
    phi: float
    eps: float
    _: KW_ONLY
    theta: float = 60.0
    k_r: float = 1.0
    k_n: float | None = None
    rho: float = GLASS_BULK_DENSITY
    g: float = STANDARD_GRAVITY
    approx: bool = False

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "k_r", check_real("k_r", self.k_r, 0.0, 100.0, lo_open=True))
        theta = check_real("theta", self.theta, 0.0, 90.0, lo_open=True, hi_open=True,
                           unit="degrees")
        if self.k_n is None:
            k_n = 0.5 / math.sin(math.radians(theta))
            if k_n > 100.0:  # the bound of k_n below, in the words of what was given
                raise ValueError(
                    f"theta must be at least {math.degrees(math.asin(0.005)):.4g} degrees "
                    f"when k_n is taken from it (k_n = 1 / (2 sin theta) in (0, 100]); "
                    f"got theta = {theta:g}; give k_n to stack flatter")
            set_(self, "k_n", k_n)
        set_(self, "k_n", check_real("k_n", self.k_n, 0.0, 100.0, lo_open=True))
        set_(self, "rho", check_real("rho", self.rho, 0.0, 1e5, lo_open=True, unit="kg/m^3"))
        set_(self, "g", check_real("g", self.g, 0.0, 100.0, lo_open=True, unit="m/s^2"))
        p, q = attenuation(self.theta, self.eps, self.phi)
        r_m = self.k_r * check_real("r_a", self.r_a, MIN_GRAIN_SIZE, 1e3, unit="m")
        eta = border_rate(self.R, self.r_a, r_m, self.approx)
        u, v = (float(x) for x in wall_losses(math.radians(theta), math.radians(theta),
                                              math.radians(self.eps), math.radians(self.phi)))
        # 1 - p q = u + v - u v: keeps its digits for tiny wall friction.
        set_(self, "_derived", (p, q, r_m, eta, u + v - u * v))

    @classmethod
    def from_column(cls, column: Column2D, R: float, r_a: float, **kwargs: Any) -> MeanField3D:
        """The 3-D model with the friction and stacking of a 2-D ``column``.

        phi and eps are the column's (degrees), theta its mean stacking angle and
        ``k_r = r_m / (mean particle radius)``; R and r_a (m) and any other keyword
        (rho, g, approx, k_n) as for the class.
        """
        if not isinstance(column, Column2D):
            raise TypeError(f"column must be a Column2D; got {type(column).__name__}")
        kwargs.setdefault("theta", math.degrees(float(np.mean(column.theta))))
        kwargs.setdefault("k_r", column.r_m / float(np.mean(column.radii)))
        return cls(R, r_a, column.phi, column.eps, **kwargs)

    @property
    def p(self) -> float:
        """Attenuation of the transmitted load at a border particle, eq. (11)."""
        return self._derived[0]

    @property
    def q(self) -> float:
        """Attenuation of a border particle's own weight, eq. (11)."""
        return self._derived[1]

    @property
    def r_m(self) -> float:
        """Mean nominal radius k_r r_a, m."""
        return self._derived[2]

    @property
    def eta(self) -> float:
        """Border rate, eq. (18)."""
        return self._derived[3]

    @property
    def section(self) -> float:
        """Section area S = pi R^2, m^2."""
        return math.pi * self.R**2

    @property
    def layer_weight(self) -> float:
        """Weight of one layer Mc g = rho S (r_m / k_n) g, N (eq. 14)."""
        return self.rho * self.section * self.r_m / self.k_n * self.g

    @property
    def loss(self) -> float:
        """Fraction of the load lost per layer, (1 - p q) eta = 1 - a (eq. 12)."""
        return self._derived[4] * self.eta

    @property
    def weight_gain(self) -> float:
        """Share of a layer's weight passed on, b = 1 - (1 - q) eta (eq. 12)."""
        return 1.0 - (1.0 - self.q) * self.eta

    def load(self, n: int | np.ndarray, top_load: float = 0.0) -> np.ndarray:
        """Base load Q_n under n layers, N: the closed form of eq. (12) (corrected eq. 14).

        ``n`` is a whole number of layers (scalar or array, 0 allowed, up to 1e12);
        ``top_load`` is Q_0 = sum f, N, in [0, 1e12].
        """
        n = _check_layers(n)
        q0 = check_real("top_load", top_load, 0.0, 1e12, unit="N")
        with np.errstate(divide="ignore"):
            a_n = np.exp(n * np.log1p(-self.loss))
        return a_n * q0 + self.weight_gain * self.layer_weight * geometric_sum(self.loss, n)

    def recursion(self, n: int, top_load: float = 0.0) -> np.ndarray:
        """Q_1..Q_n by stepping eq. (12) layer by layer, N, shape (n,).

        Written as Q += b Mc g - (1 - a) Q, which keeps the digits that forming
        a = 1 - (1 - p q) eta would round away for small eta.
        """
        n = check_int("n", n, 0, 10**7)
        q = check_real("top_load", top_load, 0.0, 1e12, unit="N")
        gain, loss = self.weight_gain * self.layer_weight, self.loss
        out = np.empty(n)
        for i in range(n):
            q += gain - loss * q
            out[i] = q
        return out

    def pressure(self, n: int | np.ndarray, top_load: float = 0.0) -> np.ndarray:
        """Base pressure Q_n / S, Pa."""
        return self.load(n, top_load) / self.section

    @property
    def saturation_load(self) -> float:
        """Q_sat, the limit of Q_n as n -> infinity, N (eq. 15).

        Raises ModelLimitError for phi = 0, where the load grows without bound.
        """
        _check_saturates(self._derived[4])
        q_sat = self.weight_gain * self.layer_weight / self.loss
        _check_finite("the saturation load Q_sat of eq. (15)", q_sat)
        return q_sat

    @property
    def saturation_pressure(self) -> float:
        """P_n = Q_sat / S, Pa (eq. 15, 19).

        Formed as (b M_c g / S) / loss, not from Q_sat: in a wide container with a wall
        friction within a few hundred orders of magnitude of 0, Q_sat passes double
        precision (and is refused) while P_n = A R + B r_a is still a number.
        """
        _check_saturates(self._derived[4])
        p_sat = self.weight_gain * self.layer_weight / self.section / self.loss
        _check_finite("the saturation pressure P_n of eq. (15)", p_sat)
        return p_sat

    @property
    def coefficients(self) -> tuple[float, float]:
        """``(A, B)`` of P_n = A R + B r_a, Pa/m (eq. 19-20).

        With the exact delta = (R - r_a) / r_m this is eq. (20) and P_n = A R + B r_a is
        an identity; with ``approx=True`` (delta = R / r_m) the -sqrt(3)/k_r term of B
        drops out, B = rho g k_r (6 q - 3) / (6 k_n (1 - p q)).
        """
        return _coefficients(self._derived[4], self.q, self.k_n, self.k_r, self.rho, self.g,
                             self.approx)


def saturation_coefficients(p: float, q: float, k_n: float, k_r: float, rho: float,
                            g: float = 9.81, approx: bool = False) -> tuple[float, float]:
    """``(A, B)`` of eq. (20), Pa/m, from p, q (eq. 11), k_n, k_r, rho (kg/m^3), g (m/s^2).

    ``p`` and ``q`` lie in (0, 1] (eq. 11; :func:`attenuation` gives them), and p q < 1:
    1 for both is a column without wall friction, which has no saturation
    (ModelLimitError). ``k_n`` and ``k_r`` in (0, 100], ``rho`` in (0, 1e5] kg/m^3 and
    ``g`` in (0, 100] m/s^2, as :class:`MeanField3D` takes them. ``approx=True`` gives
    the B that goes with the paper's delta = R / r_m.
    """
    p = check_real("p", p, 0.0, 1.0, lo_open=True)
    q = check_real("q", q, 0.0, 1.0, lo_open=True)
    k_n = check_real("k_n", k_n, 0.0, 100.0, lo_open=True)
    k_r = check_real("k_r", k_r, 0.0, 100.0, lo_open=True)
    rho = check_real("rho", rho, 0.0, 1e5, lo_open=True, unit="kg/m^3")
    g = check_real("g", g, 0.0, 100.0, lo_open=True, unit="m/s^2")
    if not isinstance(approx, bool):
        raise TypeError(f"approx must be True or False; got {approx!r}")
    return _coefficients(1.0 - p * q, q, k_n, k_r, rho, g, approx)


def _coefficients(one_minus_pq: float, q: float, k_n: float, k_r: float, rho: float,
                  g: float, approx: bool) -> tuple[float, float]:
    _check_saturates(one_minus_pq)
    scale = rho * g / (6.0 * k_n * one_minus_pq)
    a = SQRT3 * scale
    b = scale * k_r * (6.0 * q - 3.0 - (0.0 if approx else SQRT3 / k_r))
    _check_finite("A and B of eq. (20)", a, b)
    return a, b


def saturation_pressure(R: float, r_a: float, phi: float, eps: float, **kwargs) -> float:
    """Saturation pressure P_n at the base of a cylinder, Pa (eq. 15 with eq. 18).

    Parameters as :class:`MeanField3D` (R, r_a in m; angles in degrees; keywords theta,
    k_r, k_n, rho, g, approx).
    """
    return MeanField3D(R, r_a, phi, eps, **kwargs).saturation_pressure


def _check_saturates(one_minus_pq: float) -> None:
    if one_minus_pq <= 0.0:
        raise ModelLimitError(
            "without wall friction (phi = 0, or so close to 0 that p q = 1 in double "
            "precision) nothing is lost to the walls and the "
            "base pressure grows without bound: there is no saturation (eq. 15 needs phi > 0)"
        )


def _check_finite(what: str, *values: float) -> None:
    # A wall friction within a few hundred orders of magnitude of zero loses so little
    # per layer that the saturation lies beyond double precision: refused, never inf.
    if not all(math.isfinite(v) for v in values):
        raise ModelLimitError(
            f"{what}: past double precision, the wall friction being too close to 0 for a "
            "saturation to be computed (phi = 0 has none)")


def _check_layers(n: int | np.ndarray) -> np.ndarray:
    arr = np.asarray(n)
    if arr.dtype == bool or not (np.issubdtype(arr.dtype, np.integer)
                                 or np.issubdtype(arr.dtype, np.floating)):
        raise TypeError(f"n must be a whole number of layers in [0, 1e12]; got {n!r}")
    arr = arr.astype(float)
    if not np.all(np.isfinite(arr)) or np.any(arr < 0) or np.any(arr > 1e12) or np.any(
        arr != np.round(arr)
    ):
        raise ValueError(f"n must be a whole number of layers in [0, 1e12]; got {n!r}")
    return arr
