"""From a scene to a :class:`~app.solution.Solution`: where the explorer calls granpack.

:meth:`Solver.solve` builds the column, solves its force network and asks granpack for
the other fidelity levels (the 2-D mean field, Janssen's slab, the 3-D saturation lines
of Fig. 7); :meth:`Solver.ensemble` gives the ensemble of K packings as a job that a
worker runs a chunk at a time (``background.py``). No physics is computed here: this
module maps a scene to granpack calls (the model's limits, the depths, the no-friction
line, the force map's grid, the fits of Fig. 7 and the paper's lines are granpack's),
keeps the last results, and converts newtons on the base to pascals by
``Column2D.base_area``. What lies beyond one scene (the DEM, the fits) is asked of
granpack by ``grains.py``.

Caches, one entry each (a column can be large): the last column, its packing as the
force map draws it, and its solved network; a new load magnitude reuses the network,
which is linear in the top load.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Collection, Iterator, Mapping, Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any
from urllib.parse import urlencode

import numpy as np

import granpack
from granpack import Column2D, MeanField3D, ModelLimitError, Network2D, data
from granpack.constants import STANDARD_GRAVITY
from granpack.distribution import exponential_tail, q_model
from granpack.ensemble import merge
from granpack.loads import top_distribution, top_load
from granpack.meanfield2d import meanfield_curve, meanfield_saturation
from granpack.saturation import (
    DEFAULT_MAX_DIAMETER,
    GRAIN_RADII,
    fit_wall_friction,
    model_over_points,
    saturation_lines,
)
from granpack.silo import silo_pressures
from granpack.slab import hydrostatic_pressure

from .scene import COMPARE_LOADS, COMPARE_WIDTHS, Scene, SiloSettings, check_drawable
from .solution import (
    BaseCurves,
    ContactForces,
    Distribution,
    EnsembleCurve,
    Experiment,
    Fig7Fits,
    Packing,
    SiloCurves,
    Solution,
)

if TYPE_CHECKING:  # the DEM's engine (pymunk) is loaded only by what runs it
    from granpack.dem import DemRun

#: Above this many contacts (layers x 2m) the force map is a grid of forces, one cell
#: per contact: a layer is then under 2 px high at projector size, and painting every
#: segment and disc in software rendering costs several hundred ms.
MAX_SEGMENTS = 20_000
#: Parts of a Solution that only one tab's views draw (P(f), Fig. 7's lines: about 0.5 ms
#: of a redraw each): the explorer computes them only once a view built draws them.
ON_DEMAND = ("distribution", "saturation")

#: Contact forces per chunk of an ensemble (packings x layers x 2m): about 20 ms of one
#: core at 1e8 contact forces a second, so a superseded ensemble stops soon and its
#: progress moves several times a second.
CHUNK_CONTACTS = 2_000_000
#: Contacts side by side in one row of a chunk (packings x 2m), at least: each row of
#: the sweep costs some 20 numpy calls whatever its width, and below a few thousand
#: values per call that overhead, not the arithmetic, would set the time.
CHUNK_ROW = 8192
#: Seconds between two partial statistics of one ensemble, at least: each costs a sort
#: per layer.
SHOW_EVERY = 0.1


def column_of(values: Mapping[str, Any], m: int | None = None) -> Column2D:
    """The column of a scene (or of the same scene with ``m`` grains per layer)."""
    inputs = {name: values[name] for name in Scene.column_inputs}
    r_m = 0.5e-3 * values["grain_mm"]  # a person types the diameter in mm
    return Column2D(**{**inputs, "m": inputs["m"] if m is None else m}, r_m=r_m)


def limits_of(column: Column2D) -> dict[str, float]:
    """The model's limits for this packing, degrees (``Column2D.limits``)."""
    return column.limits()


#: The silo's settings, by name.
SILO_SETTINGS = SiloSettings.names()


