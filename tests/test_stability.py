"""Numerical stability over the whole valid domain and at its edges.

Every test names its edge and what the model does there: either a sound result (every
number finite, no nan or inf, and the equilibrium residual of every particle and of the
column under 1e-9 of the force scale) or a clear refusal (ModelLimitError naming the
limit). Where digits are genuinely lost near a limit, the test measures how many are
left against 50-digit arithmetic and holds them to the documented bound.
"""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from granpack import Column2D, MeanField3D, ModelLimitError, base_curve, solve_network
from granpack.ensemble import solve_ensemble
from granpack.equilibrium import column_residual, force_scale, particle_residuals
from granpack.meanfield2d import (
    meanfield_closed_form,
    meanfield_coefficients,
    meanfield_curve,
    meanfield_saturation,
)
from granpack.reference import solve_exact, solve_reference

RESIDUAL = 1e-9  # the equilibrium bound, relative to the force scale
UNIT = 2.0**-52  # one rounding of a double (relative spacing at 1)
#: Largest stacking angle a spread of radii can give, degrees: equal neighbours r_m.
THETA_EQUAL = 60.0


def assert_sound(net, residual=RESIDUAL):
    """Finite everywhere, and every particle and the whole column in balance."""
    for values in (net.forces, net.wall_forces, net.vertical_load, net.wall_friction):
        assert np.all(np.isfinite(values))
    scale = force_scale(net)
    assert np.abs(particle_residuals(net)).max(initial=0.0) <= residual * scale
    assert np.abs(column_residual(net)).max(initial=0.0) <= residual * scale


def near_90(m, layers, spread, seed, gap, phi=5.0):
    """The column whose largest theta + eps lies ``gap`` degrees below 90."""
    probe = Column2D(m, layers, 0.0, 0.0, spread=spread, seed=seed)
    theta_max = float(np.degrees(probe.theta).max())
    return Column2D(m, layers, phi, 90.0 - theta_max - gap, spread=spread, seed=seed)


# -- theta + eps -> 90 degrees: the supports of a particle become parallel -----------------

@settings(max_examples=40, deadline=None)
@given(
    m=st.integers(1, 6),
    layers=st.integers(1, 40),
    spread=st.sampled_from([0.0, 0.01, 0.1, 0.4]),
    seed=st.integers(0, 1000),
    gap=st.floats(-6.0, 0.0).map(lambda e: 10.0**e),
    load=st.sampled_from(["none", "uniform", "point"]),
)
@example(m=3, layers=24, spread=0.2, seed=3, gap=1e-6, load="uniform")
@example(m=2, layers=1, spread=0.0, seed=0, gap=1e-6, load="point")
def test_theta_plus_eps_up_to_1e_6_degrees_from_90_is_sound(m, layers, spread, seed, gap,
                                                            load):
    """Sound result: forces grow like 1 / sin(2 (theta + eps)), up to 1e7 times the loads
    here, yet every particle balances to rounding of its own forces (the sweep passes a
    pair's summed loads on with a gain of order one and only their difference with the
    large one, ``granpack.sweep``)."""
    column = near_90(m, layers, spread, seed, gap)
    top = 0.0 if load == "none" else 10.0
    net = solve_network(column, load, top)
    assert_sound(net)
    # The ensemble's sweep (packing 0 is the column) stays finite and balanced too.
    ens = solve_ensemble(column, 1, load, top)
    assert np.all(np.isfinite(ens.vertical_load))
    assert ens.residual[0] < RESIDUAL


@pytest.mark.parametrize("gap", [1e-10, 1e-12, 0.0, -1e-3])
def test_theta_plus_eps_within_the_limit_tolerance_of_90_is_refused(gap):
    """Refusal: within 1e-9 degrees of 90 (``geometry.LIMIT_TOLERANCE``) or past it."""
    with pytest.raises(ModelLimitError, match=r"theta \+ eps must stay below 90"):
        near_90(4, 12, 0.2, 1, gap)


