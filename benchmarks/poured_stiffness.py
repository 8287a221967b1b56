"""Whether a poured 3-D pile has a stiff-grain limit: the shipped D / d = 7 poured pile
(``convergence.POURED_RUN``: 1100 spheres, about 3.9 D deep, six fills) poured again
with ever stiffer grains (LAMMPS's Young's modulus ``YOUNG``, 1 MPa to 3 GPa; glass is
about 60 GPa), over three seeds.

It prints, at each modulus, the base load over the weight at the deepest fill and the
wall's friction over its Coulomb limit (``Dem3DRun.mobilisation``), the seeds' mean with
its standard error, and the time; ``--write`` puts the table in ``assets/fidelity.md``
under its own heading. The time step follows the modulus (a fraction of the Rayleigh
time), so a run costs about the square root of the modulus: 10 s at 1 MPa, 4 and 8
minutes at 1 and 3 GPa.

    nice -n 10 python benchmarks/poured_stiffness.py [--write] [--workers 2]

About 25 minutes on two cores. A benchmark: it prints and asserts nothing.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import datetime
import multiprocessing
import platform
import re
from pathlib import Path

import numpy as np
import sections
from convergence import POURED_RUN, poured, setting

from granpack import dem3d, lammps_engine

HEADING = "## Poured 3-D piles against the grains' stiffness"
MODULI = (1e6, 1e7, 1e8, 1e9, 3e9)  # Pa
SEEDS = (0, 1, 2)


def run(young: float, seed: int) -> tuple[float, float, bool, float]:
    """Base / weight and mobilisation at the deepest fill, settled, seconds."""
    cylinder, fills = poured()
    with setting(lammps_engine, "YOUNG", young):
        r = dem3d.simulate(dataclasses.replace(cylinder, seed=seed), protocol="poured",
                           fills=fills)
    return (float(r.base_load[-1] / r.weight[-1]), float(r.mobilisation[-1]),
            bool(r.settled.all()), r.seconds)


def mean_error(values: list[float]) -> str:
    a = np.array(values)
    return f"{a.mean():.3f} ± {a.std(ddof=1) / np.sqrt(a.size):.3f}"


def report(workers: int) -> str:
    cylinder, fills = poured()
    jobs = [(young, seed) for young in MODULI for seed in SEEDS]
    # The stiffest first, so that the two workers finish together.
    order = sorted(jobs, key=lambda job: -job[0])
    pool = concurrent.futures.ProcessPoolExecutor(
        max_workers=workers, mp_context=multiprocessing.get_context("fork"))
    with pool:
        done = dict(zip(order, pool.map(run, *zip(*order, strict=True)), strict=True))
    rows = []
    for young in MODULI:
        runs = [done[young, seed] for seed in SEEDS]
        unsettled = sum(not r[2] for r in runs)
        flag = f" ({unsettled} of {len(runs)} with a fill unsettled)" if unsettled else ""
        rows.append(f"| {young / 1e6:g} MPa | {', '.join(f'{r[0]:.3f}' for r in runs)} | "
                    f"{mean_error([r[0] for r in runs])}{flag} | "
                    f"{mean_error([r[1] for r in runs])} | {sum(r[3] for r in runs):.0f} s |")
        print(rows[-1], flush=True)
    lines = [HEADING, "",
             f"`python benchmarks/poured_stiffness.py`, {datetime.date.today().isoformat()}, "
             f"{platform.processor() or platform.machine()} ({platform.python_version()}), "
             f"2 shared cores. The shipped poured pile `{POURED_RUN}`'s "
             f"cylinder ({cylinder.spheres} spheres, R = {cylinder.R * 1e3:g} mm, r_a = "
             f"{cylinder.r_a * 1e3:g} mm, phi = eps = {cylinder.phi:g}, fills {list(fills)}), "
             f"as poured, seeds {', '.join(map(str, SEEDS))}, Young's modulus changed alone "
             f"(the engine's default {lammps_engine.YOUNG / 1e6:g} MPa); at the deepest fill.",
             "", "| Young's modulus | base / weight, each seed | mean | wall friction / "
             "its limit | runs |", "|--:|---|--:|--:|--:|", *rows, ""]
    return "\n".join(lines) + "\n"


def committed(path: Path = sections.REPORT) -> list[tuple[float, float, float]]:
    """The committed table of ``path``: (Young's modulus in Pa, base / weight, wall
    friction over its limit), seed means, softest first. Raises LookupError without it
    (run this benchmark with ``--write``)."""
    text = sections.section(HEADING, path)
    found = re.findall(r"^\| ([\d.]+) MPa \| [^|]+ \| ([\d.]+) ± [^|]+\| ([\d.]+) ± ",
                       text or "", re.MULTILINE)
    if not found:
        raise LookupError(f"{path.name} has no table under {HEADING!r}: run "
                          "benchmarks/poured_stiffness.py --write")
    return [(float(e) * 1e6, float(b), float(m)) for e, b, m in found]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--write", action="store_true",
                   help=f"write the table to {sections.REPORT.name}")
    p.add_argument("--workers", type=int, default=2, help="runs at once (default %(default)s)")
    a = p.parse_args()
    text = report(a.workers)
    print(text)
    if a.write:
        sections.replace(HEADING, text)


if __name__ == "__main__":
    main()
