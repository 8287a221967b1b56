"""The discrete-element reference against the network model, on the default scene.

Simulates the default scene (m = 10, 60 layers, phi = eps = 15 degrees, 5 % spread of
radii) poured and mobilised, and prints:

* the wall time of each DEM run, the network's time on the same column
  (``granpack.base_curve``, median of repeats) and the ratio of the two;
* the base load curves side by side: at each DEM fill, the weight poured, the DEM's base
  load under both protocols and the network's at the same layer count, all over the
  weight, with the DEM's wall mobilisation and its settled flags;
* the base load at the last fill over the weight, DEM and network;
* unless ``--quick``: a deeper column (150 rows, mobilised) to show where each
  saturates: the base load added per row over a row's weight, and the saturated loads
  (the network's from 20 000 layers) with the rows it takes to reach 90 % of them.

    python benchmarks/dem.py           # about a minute on two cores
    python benchmarks/dem.py --quick   # the default scene only

A benchmark, not a test: it asserts nothing, it prints.
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
import statistics
import time

import numpy as np

from granpack import base_curve
from granpack.dem import DemRun, simulate
from granpack.geometry import Column2D

SCENE = Column2D(10, 60, 15.0, 15.0, spread=0.05)
DEEP = dataclasses.replace(SCENE, layers=150)
DEEP_FILLS = (25, 50, 75, 100, 125, 150)
REPEATS = 20


def network_seconds(column: Column2D) -> float:
    """Median time of ``base_curve(column)`` over ``REPEATS`` calls, s."""
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        base_curve(column)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def network_at(column: Column2D, fills: np.ndarray) -> np.ndarray:
    """The network's base load over the weight of a column of each fill's layers."""
    load = base_curve(column).vertical_load
    return load[fills - 1] / np.cumsum(column.weights)[fills - 1]


def table(runs: dict[str, DemRun], column: Column2D) -> None:
    first = next(iter(runs.values()))
    net = network_at(column, first.fills)
    head = "  rows  weight N" + "".join(f"  {p:>9}/W mob ok" for p in runs) + "  network/W"
    print(head)
    for i, fill in enumerate(first.fills):
        cells = "".join(f"  {r.base_load[i] / r.weight[i]:11.3f} {r.mobilisation[i]:4.2f}"
                        f" {'y' if r.settled[i] else 'n'}" for r in runs.values())
        print(f"  {fill:4d}  {first.weight[i]:8.2f}{cells}  {net[i]:9.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the deep column")
    quick = parser.parse_args().quick
    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}")
    print(f"scene: {SCENE}")

    runs = {}
    for protocol in ("poured", "mobilised"):
        start = time.perf_counter()
        runs[protocol] = simulate(SCENE, protocol=protocol)
        print(f"DEM {protocol:9}: {time.perf_counter() - start:6.2f} s wall, "
              f"{SCENE.counts.sum()} discs, {len(runs[protocol].fills)} fills, "
              f"largest |residual| {np.abs(runs[protocol].residual).max():.1e}")
    dem_total = sum(r.seconds for r in runs.values())
    net_time = network_seconds(SCENE)
    print(f"DEM both protocols: {dem_total:.2f} s;  network base_curve: {net_time * 1e3:.3f} ms"
          f" (median of {REPEATS});  DEM / network: {dem_total / net_time:,.0f}")

    print("\nbase load over the weight poured (mob: DEM wall friction over its Coulomb limit;"
          " ok: settled)")
    table(runs, SCENE)
    last = runs["mobilised"]
    net_last = network_at(SCENE, last.fills[-1:])[0]
    print(f"\nat {last.fills[-1]} rows: DEM mobilised {last.base_load[-1] / last.weight[-1]:.3f}"
          f", poured {runs['poured'].base_load[-1] / runs['poured'].weight[-1]:.3f}"
          f", network {net_last:.3f} of the weight")

    if quick:
        return
    start = time.perf_counter()
    deep = simulate(DEEP, protocol="mobilised", fills=DEEP_FILLS)
    print(f"\ndeep column, {DEEP.layers} rows, mobilised: {time.perf_counter() - start:.1f} s")
    table({"mobilised": deep}, DEEP)
    per_row = np.diff(deep.base_load) / np.diff(deep.fills) / deep.layer_weight[1:]
    net = base_curve(DEEP).vertical_load
    net_row = np.diff(net[deep.fills - 1]) / np.diff(deep.fills) / deep.layer_weight[1:]
    print("  base load added per row, over a row's weight (1: no wall friction, 0: saturated)")
    for i, fill in enumerate(deep.fills[1:]):
        print(f"  rows {deep.fills[i]:3d}-{fill:3d}: DEM {per_row[i]:6.3f}"
              f"  network {net_row[i]:6.3f}")
    row = deep.layer_weight[-1]
    plateau = deep.base_load[-2:].mean()
    reach = deep.fills[np.argmax(deep.base_load >= 0.9 * plateau)]
    far = base_curve(dataclasses.replace(SCENE, layers=20_000)).vertical_load
    net_reach = int(np.argmax(far >= 0.9 * far[-1])) + 1
    print(f"  saturated: DEM {plateau:.1f} N = {plateau / row:.0f} rows' weight (mean of the"
          f" last two fills), 90 % by {reach} rows;\n"
          f"             network {far[-1]:.1f} N = {far[-1] / row:.0f} rows' weight, 90 % by"
          f" {net_reach} rows: {far[-1] / plateau:.1f} times higher")


if __name__ == "__main__":
    main()