@settings(max_examples=25, deadline=None)
@given(
    m=st.integers(1, 4),
    layers=st.integers(2, 30),
    spread=st.sampled_from([0.05, 0.2, 0.4]),
    seed=st.integers(0, 1000),
    gap=st.floats(-8.0, 0.0).map(lambda e: 10.0**e),
)
@example(m=3, layers=24, spread=0.2, seed=3, gap=1e-6)
def test_digits_left_near_90_degrees_keep_the_documented_bound(m, layers, spread, seed, gap):
    """Precision is lost, and bounded: against 50-digit arithmetic on the same inputs,
    the largest force error, relative to the largest force, stays below

        4 n u / sin(2 (theta_max + eps)),    u = 2**-52, n = layers,

    so about 15.05 - log10(n) - log10(1 / sin(2 (theta_max + eps))) digits are left: at
    1e-6 degrees from the limit, 1 / sin = 2.9e7 and a 24-layer column keeps 6 digits
    by the bound (8 measured). The base curve, a sum of such forces, loses as many.
    Equal radii lose nothing (alpha = 1, beta = 0 in eq. 7: forces pass straight on)."""
    column = near_90(m, layers, spread, seed, gap)
    net = solve_network(column, "uniform", 10.0)
    exact = solve_exact(column, "uniform", 10.0)
    error = np.abs(net.forces - exact).max() / np.abs(exact).max()
    theta_max = float(np.degrees(column.theta).max())
    divisor = math.sin(math.pi - 2.0 * math.radians(theta_max + column.eps))
    assert error <= 4.0 * layers * UNIT / divisor


def test_equal_radii_keep_every_digit_next_to_the_limit():
    column = Column2D(4, 30, 5.0, 30.0 - 1e-6)
    exact = solve_exact(column, "point", 10.0)
    net = solve_network(column, "point", 10.0)
    assert np.abs(net.forces - exact).max() <= 16 * UNIT * np.abs(exact).max()


# -- phi -> theta + eps: a border particle passes (almost) nothing on ----------------------

@settings(max_examples=30, deadline=None)
@given(
    m=st.integers(1, 6),
    layers=st.integers(1, 40),
    spread=st.sampled_from([0.0, 0.1, 0.4]),
    seed=st.integers(0, 1000),
    eps=st.floats(0.0, 25.0),
    gap=st.floats(-6.0, 0.0).map(lambda e: 10.0**e),
)
@example(m=5, layers=30, spread=0.0, seed=0, eps=10.0, gap=1e-6)
def test_phi_up_to_1e_6_degrees_below_theta_plus_eps_is_sound(m, layers, spread, seed, eps,
                                                               gap):
    """Sound result: eq. (5)'s sin(theta + eps - phi) goes to 0 and the border particle of
    the steepest row passes almost nothing on; the wall takes the rest."""
    probe = Column2D(m, layers, 0.0, eps, spread=spread, seed=seed)
    phi = float(np.degrees(probe.theta).min()) + eps - gap
    assume(phi >= 0.0)
    column = dataclasses.replace(probe, phi=phi)
    net = solve_network(column, "uniform", 50.0)
    assert_sound(net)


@pytest.mark.parametrize("gap", [1e-10, 0.0, -1e-6])
def test_phi_within_the_limit_tolerance_of_theta_plus_eps_is_refused(gap):
    """Refusal: phi within 1e-9 degrees of theta + eps, or past it."""
    probe = Column2D(5, 20, 0.0, 10.0, spread=0.1, seed=2)
    phi = float(np.degrees(probe.theta).min()) + 10.0 - gap
    with pytest.raises(ModelLimitError, match=r"phi must stay below theta \+ eps"):
        dataclasses.replace(probe, phi=phi)


# -- no friction at all, the smallest columns, the largest loads --------------------------

@pytest.mark.parametrize(("phi", "eps"), [(0.0, 0.0), (0.0, 20.0), (20.0, 0.0)])
@pytest.mark.parametrize("spread", [0.0, 0.3])
def test_zero_friction_angles_are_sound(phi, eps, spread):
    """Sound result; with phi = 0 the base carries the top load and every weight, exactly
    as much as rounding allows (docs/model.md section 1)."""
    column = Column2D(6, 150, phi, eps, spread=spread, seed=4)
    net = solve_network(column, "point", 20.0)
    assert_sound(net)
    if phi == 0.0:
        expected = 20.0 + np.cumsum(column.weights)
        np.testing.assert_allclose(net.vertical_load, expected, rtol=1e-13)


@pytest.mark.parametrize("m", [1, 2])
@pytest.mark.parametrize("layers", [1, 2, 3])
@pytest.mark.parametrize("load", ["none", "uniform", "point"])
def test_the_smallest_columns_are_sound_and_equal_the_oracle(m, layers, load):
    """Sound result down to one layer of one particle (m = 2 is the smallest column with
    internal particles on a wide layer, m = 1 the smallest of all)."""
    column = Column2D(m, layers, 12.0, 18.0, spread=0.2, seed=6)
    top = 0.0 if load == "none" else 3.0
    net = solve_network(column, load, top)
    assert_sound(net)
    forces, walls = solve_reference(column, load, top)
    scale = force_scale(net)
    assert np.abs(net.forces - forces).max() <= 1e-13 * scale
    assert np.abs(net.wall_forces - walls).max() <= 1e-13 * scale
    ens = solve_ensemble(column, 3, load, top)
    assert np.abs(ens.vertical_load[0] - net.vertical_load).max() <= 1e-13 * scale


