"""Janssen's continuum reference (docs/model.md section 3)."""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from granpack import Column2D, solve_network
from granpack.janssen import (
    K_MAX,
    janssen_pressure,
    janssen_saturation,
    k_en1991,
    k_jaky,
)
from granpack.slab import hydrostatic_pressure, janssen_column

RHO = 1500.0  # kg/m^3
D = 0.3  # m
MU = math.tan(math.radians(20.0))
K = 0.45
G = 9.81


def reference(z: float, L: float, rho: float, mu: float, k: float, p0: float, g: float) -> float:
    """Janssen's formula in 50-digit arithmetic (mpmath's expm1 keeps tiny x exact)."""
    with mpmath.workdps(50):
        z, L, rho, mu, k, p0, g = (mpmath.mpf(v) for v in (z, L, rho, mu, k, p0, g))
        x = mu * k * z / L
        if x == 0:
            return float(rho * g * z + p0)
        return float(rho * g * L / (mu * k) * -mpmath.expm1(-x) + p0 * mpmath.exp(-x))


# --- the hydrostatic limit ---------------------------------------------------------------


@pytest.mark.parametrize("p0", [0.0, 250.0])
def test_frictionless_wall_is_exactly_hydrostatic(p0: float) -> None:
    z = np.linspace(0.0, 20.0, 41)
    sigma = janssen_pressure(z, D, RHO, 0.0, K, P0=p0)
    np.testing.assert_allclose(sigma, RHO * G * z + p0, rtol=1e-15, atol=0.0)
    assert np.all(np.isfinite(sigma))


@pytest.mark.parametrize("mu", [1e-12, 1e-300, 5e-324])
def test_tiny_friction_is_hydrostatic_to_rounding(mu: float) -> None:
    z = np.array([0.0, 1e-3, 1.0, 10.0, 1e3])
    sigma = janssen_pressure(z, D, RHO, mu, K, P0=100.0)
    # The deviation from hydrostatics is ~ x / 2 relative, x = 4 mu K z / D <= 6e-9 here.
    np.testing.assert_allclose(sigma, RHO * G * z + 100.0, rtol=1e-8)
    expected = [reference(zi, D / 4, RHO, mu, K, 100.0, G) for zi in z]
    np.testing.assert_allclose(sigma, expected, rtol=1e-14)


def test_hydrostatic_at_small_depth() -> None:
    # Near the top the wall has carried nothing yet: sigma ~ P0 + (rho g - 4 mu K P0 / D) z.
    z = 1e-9  # the next order, ~ rho g z x / 2, is below 1e-16 of sigma here
    slope = RHO * G - 4 * MU * K * 100.0 / D
    assert janssen_pressure(z, D, RHO, MU, K, P0=100.0) == pytest.approx(
        100.0 + slope * z, rel=1e-13
    )


@pytest.mark.parametrize("geometry", ["cylinder", "slab"])
@pytest.mark.parametrize("mu", [1e-9, 1e-3, 0.36, 5.0])
def test_matches_high_precision_formula(geometry: str, mu: float) -> None:
    L = D / 4 if geometry == "cylinder" else D / 2
    z = np.array([0.0, 1e-6, 0.01, 0.5, 3.0, 40.0, 1e4])
    sigma = janssen_pressure(z, D, RHO, mu, K, P0=800.0, geometry=geometry)
    expected = [reference(zi, L, RHO, mu, K, 800.0, G) for zi in z]
    np.testing.assert_allclose(sigma, expected, rtol=2e-15)


# --- saturation, geometry, surcharge -------------------------------------------------------


def test_saturation_value() -> None:
    assert janssen_saturation(D, RHO, MU, K) == pytest.approx(RHO * G * D / (4 * MU * K))
    assert janssen_saturation(D, RHO, MU, K, geometry="slab") == pytest.approx(
        RHO * G * D / (2 * MU * K)
    )


