"""The force distribution P(f): normalisation, the network's narrow box, DEM contacts."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest
from scipy.integrate import quad

from granpack.contactkinds import GRAIN_GRAIN, GRAIN_WALL, KINDS
from granpack.dem import simulate
from granpack.distribution import (
    SHALLOW_BANDS,
    ForceDistribution,
    exponential_tail,
    force_distribution,
    mueth_jaeger_nagel,
    q_model,
)
from granpack.ensemble import solve_ensemble
from granpack.geometry import Column2D
from granpack.network import solve_network


def network(spread: float = 0.0, seed: int = 0, **kwargs):
    return solve_network(Column2D(m=10, layers=400, phi=15.0, eps=15.0, spread=spread,
                                  seed=seed), **kwargs)


def integral(d: ForceDistribution) -> float:
    return float(np.sum(d.density * np.diff(d.edges)))


# --- reference curves -----------------------------------------------------------------------


@pytest.mark.parametrize("supports", [1, 2, 3, 6])
def test_q_model_is_normalised_with_mean_one(supports: int) -> None:
    total, _ = quad(lambda f: q_model(f, supports), 0.0, np.inf)
    mean, _ = quad(lambda f: f * q_model(f, supports), 0.0, np.inf)
    assert total == pytest.approx(1.0, abs=1e-9)
    assert mean == pytest.approx(1.0, abs=1e-9)


def test_q_model_two_supports_is_4f_exp_minus_2f() -> None:
    f = np.array([0.0, 0.1, 1.0, 2.5, 30.0])
    np.testing.assert_allclose(q_model(f), 4 * f * np.exp(-2 * f), rtol=1e-14, atol=0.0)
    assert q_model(-0.5) == 0.0 and isinstance(q_model(1.0), float)


@pytest.mark.parametrize("beta", [0.5, 1.5, 3.0])
def test_exponential_tail_is_normalised(beta: float) -> None:
    total, _ = quad(lambda f: exponential_tail(f, beta), 0.0, np.inf)
    mean, _ = quad(lambda f: f * exponential_tail(f, beta), 0.0, np.inf)
    assert total == pytest.approx(1.0, abs=1e-9)
    assert mean == pytest.approx(1.0 / beta, rel=1e-8)
    assert exponential_tail(-1.0, beta) == 0.0


@pytest.mark.parametrize(("b", "beta"), [(0.75, 1.5), (0.0, 1.0), (1.0, 2.0)])
def test_mueth_jaeger_nagel_is_normalised(b: float, beta: float) -> None:
    total, _ = quad(lambda f: mueth_jaeger_nagel(f, b, beta), 0.0, np.inf)
    assert total == pytest.approx(1.0, abs=1e-9)


def test_mueth_jaeger_nagel_prefactor_is_the_papers() -> None:
    # a ~ 3 for b = 0.75, beta = 1.5 (Mueth, Jaeger and Nagel 1998).
    assert mueth_jaeger_nagel(0.0) / (1 - 0.75) == pytest.approx(3.03, abs=0.01)


@pytest.mark.parametrize(
    ("call", "exc", "pattern"),
    [
        (lambda: q_model(math.nan), ValueError, "f must be finite"),
        (lambda: q_model(math.inf), ValueError, "f must be finite"),
        (lambda: q_model("1"), TypeError, "f must be a real number"),
        (lambda: q_model(1.0, 0), ValueError, r"supports must lie in \[1, 100\]"),
        (lambda: exponential_tail(1.0, 0.0), ValueError, r"beta must lie in \(0, 100\]"),
        (lambda: mueth_jaeger_nagel(1.0, b=1.5), ValueError, r"b must lie in \[0, 1\]"),
    ],
)
def test_reference_curves_refuse_bad_input(call, exc: type, pattern: str) -> None:
    with pytest.raises(exc, match=pattern):
        call()


# --- the network --------------------------------------------------------------------------------


@pytest.mark.parametrize("spread", [0.0, 0.1, 0.2])
def test_density_integrates_to_one_and_f_has_mean_one(spread: float) -> None:
    net = network(spread, seed=1)
    for d in (force_distribution(net), force_distribution(net, rows=slice(None), bins=13)):
        assert integral(d) == pytest.approx(1.0, rel=1e-12)
        assert d.mean == pytest.approx(1.0, rel=1e-12)
        assert d.edges[0] <= d.f.min() and d.f.max() <= d.edges[-1]
    d = force_distribution(net)
    # Deepest half by default: rows 200..399 of 2m = 20 contacts.
    assert d.contacts == 200 * 20 and d.groups == 200 and d.normalisation == "row"
    # Each row is over its own mean.
    np.testing.assert_allclose(d.f.reshape(200, 20).mean(axis=1), 1.0, rtol=1e-12)


def test_equal_discs_sit_in_a_narrow_box() -> None:
    # Measured: max |f - 1| = 0.0618, std 0.039 over the deepest 200 rows (the wall
    # friction tilts every row by the same few per cent). Bounds with a margin.
    d = force_distribution(network())
    assert d.half_width < 0.07
    assert np.all(np.abs(d.f - 1.0) < 0.07)
    assert d.spread < 0.045
    assert d.tension == 0 and d.tension_fraction == 0.0
    # Far narrower than the q-model's (whose standard deviation is 1 / sqrt(2)).
    assert d.spread < 0.1 / math.sqrt(2.0)
    # The rows right under the top are wider: the borders' share has not spread yet.
    assert force_distribution(network(), rows=slice(0, 10)).half_width > 0.2


@pytest.mark.parametrize(("spread", "bound"), [(0.1, 0.16), (0.2, 0.3)])
def test_radius_spread_widens_the_box(spread: float, bound: float) -> None:
    # Measured over seeds 0..19, deepest half: median half-width 0.120 (max 0.134) for
    # spread 0.1; 0.215 (max 0.253) for spread 0.2.
    widths = [force_distribution(network(spread, seed)).half_width for seed in range(5)]
    assert max(widths) < bound
    assert min(widths) > force_distribution(network()).half_width


def test_rows_select_which_contacts() -> None:
    net = network()
    assert force_distribution(net, rows=[399]).contacts == 20
    assert force_distribution(net, rows=np.arange(10)).groups == 10
    everything = force_distribution(net, rows=slice(None))
    np.testing.assert_allclose(everything.f, (net.forces / net.forces.mean(1, keepdims=True))
                               .ravel(), rtol=1e-15)


def test_raw_arrays_and_ensembles() -> None:
    forces = [network(0.1, seed).forces for seed in range(3)]
    single = force_distribution(forces[0])
    np.testing.assert_array_equal(single.f, force_distribution(network(0.1, 0)).f)
    stacked = force_distribution(np.stack(forces))
    assert stacked.contacts == 3 * 200 * 20 and stacked.groups == 3 * 200
    pooled = np.concatenate([force_distribution(f).f for f in forces])
    np.testing.assert_allclose(stacked.f, pooled, rtol=1e-15)
    assert integral(stacked) == pytest.approx(1.0, rel=1e-12)


def test_tension_is_counted_and_kept_in_range() -> None:
    forces = np.array([[1.0, 2.0, -0.5, 3.0], [1.0, 1.0, 1.0, 1.0]])
    d = force_distribution(forces, rows=slice(None), bins=7)
    assert d.tension == 1 and d.tension_fraction == pytest.approx(1 / 8)
    assert d.f.min() == pytest.approx(-0.5 / 1.375)
    assert d.edges[0] <= d.f.min() < 0.0
    assert integral(d) == pytest.approx(1.0)
    assert d.contacts == 8  # nothing dropped


def test_given_edges_must_cover_every_force() -> None:
    forces = np.array([[1.0, 2.0, -0.5, 3.0]])
    d = force_distribution(forces, bins=[-1.0, 0.0, 1.0, 3.0])
    assert integral(d) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="bins must cover every f"):
        force_distribution(forces, bins=[0.0, 1.0, 3.0])


def test_equal_forces_get_a_unit_bin() -> None:
    d = force_distribution(np.ones((3, 4)), bins=1)
    np.testing.assert_allclose(d.edges, [0.5, 1.5])
    assert d.half_width == 0.0 and d.spread == 0.0 and integral(d) == 1.0


@pytest.mark.parametrize(
    ("source", "kwargs", "exc", "pattern"),
    [
        (np.ones(5), {}, ValueError, r"shape \(rows, contacts\)"),
        (np.ones((1, 1, 1, 1)), {}, ValueError, r"shape \(rows, contacts\)"),
        (np.array([[1.0, math.nan]]), {}, ValueError, "source must be finite"),
        ("forces", {}, TypeError, "source must be a real number"),
        (np.zeros((2, 3)), {}, ValueError, "row 1 has a mean contact force of 0 N"),
        (np.zeros((2, 2, 3)), {}, ValueError, "row 1 of packing 0"),
        (np.ones((2, 3)), {"rows": [2]}, ValueError, r"rows must be whole numbers in \[0, 1\]"),
        (np.ones((2, 3)), {"rows": slice(5, 9)}, ValueError, "rows selects no row"),
        (np.ones((2, 3)), {"rows": [0.5]}, TypeError, "rows must be None, a slice"),
        (np.ones((2, 3)), {"bins": 0}, ValueError, r"bins must lie in \[1, 10000\]"),
        (np.ones((2, 3)), {"bins": True}, TypeError, "bins must be a real number"),
        (np.ones((2, 3)), {"bins": [1.0, 0.5]}, ValueError, "increasing"),
        (np.ones((2, 3)), {"band": 0.01}, ValueError, "band applies to a DEM run only"),
        (np.ones((0, 3)), {}, ValueError, "at least one row"),
    ],
)
def test_refusals(source, kwargs: dict, exc: type, pattern: str) -> None:
    with pytest.raises(exc, match=pattern):
        force_distribution(source, **kwargs)


# --- DEM contacts -------------------------------------------------------------------------------


@dataclass
class FakeRun:
    """A DEM run's contacts alone, shaped by hand."""

    contacts: dict = field(default_factory=dict)


