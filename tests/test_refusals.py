"""Bad input to granpack's public functions is refused with the parameter's name and
what it takes, never with an error from inside (an AttributeError of None, numpy's own
words, "max() arg is an empty sequence")."""

from __future__ import annotations

import re

import numpy as np
import pytest

import granpack as gp

COLUMN = gp.Column2D(10, 40, 15.0, 15.0, spread=0.1)
ENSEMBLE = gp.solve_ensemble(COLUMN, 2)
CYLINDER = gp.Cylinder(0.05, 1e-3, 15.0, 15.0, spheres=10)

CASES = [
    (lambda: gp.top_load(None, "uniform", 1.0), TypeError, "column must be a Column2D"),
    (lambda: gp.janssen_column(None), TypeError, "column must be a Column2D"),
    (lambda: gp.solve_ensemble(COLUMN, 2, keep_rows=3), TypeError,
     "keep_rows must be a sequence of rows in [0, 39]"),
    (lambda: ENSEMBLE.quantile(1.5), ValueError, "q must lie in [0, 1]; got 1.5"),
    (lambda: ENSEMBLE.quantile("a"), TypeError, "q must be a quantile in [0, 1]"),
    (lambda: ENSEMBLE.quantile(True), TypeError, "q must be a quantile in [0, 1]"),
    (lambda: gp.saturation_lines(COLUMN, 10.0, grain_radii={}), ValueError,
     "grain_radii must map at least one label"),
    (lambda: gp.saturation_lines(COLUMN, 10.0, grain_radii=[1e-3]), TypeError,
     "grain_radii must map at least one label"),
    (lambda: gp.saturation_lines(COLUMN, 10.0, grain_radii={"a": "x"}), TypeError,
     "grain_radii['a'] must be a real number in [1e-06, 1000] m"),
    (lambda: CYLINDER.meanfield(g=5.0), TypeError, "meanfield takes g from the cylinder"),
]


@pytest.mark.parametrize(("call", "error", "says"), CASES,
                         ids=[says.split(" ")[0] + f"-{k}" for k, (_, _, says)
                              in enumerate(CASES)])
def test_bad_input_is_refused_in_the_parameters_words(call, error, says):
    with pytest.raises(error, match=re.escape(says)):
        call()


def test_what_the_refusals_guard_still_works():
    assert gp.top_load(COLUMN, "uniform", 1.0) > 0.0
    assert ENSEMBLE.quantile(np.array([0.05, 0.95])).shape == (2, COLUMN.layers)
    assert ENSEMBLE.quantile(0.5).shape == (COLUMN.layers,)
    assert gp.solve_ensemble(COLUMN, 2, keep_rows=np.array([5, 10])).kept_rows.tolist() == [5, 10]
    view = gp.saturation_lines(COLUMN, 10.0, grain_radii={"2 mm": 1e-3})
    assert [line.label for line in view.lines] == ["2 mm"]
    assert CYLINDER.meanfield(theta=50.0).g == CYLINDER.g


def test_the_narrowest_container_is_one_the_model_takes():
    with pytest.raises(TypeError, match="approx must be True or False"):
        gp.narrowest_radius(1e-3, 1e-3, "no")
    with pytest.raises(gp.ModelLimitError, match="past the model's 1000 m"):
        gp.narrowest_radius(1e3, 1e3)  # 2732 m, which border_rate refuses
    R = gp.narrowest_radius(1e-3, 1e-3)
    assert gp.border_rate(R, 1e-3, 1e-3) <= 1.0


def test_a_range_with_no_upper_end_is_written_open():
    """[0, inf) m: an infinite depth is refused, so the range does not hold it."""
    with pytest.raises(ValueError, match=re.escape("z must be finite, in [0, inf) m")):
        gp.janssen_pressure(np.inf, 0.1, 1500.0, 0.27, 0.5)


def test_a_wall_friction_too_small_for_double_precision_is_not_called_zero():
    """phi = 5e-324 degrees loses nothing to the walls in double precision (p q = 1):
    the refusal says so, not that phi is 0."""
    with pytest.raises(gp.ModelLimitError, match="so close to 0 that p q = 1"):
        _ = gp.MeanField3D(0.05, 1e-3, 5e-324, 15.0).saturation_pressure