@pytest.mark.parametrize("geometry", ["cylinder", "slab"])
@pytest.mark.parametrize("p0", [0.0, 5e4])
def test_saturation_approached_deep_down(geometry: str, p0: float) -> None:
    sat = janssen_saturation(D, RHO, MU, K, geometry=geometry)
    L = D / 4 if geometry == "cylinder" else D / 2
    z = np.array([1.0, 5.0, 10.0]) * L / (MU * K)  # 1, 5 and 10 decay lengths
    sigma = janssen_pressure(z, D, RHO, MU, K, P0=p0, geometry=geometry)
    gap = np.abs(sigma - sat)
    np.testing.assert_allclose(gap, abs(sat - p0) * np.exp(-z * MU * K / L), rtol=1e-9)
    deep = janssen_pressure(1e6, D, RHO, MU, K, P0=p0, geometry=geometry)
    assert deep == pytest.approx(sat, rel=1e-15)


def test_huge_depth_stays_finite() -> None:
    # x = 4 mu K z / D overflows to inf here; the saturation form still answers.
    assert janssen_pressure(1e300, 1e-10, RHO, MU, K) == pytest.approx(
        janssen_saturation(1e-10, RHO, MU, K), rel=1e-15
    )


@given(
    w=st.floats(1e-3, 100.0),
    mu=st.floats(0.0, 3.0),
    k=st.floats(0.01, K_MAX),
    p0=st.floats(0.0, 1e5),
    z=st.floats(0.0, 1e3),
)
def test_slab_of_width_w_is_cylinder_of_diameter_2w(
    w: float, mu: float, k: float, p0: float, z: float
) -> None:
    slab = janssen_pressure(z, w, RHO, mu, k, P0=p0, geometry="slab")
    cylinder = janssen_pressure(z, 2 * w, RHO, mu, k, P0=p0, geometry="cylinder")
    assert slab == pytest.approx(cylinder, rel=1e-14)


def test_slab_saturation_is_cylinder_of_twice_the_width() -> None:
    assert janssen_saturation(0.2, RHO, MU, K, geometry="slab") == pytest.approx(
        janssen_saturation(0.4, RHO, MU, K), rel=1e-15
    )


@pytest.mark.parametrize("geometry", ["cylinder", "slab"])
def test_surcharge_decays_exponentially(geometry: str) -> None:
    L = D / 4 if geometry == "cylinder" else D / 2
    z = np.linspace(0.0, 5.0, 26)
    loaded = janssen_pressure(z, D, RHO, MU, K, P0=3e4, geometry=geometry)
    unloaded = janssen_pressure(z, D, RHO, MU, K, geometry=geometry)
    np.testing.assert_allclose(loaded - unloaded, 3e4 * np.exp(-MU * K * z / L), rtol=1e-9)
    # Without weight only the surcharge is left.
    weightless = janssen_pressure(z, D, RHO, MU, K, P0=3e4, geometry=geometry, g=0.0)
    np.testing.assert_allclose(weightless, 3e4 * np.exp(-MU * K * z / L), rtol=1e-15)


@given(
    mu=st.floats(1e-6, 3.0),
    k=st.floats(0.01, K_MAX),
    fraction=st.floats(0.0, 3.0),
)
def test_monotone_towards_saturation(mu: float, k: float, fraction: float) -> None:
    sat = janssen_saturation(D, RHO, mu, k)
    p0 = fraction * sat
    z = np.linspace(0.0, 50.0 * (D / 4) / (mu * k), 200)
    sigma = janssen_pressure(z, D, RHO, mu, k, P0=p0)
    step = np.diff(sigma)
    if p0 <= sat:
        assert np.all(step >= -1e-12 * sat)  # rising to saturation
        assert np.all(sigma <= sat * (1 + 1e-12))
    else:
        assert np.all(step <= 1e-12 * sat)  # falling to saturation
        assert np.all(sigma >= sat * (1 - 1e-12))


def test_pressure_falls_with_more_friction() -> None:
    z = np.linspace(0.1, 5.0, 20)
    a = janssen_pressure(z, D, RHO, 0.2, K)
    b = janssen_pressure(z, D, RHO, 0.4, K)
    assert np.all(b < a)


def test_scalar_in_scalar_out_array_keeps_shape() -> None:
    assert isinstance(janssen_pressure(1.0, D, RHO, MU, K), float)
    z = np.ones((3, 2))
    assert janssen_pressure(z, D, RHO, MU, K).shape == (3, 2)


