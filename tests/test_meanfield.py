"""The 3-D mean-field model: eq. (11)-(20), the closed form against the recursion, stability."""

import math
import re

import mpmath
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granpack import (
    Column2D,
    MeanField3D,
    ModelLimitError,
    attenuation,
    border_rate,
    saturation_coefficients,
    saturation_pressure,
    solve_network,
)
from granpack.meanfield import geometric_sum
from granpack.meanfield2d import meanfield_curve, meanfield_saturation

SQRT3 = math.sqrt(3.0)


def exact_load(loss: float, gain: float, n: int, q0: float, digits: int = 60) -> float:
    """Q_n of eq. (12) for the given float inputs, in 60-digit arithmetic."""
    with mpmath.workdps(digits):
        x, b, q = mpmath.mpf(loss), mpmath.mpf(gain), mpmath.mpf(q0)
        a_n = (1 - x) ** n
        return float(a_n * q + b * (1 - a_n) / x)


def test_attenuation_is_eq11():
    p, q = attenuation(60.0, 15.0, 15.0)
    t, tp = math.tan(math.radians(75.0)), math.tan(math.radians(15.0))
    assert p == pytest.approx(1 - tp / t, rel=1e-15)
    assert q == pytest.approx(1 - tp / (t + tp), rel=1e-15)
    assert attenuation(60.0, 15.0, 0.0) == (1.0, 1.0)


def test_attenuation_agrees_with_the_network_border_particle():
    """Eq. (10): a border particle passes on p q of the vertical force above it, plus q of its
    weight. Read both off a solved column with equal radii (row 0 -> row 1, left wall)."""
    column = Column2D(3, 3, 12.0, 9.0)
    net = solve_network(column, "uniform", 7.0)
    s = math.sin(column.theta[0] + column.eps_rad)
    p, q = attenuation(float(np.degrees(column.theta[0])), 9.0, 12.0)
    fy_above, fy_below = net.forces[0, 0] * s, net.forces[1, 0] * s
    weight = column.particle_weights[1]
    assert fy_below == pytest.approx(p * q * fy_above + q * weight, rel=1e-13)


def test_border_rate_is_eq18_and_refuses_narrow_containers():
    R, r_a, r_m = 0.05, 1.5e-3, 1.5e-3
    delta = (R - r_a) / r_m
    assert border_rate(R, r_a, r_m) == pytest.approx(6 / (SQRT3 * delta + 3), rel=1e-15)
    assert border_rate(R, r_a, r_m, approx=True) == pytest.approx(
        6 / (SQRT3 * R / r_m + 3), rel=1e-15
    )
    # eta = 1 exactly at delta = sqrt(3); below it the layer would be all border and more.
    assert border_rate(SQRT3 * 1e-3 + 1e-3, 1e-3, 1e-3) == pytest.approx(1.0, rel=1e-12)
    with pytest.raises(ModelLimitError, match="sqrt\\(3\\)"):
        border_rate(2.5e-3, 1e-3, 1e-3)


def test_eq17_counts_give_eq18():
    """eta = N_b / N_T with N_b = pi delta and N_T of eq. (17)."""
    delta = 37.3
    n_b = math.pi * delta
    n_t = SQRT3 * math.pi * delta**2 / 6 + 0.5 * n_b
    assert n_b / n_t == pytest.approx(6 / (SQRT3 * delta + 3), rel=1e-14)


@pytest.mark.parametrize("approx", [False, True])
def test_closed_form_equals_the_recursion_for_every_n(approx):
    mf = MeanField3D(0.03, 1.5e-3, 15.0, 15.0, approx=approx)
    n = np.arange(0, 3001)
    for top in (0.0, 50.0):
        closed = mf.load(n, top)
        stepped = np.concatenate([[top], mf.recursion(3000, top)])
        np.testing.assert_allclose(closed, stepped, rtol=1e-12)


def test_the_papers_eq13_exponent_does_not_match_the_recursion():
    """Erratum: eq. (13)-(14) raise a to n in the first term but to n - 1 in the sum."""
    mf = MeanField3D(0.03, 1.5e-3, 15.0, 15.0)
    n, x = 40, mf.loss
    a = 1 - x
    printed = a**n * 0.0 + (1 - a ** (n - 1)) / x * mf.weight_gain * mf.layer_weight
    assert mf.recursion(n)[-1] != pytest.approx(printed, rel=1e-3)
    assert mf.load(n) == pytest.approx(mf.recursion(n)[-1], rel=1e-13)


@pytest.mark.parametrize("eta_target", [1.0, 0.3, 1e-2, 1e-4, 1e-6])
@pytest.mark.parametrize("n", [1, 10, 1000, 10**6])
def test_closed_form_keeps_its_digits_for_deep_columns_and_tiny_border_rates(eta_target, n):
    # r_m = r_a = 0.1 mm; delta from eta: delta = (6 / eta - 3) / sqrt(3).
    r = 1e-4
    delta = (6.0 / eta_target - 3.0) / SQRT3
    mf = MeanField3D(delta * r + r, r, 20.0, 10.0)
    assert mf.eta == pytest.approx(eta_target, rel=1e-9)
    gain = mf.weight_gain * mf.layer_weight
    for top in (0.0, 1e3 * gain):
        exact = exact_load(mf.loss, gain, n, top)
        assert float(mf.load(n, top)) == pytest.approx(exact, rel=1e-13)