@pytest.mark.parametrize("g", [0.0, 100.0])
@pytest.mark.parametrize("top", [0.0, 1e12])
def test_weightless_columns_and_the_largest_top_load_are_sound(g, top):
    """Sound result at both ends of g and of the top load (an empty column under no load
    carries exactly nothing)."""
    column = Column2D(5, 60, 15.0, 15.0, spread=0.2, seed=8, g=g)
    net = solve_network(column, "uniform", top)
    assert_sound(net)
    if g == 0.0 and top == 0.0:
        assert np.all(net.forces == 0.0)


# -- deep columns ------------------------------------------------------------------------

def test_a_network_of_1e5_layers_is_sound_in_both_modes():
    """Sound result at 1e5 layers, for the full solve (every force kept), the base-curve
    mode (O(m) working memory) and an ensemble; the three agree to rounding."""
    column = Column2D(2, 100_000, 15.0, 15.0, spread=0.1, seed=9)
    net = solve_network(column, "uniform", 40.0)
    assert_sound(net)
    scale = force_scale(net)
    curve = base_curve(column, "uniform", 40.0)
    assert np.abs(curve.vertical_load - net.vertical_load).max() <= 1e-12 * scale
    ens = solve_ensemble(column, 2, "uniform", 40.0)
    assert np.abs(ens.vertical_load[0] - net.vertical_load).max() <= 1e-12 * scale
    assert ens.residual.max() < RESIDUAL


@pytest.mark.parametrize("spread", [0.0, 0.1])
def test_the_2d_mean_field_of_1e6_layers_is_sound(spread):
    """Sound result at 1e6 layers: every step of eq. (12) holds to rounding, the
    vectorised recursion equals the closed form for equal radii and reaches the
    saturation."""
    column = Column2D(10, 1_000_000, 15.0, 15.0, spread=spread, seed=1)
    curve = meanfield_curve(column, 80.0)
    assert np.all(np.isfinite(curve))
    a, c = meanfield_coefficients(column)
    previous = np.concatenate([[80.0], curve[:-1]])
    assert np.abs(curve - (a * previous + c)).max() <= RESIDUAL * curve.max()
    if spread == 0.0:
        closed = meanfield_closed_form(column, 80.0)
        np.testing.assert_allclose(closed, curve, rtol=1e-10)
        assert curve[-1] == pytest.approx(meanfield_saturation(column), rel=1e-12)


@pytest.mark.parametrize("m", [1, 100_000])
def test_2d_border_rates_at_both_ends_are_sound(m):
    """The 2-D load border rate 1 / m runs from 1 (m = 1: every contact above a wide
    layer is a border one) to 1e-5 (m = 1e5, the largest column): sound result."""
    column = Column2D(m, 1_000_000 if m == 1 else 2000, 15.0, 15.0)
    curve = meanfield_curve(column, 10.0)
    closed = meanfield_closed_form(column, 10.0)
    assert np.all(np.isfinite(curve))
    np.testing.assert_allclose(closed, curve, rtol=1e-10)


def eta_column(eta, r_a=2e-4):
    """A 3-D column whose border rate (eq. 18, exact delta) is ``eta``."""
    delta = (6.0 / eta - 3.0) / math.sqrt(3.0)
    return MeanField3D(r_a + delta * r_a, r_a, 15.0, 15.0)


@pytest.mark.parametrize("eta", [1e-6, 1e-3, 1.0])
def test_3d_mean_field_at_border_rates_1e_6_to_1_over_1e6_layers_is_sound(eta):
    """Sound result: at eta = 1e-6 (a 700 m silo of 0.2 mm grains) and at eta = 1 (a
    container exactly sqrt(3) r_m across, every grain a border grain), over 1e6 layers,
    the closed form balances eq. (16) layer by layer and tends to eq. (15)."""
    mf = eta_column(eta)
    assert mf.eta == pytest.approx(eta, rel=1e-9)
    n = np.arange(1_000_001)
    load = mf.load(n, 5.0)
    assert np.all(np.isfinite(load))
    # eq. (16): Q_n - Q_{n-1} = Mc g - ((1 - p q) eta Q_{n-1} + (1 - q) eta Mc g).
    step = load[1:] - load[:-1]
    expected = mf.layer_weight - (mf.loss * load[:-1] + (1.0 - mf.weight_gain)
                                  * mf.layer_weight)
    assert np.abs(step - expected).max() <= RESIDUAL * load.max()
    saturated = mf.saturation_load
    assert math.isfinite(saturated)
    if mf.loss * 1e6 > 50:  # deep enough to have saturated
        assert load[-1] == pytest.approx(saturated, rel=1e-12)