# --- K helpers -----------------------------------------------------------------------------


def test_k_helpers() -> None:
    assert k_jaky(0.0) == 1.0
    assert k_jaky(30.0) == pytest.approx(0.5, rel=1e-15)
    assert k_en1991(30.0) == pytest.approx(0.55, rel=1e-15)
    assert k_en1991(0.0) == pytest.approx(1.1) == pytest.approx(K_MAX)
    assert k_jaky(89.999) > 0.0
    for eps in (0.0, 15.0, 36.0, 60.0):
        assert k_en1991(eps) == pytest.approx(1.1 * k_jaky(eps), rel=1e-15)
        janssen_pressure(1.0, D, RHO, MU, k_en1991(eps))  # both are accepted K


@pytest.mark.parametrize("eps", [45.0, 80.0, 89.9999999, 90.0 - 1e-12,
                                 math.nextafter(90.0, 0.0)])
def test_k_stays_in_its_range_up_to_90_degrees(eps: float) -> None:
    """K = 1 - sin(eps), formed without cancelling to 0.0 close to 90 degrees: against
    cos^2 / (1 + sin), the same K in a form that never cancels."""
    x = math.radians(eps)
    exact = math.cos(x) ** 2 / (1.0 + math.sin(x))
    assert 0.0 < k_jaky(eps) <= 1.0 and 0.0 < k_en1991(eps) <= K_MAX
    assert k_jaky(eps) == pytest.approx(exact, rel=1e-9)
    janssen_pressure(1.0, D, RHO, MU, k_en1991(eps))  # a K Janssen takes


@pytest.mark.parametrize("helper", [k_jaky, k_en1991])
@pytest.mark.parametrize(
    ("bad", "exc"),
    [
        (90.0, ValueError),
        (-1.0, ValueError),
        (math.nan, ValueError),
        (math.inf, ValueError),
        ("30", TypeError),
        (True, TypeError),
        (None, TypeError),
    ],
)
def test_k_helpers_refuse_bad_angles(helper, bad: object, exc: type) -> None:
    with pytest.raises(exc, match=r"eps_deg .*\[0, 90\) degrees"):
        helper(bad)


# --- fitting K -----------------------------------------------------------------------------



GOOD = {"z": 1.0, "D": D, "rho": RHO, "mu_w": MU, "K": K, "P0": 0.0, "geometry": "cylinder"}


@pytest.mark.parametrize(
    ("name", "bad", "exc", "pattern"),
    [
        ("D", 0.0, ValueError, r"D must lie in \(0, 1000\] m"),
        ("D", -1.0, ValueError, r"D must lie in \(0, 1000\] m"),
        ("D", math.nan, ValueError, r"D must be a finite number in \(0, 1000\] m"),
        ("D", math.inf, ValueError, r"D must be a finite number"),
        ("D", "0.3", TypeError, r"D must be a real number in \(0, 1000\] m"),
        ("rho", 0.0, ValueError, r"rho must lie in \(0, 100000\] kg/m\^3"),
        ("rho", math.nan, ValueError, "rho must be a finite number"),
        ("rho", "1500", TypeError, "rho must be a real number"),
        ("mu_w", -0.1, ValueError, r"mu_w must lie in \[0, inf\)"),
        ("mu_w", math.inf, ValueError, "mu_w must be a finite number"),
        ("mu_w", math.nan, ValueError, "mu_w must be a finite number"),
        ("mu_w", "0.3", TypeError, "mu_w must be a real number"),
        ("K", 0.0, ValueError, r"K must lie in \(0, 1.1\]"),
        ("K", 1.2, ValueError, r"K must lie in \(0, 1.1\]"),
        ("K", math.nan, ValueError, "K must be a finite number"),
        ("K", math.inf, ValueError, "K must be a finite number"),
        ("K", "0.4", TypeError, "K must be a real number"),
        ("P0", -1.0, ValueError, r"P0 must lie in \[0, inf\) Pa"),
        ("P0", math.nan, ValueError, "P0 must be a finite number"),
        ("P0", math.inf, ValueError, "P0 must be a finite number"),
        ("P0", "0", TypeError, "P0 must be a real number"),
        ("z", -1.0, ValueError, r"z must lie in \[0, inf\) m"),
        ("z", [1.0, math.nan], ValueError, "z must be finite"),
        ("z", math.inf, ValueError, "z must be finite"),
        ("z", "deep", TypeError, "z must be a real number"),
        ("geometry", "square", ValueError, r"geometry must be one of \('cylinder', 'slab'\)"),
        ("geometry", 1, TypeError, "geometry must be one of"),
    ],
)
def test_pressure_refuses_bad_input(name: str, bad: object, exc: type, pattern: str) -> None:
    args = dict(GOOD, **{name: bad})
    with pytest.raises(exc, match=pattern):
        janssen_pressure(**args)


