"""The top of the fidelity ladder: every level against real grains, in 2-D and in 3-D, at
the fills measured and at saturation, with error bars.

2-D: a campaign of discrete-element runs (``granpack.campaign``, mobilised walls: the
state the paper's model assumes at the walls, and the converged protocol; poured is not a
reference, ``granpack.dem``) of the paper's example column, m = 10 and
m = 20, on several seeds, each filled to at least 8 column widths, on both engines: rigid
discs (pymunk) and soft Hertzian discs (LAMMPS). The yardstick of each engine is the seed
mean of its base load at each fill. Every level (Janssen with Jaky's K and with the
DEM's effective K, the 2-D mean field of eq. 12, the network of one packing, eq. 5 and 7,
an ensemble's mean) is evaluated at the same fills, and its error is measured against
that mean, not against the model itself.

3-D: the shipped cylinders at Li 2010's geometry (``demstore.shipped_runs3d``, LAMMPS),
mobilised and, deep enough to saturate, poured, each D / d over its seeds, against
Janssen with Jaky's K and eq. (19)'s mean field (``MeanField3D``), both with the pile's
own bulk density.

- At the fills: the error of a curve is its largest deviation from the DEM mean over
  the fills, relative to the DEM's last (deepest) base load; the ratio is the level's
  base load at the last fill over the DEM's.
- At saturation: a level's own saturation (its curve on a column deep enough to settle,
  ``fidelity.saturation_estimate``) over the DEM's, which no mobilised run reaches: it
  is the saturation of Janssen's exponential fitted to the DEM (its effective K), and
  its error bar takes in the fitted K's standard error. The poured 3-D piles reach
  theirs: it is their plateau (``fidelity.dem3d_plateau``), with its scatter in the bar.
- Error bars, relative, added in quadrature: the standard error of the seed mean
  measured here, and the engine's numerics and protocol shifts as
  ``benchmarks/convergence.py`` measured them on this ladder's m = 10 column, as deep
  (its committed section of ``assets/fidelity.md``); at m = 20, the same settings'
  shifts measured on that column's seed 0 (:func:`own_parts`), since a column twice
  as wide in grains need not keep m = 10's. Where the two engines part beyond
  their bars, the rigid engine's seed 0 is run again with two, four and eight times its
  iterations, and the report says whether, and where, its solver converges at that depth.
  Where its default iterations leave a deep pile unsettled, its campaign runs at the
  iterations of :data:`RIGID_ITERATIONS`; the soft engine's stiffness is checked there on
  every seed, and where its default grains are too soft its campaign runs with the
  stiffest of them (:data:`SOFT_OVERLAP`).

What the ladder reads of each DEM run (its base load, weight and settling at each fill)
is kept in ``benchmarks/ladder-runs/``, one JSON file a run, by what fixes the run (the
column, the protocol and the engine's signature): committed, so that the report is made
again in seconds, and a ladder cut short goes on where it stopped. Emptied, it is made
again: about three and a half hours on two cores, most of it m = 20 (its campaigns,
then its bars' runs one after another).

Used by ``benchmarks/fidelity.py``; also runs alone (``--write`` replaces its section of
``assets/fidelity.md``):

    python benchmarks/ladder.py [--quick] [--write]
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import hashlib
import json
import math
import os
import statistics
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import convergence
import numpy as np
import poured_stiffness
import sections

from granpack import Column2D, MeanField3D, base_curve, demstore, lammps_engine, solve_ensemble
from granpack import dem as pymunk_dem
from granpack.campaign import campaign
from granpack.dem import REFERENCE_PROTOCOL
from granpack.demstore import shipped_runs3d
from granpack.fidelity import (
    against_dem,
    dem3d_protocol_saturation,
    janssen_curve,
    janssen_fit_to_dem,
    meanfield_pressure,
    saturation_estimate,
)
from granpack.janssen import janssen_pressure, janssen_saturation, k_jaky

HEADING = "## Against real grains: the DEM at the top of the ladder"
SEEDS = (0, 1, 2)
#: Where the engines part beyond their bars, the rigid engine's seed 0 is run again at
#: these multiples of its iterations.
ITERATION_FACTORS = (1, 2, 4, 8)
#: The rigid engine's iterations on the ladder's columns where its default leaves the
#: deep pile unsettled, by m: at m = 20 (202 rows) seed 0 missed the settling rule at 6,
#: 3, 0 and 0 of its 8 fills with 20, 40, 80 and 160 iterations, and 160 moved its last
#: fill 2.6 % from 80's (the sweep of ``engines_apart``).
RIGID_ITERATIONS = {20: 80}
#: Where the engines part beyond their bars, the soft engine's seeds are run again with
#: their grains' overlap allowance (``lammps_engine.OVERLAP``) at these multiples (each
#: halving makes a run about 1.7 times as long: 4 to 12 minutes a seed at m = 20).
OVERLAP_FACTORS = (1.0, 0.5, 0.25, 0.125)
#: The soft engine's overlap allowance, as a multiple of ``lammps_engine.OVERLAP``, on
#: the ladder's columns where its default grains are too soft, by m: at m = 20 (202 rows)
#: every seed's base load moved toward the rigid engine's as the grains were stiffened
#: over :data:`OVERLAP_FACTORS`, and at the stiffest the seeds' mean met the rigid
#: engine's (the sweep of ``engines_apart``). The row is measured there, and its bar
#: takes in the last halving's move.
SOFT_OVERLAP = {20: OVERLAP_FACTORS[-1]}
WIDTHS = 8  # fill heights, in column widths
K_ENSEMBLE = 200
#: Layers per grain of width of the column each 2-D level saturates on: the network of
#: m = 10 settles within about 600 layers, m = 20 within about 1200.
DEEP_PER_M = 300
#: Each 2-D engine by its label.
ENGINES = {"pymunk": "2-D, pymunk", "lammps": "2-D, LAMMPS"}
#: Each 2-D engine's bars by their label in ``benchmarks/convergence.py``: measured on
#: this ladder's m = 10 column (``convergence.DEEP``), as deep as its rungs.
BARS = {"pymunk": "2-D deep, pymunk", "lammps": "2-D deep, LAMMPS"}
#: Each engine as the tables name it.
NAMES = {"pymunk": "pymunk", "lammps": "LAMMPS"}
#: Each 3-D protocol's bars by their label in ``benchmarks/convergence.py``.
LABELS_3D = {"mobilised": "3-D, LAMMPS", "poured": "3-D poured, LAMMPS"}
#: What the ladder reads of each DEM run made here, kept between runs of the benchmark
#: and committed (a few kB a run): regenerable, by emptying it and running the ladder.
RUNS = Path(__file__).resolve().parent / "ladder-runs"


def column_for(m: int, quick: bool) -> Column2D:
    """The paper's example (r_m = 7.5 mm, phi = eps = 15 degrees) with 5 % spread, at
    least ``WIDTHS`` column widths deep: its smaller radii rise less than 2 r_m sin 60
    degrees a layer, so layers are added until the drawn column is that tall."""
    if quick:
        return Column2D(m, 30, 15.0, 15.0, spread=0.05)
    layers = math.ceil(WIDTHS * 2 * (m + 1) / (2 * math.sin(math.radians(60.0))))
    column = Column2D(m, layers, 15.0, 15.0, spread=0.05)
    while column.height < WIDTHS * column.width:
        column = dataclasses.replace(column, layers=column.layers + 2)
    return column


def widths(column: Column2D) -> float:
    """The column's height in column widths."""
    return column.height / column.width