def test_float_recursion_at_a_million_layers_stays_within_its_rounding():
    r = 1e-4
    mf = MeanField3D(((6.0 / 1e-6 - 3.0) / SQRT3) * r + r, r, 20.0, 10.0)
    gain = mf.weight_gain * mf.layer_weight
    stepped = mf.recursion(10**6)[-1]
    # Each of the 1e6 steps rounds once: the error grows at most like n * machine epsilon.
    assert stepped == pytest.approx(exact_load(mf.loss, gain, 10**6, 0.0), rel=1e6 * 2.3e-16)


def test_geometric_sum_limits():
    assert geometric_sum(0.0, 7) == 7.0
    assert geometric_sum(1.0, 7) == 1.0
    assert geometric_sum(0.5, 0) == 0.0
    assert geometric_sum(1e-300, 10**6) == pytest.approx(1e6, rel=1e-12)


def test_saturation_is_the_limit_of_the_load():
    mf = MeanField3D(0.04, 2e-3, 15.0, 15.0)
    assert mf.load(10**9) == pytest.approx(mf.saturation_load, rel=1e-12)
    assert mf.load(10**9, 1e4) == pytest.approx(mf.saturation_load, rel=1e-12)
    expected = mf.weight_gain * mf.rho * mf.section * mf.r_m * mf.g / (
        (1 - mf.p * mf.q) * mf.eta * mf.k_n
    )  # eq. (15)
    assert mf.saturation_load == pytest.approx(expected, rel=1e-13)
    assert saturation_pressure(0.04, 2e-3, 15.0, 15.0) == pytest.approx(
        mf.saturation_load / mf.section, rel=1e-15
    )


@settings(max_examples=200, deadline=None)
@given(
    R=st.floats(0.005, 2.0),
    r_a=st.floats(1e-4, 3e-3),
    k_r=st.floats(1.0, 1.5),
    eps=st.floats(0.0, 25.0),
    phi=st.floats(0.0, 40.0),
    theta=st.floats(45.0, 60.0),
    approx=st.booleans(),
)
def test_saturation_pressure_is_A_R_plus_B_r_a_identically(R, r_a, k_r, eps, phi, theta, approx):
    try:
        mf = MeanField3D(R, r_a, phi, eps, theta=theta, k_r=k_r, approx=approx)
    except ModelLimitError:
        return  # outside the model: refused, which other tests check
    if math.tan(math.radians(phi)) == 0.0:  # no wall friction: no saturation, refused
        with pytest.raises(ModelLimitError, match="no saturation"):
            _ = mf.saturation_pressure
        return
    try:
        A, B = mf.coefficients
    except ModelLimitError as refused:  # a friction vanishingly close to 0: past doubles
        assert "double precision" in str(refused) and phi < 1e-200
        return
    P = A * R + B * r_a
    assert math.isfinite(P)
    assert P == pytest.approx(mf.saturation_pressure, rel=1e-11, abs=1e-9)


def test_a_saturation_pressure_within_doubles_is_given_where_its_load_is_not():
    # Found by the test above: R = 2 m and phi = 2.2e-302 degrees. Q_sat = P_n S passes
    # double precision; P_n itself is A R + B r_a, a number.
    mf = MeanField3D(2.0, 0.001953125, 2.233950444288815e-302, 0.0)
    A, B = mf.coefficients
    assert mf.saturation_pressure == pytest.approx(A * 2.0 + B * 0.001953125, rel=1e-11)
    with pytest.raises(ModelLimitError, match=r"Q_sat of eq\. \(15\): past double precision"):
        _ = mf.saturation_load


def test_coefficients_are_eq20():
    p, q, k_n, k_r, rho, g = 0.9, 0.93, 0.6, 1.2, 1500.0, 9.81
    A, B = saturation_coefficients(p, q, k_n, k_r, rho, g)
    assert A == pytest.approx(SQRT3 * rho * g / (6 * k_n * (1 - p * q)), rel=1e-15)
    assert B == pytest.approx(
        rho * g * k_r / (6 * k_n * (1 - p * q)) * (6 * q - 3 - SQRT3 / k_r), rel=1e-14
    )