def silo_of(values: Mapping[str, Any], settings: Mapping[str, Any]) -> SiloCurves:
    """The silo of ``settings`` filled with the scene's grains (their diameter and eps):
    the model's vertical pressure and Janssen's with K from Jaky and from EN 1991-4."""
    rho = settings["silo_rho"] or None  # 0: the solid's own unit weight over g
    silo = silo_pressures(settings["silo_D"], settings["silo_height"], settings["solid"],
                          settings["wall"], grain_diameter=1e-3 * values["grain_mm"],
                          eps=values["eps"], rho=rho)
    solid = silo.solid
    inputs = {"solid": solid.name, "wall": silo.wall, "D_m": silo.D,
              "height_m": settings["silo_height"], "rho_kg_m3": silo.rho,
              "gamma_N_m3": silo.rho * STANDARD_GRAVITY, "mu_w": silo.mu_w,
              "phi_deg": silo.phi, "eps_deg": silo.eps, "K_m": solid.K_m,
              "K_jaky": solid.K_jaky, "phi_im_deg": solid.phi_im,
              "grain_diameter_m": silo.grain_diameter,
              # The solid's own, from EN 1991-4's upper unit weight: said beside a set one.
              "own_rho_kg_m3": solid.bulk_density(),
              "own_gamma_N_m3": solid.gamma_upper}
    return SiloCurves(depth=silo.depth, model=silo.model, janssen_jaky=silo.janssen_jaky,
                      janssen_en=silo.janssen_en, frictionless=silo.frictionless,
                      inputs=inputs,
                      saturation={"model": silo.saturation_model,
                                  "jaky": silo.saturation_jaky, "en": silo.saturation_en})


def top_load_of(column: Column2D, values: Mapping[str, Any]) -> float:
    """The scene's load on the top layer of ``column``, N."""
    return top_load(column, values["load"], values["magnitude"])


def refusal(values: Mapping[str, Any]) -> str | None:
    """Why the explorer or the model would refuse ``values``, or None: without a solve."""
    try:
        for name in Scene.names():
            Scene.check(name, values[name])
        check_drawable(values)
        column = column_of(values)
        for r_a in GRAIN_RADII.values():  # eq. (18): the container must be wide enough
            MeanField3D.from_column(column, values["r_ratio"] * r_a, r_a)
    except (TypeError, ValueError) as exc:  # ModelLimitError is a ValueError
        return str(exc)
    return None


@functools.cache
def experiments() -> tuple[Experiment, ...]:
    """The measured saturation pressures and the paper's fitted lines (eq. 21-22)."""
    li, check = data.li2010(), data.validate_li2010()
    liu, liu_fit = data.liu2009(), data.validate_liu2009()

    def experiment(label: str, rows: data.SaturationData, fit: data.LineFit,
                   name: str) -> Experiment:
        sign = "−" if fit.intercept < 0 else "+"
        ends = np.array([rows.diameter_mm.min(), rows.diameter_mm.max()])  # the fit's D, mm
        return Experiment(
            label=label, diameter=rows.diameter_m, pressure=rows.pressure_pa,
            reconstructed=rows.status == "reconstructed",
            fit_label=f"{name} P = {fit.slope:.2f} D {sign} {abs(fit.intercept):.0f}",
            fit_diameter=ends * 1e-3, fit_pressure=fit.pressure(ends),
        )

    measured = (experiment("Li 2010, 3 mm", li.select(3.0), check.fit_3mm, "fit"),
                experiment("Li 2010, 5 mm", li.select(5.0), check.refit_5mm, "eq. 21"),
                experiment("Liu 2009", liu, liu_fit, "eq. 22"))
    dem = tuple(e for e in map(dem3d_experiment, DEM3D_PROTOCOLS) if e is not None)
    return (*measured, *dem)


#: The shipped 3-D DEM runs Fig. 7 draws, by protocol, and how each's saturation is read.
DEM3D_PROTOCOLS = ("mobilised", "poured")
DEM3D_HOW = {"mobilised": "Janssen-fitted", "poured": "plateau, not a reference"}