def timed(fn: Callable[[], np.ndarray], repeats: int = 5) -> tuple[float, np.ndarray]:
    times, out = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), out


def settled_saturation(curve: np.ndarray) -> tuple[float, float]:
    """A deep curve's saturation and how far it still drifts (the deepest 10 %: its
    upper half's mean over its lower half's, minus 1)."""
    tail = curve[-max(4, curve.size // 10):]
    half = tail.size // 2
    return saturation_estimate(curve), float(abs(tail[:half].mean() / tail[half:].mean() - 1))


def seed_error(values: np.ndarray) -> float:
    """The standard error of the mean of ``values`` (one per seed), over that mean; 0
    for a single seed."""
    values = np.asarray(values, dtype=float)
    if values.size < 2:
        return 0.0
    return float(values.std(ddof=1) / values.mean() / math.sqrt(values.size))


def quadrature(*parts: float) -> float:
    return math.sqrt(sum(p * p for p in parts))


@dataclasses.dataclass(frozen=True)
class Kept:
    """What the ladder reads of a DEM run, kept in :data:`RUNS` (N, s): its fills, base
    load, weight and settling at each fill, its time and its engine's signature."""

    fills: np.ndarray
    base_load: np.ndarray
    weight: np.ndarray
    settled: np.ndarray
    seconds: float
    engine: tuple[tuple[str, object], ...]

    @classmethod
    def of(cls, run: pymunk_dem.DemRun) -> Kept:
        return cls(fills=np.asarray(run.fills), base_load=np.asarray(run.base_load),
                   weight=np.asarray(run.weight), settled=np.asarray(run.settled),
                   seconds=float(run.seconds), engine=tuple(run.engine))

    def save(self, path: Path, key: tuple) -> None:
        """Write it as JSON, with the key it was run at (floats as Python writes them,
        which read back bit for bit)."""
        fields = {"key": repr(key), "fills": self.fills.tolist(),
                  "base_load": self.base_load.tolist(), "weight": self.weight.tolist(),
                  "settled": self.settled.tolist(), "seconds": self.seconds,
                  "engine": [list(pair) for pair in self.engine]}
        text = "{\n" + ",\n".join(f" {json.dumps(k)}: {json.dumps(v)}"
                                   for k, v in fields.items()) + "\n}\n"
        part = path.with_suffix(".part")  # whole or not at all, should the run be stopped
        part.write_text(text)
        part.replace(path)

    @classmethod
    def load(cls, path: Path) -> Kept:
        d = json.loads(path.read_text())
        return cls(fills=np.array(d["fills"], dtype=np.int64),
                   base_load=np.array(d["base_load"], dtype=float),
                   weight=np.array(d["weight"], dtype=float),
                   settled=np.array(d["settled"], dtype=bool), seconds=float(d["seconds"]),
                   engine=tuple((name, value) for name, value in d["engine"]))


def kept_key(column: Column2D, engine: str) -> tuple:
    """What fixes the mobilised run of ``column`` on ``engine`` as the engine is now."""
    return demstore.key(column, REFERENCE_PROTOCOL, engine)


def kept_path(key: tuple) -> Path:
    """Where :data:`RUNS` keeps the run of ``key``."""
    return RUNS / f"{hashlib.sha256(repr(key).encode()).hexdigest()[:20]}.json"


def kept_campaign(columns: list[Column2D], engine: str,
                  settings: dict[str, object] | None = None) -> list[Kept]:
    """The mobilised runs of ``columns`` on ``engine``: those kept in :data:`RUNS` by an
    earlier run of this benchmark with the engine as it is now, the rest run (and kept
    as each ends), so that the report can be made again without the hours of DEM, and a
    ladder cut short goes on where it stopped. ``settings`` (names of the engine's module
    and their values: ``granpack.dem``'s for pymunk, ``granpack.lammps_engine``'s for
    LAMMPS) hold for these runs; they are then made in this process, one after another,
    since a campaign's workers would not see them. Without settings, a campaign runs
    them, as many at a time as the machine has cores."""
    RUNS.mkdir(exist_ok=True)
    module = pymunk_dem if engine == "pymunk" else lammps_engine
    with contextlib.ExitStack() as held:
        for name, value in (settings or {}).items():
            held.enter_context(convergence.setting(module, name, value))
        keys = [kept_key(c, engine) for c in columns]
        missing = [(c, k) for c, k in zip(columns, keys, strict=True)
                   if not kept_path(k).exists()]
        if not settings:
            # A campaign of as many runs as there are cores at a time, each kept as its
            # campaign ends.
            cores = os.cpu_count() or 1
            for start in range(0, len(missing), cores):
                chunk = missing[start:start + cores]
                runs = campaign([c for c, _ in chunk], protocol=REFERENCE_PROTOCOL,
                                engine=engine)
                for (_, k), run in zip(chunk, runs, strict=True):
                    Kept.of(run).save(kept_path(k), k)
        else:
            for c, k in missing:
                run = pymunk_dem.simulate(c, protocol=REFERENCE_PROTOCOL, engine=engine)
                Kept.of(run).save(kept_path(k), k)
    return [Kept.load(kept_path(k)) for k in keys]


def setting_check(column: Column2D, engine: str, name: str, values: tuple[object, ...],
                  held: dict[str, object] | None = None,
                  seed: int = SEEDS[0]) -> dict[object, tuple[float, int]]:
    """The engine's run of ``column``'s ``seed`` at each of ``values`` of its setting
    ``name``, with the settings ``held`` as well (see :func:`kept_campaign`), by value:
    base load over weight at its last fill and how many of its fills missed the
    settling rule."""
    first = dataclasses.replace(column, seed=seed)
    out = {}
    for value in values:
        run, = kept_campaign([first], engine, {**(held or {}), name: value})
        out[value] = (float(run.base_load[-1] / run.weight[-1]), int((~run.settled).sum()))
    return out


def own_settings(engine: str, held: dict[str, object] | None) -> list[tuple[str, str, tuple]]:
    """The settings an engine's own bar parts are measured with where the rigid engine
    runs at :data:`RIGID_ITERATIONS`, on a column wider in grains than
    ``convergence.DEEP``, whose bars need not hold there, with the engine's settings
    ``held`` there (:data:`RIGID_ITERATIONS`, :data:`SOFT_OVERLAP`): (part, setting, its
    values, the one held or the default first), read from the engines' modules now. The
    settings ``benchmarks/convergence.py`` sweeps at m = 10, and the soft engine's
    stiffness: over :data:`OVERLAP_FACTORS`, or, where it is held, its last halving."""
    held = held or {}
    if engine == "pymunk":
        rigid = held.get("ITERATIONS", pymunk_dem.ITERATIONS)
        return [("numerics", "ITERATIONS", (rigid, 2 * rigid)),
                ("numerics", "DT", (pymunk_dem.DT, pymunk_dem.DT / 2)),
                ("protocol", "SLIDE_SPEED", (pymunk_dem.SLIDE_SPEED, 2 * pymunk_dem.SLIDE_SPEED)),
                ("protocol", "SLIDE_MIN_TIME",
                 (pymunk_dem.SLIDE_MIN_TIME, 4 * pymunk_dem.SLIDE_MIN_TIME))]
    soft = lammps_engine
    overlap = held.get("OVERLAP")
    stiffness = (tuple(f * soft.OVERLAP for f in OVERLAP_FACTORS) if overlap is None
                 else (overlap, 2 * overlap))
    return [("numerics", "OVERLAP", stiffness),
            ("numerics", "DT_FRACTION", (soft.DT_FRACTION, soft.DT_FRACTION / 2)),
            ("protocol", "SLIDE_SPEED", (soft.SLIDE_SPEED, 2 * soft.SLIDE_SPEED)),
            ("protocol", "SLIDE_MIN_SECONDS",
             (soft.SLIDE_MIN_SECONDS, 4 * soft.SLIDE_MIN_SECONDS))]


def soft_sweeps() -> dict[str, tuple]:
    """The soft engine's settings and the values each is swept over where none is held
    (:func:`own_settings`)."""
    return {name: values for _, name, values in own_settings("lammps", None)}


def shift(values: np.ndarray, axis: int | None = None) -> np.ndarray | float:
    """(largest - smallest) / mean of ``values``: what a setting moves a result by."""
    return np.ptp(values, axis=axis) / np.mean(values, axis=axis)


def last_share(runs: list) -> float:
    """The runs' mean base load over weight at their last fill."""
    return float(np.mean([r.base_load[-1] / r.weight[-1] for r in runs]))


def own_parts(column: Column2D, engine: str,
              held: dict[str, object] | None = None) -> dict[str, float]:
    """The engine's numerics and protocol parts of an error bar, measured on ``column``'s
    seed 0 with the engine's settings ``held`` (see :func:`own_settings`): each part the
    largest shift, (largest - smallest) / mean of base / weight at the last fill over a
    setting's values, as ``benchmarks/convergence.py`` measures them over seeds."""
    held = held or {}
    parts = {"numerics": 0.0, "protocol": 0.0}
    for part, name, values in own_settings(engine, held):
        last = np.array([v for v, _ in setting_check(column, engine, name, values,
                                                      held).values()])
        parts[part] = max(parts[part], float(shift(last)))
    return parts


def engine_yardstick(column: Column2D, deep: Column2D, engine: str, seeds: tuple[int, ...],
                     parts: dict[str, float], held: dict[str, object] | None = None) -> dict:
    """One engine's campaign on ``column`` (with the engine's settings ``held``, if
    given): its seed mean at each fill, and its saturation from the Janssen K fitted to
    that mean, with relative error bars."""
    runs = kept_campaign([dataclasses.replace(column, seed=s) for s in seeds], engine,
                         held or None)
    fills = runs[0].fills
    dem = np.array([r.base_load for r in runs])  # (seeds, fills), N
    mean = dem.mean(axis=0)
    sd = dem.std(axis=0, ddof=1) if len(runs) > 1 else np.zeros_like(mean)
    fit = janssen_fit_to_dem(column, fills, mean)  # the DEM's effective Janssen K
    K = float(fit.params["K"])
    K_err = float(fit.stderr["K"]) if fit.stderr is not None else math.nan
    area = column.base_area

    def saturation(k: float) -> float:
        return settled_saturation(janssen_curve(deep, 0.0, k) * area)[0]

    sat = saturation(K)
    fit_part = (abs(saturation(K - K_err) - saturation(K + K_err)) / (2 * sat)
                if math.isfinite(K_err) and K_err < K else math.inf)
    last_bar = quadrature(seed_error(dem[:, -1]), parts["numerics"], parts["protocol"])
    return {"engine": NAMES[engine], "label": ENGINES[engine], "runs": runs, "fills": fills,
            "mean": mean, "scatter": float((sd / mean).max()), "K": K, "K_err": K_err,
            "saturation": sat, "reached": float(mean[-1] / sat), "last_bar": last_bar,
            "sat_bar": quadrature(last_bar, fit_part), "parts": parts,
            "seconds": statistics.median(r.seconds for r in runs),
            "unsettled": sum(int((~r.settled).sum()) for r in runs),
            "measured": sum(r.settled.size for r in runs),
            "iterations": dict(runs[0].engine).get("iterations"),
            "overlap": (held or {}).get("OVERLAP")}


def rung(m: int, quick: bool) -> dict:
    """One column on both engines, and every level against each engine's seed mean."""
    column = column_for(m, quick)
    deep = dataclasses.replace(column, layers=max(column.layers, DEEP_PER_M * m))
    seeds = SEEDS[:2] if quick else SEEDS
    bars = convergence.bars()
    held = {"pymunk": {}, "lammps": {}}
    if not quick and m in RIGID_ITERATIONS:
        held["pymunk"]["ITERATIONS"] = RIGID_ITERATIONS[m]
    if not quick and m in SOFT_OVERLAP:
        held["lammps"]["OVERLAP"] = SOFT_OVERLAP[m] * lammps_engine.OVERLAP
    # Where the rigid engine needs more iterations, this column is deeper in grains
    # than the convergence benchmark's: both engines' bars are measured on it.
    own = not quick and m in RIGID_ITERATIONS
    dems = []
    for engine, label in BARS.items():
        parts = own_parts(column, engine, held[engine]) if own else bars[label]
        d = engine_yardstick(column, deep, engine, seeds, parts, held[engine])
        d["own_parts"] = own
        d["m10"] = bars[label]  # the convergence benchmark's: the yardstick of a setting
        dems.append(d)
    area = column.base_area
    fitted = dems[0]["K"]
    levels = {
        "Janssen, K from Jaky": (lambda c: janssen_curve(c) * area,
                                 f"K = {k_jaky(column.eps):.3f}"),
        "Janssen, K fitted to the DEM": (
            lambda c: janssen_curve(c, 0.0, fitted) * area,
            f"K = {fitted:.3f}, the rigid DEM's effective K"),
        "mean field": (lambda c: meanfield_pressure(c, 0.0, closed_form=True) * area,
                       "eq. (12), closed form"),
        "network": (lambda c: base_curve(c).vertical_load, "one packing, seed 0"),
        f"ensemble, K = {K_ENSEMBLE}": (lambda c: solve_ensemble(c, K_ENSEMBLE).mean,
                                        "mean of the packings"),
    }
    rows = []
    for name, (fn, note) in levels.items():
        seconds, curve = timed(lambda fn=fn: fn(column))
        saturation, drift = settled_saturation(fn(deep))
        against = []
        for d in dems:
            distance = against_dem(curve, d["fills"], d["mean"])
            against.append({"error": distance.error, "ratio": distance.ratio,
                            "saturation": saturation / d["saturation"]})
        rows.append({"level": name, "seconds": seconds, "note": note, "drift": drift,
                     "against": against})
    network = next(r for r in rows if r["level"] == "network")
    return {"m": m, "column": column, "deep": deep, "dems": dems, "rows": rows,
            "speedup": dems[0]["seconds"] / network["seconds"]}


def listed(items: Iterable[str]) -> str:
    """Items as prose lists them: "1", "1 and 2", "1, 2 and 3"."""
    *first, last = items
    return f"{', '.join(first)} and {last}" if first else last


def engines_apart(dems: list[dict], column: Column2D) -> list[str]:
    """Whether the two engines' base loads at the last fill agree within their bars: that
    first; where they do not, then what each engine's settings move, one engine a part."""
    a, b = dems
    apart = abs(a["mean"][-1] / b["mean"][-1] - 1.0)
    bar = quadrature(a["last_bar"], b["last_bar"])
    said = (f"the two engines' base loads at the last fill differ by {100 * apart:.1f} %, "
            f"{'within' if apart <= bar else 'outside'} their combined bar of {100 * bar:.1f} %")
    deep = convergence.DEEP
    where = ("measured on this column" if column == deep else
             f"measured on this column, on seed {SEEDS[0]}" if a["own_parts"] else
             f"measured on the column of m = {deep.m}, {deep.layers} rows" + (
                 ", as deep" if abs(widths(column) - widths(deep)) < 0.5 else ""))
    said += f" (the bars' numerics and protocol parts {where})"
    rigid = next(d for d in dems if d["engine"] == NAMES["pymunk"])
    soft = next(d for d in dems if d["engine"] == NAMES["lammps"])
    if apart <= bar:
        return [said] + ([stiffness_said(column, rigid, soft)]
                         if soft["overlap"] is not None else [])
    missed = {d["engine"]: d["unsettled"] / d["measured"] for d in dems}
    worst = max(missed, key=missed.get)
    if missed[worst] > 0:
        said += (f"; {100 * missed[worst]:.0f} % of {worst}'s fills missed the settling rule "
                 "(the pile was still moving when it was weighed)")
    iterations = tuple(f * pymunk_dem.ITERATIONS for f in ITERATION_FACTORS)
    # (iterations, (last fill over weight, fills unsettled))
    sweep = list(setting_check(column, "pymunk", "ITERATIONS", iterations).items())
    soft_last = last_share(soft["runs"])
    # A setting's move is weighed against what the engine's numerics moved at m = 10.
    bar = rigid["m10"]["numerics"]
    fills = len(rigid["fills"])
    rigid_said = (f"the rigid engine's seed {SEEDS[0]} at "
                  + ", ".join(f"{i}" for i, _ in sweep) + " iterations puts "
                  + ", ".join(f"{v:.3f}" for _, (v, _) in sweep)
                  + " of the weight on the base at the last fill, "
                  + ", ".join(f"{n}" for _, (_, n) in sweep)
                  + f" of its {fills} fills missing the settling rule (the soft engine's "
                  f"seeds: {soft_last:.3f})")
    (i1, (v1, _)), (i2, (v2, n2)) = sweep[-2:]
    last_move = abs(v2 / v1 - 1.0)
    rigid_converged = last_move <= bar and n2 == 0
    if rigid_converged:
        rigid_said += (f"; from {i1} to {i2} iterations it moves {100 * last_move:.1f} %, "
                       f"within the {100 * bar:.1f} % its numerics moved at m = {deep.m}: "
                       f"converged, {100 * abs(v2 / soft_last - 1):.0f} % from the soft engine")
    else:
        rigid_said += (f"; from {i1} to {i2} iterations it still moves "
                       f"{100 * last_move:.1f} % (its numerics moved {100 * bar:.1f} % at "
                       f"m = {deep.m})")
    soft_settings = soft_sweeps()
    # The verdict holds only if it holds on every seed.
    overlaps, stiff = stiffness_sweep(column)
    soft_bar = soft["m10"]["numerics"]
    soft_said = (f"the soft engine's seed {SEEDS[0]}, its grains stiff enough to overlap "
                 + ", ".join(f"{o:g}" for o in overlaps) + " of a radius at the base, puts "
                 + ", ".join(f"{v:.3f}" for v in stiff[0])
                 + " of the weight on the base at the last fill")
    o1, o2 = overlaps[-2:]
    (_, (t1, _)), (_, (t2, _)) = setting_check(column, "lammps", "DT_FRACTION",
                                               soft_settings["DT_FRACTION"]).items()
    moves = np.abs(stiff[:, -1] / stiff[:, -2] - 1.0)  # each seed's last halving
    toward = bool(np.all(np.abs(stiff[:, -1] - v2) < np.abs(stiff[:, 0] - v2)))
    soft_move = moves[0]
    soft_unconverged = moves.min() > soft_bar and toward
    others = SEEDS[1:]
    soft_said += (f"; from {o1:g} to {o2:g} it moves {100 * soft_move:.1f} %, "
                  + ("within" if soft_move <= soft_bar else "beyond")
                  + f" the {100 * soft_bar:.1f} % its numerics moved at m = {deep.m}, and "
                  + f"seeds {listed(str(s) for s in others)} move "
                  + f"{listed(f'{100 * m:.1f}' for m in moves[1:])} %"
                  + (": at this depth it is not converged in its stiffness on any seed, and "
                     "its grains stiffened bring it toward the rigid engine"
                     if soft_unconverged else ""))
    shifts = shift(stiff, axis=1)  # each seed's, as own_parts measures seed 0's
    if soft["own_parts"]:
        passed = shifts.max() > soft["parts"]["numerics"]
        soft_said += (f" (its bar here takes in the {100 * soft['parts']['numerics']:.1f} % of "
                      f"its numerics on this column, a bound "
                      + ("the other seeds pass" if passed else "it may still pass") + ")")
    soft_said += f"; half its time step moves it {100 * abs(t2 / t1 - 1):.1f} %"
    # Over the seeds: what the stiffness does to the engine's mean and to its scatter.
    rigid_share = last_share(rigid["runs"])
    seeds_said = (f"over seeds {listed(str(s) for s in SEEDS)} the soft engine puts "
                  + ", ".join(f"{m:.3f}" for m in stiff.mean(axis=0))
                  + " of the weight on the base at the last fill at these stiffnesses (the "
                  f"rigid engine's seeds: {rigid_share:.3f}), its seeds spread "
                  "over " + ", ".join(f"{100 * d:.1f}" for d in shift(stiff, axis=0))
                  + " % of their mean; each seed's shift over the stiffnesses is "
                  + ", ".join(f"{100 * d:.1f}" for d in shifts) + " %")
    # The stiffest grains' seed mean against the rigid engine's, within the rigid bar and
    # the standard error of that mean.
    stiffest = stiff[:, -1]
    gap = abs(float(stiffest.mean()) / rigid_share - 1.0)
    gap_bar = quadrature(rigid["last_bar"], seed_error(stiffest))
    meets = gap <= gap_bar
    seeds_said += (f"; at the stiffest their mean lies {100 * gap:.1f} % from the rigid "
                   f"engine's, {'within' if meets else 'outside'} the {100 * gap_bar:.1f} % "
                   "of the rigid engine's bar and that mean's standard error")
    if rigid_converged and (soft_unconverged or meets):
        verdict = "at this depth the converged rigid engine is the reference"
        if meets:
            verdict += (": the soft engine comes to it as its grains are stiffened, and its "
                        "default grains are too soft here")
    else:
        verdict = "the spread between the engines is the ground truth's own uncertainty here"
    if soft["overlap"] is not None:
        verdict += (f"; the soft engine's row here is measured with its stiffest grains "
                    f"({soft['overlap']:g} of a radius), its bar taking in their last halving")
    return [said, rigid_said, soft_said, seeds_said, verdict]


def stiffness_sweep(column: Column2D) -> tuple[tuple, np.ndarray]:
    """The soft engine's overlap allowances over :data:`OVERLAP_FACTORS`, and each seed's
    base / weight at the last fill at each: an array (seeds, stiffnesses)."""
    overlaps = soft_sweeps()["OVERLAP"]
    stiff = np.array([[v for v, _ in setting_check(column, "lammps", "OVERLAP", overlaps,
                                                   seed=seed).values()] for seed in SEEDS])
    return overlaps, stiff


def stiffness_said(column: Column2D, rigid: dict, soft: dict) -> str:
    """Why the soft engine's row runs with the stiffest grains of its sweep
    (:data:`SOFT_OVERLAP`): its seeds' mean base load at the last fill at each stiffness,
    against the rigid engine's, and the last halving's move that its bar takes in."""
    overlaps, stiff = stiffness_sweep(column)
    return ("the soft engine's grains stiff enough to overlap "
            + ", ".join(f"{o:g}" for o in overlaps) + " of a radius at the base put "
            + ", ".join(f"{m:.3f}" for m in stiff.mean(axis=0))
            + " of the weight on the base at the last fill over seeds "
            f"{listed(str(s) for s in SEEDS)} (the rigid engine's: "
            f"{last_share(rigid['runs']):.3f}); its default grains are too soft at this "
            f"depth, and its row is measured with its stiffest ({soft['overlap']:g}), its "
            f"bar taking in their last halving ({100 * shift(stiff[0, -2:]):.1f} % on seed "
            f"{SEEDS[0]})")


def engines_lines(said: list[str]) -> list[str]:
    """:func:`engines_apart` as a list item, each engine's findings and the verdict a
    sentence under it."""
    first, *rest = said
    return [f"- The engines: {first}{':' if rest else '.'}",
            *[f"  - {part[0].upper()}{part[1:]}." for part in rest]]


def rung3d(protocol: str = "mobilised") -> list[dict]:
    """The shipped cylinders of ``protocol``, by D / d over their seeds, against Janssen
    with Jaky's K and eq. (19), each with the pile's own bulk density. Each run's
    saturation is found as ``fidelity.SATURATION_METHOD`` says: Janssen's exponential
    fitted to a mobilised run, the plateau of a poured one."""
    parts = convergence.bars()[LABELS_3D[protocol]]
    by_ratio: dict[float, list] = {}
    for run in shipped_runs3d():
        if run.protocol == protocol:
            by_ratio.setdefault(round(run.cylinder.R / run.cylinder.r_a, 6), []).append(run)
    out = []
    for ratio, runs in sorted(by_ratio.items()):
        sats = [dem3d_protocol_saturation(r) for r in runs]
        cyl = runs[0].cylinder
        D, mu = 2 * cyl.R, math.tan(math.radians(cyl.phi))
        rho = float(np.mean([s.rho for s in sats]))
        height = float(np.mean([r.height[-1] for r in runs]))
        last = np.array([r.pressure[-1] for r in runs])
        sat = np.array([s.pressure for s in sats])
        fit_part = float(np.mean([(s.pressure_stderr or math.inf) / s.pressure for s in sats]))
        last_bar = quadrature(seed_error(last), parts["numerics"], parts["protocol"])
        sat_bar = quadrature(seed_error(sat), fit_part, parts["numerics"], parts["protocol"])
        K = k_jaky(cyl.eps)
        mf = MeanField3D(cyl.R, cyl.r_a, cyl.phi, cyl.eps, rho=rho)
        layers = round(height / (mf.r_m / mf.k_n))
        start = time.perf_counter()
        mf_last = float(mf.pressure(layers))
        mf_sat = mf.saturation_pressure
        mf_seconds = time.perf_counter() - start
        onsets = [s.onset for s in sats if s.onset is not None]
        out.append({
            "ratio": ratio, "D": D, "spheres": cyl.spheres, "seeds": len(runs),
            "seconds": statistics.median(r.seconds for r in runs), "depth": height / D,
            "rho": rho, "last": float(last.mean()), "saturation": float(sat.mean()),
            "K_eff": float(np.mean([s.K for s in sats])), "reached": float(last.mean()
                                                                          / sat.mean()),
            "onsets": onsets, "mobilisation": [float(r.mobilisation[-1]) for r in runs],
            "last_bar": last_bar, "sat_bar": sat_bar, "mf_seconds": mf_seconds,
            "unsettled": sum(int((~r.settled).sum()) for r in runs),
            "measured": sum(r.settled.size for r in runs),
            "levels": {
                "Janssen, K from Jaky": (janssen_pressure(height, D, rho, mu, K) / last.mean(),
                                         janssen_saturation(D, rho, mu, K) / sat.mean()),
                "mean field, eq. (19)": (mf_last / last.mean(), mf_sat / sat.mean()),
            },
        })
    return out


def ladder(quick: bool) -> dict:
    return {"2d": [rung(m, quick) for m in ((10,) if quick else (10, 20))],
            "3d": rung3d("mobilised"), "3d_poured": rung3d("poured")}


def pm(value: float, bar: float) -> str:
    """A ratio with its absolute error bar, from the relative one."""
    return f"{value:.2f} ± {value * bar:.2f}" if math.isfinite(bar) else f"{value:.2f} (± ?)"


def dem_line(d: dict) -> str:
    at = ("" if d["iterations"] is None else f" at {d['iterations']} iterations") + (
        "" if d["overlap"] is None else f" with grains overlapping {d['overlap']:g} of a radius")
    where = (f"measured on this column's seed {SEEDS[0]}" if d["own_parts"] else
             f"measured at m = {convergence.DEEP.m}")
    return (f"{d['label']}{at}: {len(d['runs'])} seeds, {d['seconds']:.0f} s a run (median), "
            f"scatter between seeds up to {100 * d['scatter']:.1f} % of the mean, "
            f"{d['unsettled']} of {d['measured']} fills missed the settling rule; base load "
            f"at the last fill {d['mean'][-1] / d['runs'][0].weight[-1]:.2f} of the weight, "
            f"{100 * d['reached']:.0f} % of its saturation; effective Janssen K "
            f"{d['K']:.3f} ± {d['K_err']:.3f}; bar {100 * d['last_bar']:.1f} % at the last "
            f"fill (seeds, numerics {100 * d['parts']['numerics']:.1f} %, protocol "
            f"{100 * d['parts']['protocol']:.1f} %, {where}), {100 * d['sat_bar']:.1f} % at "
            "saturation (with the fitted K's)")


def report(results: dict) -> list[str]:
    """The ladder as printed lines."""
    out = []
    for r in results["2d"]:
        c = r["column"]
        out.append(f"m = {r['m']}, {c.layers} layers ({widths(c):.1f} widths); saturation "
                   f"on {r['deep'].layers} layers; "
                   + "; ".join(engines_apart(r["dems"], r["column"])))
        out += [f"  {dem_line(d)}" for d in r["dems"]]
        for row in r["rows"]:
            cells = "  ".join(
                f"{d['engine']}: err {a['error']:.2f} x{pm(a['ratio'], d['last_bar'])} "
                f"sat x{pm(a['saturation'], d['sat_bar'])}"
                for a, d in zip(row["against"], r["dems"], strict=True))
            out.append(f"  {row['level']:30s} {1e3 * row['seconds']:9.3f} ms  {cells}  "
                       f"(drift {row['drift']:.0e})")
    for protocol, key in (("mobilised", "3d"), ("poured", "3d_poured")):
        for s in results[key]:
            cells = "  ".join(f"{name}: x{pm(a, s['last_bar'])} sat x{pm(b, s['sat_bar'])}"
                              for name, (a, b) in s["levels"].items())
            out.append(f"3-D {protocol} D/d = {s['ratio']:.0f}: {s['spheres']} spheres, "
                       f"{s['seeds']} seeds, {s['seconds']:.0f} s a run, {s['depth']:.1f} D "
                       f"deep, {100 * s['reached']:.0f} % of saturation; {cells}")
    return out


def markdown(results: dict) -> list[str]:
    lines = [
        HEADING,
        "",
        "Every level above is measured against the model itself. Here the reference is "
        "real grains: discrete-element simulations of the same column on two engines "
        "(`granpack.dem`: pymunk's rigid discs with Coulomb friction, and LAMMPS's soft "
        "Hertz-Mindlin discs), mobilised walls, the seed mean of each engine's base load "
        "at each fill; in 3-D the shipped LAMMPS cylinders. At the fills, error: the "
        "largest deviation over the fills relative to the DEM's deepest base load; "
        "ratio: the level's base load at the last fill over the DEM's. At saturation: the "
        "level's own saturation over the DEM's, which no mobilised run reaches and which "
        "is estimated by Janssen's exponential fitted to the DEM (its effective K); the "
        "poured 3-D piles reach theirs, and it is measured. Bars: "
        "the seed mean's standard error, the engine's numerics and protocol shifts "
        "(\"Convergence of the DEM engines\" below, at m = 10; at m = 20 the same "
        "settings on that column's seed 0) and, at saturation, the fitted K's "
        "standard error, added in quadrature. This distance is a finding about the "
        "model, not a number tuned away. `python benchmarks/ladder.py --write`.",
        "",
    ]
    for r in results["2d"]:
        c, (a, b) = r["column"], r["dems"]
        lines += [
            f"### 2-D, m = {r['m']}, {c.layers} layers ({widths(c):.1f} column widths), "
            "phi = eps = 15, 5 % spread",
            "",
            *[f"- {dem_line(d)}." for d in r["dems"]],
            *engines_lines(engines_apart(r["dems"], r["column"])),
            f"- Each level's saturation: its curve on {r['deep'].layers} layers; the network "
            f"is {r['speedup']:.2g} times faster than the rigid DEM.",
            "",
            f"| level | time | error over the fills ({a['engine']} / {b['engine']}) | "
            f"last fill, over {a['engine']} | over {b['engine']} | saturation, over "
            f"{a['engine']} | over {b['engine']} | note |",
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: | --- |",
        ]
        for row in r["rows"]:
            x, y = row["against"]
            lines.append(
                f"| {row['level']} | {1e3 * row['seconds']:.3f} ms | {x['error']:.2f} / "
                f"{y['error']:.2f} | {pm(x['ratio'], a['last_bar'])} | "
                f"{pm(y['ratio'], b['last_bar'])} | {pm(x['saturation'], a['sat_bar'])} | "
                f"{pm(y['saturation'], b['sat_bar'])} | {row['note']} |")
        lines.append("")
    lines += table3d(results["3d"], [
        "### 3-D, the shipped cylinders (Li 2010's 3 mm beads, phi = eps = 15)",
        "",
        "Mobilised, LAMMPS; each D / d over its seeds. Both levels with the pile's own "
        "bulk density; the mean field at as many layers (r_m / k_n high) as the pile "
        "is deep. The runs reach 0.7 to 1.5 D deep: their saturation is an "
        "extrapolation of the fitted exponential, which its bar takes in only through "
        "the fitted K. The model's levels take microseconds; the DEM's run is the "
        "work that grows with the spheres."])
    poured = results["3d_poured"]
    if poured:
        onset = [x for s in poured for x in s["onsets"]]  # each run's
        mob = [x for s in poured for x in s["mobilisation"]]
        parts = convergence.bars()[LABELS_3D["poured"]]
        (soft, base_soft, _), *_, (stiff, base_stiff, mob_stiff) = poured_stiffness.committed()
        lines += table3d(poured, [
            "### 3-D, the same cylinders as poured (no wall slid): not a reference",
            "",
            "Poured, LAMMPS, as an experiment fills its silo: the wall carries what its "
            "friction takes without being slid, not its Coulomb limit, so this is not the "
            "state the model assumes; and the answer is not converged: stiffer grains put "
            f"more on the base (numerics {100 * parts['numerics']:.0f} %, the grains' "
            f"stiffness from 1 to 30 MPa; protocol {100 * parts['protocol']:.0f} %, below), "
            f"and the D/d = 7 pile's base load goes on rising: {base_soft:.3f} of its weight "
            f"at {soft / 1e6:g} MPa, {base_stiff:.3f} at {stiff / 1e6:g} MPa, the wall's "
            f"friction down to {mob_stiff:.3f} of its limit, with no limit in reach "
            "(\"Poured 3-D piles against the grains' stiffness\" below), which no bar here "
            "bounds: most of the poured piles' screening is the simulated grains' softness. "
            "The piles are about 4 D deep, and their base "
            f"pressure stops growing from {min(onset):.1f}-{max(onset):.1f} D on: their "
            "saturation is measured (the mean of the fills within 5 % of the deepest, "
            "`fidelity.dem3d_plateau`), not extrapolated, and its bar takes in the "
            "plateau's scatter, the seeds and the poured pile's own numerics and protocol "
            "(\"3-D poured, LAMMPS\" below). At the deepest fill the wall's friction is "
            f"{min(mob):.2f}-{max(mob):.2f} of its limit."])
    return lines


def table3d(rows: list[dict], head: list[str]) -> list[str]:
    """One 3-D protocol's table under ``head``, with its settling count."""
    if not rows:
        return []
    lines = [*head, "",
             "| D / d | spheres | DEM run | depth | reached | Janssen (Jaky's K), last fill "
             "| at saturation | eq. (19), last fill | at saturation |",
             "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for s in rows:
        (ja, js), (ma, ms) = s["levels"].values()
        lines.append(
            f"| {s['ratio']:.0f} | {s['spheres']:,} | {s['seconds']:.0f} s | "
            f"{s['depth']:.1f} D | {100 * s['reached']:.0f} % | "
            f"{pm(ja, s['last_bar'])} | {pm(js, s['sat_bar'])} | "
            f"{pm(ma, s['last_bar'])} | {pm(ms, s['sat_bar'])} |")
    unsettled = sum(s["unsettled"] for s in rows)
    measured = sum(s["measured"] for s in rows)
    return [*lines, "", f"{unsettled} of the {measured} fills missed the settling rule "
                        "(they are kept, and flagged in the runs).", ""]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="m = 10, 30 layers, 2 seeds")
    parser.add_argument("--write", action="store_true",
                        help=f"replace its section of {sections.REPORT.name}")
    args = parser.parse_args(argv)
    results = ladder(args.quick)
    print("\n".join(report(results)))
    if args.write and not args.quick:
        sections.replace(HEADING, "\n".join(markdown(results)))
        print(f"wrote {sections.REPORT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
