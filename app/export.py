"""Each picture's numbers as a CSV file, from the parts of a :class:`Solution`.

Plain functions of the plain data a view was given (no Panel, no Bokeh): what the file
holds is what the view drew, at full precision (the browser gets float32). SI units,
named in each column's header; the first lines, starting with ``#``, say what the file
is and which scene it belongs to. A view's ``csv_of`` returns one of these, or writes its
own with :func:`csv_text`.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from granpack.saturation import SaturationView

from .solution import BaseCurves, ContactForces, EnsembleCurve, Experiment, SiloCurves


def csv_text(title: str, scene: Mapping[str, Any] | None, header: Sequence[str],
             rows: Iterable[Sequence[Any]]) -> str:
    """A CSV file: a ``#`` line with ``title``, one with the scene's values (if any), the
    header, and the rows; floats at full precision, a non-finite one as an empty cell."""
    out = io.StringIO()
    out.write(f"# {title}\n")
    if scene:
        out.write("# scene: " + ", ".join(f"{k}={v}" for k, v in scene.items()) + "\n")
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow([_cell(v) for v in row])
    return out.getvalue()


def _cell(value: Any) -> Any:
    if isinstance(value, float | np.floating):
        return "" if not np.isfinite(value) else repr(float(value))
    return value


def base_curves_csv(curves: BaseCurves, scene: Mapping[str, Any] | None = None,
                    ensemble: EnsembleCurve | None = None) -> str:
    """The base-pressure plot: one row per column height, one column per curve, Pa."""
    n = curves.layers.size
    columns: dict[str, np.ndarray] = {"layers": curves.layers}
    if curves.depth is not None:
        columns["depth_m"] = curves.depth
    columns["network_Pa"] = curves.network
    columns["meanfield_Pa"] = curves.meanfield
    columns["janssen_Pa"] = curves.janssen
    if curves.hydrostatic is not None:
        columns["no_friction_Pa"] = curves.hydrostatic
    if curves.saturation is not None:
        columns["saturation_Pa"] = np.full(n, curves.saturation)
    for label, p in curves.compare:
        columns[f"{label}_Pa".replace(" ", "_")] = p
    if ensemble is not None and ensemble.mean.size == n:
        columns.update(ensemble_mean_Pa=ensemble.mean, ensemble_p5_Pa=ensemble.low,
                       ensemble_p95_Pa=ensemble.high)
    rows = zip(*(np.asarray(c).tolist() for c in columns.values()), strict=True)
    return csv_text("base pressure against column height (granpack explorer)", scene,
                list(columns), rows)


def contact_forces_csv(contacts: ContactForces, scene: Mapping[str, Any] | None = None) -> str:
    """The force map: one row per contact, its layer, its place in the row and its force."""
    forces = contacts.forces
    rows, cols = np.indices(forces.shape)
    packing = contacts.packing
    header = ["under_layer", "contact", "force_N"]
    data: list[np.ndarray] = [rows.ravel() + 1, cols.ravel() + 1, forces.ravel()]
    if packing.segments is not None:
        header += ["x0_m", "y0_m", "x1_m", "y1_m"]
        data += [s.ravel() for s in packing.segments]
    table = zip(*(d.tolist() for d in data), strict=True)
    return csv_text("contact forces, row i under layer i from the top (granpack explorer)",
                scene, header, table)


def saturation_csv(view: SaturationView, experiments: Sequence[Experiment],
                   scene: Mapping[str, Any] | None = None) -> str:
    """Fig. 7: the model's lines, Janssen's, the measured points and their fitted lines."""
    rows: list[tuple[Any, ...]] = []
    for line in view.lines:
        rows += [("model eq. 19", line.label, d, p, "")
                 for d, p in zip(line.diameter.tolist(), line.pressure.tolist(), strict=True)]
        rows.append(("model at R / r_a", line.label, line.at_diameter, line.at_pressure, ""))
    rows += [("Janssen", "cylinder", d, p, "") for d, p in
             zip(np.asarray(view.janssen_diameter).tolist(),
                 np.asarray(view.janssen_pressure).tolist(), strict=True)]
    for exp in experiments:
        rows += [("measured", exp.label, d, p, "reconstructed" if r else "")
                 for d, p, r in zip(exp.diameter.tolist(), exp.pressure.tolist(),
                                    exp.reconstructed.tolist(), strict=True)]
        rows += [("fit", f"{exp.label}: {exp.fit_label}", d, p, "")
                 for d, p in zip(exp.fit_diameter.tolist(), exp.fit_pressure.tolist(),
                                 strict=True)]
    return csv_text("saturation pressure against container diameter, Fig. 7 (granpack explorer)",
                scene, ["series", "label", "diameter_m", "pressure_Pa", "note"], rows)


def silo_csv(silo: SiloCurves) -> str:
    """The silo: one row per depth, the model, both Janssen curves and rho g depth (no
    wall friction), Pa."""
    rows = zip(silo.depth.tolist(), silo.model.tolist(), silo.janssen_en.tolist(),
               silo.janssen_jaky.tolist(), silo.frictionless.tolist(), strict=True)
    return csv_text("vertical pressure in a silo, EN 1991-4 Annex E solid (granpack explorer)",
                silo.inputs, ["depth_m", "model_Pa", "janssen_EN1991_K_Pa",
                              "janssen_Jaky_K_Pa", "no_wall_friction_Pa"], rows)