@functools.cache
def dem3d_fig7(protocol: str = "mobilised") -> tuple[tuple, Any] | None:
    """The shipped 3-D DEM runs' saturations of ``protocol`` and eq. (19) fitted to them,
    or None if fewer than two ship for the engine as it is
    (``granpack.fidelity.dem3d_saturations``: Janssen-fitted when mobilised, the
    measured plateau when poured)."""
    from granpack.demstore import shipped_runs3d
    from granpack.fidelity import dem3d_saturations, fit_dem3d

    # Only this protocol's runs: each protocol's call reads its own saturations once.
    sats = dem3d_saturations(r for r in shipped_runs3d() if r.protocol == protocol)
    if len(sats) < 2:
        return None
    return sats, fit_dem3d(sats, protocol=protocol)


def dem3d_experiment(protocol: str = "mobilised") -> Experiment | None:
    """Fig. 7's real grains: each shipped 3-D DEM run's saturation pressure, with eq. (19)
    fitted to them."""
    found = dem3d_fig7(protocol)
    if found is None:
        return None
    sats, fit = found
    D = np.array([s.D for s in sats])
    ends = [int(np.argmin(D)), int(np.argmax(D))]
    return Experiment(
        label=f"DEM 3-D, 3 mm, {protocol} ({DEM3D_HOW[protocol]})", diameter=D,
        pressure=np.array([s.pressure for s in sats]), reconstructed=np.zeros(len(D), bool),
        fit_label=f"eq. 19 fitted, φ = {fit.params['phi']:.0f}°",
        fit_diameter=D[ends], fit_pressure=np.asarray(fit.curve)[ends])