def dem_run(layers: int, seed: int = 0, diameter: float = 2e-3) -> FakeRun:
    """A hexagonal pile: forces grow with depth, scattered by +-30 %; walls pushing hard."""
    rng = np.random.default_rng(seed)
    rise = diameter * math.sqrt(3) / 2
    y0, y1 = [], []
    for i in range(layers):
        # 10 contacts down to the layer below, 9 along the layer.
        y0 += [i * rise] * 19
        y1 += [(i - 1) * rise] * 10 + [i * rise] * 9
    y0, y1 = np.array(y0), np.array(y1)
    depth = layers - 0.5 * (y0 + y1) / rise  # in layers
    normal = (10.0 + depth) * (1.0 + 0.3 * rng.uniform(-1, 1, y0.size))
    kind = np.full(y0.size, GRAIN_GRAIN, dtype=np.int8)
    # Wall contacts: large forces that must not enter P(f).
    walls = np.full(layers, 1e6)
    heights = np.arange(layers) * rise
    return FakeRun({
        "normal": np.concatenate((normal, walls)),
        "y0": np.concatenate((y0, heights)),
        "y1": np.concatenate((y1, heights)),
        "kind": np.concatenate((kind, np.full(layers, GRAIN_WALL, dtype=np.int8))),
    })


