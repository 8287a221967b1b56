"""Make the shipped 3-D DEM runs again (granpack/datasets/dem3d/): Li et al. 2010's geometry.

Glass beads of 3 mm (r_a = 1.5 mm, radius spread 0.05) poured into cylinders of
D / d = 7, 10, 13 and 17 (D = 21 to 51 mm), with the paper's friction (phi = eps = 15
degrees), on LAMMPS (``granpack.dem3d``). Each run measures its base load at
``FILLS`` fills. The mobilised runs are about 0.7 to 1.5 D deep, short of saturation
itself, and Janssen's exponential is fitted to them (``granpack.fidelity.dem3d_saturation``);
the poured ones about 4 D, because a poured pile's wall carries load only once it is
deep (``benchmarks/poured3d.py``), and their saturation is the plateau they reach
(``granpack.fidelity.dem3d_plateau``).
The mobilised runs come first, then the poured ones, then more seeds, in the order of
:data:`PLAN`; each file is written as soon as its run ends, so a run stopped early keeps
the runs already made. Each run carries the engine's signature
(``granpack.lammps_engine.engine_signature``): run this again after a change of the
engine's settings. From the repository root, on a shared machine:
``nice -n 10 python scripts/make_dem3d_runs.py`` (about 20 minutes on 2026-12-25, beside
one other run on two cores; ``--only NAME ...`` makes only those runs,
``--skip-existing`` leaves made runs alone).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from granpack import demstore
from granpack.checks import check_dem_fills
from granpack.cylinder import Cylinder
from granpack.dem3d import simulate

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "granpack" / "datasets" / "dem3d"
#: Li et al. 2010's beads and the paper's friction.
R_A, PHI, EPS, SPREAD = 1.5e-3, 15.0, 15.0, 0.05
#: Spheres poured in all at each D / d, by protocol: about 0.7 to 1.5 D deep mobilised,
#: about 4 D poured.
SPHERES = {"mobilised": {7: 400, 10: 1000, 13: 1700, 17: 2800},
           "poured": {7: 1100, 10: 3400, 13: 7500, 17: 15800}}
#: Fills measured per run, evenly spread.
FILLS = {"mobilised": 3, "poured": 6}
RATIOS = (7, 10, 13, 17)
#: (D / d, seed, protocol), in the order they are made.
PLAN = [(r, seed, protocol) for seed in (0, 1) for protocol in ("mobilised", "poured")
        for r in RATIOS]


def cylinder(ratio: int, seed: int, protocol: str) -> Cylinder:
    """The cylinder of D / d = ``ratio`` (d = 2 r_a, R = ratio r_a) for ``protocol``."""
    return Cylinder(ratio * R_A, R_A, PHI, EPS, spheres=SPHERES[protocol][ratio],
                    spread=SPREAD, seed=seed)


def name(ratio: int, seed: int, protocol: str) -> str:
    return f"li2010-d{ratio:02d}-s{seed}-{protocol}"


def fills(spheres: int, protocol: str) -> list[int]:
    """``FILLS[protocol]`` counts of spheres, evenly spread up to ``spheres``."""
    return check_dem_fills(None, spheres, FILLS[protocol], "sphere").tolist()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--only", nargs="+", help="names of the runs to make")
    p.add_argument("--skip-existing", action="store_true")
    a = p.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    for ratio, seed, protocol in PLAN:
        label = name(ratio, seed, protocol)
        path = OUT / f"{label}.npz"
        if (a.only and label not in a.only) or (a.skip_existing and path.exists()):
            continue
        cyl = cylinder(ratio, seed, protocol)
        start = time.perf_counter()
        run = simulate(cyl, protocol=protocol, fills=fills(cyl.spheres, protocol))
        demstore.save(run, path)
        print(f"{path.relative_to(ROOT)}: {cyl.spheres} spheres, "
              f"{run.height[-1] / (2 * cyl.R):.2f} D deep, base/weight "
              f"{run.base_load[-1] / run.weight[-1]:.3f}, settled {run.settled.tolist()}, "
              f"{time.perf_counter() - start:.0f} s", flush=True)


if __name__ == "__main__":
    main()