@pytest.mark.parametrize(("args", "error", "says"), [
    ((-5.0, 0.9, 0.6, 1.2, 1500.0), ValueError, "p must lie in (0, 1]"),
    ((0.9, 1.5, 0.6, 1.2, 1500.0), ValueError, "q must lie in (0, 1]"),
    ((0.9, 0.9, 0.0, 1.2, 1500.0), ValueError, "k_n must lie in (0, 100]"),
    ((0.9, 0.9, 0.6, 0.0, 1500.0), ValueError, "k_r must lie in (0, 100]"),
    ((0.9, 0.9, 0.6, 1.2, -1500.0), ValueError, "rho must lie in (0, 100000] kg/m^3"),
    ((0.9, 0.9, 0.6, 1.2, 1500.0, 0.0), ValueError, "g must lie in (0, 100] m/s^2"),
    ((math.nan, 0.9, 0.6, 1.2, 1500.0), ValueError, "p must be a finite number"),
    (("a", 0.9, 0.6, 1.2, 1500.0), TypeError, "p must be a real number"),
    ((0.9, 0.9, 0.6, 1.2, 1500.0, 9.81, "x"), TypeError, "approx must be True or False"),
    ((1.0, 1.0, 0.6, 1.2, 1500.0), ModelLimitError, "no saturation"),
])
def test_coefficients_refuse_what_the_model_does_not_take(args, error, says):
    with pytest.raises(error, match=re.escape(says)):
        saturation_coefficients(*args)


def test_sign_of_B_follows_friction_and_stacking():
    """Section 3.3: B, and so the size effect, changes sign with q (eq. 20)."""
    _, b_small_phi = MeanField3D(0.05, 1e-3, 2.0, 15.0).coefficients
    _, b_large_phi = MeanField3D(0.05, 1e-3, 70.0, 15.0, theta=60.0).coefficients
    assert b_small_phi > 0 > b_large_phi


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        (dict(R=0.0), ValueError, "R"), (dict(R=math.nan), ValueError, "R"),
        (dict(r_a=0.06), ValueError, "r_a"), (dict(r_a="1"), TypeError, "r_a"),
        (dict(phi=-1.0), ValueError, "phi"), (dict(eps=math.inf), ValueError, "eps"),
        (dict(theta=0.0), ValueError, "theta"), (dict(k_n=0.0), ValueError, "k_n"),
        (dict(k_r=-1.0), ValueError, "k_r"), (dict(rho=0.0), ValueError, "rho"),
        (dict(approx="yes"), TypeError, "approx"), (dict(eps=35.0), ModelLimitError, "theta"),
        (dict(phi=80.0), ModelLimitError, "phi"), (dict(R=0.002), ModelLimitError, "delta"),
    ],
)
def test_bad_meanfield_input_is_refused(kwargs, error, match):
    args = dict(R=0.05, r_a=1e-3, phi=15.0, eps=15.0) | kwargs
    with pytest.raises(error, match=match):
        MeanField3D(args.pop("R"), args.pop("r_a"), args.pop("phi"), args.pop("eps"), **args)


def test_no_wall_friction_means_no_saturation():
    column = Column2D(5, 10, 0.0, 10.0)
    with pytest.raises(ModelLimitError, match="no saturation"):
        meanfield_saturation(column)
    with pytest.raises(ModelLimitError, match="no saturation"):
        saturation_pressure(0.05, 1e-3, 0.0, 15.0)
    # The load itself is fine: it grows by the layer weight, like a liquid.
    mf = MeanField3D(0.05, 1e-3, 0.0, 15.0)
    assert mf.load(10) == pytest.approx(10 * mf.layer_weight, rel=1e-14)


@pytest.mark.parametrize("n", [-1, 2.5, math.nan, "10", True])
def test_bad_layer_counts_are_refused(n):
    mf = MeanField3D(0.05, 1e-3, 15.0, 15.0)
    with pytest.raises((TypeError, ValueError), match="n must be"):
        mf.load(n)


# -- the 2-D analogue -----------------------------------------------------------------------

def test_2d_meanfield_equals_the_network_without_wall_friction():
    column = Column2D(8, 300, 0.0, 14.0, spread=0.2, seed=1)
    net = solve_network(column, "uniform", 20.0)
    np.testing.assert_allclose(meanfield_curve(column, 20.0), net.vertical_load, rtol=1e-13)


def test_2d_meanfield_saturation_is_its_curves_limit_and_near_the_network():
    column = Column2D(10, 4000, 15.0, 15.0)
    curve = meanfield_curve(column)
    assert curve[-1] == pytest.approx(meanfield_saturation(column), rel=1e-10)
    # The mean field spreads the load evenly; the network does not, but lands near it.
    network = solve_network(column).vertical_load[-1]
    assert network == pytest.approx(curve[-1], rel=0.1)


def test_a_flat_stacking_is_refused_in_the_words_of_theta_when_k_n_comes_from_it():
    """k_n = 1 / (2 sin theta) passes its bound of 100 below 0.2865 degrees: the error
    named k_n, which the caller never gave."""
    with pytest.raises(ValueError, match=r"theta must be at least 0\.2865 degrees when k_n "
                                         r"is taken from it .*got theta = 0\.2"):
        MeanField3D(0.05, 1.5e-3, 0.1, 15.0, theta=0.2)
    assert MeanField3D(0.05, 1.5e-3, 0.1, 15.0, theta=0.2865).k_n <= 100.0
    assert MeanField3D(0.05, 1.5e-3, 0.1, 15.0, theta=0.2, k_n=1.0).k_n == 1.0