def test_dem_contacts_are_normalised_band_by_band() -> None:
    run = dem_run(30)
    d = force_distribution(run)
    grain = run.contacts["kind"] == GRAIN_GRAIN
    assert d.contacts == int(grain.sum())  # the walls are left out
    assert d.normalisation == "band" and d.groups > SHALLOW_BANDS
    assert d.mean == pytest.approx(1.0, rel=1e-12)
    assert integral(d) == pytest.approx(1.0, rel=1e-12)
    # Scattered by +-30 % about a mean that grows 4-fold down the pile: the band means
    # take out the growth (to < 10 % within a band), the global mean would not.
    assert 0.5 < d.f.min() and d.f.max() < 1.5
    force = run.contacts["normal"][grain]
    assert np.ptp(force / force.mean()) > 2 * np.ptp(d.f)
    # Within each band of one rise (the largest |y1 - y0|), f averages to 1.
    y0, y1 = run.contacts["y0"][grain], run.contacts["y1"][grain]
    height, rise = 0.5 * (y0 + y1), np.max(np.abs(y1 - y0))
    assert rise == pytest.approx(2e-3 * math.sqrt(3) / 2)
    band = np.minimum(((height - height.min()) // rise).astype(int), d.groups - 1)
    for b in range(d.groups):
        assert d.f[band == b].mean() == pytest.approx(1.0, rel=1e-12)


def test_dem_band_can_be_given() -> None:
    run = dem_run(30)
    d = force_distribution(run, band=5 * 2e-3)
    assert d.normalisation == "band" and d.groups == 5


def test_shallow_dem_packing_uses_the_global_mean() -> None:
    run = dem_run(3)
    d = force_distribution(run)
    assert d.normalisation == "global" and d.groups == 1
    grain = run.contacts["kind"] == GRAIN_GRAIN
    force = run.contacts["normal"][grain]
    np.testing.assert_allclose(d.f, force / force.mean(), rtol=1e-15)


def test_dem_tension_is_counted() -> None:
    run = dem_run(30)
    run.contacts["normal"][:3] = -0.5
    d = force_distribution(run)
    assert d.tension == 3 and d.edges[0] < 0.0


@pytest.mark.parametrize(
    ("change", "exc", "pattern"),
    [
        (lambda c: c.pop("kind"), ValueError, r"missing \['kind'\]"),
        (lambda c: c.update(kind=np.zeros(c["y0"].size)), TypeError, "integer codes"),
        (lambda c: c.update(kind=np.array(KINDS)[c["kind"]]), TypeError, "integer codes"),
        (lambda c: c.update(kind=c["kind"] + len(KINDS)), ValueError, r"codes in \[0, 2\]"),
        (lambda c: c.update(kind=np.full(c["y0"].size, GRAIN_WALL)), ValueError,
         "no grain-grain contact"),
        (lambda c: c.update(y1=c["y1"][:-1]), ValueError, "equal length"),
        (lambda c: c["normal"].__setitem__(0, math.nan), ValueError, "must be finite"),
    ],
)
def test_dem_refusals(change, exc: type, pattern: str) -> None:
    run = dem_run(10)
    change(run.contacts)
    with pytest.raises(exc, match=pattern):
        force_distribution(run)


def test_dem_refuses_rows_and_a_non_mapping() -> None:
    with pytest.raises(ValueError, match="rows must be None for a DEM run"):
        force_distribution(dem_run(10), rows=slice(0, 2))
    with pytest.raises(TypeError, match=r"source\.contacts must be a mapping"):
        force_distribution(FakeRun(contacts=[1, 2]))


@pytest.mark.slow  # a DEM run, a quarter of a second
def test_a_dem_run_is_taken_as_granpack_dem_makes_it() -> None:
    run = simulate(Column2D(4, 12, 20.0, 20.0, spread=0.05, seed=0), protocol="poured")
    c = run.contacts
    assert c["kind"].dtype == np.int8  # the codes, not names
    grain = c["kind"] == GRAIN_GRAIN
    d = force_distribution(run)
    assert d.contacts == int(grain.sum()) < c["kind"].size  # walls and base left out
    assert d.normalisation == "band" and d.groups > SHALLOW_BANDS
    assert d.mean == pytest.approx(1.0, rel=1e-12) and integral(d) == pytest.approx(1.0)
    # Every force over the mean of its band, as for any other source of contacts.
    same = force_distribution(FakeRun({k: c[k] for k in ("normal", "y0", "y1", "kind")}))
    np.testing.assert_array_equal(d.f, same.f)
    assert np.all(d.f >= 0.0) and d.tension == 0  # rigid contacts only push


@pytest.mark.parametrize("band", [1e-9, 1e-300])
def test_a_band_far_finer_than_a_grain_puts_each_height_in_a_band_of_its_own(band) -> None:
    """Only the bands that hold a contact are counted: a billion empty ones took 2 GB,
    and at 1e-300 m their count overflowed."""
    run = dem_run(30)
    d = force_distribution(run, band=band)
    grain = run.contacts["kind"] == GRAIN_GRAIN
    height = 0.5 * (run.contacts["y0"][grain] + run.contacts["y1"][grain])
    assert d.normalisation == "band" and d.groups == np.unique(height).size
    for h in np.unique(height):
        assert d.f[height == h].mean() == pytest.approx(1.0, rel=1e-12)


def test_forces_near_the_largest_double_keep_their_mean() -> None:
    """Four forces of 1e308 N sum past 1.8e308: the mean was inf, and every f 0."""
    d = force_distribution(np.full((2, 4), 1e308))
    assert d.mean == 1.0 and d.spread == 0.0
    np.testing.assert_array_equal(d.f, 1.0)
    run = dem_run(30)
    run.contacts["normal"] = run.contacts["normal"] * (1e308 / run.contacts["normal"].max())
    big = force_distribution(run)
    np.testing.assert_allclose(big.f, force_distribution(dem_run(30)).f, rtol=1e-12)


def test_an_ensemble_gives_the_distribution_of_every_row_it_kept() -> None:
    """As the README says: P(f) of a network, an ensemble or a DEM run."""
    column = Column2D(10, 40, 15.0, 15.0, spread=0.1)
    ensemble = solve_ensemble(column, 4, keep_rows=[20, 30])
    d = force_distribution(ensemble)
    assert d.contacts == ensemble.kept_forces.size and d.groups == 4 * 2
    np.testing.assert_array_equal(
        d.f, force_distribution(ensemble.kept_forces, rows=slice(None)).f)
    with pytest.raises(ValueError, match="kept no row's forces: solve it with keep_rows"):
        force_distribution(solve_ensemble(column, 4))
    with pytest.raises(ValueError, match="rows must be None for an ensemble"):
        force_distribution(ensemble, rows=[0])
