"""The column's geometry beyond the network: the model's limits, layer depths, the grid
of contacts."""

from __future__ import annotations

import numpy as np
import pytest

from granpack import Column2D, ModelLimitError


@pytest.mark.parametrize("spread", [0.0, 0.2])
def test_the_limits_are_the_stacking_angles_against_friction(spread: float) -> None:
    column = Column2D(6, 40, 10.0, 12.0, spread=spread, seed=4)
    limits = column.limits()
    theta = np.degrees(column.theta)
    assert limits["theta_min"] == theta.min() and limits["theta_max"] == theta.max()
    assert limits["eps_max"] == pytest.approx(90.0 - theta.max(), abs=1e-12)
    assert limits["phi_max"] == pytest.approx(theta.min() + 12.0, abs=1e-12)
    if spread == 0.0:  # equal discs stack at 60 degrees
        assert limits["theta_min"] == pytest.approx(60.0) == limits["theta_max"]
    # Just inside each bound the column stands; on it, the model refuses it.
    eps, phi = limits["eps_max"] - 1e-6, limits["phi_max"] - 1e-6
    Column2D(6, 40, 10.0, eps, spread=spread, seed=4)
    Column2D(6, 40, phi, 12.0, spread=spread, seed=4)
    with pytest.raises(ModelLimitError, match="theta"):
        Column2D(6, 40, 10.0, limits["eps_max"] + 1e-6, spread=spread, seed=4)
    with pytest.raises(ModelLimitError, match="phi"):
        Column2D(6, 40, limits["phi_max"] + 1e-6, 12.0, spread=spread, seed=4)


@pytest.mark.parametrize("spread", [0.0, 0.3])
def test_layer_depths_run_from_the_top_grains_bottom_to_the_bottom_grains(spread: float):
    column = Column2D(3, 25, 15.0, 15.0, spread=spread, seed=2)
    _, y, r, layer = column.particles
    bottom = np.array([np.min(y[layer == i] - r[layer == i]) for i in range(column.layers)])
    top = np.max(y + r)
    np.testing.assert_allclose(column.depths, top - bottom, rtol=1e-14)
    assert column.depths[0] == pytest.approx(2.0 * column.radii[0], rel=1e-14)
    assert np.all(np.diff(column.depths) > 0.0)
    if spread == 0.0:  # one rise of 2 r_m sin 60 a layer
        np.testing.assert_allclose(np.diff(column.depths), np.sqrt(3) * column.r_m,
                                   rtol=1e-12)


def test_the_contact_grid_has_a_cell_centred_on_every_contact():
    column = Column2D(4, 7, 15.0, 15.0, spread=0.1, seed=1)
    x, y, width, height = column.contact_grid
    x0, y0, x1, y1 = column.contact_segments()
    cell = width / column.contacts_per_row
    mid = 0.5 * (x0 + x1)
    # Contact c's midpoint is the centre of column c of the grid.
    np.testing.assert_allclose(mid, x + cell * (np.arange(column.contacts_per_row) + 0.5)
                               * np.ones((column.layers, 1)), rtol=1e-14)
    assert cell == column.r_m and x + width == (2 * column.m + 1) * column.r_m
    # The rows span from the base layer's centres up to the top layer's.
    assert y == 0.0 == y1.min() and height == y0.max() == column.heights[0]


def test_a_refusal_never_shows_a_value_rounded_onto_its_bound() -> None:
    """Six digits of 29.999999999 read "30", the bound it is refused for being at."""
    with pytest.raises(ModelLimitError, match=r"must be below 30; got eps = 29\.999999999$"):
        Column2D(10, 10, 15.0, 29.999999999)
    with pytest.raises(ValueError, match=r"phi must lie in \[0, 90\) degrees; got 90$"):
        Column2D(10, 10, 90.0, 15.0)  # a value on its bound is shown as it is


def test_an_integer_past_every_float_is_refused_by_its_range() -> None:
    with pytest.raises(ValueError, match=r"phi must lie in \[0, 90\) degrees; got an "
                                         r"integer of 401 digits"):
        Column2D(10, 10, 10**400, 15.0)
