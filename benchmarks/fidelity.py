"""Speed against accuracy: granpack's fidelity levels, measured on five scenes.

For each scene (the paper's example, a wide column m = 40, a deep one, a point load and a
10 % spread of radii) every level computes the base-pressure curve; the script prints
its time (median of repeats) and its error against a reference: the network itself for
equal radii, an ensemble of 10 000 packings (seeds disjoint from the level's) where radii
spread. Errors are on the whole curve (largest deviation over the reference's largest
pressure) and on the saturation value (mean over the deepest 10 % of layers). That is
accuracy against the model; ``benchmarks/ladder.py`` then measures every 2-D level
against real grains, a discrete-element simulation of the same column. Janssen
appears twice: with Jaky's K and with the K fitted to the reference, the best the
continuum can do. Then the speed targets, the peak memory of the two network modes at
1e5 layers, and the digits left near theta + eps = 90 degrees.

Writes ``assets/fidelity.md`` (the tables, with the date and the machine) and
``assets/fidelity.png`` (error against time, drawn with Bokeh and rendered to PNG by
Debian's Chromium through Playwright).

    python benchmarks/fidelity.py           # about ten minutes on two cores (the DEM)
    python benchmarks/fidelity.py --quick   # a smoke run: fewer repeats, writes nothing

A benchmark, not a test: it asserts nothing, it prints.
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from dataclasses import dataclass, replace
from pathlib import Path

import convergence
import ladder
import numpy as np
import poured_stiffness
import sections

from granpack import Column2D, MeanField3D, base_curve, solve_network
from granpack.ensemble import solve_ensemble
from granpack.fidelity import (
    janssen_curve,
    janssen_fit,
    meanfield_pressure,
    network_pressure,
    saturation_estimate,
)
from granpack.janssen import k_jaky
from granpack.reference import solve_exact, solve_reference

ROOT = Path(__file__).resolve().parents[1]
ASSETS = ROOT / "assets"
sys.path.insert(0, str(ROOT))  # the tests' harness: its Chromium launch
from tests.harness import launch_chromium  # noqa: E402

K_LEVEL = 1000  # packings of the ensemble level
K_REFERENCE = 10_000  # packings of the reference where radii spread
REFERENCE_SEED = 1_000_000  # its seeds start here: disjoint from the level's 0..999
FLOOR = 1e-16  # errors below this are drawn at it (log axis)
WIDTH, HEIGHT = 1100, 620  # the plot, CSS pixels


@dataclass(frozen=True)
class Scene:
    key: str
    name: str
    column: Column2D
    load: str
    top_load: float  # N


def scenes() -> list[Scene]:
    base = Column2D(10, 1000, 15.0, 15.0)  # the paper's example: r_m = 7.5 mm, m = 10
    return [
        Scene("default", "paper's example, m = 10, 1000 layers", base, "uniform", 100.0),
        Scene("wide", "wide, m = 40, 4000 layers", replace(base, m=40, layers=4000),
              "uniform", 100.0),
        Scene("deep", "deep, m = 10, 2000 layers", replace(base, layers=2000),
              "uniform", 100.0),
        Scene("point", "point load, m = 10, 1000 layers", base, "point", 100.0),
        Scene("spread", "10 % spread, m = 10, 1000 layers", replace(base, spread=0.1),
              "uniform", 100.0),
    ]


# -- measuring -------------------------------------------------------------------------

def timed(fn, budget: float, most: int = 50, least: int = 3):
    """Median wall time of ``fn()`` over repeats (s) and its last result: at least
    ``least`` runs, more until ``budget`` seconds are spent, at most ``most``; a run
    that alone takes longer than the budget is not repeated."""
    times, result = [], None
    start = time.perf_counter()
    while len(times) < most:
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
        spent = time.perf_counter() - start
        if times[0] > budget or (len(times) >= least and spent > budget):
            break
    return statistics.median(times), result, len(times)


def curve_error(curve: np.ndarray, reference: np.ndarray) -> float:
    return float(np.abs(curve - reference).max() / np.abs(reference).max())


def saturation_error(curve: np.ndarray, reference: np.ndarray) -> float:
    return saturation_estimate(curve) / saturation_estimate(reference) - 1.0


def oracle_pressure(column: Column2D, load: str, top_load: float) -> np.ndarray:
    """Base pressure from the particle-by-particle forces: sum of F sin(theta + eps)."""
    forces, _ = solve_reference(column, load, top_load)
    vertical = forces.sum(axis=1) * np.sin(column.theta + column.eps_rad)
    return vertical / (column.width * column.disc_thickness)


def run_scene(scene: Scene, quick: bool) -> tuple[list[dict], dict]:
    col, load, top = scene.column, scene.load, scene.top_load
    area = col.width * col.disc_thickness
    budget = 0.1 if quick else 0.4
    k_ref = 500 if quick else K_REFERENCE
    if col.spread == 0.0:
        reference = solve_network(col, load, top).base_pressure
        ref_name = "the network"
    else:
        reference = solve_ensemble(col, k_ref, load, top, seed=REFERENCE_SEED).mean_pressure
        ref_name = f"ensemble of {k_ref} packings, seeds {REFERENCE_SEED}.."
    _, drift = ladder.settled_saturation(reference)
    fit = janssen_fit(col, top, reference)
    k_ens = 50 if quick else K_LEVEL
    levels = [
        ("Janssen, K from Jaky", 1, lambda: janssen_curve(col, top),
         f"K = {k_jaky(col.eps):.3f}"),
        ("Janssen, K fitted", 1, lambda: janssen_curve(col, top, fit.params["K"]),
         f"K = {fit.params['K']:.3f}" + (" (on a bound)" if fit.at_bound else "")),
        ("mean field, closed form", 2, lambda: meanfield_pressure(col, top, closed_form=True),
         "eq. (12) on the m / m+1 column"),
        ("mean field, recursion", 2, lambda: meanfield_pressure(col, top), "vectorised"),
        ("network, every force", 3, lambda: solve_network(col, load, top).base_pressure,
         "solve_network" + (": the reference" if col.spread == 0.0 else ", packing seed 0")),
        ("network, base curve only", 3, lambda: network_pressure(col, load, top),
         "base_curve, O(m) memory"),
        ("per-particle oracle", 3, lambda: oracle_pressure(col, load, top),
         "reference.solve_reference"),
        (f"ensemble, K = {k_ens}", 4,
         lambda: solve_ensemble(col, k_ens, load, top).mean_pressure,
         "equal radii: K equal packings" if col.spread == 0.0 else "seeds 0.."),
    ]
    rows = []
    for name, rank, fn, note in levels:
        oracle = name.startswith("per-particle")
        seconds, curve, repeats = timed(fn, 0.05 if quick and oracle else budget,
                                        most=3 if oracle else 50, least=1 if oracle else 3)
        rows.append({
            "scene": scene.key, "level": name, "rank": rank, "seconds": seconds,
            "repeats": repeats, "curve": curve_error(curve, reference),
            "saturation": saturation_error(curve, reference), "note": note,
        })
    info = {"reference": ref_name, "drift": drift,
            "saturation": saturation_estimate(reference), "area": area}
    return rows, info


def targets(quick: bool) -> list[tuple[str, str, str, bool]]:
    budget = 0.3 if quick else 1.5
    out = []
    one = Column2D(10, 1000, 15.0, 15.0)
    t_one, net, _ = timed(lambda: solve_network(one, "uniform", 100.0), budget)
    out.append(("one packing, m = 10, 1000 layers (solve_network)", "<= 2 ms",
                f"{1e3 * t_one:.2f} ms", t_one <= 2e-3))
    ens = Column2D(20, 500, 15.0, 15.0, spread=0.1)
    K = 100 if quick else 1000
    t_ens, _, _ = timed(lambda: solve_ensemble(ens, K, "uniform", 100.0), budget)
    rate = K * ens.layers * ens.contacts_per_row / t_ens
    out.append((f"ensemble, K = {K}, m = 20, 500 layers, seeds drawn too",
                ">= 1.4e8 forces/s", f"{rate:.3g} forces/s ({1e3 * t_ens:.0f} ms)",
                rate >= 1.4e8))
    loads = iter(np.linspace(1.0, 1e3, 100_000))

    def new_top():
        moved = net.with_top_load(float(next(loads)))
        return moved.forces, moved.vertical_load, moved.wall_forces

    t_top, _, _ = timed(new_top, budget, most=2000, least=100)
    out.append(("new top load on a solved column (every force, load and wall force)",
                "<= 0.1 ms", f"{1e3 * t_top:.4f} ms", t_top <= 1e-4))
    t_ref, _, _ = timed(lambda: solve_reference(one, "uniform", 100.0), budget, most=5,
                        least=1)
    ratio = t_ref / t_one
    out.append(("fast network against the per-particle oracle, same scene", ">= 30 x",
                f"{ratio:.0f} x ({1e3 * t_ref:.0f} ms / {1e3 * t_one:.2f} ms)", ratio >= 30))
    return out


def memory(layers: int) -> list[tuple[str, float, float, float]]:
    """Peak traced memory (MB) of the two network modes on one column of ``layers``, and
    of the base-curve mode ten times deeper: beyond its curves, it should not grow."""
    rows = []
    for name, fn, depth in (("solve_network: every force", solve_network, layers),
                            ("base_curve: the base curve only", base_curve, layers),
                            ("base_curve, ten times deeper", base_curve, 10 * layers)):
        column = Column2D(10, depth, 15.0, 15.0)
        _ = column.theta, column.particle_weights, column.weights  # the column's own arrays
        tracemalloc.start()
        result = fn(column, "uniform", 100.0)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        kept = sum(a.nbytes for a in (result.vertical_load, result.wall_friction))
        rows.append((f"{name} ({depth:.0e} layers)", peak / 1e6, kept / 1e6, peak / depth))
        del result
    return rows


def meanfield_3d(quick: bool) -> list[tuple[str, float, float]]:
    """Level 2 in 3-D (eq. 12 in a cylinder, ``MeanField3D``): the closed form for every
    n up to 1e6 against the layer-by-layer recursion, (what, seconds, largest relative
    difference to the recursion)."""
    mf = MeanField3D(R=0.05, r_a=1.5e-3, phi=15.0, eps=15.0)  # the README's example
    n = 10_000 if quick else 1_000_000
    t_rec, recursion, _ = timed(lambda: mf.recursion(n, 50.0), 0.5, most=3, least=1)
    layers = np.arange(1, n + 1)
    t_closed, closed, _ = timed(lambda: mf.load(layers, 50.0), 0.5)
    t_one, _, _ = timed(lambda: mf.load(n, 50.0), 0.2, most=1000, least=10)
    diff = float(np.abs(closed - recursion).max() / np.abs(recursion).max())
    return [(f"recursion, eq. (12), Q_1..Q_n, n = {n:.0e}", t_rec, 0.0),
            (f"closed form, all of Q_1..Q_n, n = {n:.0e}", t_closed, diff),
            (f"closed form, Q_n alone, n = {n:.0e}", t_one, float("nan"))]


def digits_near_90() -> list[tuple[float, float, float, float, float, float]]:
    """Forces against 50-digit arithmetic as theta + eps -> 90: (gap in degrees,
    1 / sin(2 (theta_max + eps)), relative error, digits left, the bound's digits,
    the equilibrium residual)."""
    from granpack.equilibrium import column_residual, force_scale, particle_residuals

    probe = Column2D(3, 24, 0.0, 0.0, spread=0.2, seed=3)
    theta_max = float(np.degrees(probe.theta).max())
    out = []
    for gap in (1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
        column = replace(probe, phi=5.0, eps=90.0 - theta_max - gap)
        net = solve_network(column, "uniform", 10.0)
        exact = solve_exact(column, "uniform", 10.0)
        error = float(np.abs(net.forces - exact).max() / np.abs(exact).max())
        gain = 1.0 / math.sin(math.pi - 2.0 * math.radians(theta_max + column.eps))
        bound = 4.0 * column.layers * 2.0**-52 * gain
        scale = force_scale(net)
        residual = max(np.abs(particle_residuals(net)).max(),
                       np.abs(column_residual(net)).max()) / scale
        out.append((gap, gain, error, -math.log10(max(error, 1e-17)), -math.log10(bound),
                    residual))
    return out


# -- reporting -------------------------------------------------------------------------

def machine() -> dict:
    def run(*cmd):
        try:
            return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
        except (OSError, subprocess.CalledProcessError):
            return ""

    model = next((line.split(":", 1)[1].strip() for line in run("lscpu").splitlines()
                  if line.startswith("Model name")), platform.processor() or "unknown")
    return {
        "date": run("date").strip() or datetime.datetime.now().astimezone().isoformat(),
        "nproc": run("nproc").strip() or str(os.cpu_count()),
        "cpu": model,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }


def fmt_time(seconds: float) -> str:
    if seconds < 1e-3:
        return f"{1e6 * seconds:.0f} µs"
    if seconds < 1.0:
        return f"{1e3 * seconds:.2f} ms"
    return f"{seconds:.2f} s"


def fmt_error(x: float) -> str:
    return "0" if x == 0.0 else f"{x:.1e}"


def markdown(info: dict, all_rows, infos, target_rows, mem, digits, three_d,
             quick: bool) -> str:
    lines = [
        "# Fidelity levels: speed against accuracy",
        "",
        f"Measured {info['date']} on {info['nproc']} cores of an {info['cpu']}, numpy "
        f"{info['numpy']}, Python {info['python']}, by `python benchmarks/fidelity.py`"
        + (" (--quick)" if quick else "") + ". Times are medians of repeats on a machine "
        "shared with other work: expect them to move by tens of per cent.",
        "",
        "Errors are against the reference of each scene: on the whole curve, the largest "
        "deviation over the reference's largest base pressure; on the saturation, the "
        "relative difference of the mean base pressure over the deepest 10 % of layers.",
        "",
    ]
    lines += [
        "## Summary: time and error on the whole curve",
        "",
        "| level | " + " | ".join(i["name"] for i in infos.values()) + " |",
        "| --- |" + " ---: |" * len(infos),
    ]
    for level in dict.fromkeys(r["level"] for r in all_rows):
        cells = []
        for key in infos:
            r = next(r for r in all_rows if r["scene"] == key and r["level"] == level)
            cells.append(f"{fmt_time(r['seconds'])}, {fmt_error(r['curve'])}")
        lines.append(f"| {level} | " + " | ".join(cells) + " |")
    lines += ["", "An error of 0 is the reference itself; the scenes follow in detail.", ""]
    for key, scene_info in infos.items():
        rows = [r for r in all_rows if r["scene"] == key]
        lines += [
            f"## {scene_info['name']}",
            "",
            f"Reference: {scene_info['reference']}; its saturation "
            f"{scene_info['saturation']:.1f} Pa, settled to {scene_info['drift']:.0e} "
            f"over the deepest 10 %.",
            "",
            "| level | | time | curve error | saturation error | note |",
            "| --- | --- | ---: | ---: | ---: | --- |",
        ]
        for r in rows:
            lines.append(f"| {r['level']} | {r['rank']} | {fmt_time(r['seconds'])} | "
                         f"{fmt_error(r['curve'])} | {r['saturation']:+.1e} | {r['note']} |")
        lines.append("")
    lines += [
        "## The mean field in 3-D",
        "",
        "`MeanField3D(R=0.05, r_a=1.5e-3, phi=15, eps=15)`, top load 50 N: eq. (12) step by "
        "step against its closed form (relative to the recursion's largest load).",
        "",
        "| what | time | difference to the recursion |",
        "| --- | ---: | ---: |",
    ]
    for what, seconds, diff in three_d:
        shown = "the reference" if diff == 0.0 else ("" if math.isnan(diff) else f"{diff:.1e}")
        lines.append(f"| {what} | {fmt_time(seconds)} | {shown} |")
    lines += ["", "## Targets", "", "| what | target | measured | met |",
              "| --- | --- | --- | --- |"]
    for what, target, measured, met in target_rows:
        lines.append(f"| {what} | {target} | {measured} | {'yes' if met else 'no'} |")
    lines += ["", "## Memory, m = 10 (tracemalloc peak of the solve)", "",
              "| mode | peak | of it, the returned curves | peak per layer |",
              "| --- | ---: | ---: | ---: |"]
    for name, peak, kept, per_layer in mem:
        lines.append(f"| {name} | {peak:.1f} MB | {kept:.1f} MB | {per_layer:.0f} B |")
    lines += [
        "",
        "The base-curve mode holds the forces of one block of rows at a time, a working "
        "set of a few MB whatever the depth, and per layer only its curves (vertical load, "
        "two wall forces, wall friction, a tension flag: 33 bytes), so its peak per layer "
        "falls towards that as the column deepens. The full solve keeps every force of the "
        "weights and of a unit top load: 2 x 2m forces per layer, O(layers x m).",
        "",
        "## Digits left as theta + eps -> 90 degrees",
        "",
        "Column m = 3, 24 layers, 20 % spread, seed 3, phi = 5, uniform 10 N; eps set so "
        "that the steepest row's theta + eps lies `gap` below 90 degrees. Forces against "
        "50-digit arithmetic on the same double inputs; the residual is the larger of the "
        "particle and column equilibrium residuals over the force scale.",
        "",
        "| gap (deg) | 1 / sin 2(theta+eps) | force error | digits left | bound's digits "
        "| equilibrium residual |",
        "| ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for gap, gain, error, left, bound, residual in digits:
        lines.append(f"| {gap:.0e} | {gain:.1e} | {error:.1e} | {left:.1f} | {bound:.1f} | "
                     f"{residual:.0e} |")
    lines += [
        "",
        "The bound: the largest force error, relative to the largest force, stays below "
        "4 n u / sin(2 (theta_max + eps)) with u = 2^-52 and n layers, so about "
        "15.05 - log10(n) - log10(1 / sin 2(theta_max + eps)) digits are left; at 1e-6 "
        "degrees, 1 / sin = 2.9e7. The loss is the problem's own conditioning (the "
        "forces of a row whose supports are nearly parallel change by that factor for one "
        "rounding of the angles), not the algorithm's: the equilibrium residual stays at "
        "rounding. Columns within 1e-9 degrees of the limit are refused.",
        "",
    ]
    return "\n".join(lines)


def plot(all_rows, infos, path: Path, info: dict) -> None:
    """Error on the curve against time, log-log, drawn with Bokeh, rendered by Chromium."""
    from bokeh.embed import file_html
    from bokeh.models import ColumnDataSource, Legend, LegendItem, Title
    from bokeh.palettes import Category10
    from bokeh.plotting import figure
    from bokeh.resources import INLINE
    from playwright.sync_api import sync_playwright

    levels = list(dict.fromkeys(r["level"] for r in all_rows))
    markers = ["circle", "square", "triangle", "diamond", "inverted_triangle"]
    fig = figure(width=WIDTH, height=HEIGHT, x_axis_type="log", y_axis_type="log",
                 toolbar_location=None,
                 title="granpack fidelity levels: error of the base-pressure curve "
                       "against time", x_axis_label="time per curve (s, median of repeats)",
                 y_axis_label=f"largest error / largest pressure (below {FLOOR:g}: "
                              f"drawn at {FLOOR:g})")
    fig.title.text_font_size = "14px"
    fig.add_layout(Title(text=f"measured {info['date']} on {info['nproc']} cores of an "
                              f"{info['cpu']}, numpy {info['numpy']}; for equal radii the "
                              f"network is the reference (its error 0 is drawn at {FLOOR:g})",
                         text_font_size="11px", text_font_style="normal"), "above")
    colours = Category10[10]
    for i, level in enumerate(levels):
        for j, key in enumerate(infos):
            rows = [r for r in all_rows if r["level"] == level and r["scene"] == key]
            src = ColumnDataSource({"t": [r["seconds"] for r in rows],
                                    "e": [max(r["curve"], FLOOR) for r in rows]})
            fig.scatter("t", "e", source=src, size=12, alpha=0.8, line_color="black",
                        line_width=0.5, marker=markers[j % len(markers)],
                        fill_color=colours[i % 10])
    # Legend entries from invisible one-point proxies: colour = level, shape = scene.
    items = []
    nowhere = {"x": [math.nan], "y": [math.nan]}
    for i, level in enumerate(levels):
        proxy = fig.scatter("x", "y", source=ColumnDataSource(nowhere), marker="square",
                            size=11, fill_color=colours[i % 10], line_color="black",
                            line_width=0.5)
        items.append(LegendItem(label=level, renderers=[proxy]))
    for j, scene_info in enumerate(infos.values()):
        proxy = fig.scatter("x", "y", source=ColumnDataSource(nowhere),
                            marker=markers[j % len(markers)], size=11, fill_color="white",
                            line_color="black")
        items.append(LegendItem(label=scene_info["name"], renderers=[proxy]))
    fig.add_layout(Legend(items=items, label_text_font_size="11px", spacing=2), "right")
    fig.min_border = 10
    html = file_html(fig, INLINE, "fidelity").replace(
        "<body>", '<body style="margin: 0; background: white">')
    with tempfile.TemporaryDirectory() as tmp:
        page_path = Path(tmp) / "fidelity.html"
        page_path.write_text(html, encoding="utf-8")
        with sync_playwright() as pw:
            browser = launch_chromium(pw)
            page = browser.new_page(viewport={"width": WIDTH, "height": HEIGHT},
                                    device_scale_factor=1.5)
            page.goto(page_path.as_uri())
            # Bokeh draws into a canvas inside its shadow DOM once the document is idle.
            page.wait_for_function("() => window.Bokeh !== undefined && "
                                   "Bokeh.documents.length > 0", timeout=20_000)
            page.wait_for_timeout(1000)
            page.screenshot(path=str(path), clip={"x": 0, "y": 0, "width": WIDTH,
                                                  "height": HEIGHT})
            browser.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a smoke run; writes nothing")
    args = parser.parse_args(argv)
    info = machine()
    print(f"{info['date']} | {info['nproc']} cores | {info['cpu']} | numpy {info['numpy']}")
    all_rows, infos = [], {}
    for scene in scenes():
        rows, scene_info = run_scene(scene, args.quick)
        infos[scene.key] = {**scene_info, "name": scene.name}
        all_rows += rows
        print(f"\n{scene.name}  (reference: {scene_info['reference']}, saturation "
              f"{scene_info['saturation']:.1f} Pa, settled to {scene_info['drift']:.0e})")
        print(f"  {'level':28s} {'time':>10s} {'curve err':>10s} {'sat. err':>10s}  note")
        for r in rows:
            print(f"  {r['level']:28s} {fmt_time(r['seconds']):>10s} "
                  f"{fmt_error(r['curve']):>10s} {r['saturation']:>+10.1e}  {r['note']}")
    three_d = meanfield_3d(args.quick)
    print("\nthe mean field in 3-D (R = 50 mm, r_a = 1.5 mm, phi = eps = 15, 50 N on top)")
    for what, seconds, diff in three_d:
        shown = ("the reference" if diff == 0.0 else
                 "" if math.isnan(diff) else f"{diff:.1e} off the recursion")
        print(f"  {what:44s} {fmt_time(seconds):>10s}  {shown}")
    target_rows = targets(args.quick)
    print("\ntargets")
    for what, target, measured, met in target_rows:
        print(f"  {what:66s} {target:>16s}  {measured:32s} {'met' if met else 'NOT MET'}")
    dem = ladder.ladder(args.quick)
    print("\nagainst real grains: every 2-D level against the seed mean of a mobilised DEM")
    print("\n".join(ladder.report(dem)))
    mem = memory(100_000)
    print("\npeak memory, m = 10")
    for name, peak, kept, per_layer in mem:
        print(f"  {name:48s} {peak:8.1f} MB  (returned curves {kept:.1f} MB, "
              f"{per_layer:.0f} B per layer)")
    digits = digits_near_90()
    print("\ndigits left near theta + eps = 90 degrees (m = 3, 24 layers, 20 % spread)")
    print(f"  {'gap':>8s} {'1/sin':>9s} {'error':>9s} {'digits':>7s} {'bound':>7s} "
          f"{'residual':>9s}")
    for gap, gain, error, left, bound, residual in digits:
        print(f"  {gap:8.0e} {gain:9.1e} {error:9.1e} {left:7.1f} {bound:7.1f} "
              f"{residual:9.0e}")
    if args.quick:
        return 0
    text = markdown(info, all_rows, infos, target_rows, mem, digits, three_d, args.quick)
    text += "\n" + "\n".join(ladder.markdown(dem)) + "\n"
    for heading in (convergence.HEADING, poured_stiffness.HEADING):  # their own benchmarks'
        kept = sections.section(heading)
        if kept is not None:
            text += "\n" + kept.rstrip("\n") + "\n"
    (ASSETS / "fidelity.md").write_text(text, encoding="utf-8")
    plot(all_rows, infos, ASSETS / "fidelity.png", info)
    print(f"\nwrote {ASSETS / 'fidelity.md'} and {ASSETS / 'fidelity.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