def test_a_container_narrower_than_sqrt3_r_m_is_refused():
    """Refusal: eta would exceed 1 (eq. 18)."""
    with pytest.raises(ModelLimitError, match="at least sqrt"):
        MeanField3D(1.5e-3, 1e-3, 15.0, 15.0)


# -- tension that grows without bound -------------------------------------------------------

OVERFLOWING = {"m": 10, "phi": 15.0, "eps": 28.0, "spread": 0.2, "seed": 5}


def test_tension_growing_past_double_precision_is_refused_not_returned_as_inf():
    """Refusal: with eps = 28 and a 20 % spread, contacts pull from the second layer on
    and the forces grow roughly tenfold every 100 layers, past 1.8e308 N near layer 30000.
    Every solver refuses, naming the layer; none returns inf or nan."""
    column = Column2D(layers=40_000, **OVERFLOWING)
    with pytest.raises(ModelLimitError, match=r"exceed double precision .* at layer \d+; "
                                              r"contacts pull from layer 2 on"):
        base_curve(column, "point", 10.0)
    with pytest.raises(ModelLimitError, match="exceed double precision"):
        solve_network(column, "point", 10.0)
    with pytest.raises(ModelLimitError, match=r"packing 0 of the ensemble \(seed 5\): "
                                              r"the contact forces exceed"):
        solve_ensemble(column, 2, "point", 10.0)


def test_forces_still_finite_whose_base_pressure_is_not_are_refused():
    """Refusal: about 1e307 N, a finite force, over a base of 5e-3 m^2 is past 1.8e308 Pa:
    each solver's base pressure refuses, naming the layer, where it returned inf."""
    column = Column2D(20, 7086, 15.0, 30.0, spread=0.4)
    network, curve, ensemble = (solve_network(column), base_curve(column),
                                solve_ensemble(column, 1))
    assert np.isfinite(network.vertical_load).all() and np.isfinite(curve.vertical_load).all()
    assert network.vertical_load.max() > np.finfo(float).max * column.base_area
    for solved in (network, curve, ensemble):
        with pytest.raises(ModelLimitError, match=r"the base pressure exceeds double "
                                                  r"precision \(1\.8e308 Pa\) at layer \d+; "
                                                  r"contacts pull from layer \d+ on"):
            _ = solved.base_pressure
    # Above that layer the pressure is what the load gives.
    rows = 7000
    shallow = solve_network(Column2D(20, rows, 15.0, 30.0, spread=0.4))
    np.testing.assert_array_equal(shallow.base_pressure,
                                  network.vertical_load[:rows] / column.base_area)


@pytest.mark.parametrize("r_m", [1e-300, 1e-160, 9.99e-7])
def test_grains_below_a_micrometre_are_refused_where_their_weights_would_underflow(r_m):
    """At r_m = 1e-160 m a grain's weight is 0.0 and the base pressure 0 (silently); at
    1e-300 m the base area too, and the pressure nan. A micrometre is the floor."""
    with pytest.raises(ValueError, match=r"r_m must lie in \[1e-06, 1\] m"):
        Column2D(3, 5, 15.0, 15.0, r_m=r_m)
    with pytest.raises(ValueError, match=r"r_a must lie in \[1e-06, "):
        MeanField3D(1e-200 if r_m < 1e-100 else 1e-5, r_m, 15.0, 15.0)
    smallest = solve_network(Column2D(3, 5, 15.0, 15.0, r_m=1e-6)).base_pressure
    assert np.all(np.isfinite(smallest)) and np.all(smallest > 0.0)


def test_a_new_top_load_that_overflows_is_refused():
    """Refusal: a solved column whose forces are finite but within 1e12 of the largest
    double cannot take a top load of 1e12 N; a moderate one it can."""
    net = solve_network(Column2D(layers=30_000, **OVERFLOWING), "point", 1.0)
    assert np.all(np.isfinite(net.forces))
    assert np.all(np.isfinite(net.with_top_load(10.0).vertical_load))
    with pytest.raises(ModelLimitError, match="exceed double precision"):
        _ = net.with_top_load(1e12).forces
