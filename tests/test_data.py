"""The paper's validation data and fits (section 3.3, Table 1, eq. 21-22).

Conventions: docs/model.md section 4.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from granpack import MeanField3D, data
from granpack.data import (
    LineFit,
    SaturationData,
    fit_line,
    li2010,
    liu2009,
    pressure_from_mass,
    validate_li2010,
    validate_liu2009,
)
from granpack.saturation import model_over_points

# Table 1 as printed: D (mm), P_3mm (Pa), P_5mm (Pa).
TABLE1_D = [21.3, 27.0, 33.8, 47.2, 68.2, 103.9]
TABLE1_P3 = [205.17, 262.73, 390.90, 549.05, 836.51, 1375.77]
TABLE1_P5 = [221.12, 227.48, 290.90, 386.35, 775.32, 1246.77]


# --- Table 1 --------------------------------------------------------------------------------


def test_li2010_holds_table1_masses() -> None:
    li = li2010()
    assert len(li) == 12
    assert li.sizes_mm() == (3.0, 5.0)
    np.testing.assert_array_equal(li.select(3).diameter_mm, TABLE1_D)
    np.testing.assert_array_equal(li.select(5).diameter_mm, TABLE1_D)
    np.testing.assert_array_equal(li.select(3).mass_g, [7.46, 15.35, 35.79, 98.03, 311.82, 1190.26])
    np.testing.assert_array_equal(li.select(5).mass_g, [8.04, 13.29, 26.56, 68.98, 289.01, 1078.65])
    assert set(li.status) == {"measured"}


def test_table1_pressures_come_back_from_the_masses_3mm() -> None:
    p = li2010().select(3).pressure_pa
    np.testing.assert_array_equal(np.round(p, 2), TABLE1_P3)


def test_table1_pressures_come_back_from_the_masses_5mm_but_one_misprint() -> None:
    p = li2010().select(5).pressure_pa
    rounded = np.round(p, 2)
    # D = 33.8 mm: Q = 26.56 g gives 290.09 Pa; the table prints 290.90 (a misprint).
    assert rounded[2] == 290.09
    assert TABLE1_P5[2] == 290.90
    # D = 27 mm: Q = 13.29 g gives 227.474986 Pa, 1.4e-5 below the rounding boundary of
    # the printed 227.48 (the paper rounded a less precise intermediate).
    assert rounded[1] == 227.47
    assert abs(p[1] - 227.475) < 2e-5
    others = [0, 3, 4, 5]
    np.testing.assert_array_equal(rounded[others], np.asarray(TABLE1_P5)[others])


def test_units_of_the_loaded_data() -> None:
    li = li2010()
    np.testing.assert_allclose(li.diameter_m, li.diameter_mm / 1000, rtol=1e-15)
    np.testing.assert_allclose(li.mass_kg, li.mass_g / 1000, rtol=1e-15)
    np.testing.assert_allclose(li.particle_size_m, li.particle_size_mm / 1000, rtol=1e-15)
    np.testing.assert_allclose(
        li.pressure_pa, li.mass_kg * 9.8 / (np.pi * li.diameter_m**2 / 4), rtol=1e-15
    )
    assert li.g == 9.8


def test_loaded_data_is_frozen() -> None:
    li = li2010()
    with pytest.raises(dataclasses.FrozenInstanceError):
        li.source = "x"  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        li.mass_g[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        li.select(3).diameter_mm[0] = 1.0


# --- the validation of section 3.3 (docs/model.md section 4) -----------------------------------


def test_3mm_fit() -> None:
    v = validate_li2010()
    assert round(v.fit_3mm.slope, 3) == 14.145
    assert round(v.fit_3mm.intercept, 1) == -107.2
    # The paper's "correlation coefficient" 0.998 is r^2 = 0.998548, which rounds to 0.999:
    # the paper truncated it (r itself, 0.99927, is further off).
    assert v.fit_3mm.r_squared == pytest.approx(0.998548, abs=1e-6)
    assert math.floor(v.fit_3mm.r_squared * 1000) / 1000 == 0.998


def test_5mm_fit() -> None:
    v = validate_li2010()
    assert round(v.fit_5mm.r_squared, 2) == 0.98
    # Not printed in the paper; recorded so that a change shows.
    assert v.fit_5mm.slope == pytest.approx(13.0102, abs=1e-4)
    assert v.fit_5mm.intercept == pytest.approx(-129.028, abs=1e-3)


def test_eq21_refit_with_the_3mm_slope() -> None:
    v = validate_li2010()
    assert v.refit_5mm.fixed_slope
    assert v.refit_5mm.slope == v.fit_3mm.slope
    assert round(v.refit_5mm.slope, 3) == 14.145
    assert round(v.refit_5mm.intercept) == -186
    assert v.refit_5mm.intercept == pytest.approx(-186.040, abs=1e-3)


def test_predicted_5mm_intercept_and_relative_error() -> None:
    v = validate_li2010()
    # The paper prints 178.67 without its sign: eq. (19)'s B r_a scaled by 5/3.
    assert round(v.predicted_intercept_5mm, 2) == -178.67
    assert round(-107.2 * 5 / 3, 2) == -178.67
    assert round(100 * v.relative_error, 1) == 4.1
    # The paper's own rounded figures give the same 4.1 %.
    assert round(100 * abs(-186 + 178.67) / 178.67, 1) == 4.1


# --- Liu et al. 2009 and eq. (22) ------------------------------------------------------------

LIU_MASS_G = [18.1, 26.3, 40.8, 62.4, 84.6, 95.0, 128.0]
LIU_PRINTED_D = [25.4, 29.5, 33.1, 39.4, 43.7, 46.3]


def test_liu2009_pairs_masses_and_diameters_as_printed() -> None:
    liu = liu2009()
    np.testing.assert_array_equal(liu.mass_g, LIU_MASS_G)
    np.testing.assert_array_equal(liu.diameter_mm[:6], LIU_PRINTED_D)
    assert liu.particle_size_mm is None
    assert liu.particle_size_m is None
    assert liu.sizes_mm() == ()


def test_liu2009_reconstructed_row_is_marked() -> None:
    liu = liu2009()
    assert list(liu.status) == ["measured"] * 6 + ["reconstructed"]
    (row,) = np.flatnonzero(liu.status == "reconstructed")
    assert liu.mass_g[row] == 128.0  # the mass printed without a diameter
    assert liu.diameter_mm[row] == 50.0


def test_eq22_comes_back_with_the_reconstructed_diameter() -> None:
    fit = validate_liu2009()
    assert round(fit.r_squared, 4) == 0.9638
    # With the exact pi the line is 11.011 D + 70.523, 0.05 % below eq. (22) ...
    assert round(fit.slope, 3) == 11.011
    assert round(fit.intercept, 3) == 70.523
    # ... which is the factor pi / 3.14: the paper's digits come back with pi = 3.14.
    paper_pi = fit_line(liu2009().diameter_mm, liu2009().pressure_pa * np.pi / 3.14)
    assert round(paper_pi.slope, 3) == 11.017
    assert round(paper_pi.intercept, 3) == 70.559
    assert paper_pi.r_squared == pytest.approx(fit.r_squared, rel=1e-12)


def _liu_fit(d7: float, pi: float = np.pi) -> LineFit:
    d = np.append(LIU_PRINTED_D, d7)
    return fit_line(d, np.asarray(LIU_MASS_G) * 1e-3 * 9.8 / (pi * (d * 1e-3) ** 2 / 4))


def test_reconstructed_diameter_is_the_best_at_the_printed_precision() -> None:
    # Every 0.1 mm step above the last printed diameter: 50.0 mm is the best by each
    # criterion separately (r^2 alone does not depend on pi).
    candidates = np.round(np.arange(46.4, 70.0, 0.1), 1)

    def best(score) -> float:
        return float(candidates[np.argmin([score(d) for d in candidates])])

    assert best(lambda d: abs(_liu_fit(d).r_squared - 0.9638)) == 50.0
    for pi in (np.pi, 3.14):
        assert best(lambda d, pi=pi: abs(_liu_fit(d, pi).slope - 11.017)) == 50.0
        assert best(lambda d, pi=pi: abs(_liu_fit(d, pi).intercept - 70.559)) == 50.0


def test_eq22_pins_the_seventh_diameter_to_a_few_micrometres() -> None:
    # The continuous solutions, to 0.1 mm all 50.0 (the file header quotes them).
    def root(f, lo: float = 49.9, hi: float = 50.1) -> float:
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if (f(mid) > 0) == (f(lo) > 0):
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)

    assert root(lambda d: _liu_fit(d).r_squared - 0.9638) == pytest.approx(50.0019, abs=1e-4)
    assert root(lambda d: _liu_fit(d, 3.14).slope - 11.017) == pytest.approx(49.9994, abs=1e-4)
    assert root(lambda d: _liu_fit(d, 3.14).intercept - 70.559) == pytest.approx(50.0, abs=1e-4)


# --- fit_line -------------------------------------------------------------------------------


def test_free_fit_matches_polyfit_and_pearson() -> None:
    rng = np.random.default_rng(3)
    x = np.linspace(20, 100, 9)
    y = 12.0 * x - 80.0 + rng.normal(0, 20, x.size)
    fit = fit_line(x, y)
    slope, intercept = np.polyfit(x, y, 1)
    assert fit.slope == pytest.approx(slope, rel=1e-12)
    assert fit.intercept == pytest.approx(intercept, rel=1e-12)
    assert fit.r_squared == pytest.approx(np.corrcoef(x, y)[0, 1] ** 2, rel=1e-12)
    assert not fit.fixed_slope


def test_fixed_slope_fit_is_least_squares() -> None:
    li = li2010().select(5)
    x, y = li.diameter_mm, li.pressure_pa
    fit = fit_line(x, y, slope=14.145)
    residual = y - (14.145 * x + fit.intercept)
    assert abs(residual.sum()) < 1e-10 * np.abs(y).sum()

    def sse(a: float) -> float:
        return float(np.sum((y - 14.145 * x - a) ** 2))

    assert sse(fit.intercept) < sse(fit.intercept + 1e-3)
    assert sse(fit.intercept) < sse(fit.intercept - 1e-3)
    assert fit.slope == 14.145 and fit.fixed_slope
    assert fit.r_squared == pytest.approx(1 - sse(fit.intercept) / np.sum((y - y.mean()) ** 2))


def test_fixed_slope_equal_to_the_free_one_gives_the_free_fit() -> None:
    x = np.array([1.0, 2.0, 4.0, 7.0])
    y = np.array([3.0, 4.5, 9.0, 14.0])
    free = fit_line(x, y)
    fixed = fit_line(x, y, slope=free.slope)
    assert fixed.intercept == pytest.approx(free.intercept, rel=1e-14)
    assert fixed.r_squared == pytest.approx(free.r_squared, rel=1e-14)


@pytest.mark.parametrize(
    ("args", "exc", "pattern"),
    [
        (([1.0, 2.0], [1.0]), ValueError, "equal length"),
        (([1.0], [1.0]), ValueError, "at least 2 points"),
        (([1.0, 1.0], [1.0, 2.0]), ValueError, "2 distinct diameters"),
        (([1.0, 2.0], [5.0, 5.0]), ValueError, "P_Pa must not be constant"),
        (([1.0, math.nan], [1.0, 2.0]), ValueError, "D_mm must be finite"),
        (([1.0, 2.0], [1.0, math.inf]), ValueError, "P_Pa must be finite"),
        ((["a", "b"], [1.0, 2.0]), TypeError, "D_mm must be a real number"),
        (([1.0, 2.0], [1.0, 2.0], math.nan), ValueError, "slope must be a finite number"),
        (([1.0, 2.0], [1.0, 2.0], "14"), TypeError, "slope must be a real number"),
        (([1.0, 2.0], [-1e300, 1e300]), ValueError, "overflows"),
    ],
)
def test_fit_line_refuses_bad_input(args: tuple, exc: type, pattern: str) -> None:
    with pytest.raises(exc, match=pattern):
        fit_line(*args)


# --- pressure_from_mass and the loaders -------------------------------------------------------


def test_pressure_from_mass() -> None:
    p = pressure_from_mass(1.0, 0.1)
    assert isinstance(p, float)
    assert p == pytest.approx(9.8 / (np.pi * 0.01 / 4), rel=1e-15)
    assert pressure_from_mass(1.0, 0.1, g=9.81) == pytest.approx(p * 9.81 / 9.8, rel=1e-15)
    both = pressure_from_mass([1.0, 2.0], 0.1)
    np.testing.assert_allclose(both, [p, 2 * p], rtol=1e-15)
    assert pressure_from_mass(0.0, 0.1) == 0.0


@pytest.mark.parametrize(
    ("args", "kwargs", "exc", "pattern"),
    [
        ((-1.0, 0.1), {}, ValueError, r"mass_kg must lie in \[0, inf\) kg"),
        ((1.0, 0.0), {}, ValueError, r"D_m must lie in \(0, inf\) m"),
        ((1.0, math.nan), {}, ValueError, "D_m must be finite"),
        ((math.inf, 0.1), {}, ValueError, "mass_kg must be finite"),
        ((1.0, "x"), {}, TypeError, "D_m must be a real number"),
        ((1.0, 0.1), {"g": 0.0}, ValueError, r"g must lie in \(0, 100\] m/s\^2"),
        ((1.0, 0.1), {"g": "9.8"}, TypeError, "g must be a real number"),
        (([1.0, 2.0], [0.1, 0.2, 0.3]), {}, ValueError, "must broadcast"),
        ((1e300, 1e-300), {}, ValueError, "overflows"),
    ],
)
def test_pressure_from_mass_refuses_bad_input(args, kwargs, exc, pattern) -> None:
    with pytest.raises(exc, match=pattern):
        pressure_from_mass(*args, **kwargs)


def test_select_refuses_unknown_sizes() -> None:
    with pytest.raises(ValueError, match=r"particle_size_mm must be one of \(3.0, 5.0\)"):
        li2010().select(4)
    with pytest.raises(ValueError, match="gives no particle size"):
        liu2009().select(3)
    with pytest.raises(TypeError, match="particle_size_mm must be a real number"):
        li2010().select("3")


def test_validators_refuse_other_data() -> None:
    with pytest.raises(TypeError, match="data must be a SaturationData"):
        validate_li2010({"D": [1, 2]})  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="data must be a SaturationData"):
        validate_liu2009(3)  # type: ignore[arg-type]


def test_missing_data_file_is_a_clear_error(monkeypatch, tmp_path) -> None:
    monkeypatch.setattr(data, "DATASETS", tmp_path / "nowhere")
    with pytest.raises(FileNotFoundError, match=r"datasets/li2010\.csv is missing.*reinstall"):
        li2010()
    with pytest.raises(FileNotFoundError, match=r"liu2009\.csv is missing"):
        liu2009()


def test_malformed_file_is_a_clear_error(monkeypatch, tmp_path) -> None:
    monkeypatch.setattr(data, "DATASETS", tmp_path)
    (tmp_path / "liu2009.csv").write_text("# x\ndiameter_mm,mass_g,status\n25.4,18.1,guessed\n")
    with pytest.raises(ValueError, match="status must be one of"):
        liu2009()
    (tmp_path / "liu2009.csv").write_text("diameter_mm,mass_g\n25.4,18.1\n")
    with pytest.raises(ValueError, match="expected columns"):
        liu2009()
    (tmp_path / "liu2009.csv").write_text("diameter_mm,mass_g,status\n25.4,lots,measured\n")
    with pytest.raises(ValueError, match="non-number"):
        liu2009()


def test_csv_headers_give_the_source() -> None:
    for name, words in [
        ("li2010.csv", ["Li et al. 2010", "Table 1", "g = 9.8", "290.90", "290.09"]),
        ("liu2009.csv", ["Liu et al. 2009", "eq. (22)", "reconstructed", "3.14"]),
    ]:
        text = (data.DATASETS / name).read_text(encoding="utf-8")
        header = "\n".join(ln for ln in text.splitlines() if ln.startswith("#"))
        for word in words:
            assert word in header, (name, word)


def test_saturation_data_is_the_documented_type() -> None:
    assert isinstance(li2010(), SaturationData)
    assert isinstance(liu2009(), SaturationData)


def test_the_li2010_intercepts_are_out_of_the_models_reach():
    """B / A of eq. (20) is k_r (6 q - 3) / sqrt(3) - 1 > -1 whenever q > 1/2 (phi below
    theta + eps); Li 2010's lines imply about -2.5, whatever the friction."""
    check = validate_li2010()
    assert check.ratio_floor == -1.0
    assert check.ratio_3mm == pytest.approx(-2.53, abs=0.01)
    assert check.ratio_5mm == pytest.approx(-2.63, abs=0.01)
    for phi, eps in ((1.0, 0.0), (15.0, 15.0), (40.0, 25.0), (59.0, 0.5)):
        model = MeanField3D(0.05, 1.5e-3, phi, eps)
        A, B = model.coefficients
        assert model.q > 0.5
        assert B / A > check.ratio_floor > check.ratio_3mm


def test_eq19_with_the_papers_friction_lies_far_above_the_points():
    li = model_over_points(li2010())
    assert li.min() == pytest.approx(2.1, abs=0.05) and li.max() == pytest.approx(3.56, abs=0.05)
    liu = model_over_points(liu2009(), r_a=1.5e-3)
    assert liu.min() == pytest.approx(2.04, abs=0.05) and liu.max() == pytest.approx(2.37, abs=0.05)
    with pytest.raises(ValueError, match="gives no particle size: pass r_a"):
        model_over_points(liu2009())


def test_a_fitted_line_is_evaluated_in_pascals_at_millimetres():
    fit = validate_li2010().fit_3mm
    d = np.array([21.0, 50.0, 104.0])
    np.testing.assert_allclose(fit.pressure(d), fit.slope * d + fit.intercept, rtol=1e-15)
    assert isinstance(fit.pressure(50.0), float)
    # The line passes through the mean of the points it was fitted to (least squares).
    rows = li2010().select(3.0)
    assert fit.pressure(rows.diameter_mm.mean()) == pytest.approx(rows.pressure_pa.mean())
    with pytest.raises(ValueError, match="D_mm must be finite"):
        fit.pressure(math.nan)
