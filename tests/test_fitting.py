"""Effective parameters by least squares: the network, the 3-D mean field, Janssen's K."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from granpack import data
from granpack.checks import ModelLimitError
from granpack.fitting import (
    LIMIT_MARGIN,
    Fit,
    JanssenModel,
    fit_janssen,
    fit_meanfield3d,
    fit_network,
)
from granpack.geometry import Column2D
from granpack.janssen import K_MAX, janssen_pressure
from granpack.meanfield import MeanField3D
from granpack.network import base_curve

COLUMN = Column2D(m=10, layers=200, phi=20.0, eps=15.0)
FILLS = np.arange(1, 201, 4)


def network_curve(column: Column2D, fills: np.ndarray = FILLS, **kwargs) -> np.ndarray:
    return base_curve(column, **kwargs).vertical_load[fills - 1]


def ratio(phi: float, eps: float, theta: float = 60.0) -> float:
    """tan(phi) / tan(theta + eps) = 1 - p of eq. (11)."""
    return math.tan(math.radians(phi)) / math.tan(math.radians(theta + eps))


def saturation(D: np.ndarray, r_a: float, phi: float, eps: float, **kwargs) -> np.ndarray:
    return np.array([MeanField3D(d / 2, r_a, phi, eps, **kwargs).saturation_pressure
                     for d in D])


# --- the network ------------------------------------------------------------------------------


@pytest.mark.parametrize("start", [5.0, 40.0])
def test_network_phi_comes_back_from_another_start(start: float) -> None:
    fit = fit_network(FILLS, network_curve(COLUMN), dataclasses.replace(COLUMN, phi=start))
    assert isinstance(fit, Fit)
    assert fit.kind == "network" and fit.unit == "N" and fit.success
    assert abs(fit.params["phi"] - 20.0) < 0.1
    assert fit.params["phi"] == pytest.approx(20.0, abs=1e-8)
    assert fit.rms <= 1e-12 * network_curve(COLUMN).max()
    assert fit.determined and fit.stderr is not None and fit.correlation is None
    assert fit.at_bound == ()
    # The fitted model is the column, max(fills) layers deep, at the fitted angle.
    assert isinstance(fit.model, Column2D)
    assert fit.model.layers == FILLS.max() and fit.model.phi == fit.params["phi"]
    assert fit.model.eps == COLUMN.eps


def test_network_eps_alone_comes_back() -> None:
    fit = fit_network(FILLS, network_curve(COLUMN), dataclasses.replace(COLUMN, eps=3.0),
                      vary="eps")
    assert abs(fit.params["eps"] - 15.0) < 0.1
    assert fit.model.phi == COLUMN.phi


def test_network_phi_and_eps_come_back_for_unequal_discs() -> None:
    # With a radius spread every row has its own theta, so phi and eps act differently.
    column = Column2D(m=10, layers=200, phi=20.0, eps=15.0, spread=0.2, seed=4)
    fit = fit_network(FILLS, network_curve(column),
                      dataclasses.replace(column, phi=8.0, eps=4.0), vary=("phi", "eps"))
    assert abs(fit.params["phi"] - 20.0) < 0.1
    assert abs(fit.params["eps"] - 15.0) < 0.1
    assert fit.determined and fit.correlation is not None
    assert 0.99 < abs(fit.correlation) <= 1.0  # well fitted, yet strongly correlated


def test_equal_discs_fix_only_the_ratio_of_eq_11() -> None:
    # With one stacking angle the network depends on phi and eps only through
    # tan(phi) / tan(theta + eps): the fit must say so, not invent two angles.
    fit = fit_network(FILLS, network_curve(COLUMN),
                      dataclasses.replace(COLUMN, phi=8.0, eps=4.0), vary=("eps", "phi"))
    assert tuple(fit.params) == ("phi", "eps")  # a fixed order, whatever the caller's
    assert not fit.determined
    assert fit.stderr is None and fit.correlation is None
    assert any("tan(phi) / tan(theta + eps)" in n for n in fit.notes)
    assert ratio(fit.params["phi"], fit.params["eps"]) == pytest.approx(ratio(20.0, 15.0),
                                                                        rel=1e-8)
    assert fit.rms <= 1e-10 * network_curve(COLUMN).max()


def test_network_fit_under_a_top_load() -> None:
    kwargs = {"load": "point", "top_load": 5.0}
    fit = fit_network(FILLS, network_curve(COLUMN, **kwargs),
                      dataclasses.replace(COLUMN, phi=10.0), **kwargs)
    assert abs(fit.params["phi"] - 20.0) < 0.1


def test_network_fit_of_part_of_a_deep_packing_sees_the_same_packing() -> None:
    # A fit on the first 60 layers of a 300-layer column with spread: the radii of the
    # shorter column are the first ones of the longer, so the curve is the same.
    column = Column2D(m=6, layers=300, phi=12.0, eps=10.0, spread=0.15, seed=9)
    fills = np.array([3, 10, 25, 60, 60])
    fit = fit_network(fills, network_curve(column, fills), dataclasses.replace(column, phi=30))
    assert fit.model.layers == 60
    assert fit.params["phi"] == pytest.approx(12.0, abs=1e-7)


def test_fit_fields_are_consistent() -> None:
    y = network_curve(COLUMN) * 1.01
    fit = fit_network(FILLS, y, COLUMN)
    np.testing.assert_allclose(fit.curve, network_curve(fit.model), rtol=1e-14)
    np.testing.assert_allclose(fit.residuals, fit.curve - y, rtol=1e-12, atol=1e-15)
    assert fit.rms == pytest.approx(math.sqrt(np.mean(fit.residuals**2)))
    np.testing.assert_array_equal(fit.x, FILLS)
    np.testing.assert_array_equal(fit.data, y)
    for arr in (fit.x, fit.data, fit.curve, fit.residuals):
        assert not arr.flags.writeable
    lo, hi = fit.bounds["phi"]
    assert lo == 0.0 and hi == pytest.approx(60.0 + 15.0 - LIMIT_MARGIN)
    assert fit.nfev > 0 and isinstance(fit.message, str)


def test_noisy_curve_gives_a_finite_stderr_that_shrinks_with_more_points() -> None:
    rng = np.random.default_rng(3)
    errors = []
    for step in (20, 5, 1):
        fills = np.arange(1, 201, step)
        y = network_curve(COLUMN, fills) * (1.0 + 0.03 * rng.standard_normal(fills.size))
        fit = fit_network(fills, y, dataclasses.replace(COLUMN, phi=10.0))
        assert fit.determined and math.isfinite(fit.stderr["phi"]) and fit.stderr["phi"] > 0
        assert abs(fit.params["phi"] - 20.0) < 5 * fit.stderr["phi"] + 0.05
        errors.append(fit.stderr["phi"])
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.5 * errors[0]  # 20 times the points: ~ 1 / sqrt(20) expected


def test_undetermined_when_the_data_cannot_see_the_parameter() -> None:
    # The top layer touches no wall: its load does not depend on phi.
    fit = fit_network([1, 1, 1], network_curve(COLUMN, np.array([1, 1, 1])) * 1.1, COLUMN)
    assert not fit.determined and fit.stderr is None
    assert any("singular" in n for n in fit.notes)


def test_undetermined_without_degrees_of_freedom() -> None:
    fit = fit_network([50], network_curve(COLUMN, np.array([50])), dataclasses.replace(
        COLUMN, phi=10.0))
    assert fit.params["phi"] == pytest.approx(20.0, abs=1e-6)
    assert not fit.determined and fit.stderr is None
    assert any("no more points" in n for n in fit.notes)


def test_bounds_are_kept_and_reported() -> None:
    fit = fit_network(FILLS, network_curve(COLUMN), COLUMN, bounds={"phi": (25.0, 40.0)})
    assert fit.params["phi"] == pytest.approx(25.0, abs=1e-6)
    assert fit.at_bound == ("phi",)
    assert any("bound" in n for n in fit.notes)


@pytest.mark.parametrize(
    ("kwargs", "exc", "pattern"),
    [
        ({"vary": ("mu",)}, ValueError, r"vary must be one of \('phi', 'eps'\)"),
        ({"vary": ()}, ValueError, "vary must name at least one"),
        ({"vary": ("phi", "phi")}, ValueError, "must not repeat"),
        ({"vary": 3}, TypeError, "vary must name"),
        ({"bounds": {"eps": (0.0, 10.0)}}, ValueError, "bounds names 'eps', which is not"),
        ({"bounds": {"phi": (10.0, 5.0)}}, ValueError, "lo < hi"),
        ({"bounds": {"phi": (0.0, math.nan)}}, ValueError, "must be a finite number"),
        ({"bounds": {"phi": 5.0}}, TypeError, "must be a pair"),
        ({"bounds": {"phi": (0.0, 80.0)}}, ModelLimitError, "bounds reach a limit"),
        ({"bounds": ("phi", 1, 2)}, TypeError, "bounds must map"),
        ({"fills": [0, 5]}, ValueError, r"fills must lie in \[1, 200\]"),
        ({"fills": [5, 201]}, ValueError, r"fills must lie in \[1, 200\]"),
        ({"fills": [2.5, 5]}, ValueError, "whole numbers of layers"),
        ({"fills": [math.nan, 5]}, ValueError, "whole numbers of layers"),
        ({"fills": [True, False]}, TypeError, "whole numbers of layers"),
        ({"fills": ["a", "b"]}, TypeError, "whole numbers of layers"),
        ({"fills": [1, 2, 3]}, ValueError, "equal length"),
        ({"base_load": [1.0, math.nan]}, ValueError, "base_load must be finite"),
        ({"base_load": [1.0, math.inf]}, ValueError, "base_load must be finite"),
        ({"base_load": [1.0, -1.0]}, ValueError, r"base_load must lie in \[0, inf\) N"),
        ({"fills": [], "base_load": []}, ValueError, "between 1"),
        ({"column": "column"}, TypeError, "column must be a Column2D"),
        ({"load": "heavy"}, ValueError, "load must be one of"),
        ({"top_load": 1.0}, ValueError, "top_load must be 0"),
    ],
)
def test_network_fit_refuses_bad_input(kwargs: dict, exc: type, pattern: str) -> None:
    args = {"fills": [5, 10], "base_load": [1.0, 2.0], "column": COLUMN}
    args.update(kwargs)
    fills, load, column = args.pop("fills"), args.pop("base_load"), args.pop("column")
    with pytest.raises(exc, match=pattern):
        fit_network(fills, load, column, **args)


def test_two_parameters_need_two_points() -> None:
    with pytest.raises(ValueError, match=r"between 2 \(one per fitted parameter\)"):
        fit_network([5], [1.0], COLUMN, vary=("phi", "eps"))


# --- the 3-D mean field -----------------------------------------------------------------------

D = np.linspace(0.02, 0.10, 8)  # m
R_A = 1.5e-3  # m


@pytest.mark.parametrize("start", [3.0, 50.0])
def test_meanfield_phi_comes_back(start: float) -> None:
    fit = fit_meanfield3d(D, saturation(D, R_A, 22.0, 15.0), r_a=R_A, phi=start, eps=15.0)
    assert fit.kind == "meanfield3d" and fit.unit == "Pa"
    assert abs(fit.params["phi"] - 22.0) < 0.1
    assert fit.params["phi"] == pytest.approx(22.0, abs=1e-8)
    assert isinstance(fit.model, MeanField3D)
    assert fit.model.R == pytest.approx(D.max() / 2) and fit.model.phi == fit.params["phi"]


def test_meanfield_eps_comes_back() -> None:
    fit = fit_meanfield3d(D, saturation(D, R_A, 22.0, 15.0), r_a=R_A, vary="eps", phi=22.0,
                          eps=2.0)
    assert abs(fit.params["eps"] - 15.0) < 0.1


def test_meanfield_passes_its_keywords_on() -> None:
    kw = {"theta": 55.0, "rho": 1600.0, "k_r": 1.1, "approx": True}
    fit = fit_meanfield3d(D, saturation(D, R_A, 12.0, 20.0, **kw), r_a=R_A, eps=20.0, **kw)
    assert fit.params["phi"] == pytest.approx(12.0, abs=1e-8)
    assert fit.model.theta == 55.0 and fit.model.approx


def test_meanfield_phi_and_eps_fix_only_the_ratio_of_eq_11() -> None:
    # eq. (11)-(15) hold phi and eps only in tan(phi) / tan(theta + eps): the pair is
    # not determined by any P_sat(D), and the fit reports that instead of two numbers.
    fit = fit_meanfield3d(D, saturation(D, R_A, 22.0, 15.0), r_a=R_A, vary=("phi", "eps"),
                          phi=10.0, eps=25.0)
    assert not fit.determined and fit.stderr is None and fit.correlation is None
    assert any("tan(phi) / tan(theta + eps)" in n for n in fit.notes)
    assert ratio(fit.params["phi"], fit.params["eps"]) == pytest.approx(ratio(22.0, 15.0),
                                                                        rel=1e-8)


def test_meanfield_noisy_stderr_shrinks_with_more_points() -> None:
    rng = np.random.default_rng(1)
    errors = []
    for n in (6, 96):
        d = np.linspace(0.02, 0.10, n)
        p = saturation(d, R_A, 22.0, 15.0) * (1.0 + 0.03 * rng.standard_normal(n))
        fit = fit_meanfield3d(d, p, r_a=R_A)
        assert fit.determined and 0.0 < fit.stderr["phi"] < 1.0
        errors.append(fit.stderr["phi"])
    assert errors[1] < 0.5 * errors[0]


def test_li2010_effective_wall_friction() -> None:
    # The paper compares with Li et al. 2010 at phi = eps = 15 degrees; fitted, phi comes
    # out elsewhere, and the fit reproduces the 3 mm saturation pressures much better.
    li = data.li2010().select(3.0)
    r_a = 1.5e-3  # 3 mm beads
    fit = fit_meanfield3d(li.diameter_m, li.pressure_pa, r_a=r_a, eps=15.0)
    paper = saturation(li.diameter_m, r_a, 15.0, 15.0) - li.pressure_pa
    rms_paper = math.sqrt(np.mean(paper**2))
    assert fit.success and fit.determined and fit.at_bound == ()
    assert fit.rms < rms_paper
    assert fit.rms < 0.2 * rms_paper
    assert 0.0 < fit.params["phi"] < 75.0 and math.isfinite(fit.stderr["phi"])
    # The fitted phi is a minimum: a small step either way makes the fit worse.
    for step in (-0.05, 0.05):
        worse = saturation(li.diameter_m, r_a, fit.params["phi"] + step, 15.0) - li.pressure_pa
        assert math.sqrt(np.mean(worse**2)) > fit.rms


def test_liu2009_fit_runs_on_the_shipped_data() -> None:
    liu = data.liu2009()
    r_a = 1.5e-3  # not given by the paper: an assumed 3 mm grain
    fit = fit_meanfield3d(liu.diameter_m, liu.pressure_pa, r_a=r_a, eps=15.0)
    at_paper = saturation(liu.diameter_m, r_a, 15.0, 15.0) - liu.pressure_pa
    assert fit.success and fit.determined
    assert fit.rms < math.sqrt(np.mean(at_paper**2))


@pytest.mark.parametrize(
    ("kwargs", "exc", "pattern"),
    [
        ({"vary": ("theta",)}, ValueError, "vary must be one of"),
        ({"D": [0.05, math.nan]}, ValueError, "D must be finite"),
        ({"D": [0.05, -0.1]}, ValueError, r"D must lie in \(0, 2000\] m"),
        ({"pressure": [100.0, math.nan]}, ValueError, "pressure must be finite"),
        ({"pressure": [100.0, 200.0, 300.0]}, ValueError, "equal length"),
        ({"D": [0.005, 0.05]}, ModelLimitError, r"D\[0\] = 0.005 m: the section filling"),
        ({"r_a": 0.0}, ValueError, r"r_a must lie in \(0, 1000\) m"),
        ({"phi": math.nan}, ValueError, "phi must be a finite number"),
        ({"bounds": {"phi": (0.0, 30.0)}}, ModelLimitError, "no saturation"),
        ({"bounds": {"phi": (5.0, 75.0)}}, ModelLimitError, "bounds reach a limit"),
        ({"R": 0.1}, TypeError, "passes only"),
        ({"theta": 90.0}, ValueError, r"theta must lie in \(0, 90\) degrees"),
    ],
)
def test_meanfield_fit_refuses_bad_input(kwargs: dict, exc: type, pattern: str) -> None:
    args = {"D": [0.05, 0.08], "pressure": [500.0, 800.0], "r_a": R_A}
    args.update(kwargs)
    d, p = args.pop("D"), args.pop("pressure")
    with pytest.raises(exc, match=pattern):
        fit_meanfield3d(d, p, **args)


# --- Janssen's K ----------------------------------------------------------------------------

RHO = 1500.0  # kg/m^3
WIDTH = 0.3  # m
MU = math.tan(math.radians(20.0))


@pytest.mark.parametrize("geometry", ["cylinder", "slab"])
@pytest.mark.parametrize("k_true", [0.05, 0.3, 0.4321, 0.9, K_MAX])
@pytest.mark.parametrize("p0", [0.0, 2e4])
def test_janssen_recovers_known_k(geometry: str, k_true: float, p0: float) -> None:
    z = np.linspace(0.0, 4.0, 60)
    sigma = janssen_pressure(z, WIDTH, RHO, MU, k_true, P0=p0, geometry=geometry)
    fit = fit_janssen(z, sigma, width=WIDTH, rho=RHO, mu_w=MU, P0=p0, geometry=geometry)
    assert fit.kind == "janssen" and fit.unit == "Pa" and fit.success
    assert fit.params["K"] == pytest.approx(k_true, rel=1e-10)
    assert fit.rms <= 1e-9 * float(np.max(sigma))
    assert fit.at_bound == (("K",) if k_true == K_MAX else ())
    assert isinstance(fit.model, JanssenModel)
    np.testing.assert_allclose(fit.model.pressure(z), fit.curve, rtol=1e-15)


def test_janssen_noisy_fit_is_least_squares() -> None:
    rng = np.random.default_rng(7)
    z = np.linspace(0.05, 3.0, 40)
    sigma = janssen_pressure(z, WIDTH, RHO, MU, 0.5) * (1 + 0.02 * rng.standard_normal(z.size))
    fit = fit_janssen(z, sigma, width=WIDTH, rho=RHO, mu_w=MU)

    def cost(k: float) -> float:
        return float(np.sum((janssen_pressure(z, WIDTH, RHO, MU, k) - sigma) ** 2))

    k = fit.params["K"]
    assert k == pytest.approx(0.5, rel=0.05)
    for other in (k * (1 - 1e-6), k * (1 + 1e-6)):
        assert cost(other) >= cost(k)
    assert fit.rms == pytest.approx(math.sqrt(cost(k) / z.size))
    assert fit.determined and 0.0 < fit.stderr["K"] < 0.05 and fit.at_bound == ()


def test_janssen_hydrostatic_data_end_on_the_lower_bound() -> None:
    z = np.linspace(0.0, 2.0, 20)
    fit = fit_janssen(z, RHO * 9.81 * z, width=WIDTH, rho=RHO, mu_w=MU, bounds=(0.1, K_MAX))
    assert fit.params["K"] == pytest.approx(0.1)
    assert fit.at_bound == ("K",)
    # A lower bound of 0 is open: the search stops just above it, never at K = 0.
    fit = fit_janssen(z, RHO * 9.81 * z, width=WIDTH, rho=RHO, mu_w=MU)
    assert 0.0 < fit.params["K"] <= 1e-5 and fit.at_bound == ("K",)


@pytest.mark.parametrize(
    ("kwargs", "exc", "pattern"),
    [
        ({"mu_w": 0.0}, ValueError, r"mu_w must lie in \(0, inf\)"),
        ({"depth": np.zeros(5)}, ValueError, "at least one depth above 0"),
        ({"pressure": np.ones(4)}, ValueError, "same shape"),
        ({"pressure": -np.ones(5)}, ValueError, r"pressure must lie in \[0, inf\) Pa"),
        ({"pressure": [1, 1, 1, 1, math.nan]}, ValueError, "pressure must be finite"),
        ({"bounds": (0.5, 0.4)}, ValueError, "bounds must have lo < hi"),
        ({"bounds": (0.1, 2.0)}, ValueError, r"bounds\[1\] must lie in \(0, 1.1\]"),
        ({"bounds": (-0.1, 1.0)}, ValueError, r"bounds\[0\] must lie in \[0, 1.1\)"),
        ({"bounds": 0.5}, TypeError, "bounds must be a pair"),
        ({"g": 0.0}, ValueError, "g and P0 are both 0"),
        ({"depth": ["a"] * 5}, TypeError, "depth must be a real number"),
        ({"geometry": "square"}, ValueError, "geometry must be one of"),
        ({"width": 0.0}, ValueError, r"width must lie in \(0, 1000\] m"),
    ],
)
def test_janssen_fit_refuses_bad_input(kwargs: dict, exc: type, pattern: str) -> None:
    args = {"depth": np.linspace(0, 1, 5), "pressure": np.ones(5), "width": WIDTH,
            "rho": RHO, "mu_w": MU}
    args.update(kwargs)
    z, p = args.pop("depth"), args.pop("pressure")
    with pytest.raises(exc, match=pattern):
        fit_janssen(z, p, **args)


def test_data_far_past_any_model_curve_keep_a_finite_rms_and_say_why_nothing_moved():
    """Loads of 1e200 N: their squared residuals overflowed the cost to inf, the fit
    stopped where it started and gave rms = inf. The rms is now the misfit itself."""
    column = Column2D(10, 60, 15.0, 15.0)
    fit = fit_network(range(1, 61), [1e200] * 60, column)
    assert math.isfinite(fit.rms) and fit.rms == pytest.approx(1e200, rel=1e-12)
    assert np.all(np.isfinite(fit.residuals))
    assert any("does not change with phi" in note for note in fit.notes)