class Solver:
    """Solves scenes with granpack, keeping the last column, packing and network.

    ``max_segments``: above this many contacts the force map gets a grid of forces
    instead of every contact's end points.
    """

    def __init__(self, max_segments: int = MAX_SEGMENTS) -> None:
        self.max_segments = max_segments
        #: Force-network solves so far: a new load magnitude must not add one.
        self.solves = 0
        self._column: tuple[tuple, Column2D] | None = None
        self._packing: Packing | None = None
        self._network: tuple[tuple, Network2D] | None = None

    def release(self) -> None:
        """Let go of every cached array."""
        self._column = self._packing = self._network = None

    @property
    def holds(self) -> bool:
        """Whether any cached array is still held."""
        return any(x is not None for x in (self._column, self._packing, self._network))

    def solve(self, scene: Scene | Mapping[str, Any], *,
              skip: Collection[str] = ()) -> Solution:
        """Everything the views show for ``scene`` but the parts of :data:`ON_DEMAND`
        named in ``skip`` (None: no view built draws them; :meth:`on_demand` computes
        one later); raises what the model refuses."""
        unknown = set(skip) - set(ON_DEMAND)
        if unknown:
            raise TypeError(f"Solver.solve: skip names parts of {', '.join(ON_DEMAND)}; "
                            f"got {', '.join(sorted(unknown))}")
        values = scene.values() if isinstance(scene, Scene) else dict(scene)
        start = time.perf_counter()
        check_drawable(values)
        column = self.column(values)
        load, top = values["load"], top_load_of(column, values)
        network = self._network_for(column, load, top)
        timings = {"network": time.perf_counter() - start}
        contacts = ContactForces(self._packing_of(column), network.forces,
                                 top_distribution(column.m, load) * top,
                                 int(np.count_nonzero(network.tension)))
        curves = self._curves(column, network, values, top, timings)
        solution = Solution(
            scene=values, query=urlencode(Scene.query_of(values)), contacts=contacts,
            curves=curves, saturation=None, experiments=experiments(), timings=timings,
            seconds=time.perf_counter() - start, fig7_fits=fig7_fits(),
            limits=limits_of(column),
        )
        for part in ON_DEMAND:  # computed as a lazy page computes them later
            if part not in skip:
                solution = self.on_demand(solution, part)
        return solution

    def on_demand(self, solution: Solution, part: str, dem: DemRun | None = None) -> Solution:
        """``solution`` with its part ``part`` of :data:`ON_DEMAND` computed: P(f), with
        the DEM's ``dem`` beside the model's, or Fig. 7's lines for the scene's grains
        (eq. 19 at each bead size of the data)."""
        if part == "distribution":
            return replace(solution, distribution=distribution_of(
                solution.contacts.forces, dem))
        if part == "saturation":
            column = self.column(solution.scene)
            return replace(solution, saturation=saturation_lines(
                column, solution.scene["r_ratio"], GRAIN_RADII, DEFAULT_MAX_DIAMETER))
        raise TypeError(f"Solver.on_demand: part must be one of {', '.join(ON_DEMAND)}; "
                        f"got {part!r}")

    def column(self, values: Mapping[str, Any]) -> Column2D:
        """The scene's column, kept while the scene's column inputs stay the same."""
        key = tuple(values[n] for n in (*Scene.column_inputs, "grain_mm"))
        if self._column is None or self._column[0] != key:
            self._column = (key, column_of(values))
        return self._column[1]

    def ensemble(self, values: Mapping[str, Any], K: int) -> Iterator[EnsembleCurve | None]:
        """The scene's ensemble of K packings, as a job of chunks (see :func:`ensemble_job`)."""
        column = self.column(values)
        return ensemble_job(column, K, values["load"], top_load_of(column, values))

    def _network_for(self, column: Column2D, load: str, top: float) -> Network2D:
        key = (id(column), load)
        if self._network is not None and self._network[0] == key:
            return self._network[1].with_top_load(top)  # linear in the top load: no solve
        network = granpack.solve_network(column, load, top)
        self.solves += 1
        self._network = (key, network)
        return network

    def _packing_of(self, column: Column2D) -> Packing:
        segments = column.layers * column.contacts_per_row <= self.max_segments
        key = (column.m, column.layers, column.spread, column.seed, column.r_m, segments)
        if self._packing is not None and self._packing.key == key:
            return self._packing
        base_x = column.layer_x(column.layers)  # the base layer the column stands on
        base_r = float(column.radii[-1])
        if segments:
            x, y, r, _ = column.particles
            ends, grid = column.contact_segments(), None
        else:
            x = y = r = np.zeros(0)
            ends, grid = None, column.contact_grid
        self._packing = Packing(
            key=key, x=np.concatenate([x, base_x]),
            y=np.concatenate([y, np.zeros(base_x.size)]),
            r=np.concatenate([r, np.full(base_x.size, base_r)]),
            base=np.arange(x.size + base_x.size) >= x.size, segments=ends, grid=grid,
            width=column.width, bottom=-base_r, top=column.height,
            top_x=column.layer_x(0), r_m=column.r_m,
        )
        return self._packing

    def _curves(self, column: Column2D, network: Network2D, values: Mapping[str, Any],
                top: float, timings: dict[str, float]) -> BaseCurves:
        area = column.base_area
        try:
            sat: float | None = meanfield_saturation(column) / area
        except ModelLimitError:  # phi = 0: the load grows without bound
            sat = None
        compare: list[tuple[str, np.ndarray]] = []
        if values["compare"] == "loads" and top > 0.0:
            for share in COMPARE_LOADS:
                label = f"{share * values['magnitude']:g} grain weights"
                compare.append((label, network.with_top_load(share * top).base_pressure))
        elif values["compare"] == "widths":
            for m in sorted({max(1, round(f * column.m)) for f in COMPARE_WIDTHS} - {column.m}):
                other = column_of(values, m)
                curve = granpack.base_curve(other, values["load"], top_load_of(other, values))
                compare.append((f"m = {m}", curve.base_pressure))
        start = time.perf_counter()
        meanfield = meanfield_curve(column, top) / area
        timings["mean field"] = time.perf_counter() - start
        start = time.perf_counter()
        janssen = granpack.janssen_column(column, top)
        timings["Janssen"] = time.perf_counter() - start
        return BaseCurves(layers=np.arange(1, column.layers + 1), network=network.base_pressure,
                          meanfield=meanfield, janssen=janssen, saturation=sat,
                          compare=tuple(compare), valid_layers=network.valid_layers,
                          hydrostatic=hydrostatic_pressure(column, top),
                          depth=column.depths, load=values["load"])


