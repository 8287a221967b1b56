"""Regenerate the DEM runs shipped for the explorer's presets (granpack/datasets/dem/).

For every preset of ``app/presets.yml`` whose column lies within the explorer's DEM cap
(``app.grains.MAX_DEM_DISCS``), one run per protocol, named after the first preset with
that column (fig3b and fig3c share fig3a's column: the DEM carries no top load). Run
from the repository root: ``python scripts/make_dem_reference.py``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.grains import dem_key, dem_refusal, run_dem  # noqa: E402
from app.scene import Scene, load_presets  # noqa: E402
from granpack import demstore  # noqa: E402
from granpack.dem import PROTOCOLS  # noqa: E402

OUT = ROOT / "granpack" / "datasets" / "dem"


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    seen: set[tuple] = set()
    for name, preset in load_presets().items():
        values = {**Scene().values(), **preset["scene"]}
        if dem_refusal(values) is not None:
            print(f"{name}: past the explorer's DEM cap, not shipped")
            continue
        for protocol in PROTOCOLS:
            key = dem_key(values, protocol)
            if key in seen:
                continue
            seen.add(key)
            start = time.perf_counter()
            run = run_dem(values, protocol)
            path = demstore.save(run, OUT / f"{name}-{protocol}.npz")
            print(f"{path.relative_to(ROOT)}: {run.fills[-1]} layers, "
                  f"{time.perf_counter() - start:.1f} s, {path.stat().st_size / 1e3:.0f} kB")


if __name__ == "__main__":
    main()