@pytest.mark.parametrize(
    ("bad", "exc", "pattern"),
    [
        (-1.0, ValueError, r"g must lie in \[0, 100\] m/s\^2"),
        (math.nan, ValueError, "g must be a finite number"),
        ("9.81", TypeError, "g must be a real number"),
    ],
)
def test_pressure_refuses_bad_gravity(bad: object, exc: type, pattern: str) -> None:
    with pytest.raises(exc, match=pattern):
        janssen_pressure(1.0, D, RHO, MU, K, g=bad)


@pytest.mark.parametrize(
    ("name", "bad", "exc", "pattern"),
    [
        ("mu_w", 0.0, ValueError, r"mu_w must lie in \(0, inf\)"),
        ("mu_w", math.nan, ValueError, "mu_w must be a finite number"),
        ("K", 0.0, ValueError, r"K must lie in \(0, 1.1\]"),
        ("K", "x", TypeError, "K must be a real number"),
        ("D", math.inf, ValueError, "D must be a finite number"),
        ("rho", -5.0, ValueError, "rho must lie in"),
        ("geometry", "box", ValueError, "geometry must be one of"),
    ],
)
def test_saturation_refuses_bad_input(name: str, bad: object, exc: type, pattern: str) -> None:
    args = {"D": D, "rho": RHO, "mu_w": MU, "K": K, "geometry": "cylinder"}
    args[name] = bad
    with pytest.raises(exc, match=pattern):
        janssen_saturation(**args)


def test_overflow_is_refused_not_returned() -> None:
    with pytest.raises(ValueError, match="overflows"):
        janssen_saturation(D, RHO, 1e-300, 1e-10)
    with pytest.raises(ValueError, match="overflows"):
        janssen_pressure(1e308, D, 1e5, 0.0, K)


# --- the no-friction line of a column (granpack.slab) ---------------------------------------


@pytest.mark.parametrize(("spread", "top"), [(0.0, 0.0), (0.3, 12.5)])
def test_the_hydrostatic_line_is_the_weight_above_over_the_base(spread: float, top: float):
    column = Column2D(5, 40, 15.0, 15.0, spread=spread, seed=7)
    line = hydrostatic_pressure(column, top)
    *_, r, layer = column.particles
    weight = column.density * np.pi * r**2 * column.disc_thickness * column.g
    above = np.array([weight[layer <= i].sum() for i in range(column.layers)])
    np.testing.assert_allclose(line, (top + above) / column.base_area, rtol=1e-12)


def test_without_wall_friction_the_network_and_janssen_are_the_hydrostatic_line():
    column = Column2D(6, 50, 0.0, 12.0, spread=0.2, seed=3)
    line = hydrostatic_pressure(column, 30.0)
    network = solve_network(column, "uniform", 30.0).base_pressure
    np.testing.assert_allclose(network, line, rtol=1e-12)
    np.testing.assert_allclose(janssen_column(column, 30.0), line, rtol=1e-12)
    # With friction the walls carry some of it: both fall below the line.
    rough = Column2D(6, 50, 15.0, 12.0, spread=0.2, seed=3)
    assert np.all(solve_network(rough, "uniform", 30.0).base_pressure[1:]
                  < hydrostatic_pressure(rough, 30.0)[1:])


def test_the_hydrostatic_line_refuses_a_bad_top_load():
    column = Column2D(2, 3, 15.0, 15.0)
    with pytest.raises(ValueError, match=r"top_load must lie in \[0, 1e\+12\] N"):
        hydrostatic_pressure(column, -1.0)