def chunk_size(column: Column2D) -> int:
    """Packings per chunk for ``column``: :data:`CHUNK_CONTACTS` worth, but never so few
    that a row of the chunk holds fewer than :data:`CHUNK_ROW` contacts."""
    row = column.contacts_per_row
    return max(-(-CHUNK_ROW // row), CHUNK_CONTACTS // (column.layers * row))


def ensemble_job(column: Column2D, K: int, load: str,
                 top: float) -> Iterator[EnsembleCurve | None]:
    """Solve K packings of ``column`` under ``top`` N placed as ``load``, a chunk per step.

    Each step solves one chunk and yields the statistics of every packing so far, or
    None where the last ones were shown under :data:`SHOW_EVERY` ago; the last step
    yields the complete ensemble. Chunk k solves packings ``seed + offset ..`` with
    ``solve_ensemble(..., seed=column.seed + offset)``, so the chunks together are
    ``solve_ensemble(column, K)``, packing for packing. Raises what the model refuses.
    """
    start = shown = time.perf_counter()
    size = chunk_size(column)
    parts: list[granpack.Ensemble] = []
    done = 0
    while done < K:
        k = min(size, K - done)
        parts.append(granpack.solve_ensemble(column, k, load, top, seed=column.seed + done))
        done += k
        if done < K and time.perf_counter() - shown < SHOW_EVERY:
            yield None
            continue
        shown = time.perf_counter()
        parts = [merge(parts)]  # merged once: the next statistics merge only what is new
        whole = parts[0]
        low, high = whole.band_pressure
        yield EnsembleCurve(done, K, whole.mean_pressure, low, high,
                            time.perf_counter() - start, int(np.count_nonzero(whole.tension)),
                            int(whole.valid_count.min()))


# -- P(f) and Fig. 7's fits: parts of every solution ---------------------------------

#: Where the reference curves of P(f) are drawn.
DISTRIBUTION_F = np.linspace(0.0, 4.0, 161)
#: The exponential tail's rate, Mueth, Jaeger and Nagel 1998.
TAIL_BETA = 1.5


def distribution_of(forces: np.ndarray, dem: DemRun | None) -> Distribution | None:
    """P(f) of a network's forces (its deepest half) and of a DEM run's grain contacts,
    the run as ``granpack.dem`` makes it."""
    try:
        model = granpack.force_distribution(forces)
    except ValueError:  # a row whose mean force is not positive: no P(f) to show
        return None
    dem_edges = dem_density = dem_spread = None
    if dem is not None:
        try:
            d = granpack.force_distribution(dem)
            dem_edges, dem_density, dem_spread = d.edges, d.density, d.spread
        except ValueError:
            pass
    lo, hi = float(model.f.min()), float(model.f.max())
    note = (f"This scene: f from {lo:.2f} to {hi:.2f}, spread {model.spread:.2g}"
            + (f"; the DEM's spread {dem_spread:.2g}." if dem_spread is not None else "."))
    return Distribution(edges=model.edges, density=model.density, spread=model.spread,
                        dem_edges=dem_edges, dem_density=dem_density, dem_spread=dem_spread,
                        f=DISTRIBUTION_F, q_model=np.asarray(q_model(DISTRIBUTION_F)),
                        tail=np.asarray(exponential_tail(DISTRIBUTION_F, TAIL_BETA)),
                        note=note)


#: The paper's example friction, degrees, with which it draws Fig. 7.
PAPER_FRICTION = 15.0
#: Liu 2009 gives no grain size: 1.5 mm grains, as granpack's own check takes.
LIU_GRAIN_RADIUS = 0.75e-3


@functools.cache
def fig7_fits() -> Fig7Fits:
    """Eq. (19) with phi fitted (eps at the paper's 15 degrees) to Li 2010's 3 mm points
    and to Liu 2009's, and in words how far the model lies from the points."""
    li, liu = data.li2010().select(3.0), data.liu2009()
    rows, words = [], []
    for label, points, r_a in (("Li 2010, 3 mm", li, 1.5e-3),
                               ("Liu 2009", liu, LIU_GRAIN_RADIUS)):
        over = model_over_points(points, PAPER_FRICTION, PAPER_FRICTION, r_a=r_a)
        fit = fit_wall_friction(points, r_a=r_a, eps=PAPER_FRICTION, phi=PAPER_FRICTION)
        rows.append((f"{label}, fitted φ = {fit.phi:.0f}°", fit.diameter, fit.pressure))
        words.append((label, float(over.min()), float(over.max()), fit.phi, fit.rms))
    (a, a_lo, a_hi, a_phi, a_rms), (b, b_lo, b_hi, b_phi, b_rms) = words
    ratio = data.validate_li2010().ratio_3mm
    text = (f"With the paper's friction (φ = ε = {PAPER_FRICTION:g}°), eq. 19 lies "
            f"{a_lo:.1f}-{a_hi:.1f} times above {a} and {b_lo:.1f}-{b_hi:.1f} times above "
            f"{b} (1.5 mm grains). Fitted, it passes within {a_rms:.0f} Pa rms of {a} "
            f"(φ = {a_phi:.0f}°) and {b_rms:.0f} Pa of {b} (φ = {b_phi:.0f}°). Li's "
            f"negative intercepts (B/A about {ratio:.1f}) are out of the model's reach "
            f"whatever the friction (B/A > −1).")
    found = dem3d_fig7("mobilised")
    if found is not None:
        from granpack.fidelity import model_over_dem3d

        sats, fit = found
        over = model_over_dem3d(sats, PAPER_FRICTION, PAPER_FRICTION)
        text += (f" Real grains (3-D DEM on LAMMPS, 3 mm beads, φ = ε = {PAPER_FRICTION:g}°, "
                 f"mobilised walls; each run's saturation estimated by fitting Janssen's "
                 f"exponential to its base load): eq. 19 lies {over.min():.1f}-{over.max():.1f} "
                 f"times above them, and fitted passes within {fit.rms:.0f} Pa rms with "
                 f"φ = {fit.params['phi']:.0f}°.")
        text += poured_words(sats)
    return Fig7Fits(lines=tuple(rows), text=text)


def poured_words(mobilised: Sequence[Any]) -> str:
    """What Fig. 7 says of the poured 3-D runs: where their base pressure stops growing,
    against the mobilised runs' estimate at the same D / d, eq. (19) and Li 2010's line."""
    found = dem3d_fig7("poured")
    if found is None:
        return ""
    from granpack.fidelity import model_over_dem3d

    sats, fit = found
    by_ratio: dict[int, list[float]] = {}
    for m in mobilised:
        by_ratio.setdefault(round(m.ratio), []).append(m.pressure)
    over_mobilised = np.array([s.pressure / np.mean(by_ratio[round(s.ratio)])
                               for s in sats if round(s.ratio) in by_ratio])
    over = model_over_dem3d(sats, PAPER_FRICTION, PAPER_FRICTION)
    li = data.validate_li2010().fit_3mm
    over_li = np.array([s.pressure / li.pressure(s.D * 1e3) for s in sats])
    onset = np.array([s.onset for s in sats])
    words = (f" Poured as an experiment fills (no wall slid), the same beads' base "
             f"pressure stops growing from {onset.min():.1f}-{onset.max():.1f} D deep, the "
             f"wall's friction still partly unused: ")
    if over_mobilised.size:
        words += (f"{over_mobilised.min():.1f}-{over_mobilised.max():.1f} times the mobilised "
                  f"estimate, ")
    return words + (f"{over_li.min():.1f}-{over_li.max():.1f} times Li 2010's 3 mm line. "
                    f"That plateau is not a reference: stiffer grains put more of the pile "
                    f"on the base, with no limit in reach (mobilised, they change nothing), "
                    f"so most of the poured piles' screening is the simulated grains' "
                    f"softness; that eq. 19 lies "
                    f"{over.min():.2f}-{over.max():.2f} times above them (fitted "
                    f"φ = {fit.params['phi']:.0f}°) is a coincidence of these grains.")
