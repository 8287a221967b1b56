"""One sentence per picture that says what it shows, from the Solution's numbers.

A screen reader reads it in place of the plot, and it is kept current as the scene
changes: each sentence is computed from the numbers the picture is drawn from, never
written by hand. Pressures are given in kPa, forces in N, depths in layers.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .solution import Solution

#: The share of the saturation pressure at which the base pressure "levels off".
LEVELLED = 0.9


def _kpa(pascals: float) -> str:
    return f"{pascals / 1e3:.3g} kPa"


def forcemap(solution: Solution) -> str:
    """Where the force map's strongest contact lies, and whether any contact pulls."""
    contacts = solution.contacts
    forces = np.asarray(contacts.forces)
    rows = forces.shape[0] if forces.ndim == 2 else 0
    if forces.size == 0:
        return "The force map shows no contact."
    row = int(np.unravel_index(int(np.argmax(forces)), forces.shape)[0]) + 1
    where = "at the base" if row >= 0.9 * rows else f"under layer {row} of {rows}"
    tension = (f"{contacts.tension:,} contacts would pull (drawn blue)" if contacts.tension
               else "no contact pulls")
    return (f"The force map shows {forces.size:,} contacts of a column "
            f"{solution.scene['m']} grains wide and {solution.scene['layers']} layers "
            f"deep; the strongest carries {contacts.f_max:.3g} N, {where}; {tension}.")


def basecurve(solution: Solution) -> str:
    """Whether the base pressure levels off, where, and what the walls carry."""
    curves = solution.curves
    network = np.asarray(curves.network, float)
    if network.size == 0:
        return "The base-pressure plot is empty."
    layers = int(curves.layers[-1])
    last = float(network[-1])
    water = (f"; without wall friction it would be {_kpa(float(curves.hydrostatic[-1]))}"
             if curves.hydrostatic is not None else "")
    if curves.saturation is None or curves.saturation <= 0.0:
        return (f"The base pressure grows with depth to {_kpa(last)} at {layers} layers and "
                f"does not level off: without wall friction the walls carry nothing.")
    saturation = float(curves.saturation)
    reached = np.flatnonzero(network >= LEVELLED * saturation)
    if reached.size:
        return (f"The base pressure levels off at {_kpa(saturation)} after about "
                f"{int(curves.layers[reached[0]])} layers{water} at {layers} layers: "
                f"the walls carry the rest.")
    share = 100.0 * last / saturation
    return (f"The base pressure rises to {_kpa(last)} at {layers} layers, {share:.0f} % of "
            f"the {_kpa(saturation)} at which it would level off{water}: the walls "
            f"already carry the difference.")


def saturation(solution: Solution) -> str:
    """Fig. 7: the model's lines against the measured points."""
    if solution.saturation is None:
        return "Fig. 7's lines are not computed yet."
    points = sum(len(e.diameter) for e in solution.experiments)
    lines = len(solution.saturation.lines)
    said = (f"Saturation pressure against container diameter: {lines} model lines of "
            f"eq. (19) beside {points} measured points of Li 2010 and Liu 2009.")
    return said if solution.dem3d is None else f"{said} {solution.dem3d.summary}"


def dem(solution: Solution) -> str:
    """Real grains: the DEM's run, or that there is none yet; and the 3-D slice."""
    return f"{dem2d(solution)} {dem3dslice(solution)}"


def dem2d(solution: Solution) -> str:
    """Real grains in 2-D: the DEM's run, or that there is none yet."""
    if solution.dem is not None:
        return solution.dem.summary
    if solution.dem_status is not None:
        return "The real grains (DEM) are being poured; their picture follows."
    return "No real grains (DEM) are shown: tick Real grains to pour them."


def dem3dslice(solution: Solution) -> str:
    """Real grains in 3-D: how far eq. (19) lies from the scene's run, or which run the
    slice shows."""
    if solution.dem3d is not None:
        return f"A slice through the scene's 3-D cylinder. {solution.dem3d.summary}"
    if solution.dem3d_status is not None and solution.dem3d_status.refused is None:
        return "The real grains in 3-D are being poured; their slice follows."
    shipped = solution.dem3d_shipped
    if shipped is None:
        return "No 3-D run is shown: tick Real grains in 3-D in the Fig. 7 tab."
    return f"A slice through the contact forces of {shipped.label}."


def distribution(solution: Solution) -> str:
    """P(f): how broad the model's force distribution is."""
    d = solution.distribution
    if d is None:
        return "The force distribution is not computed yet."
    dem = (f", the DEM's {d.dem_spread:.2f}" if d.dem_spread is not None else "")
    return (f"The contact forces over their mean spread with a standard deviation of "
            f"{d.spread:.2f} in the model{dem}. {d.note}").strip()


def silo(solution: Solution) -> str:
    """The silo's floor pressure by EN 1991-4, with the other two as comparisons, and
    what the floor would carry with no wall friction."""
    s = solution.silo
    if s is None or not len(s.depth):
        return "The silo is computed when its tab is opened."
    depth = float(s.depth[-1])
    return (f"At {depth:.3g} m the floor pressure is {_kpa(float(s.janssen_en[-1]))} by "
            f"EN 1991-4 (Janssen with the standard's K), {_kpa(float(s.janssen_jaky[-1]))} "
            f"with Jaky's K and {_kpa(float(s.model[-1]))} by the model, against "
            f"{_kpa(float(s.frictionless[-1]))} with no wall friction.")


#: The sentence of each view, by its key.
SENTENCES: dict[str, Callable[[Solution], str]] = {
    "forcemap": forcemap, "basecurve": basecurve, "saturation": saturation, "dem": dem,
    "distribution": distribution, "silo": silo,
}


def sentence(key: str, solution: Solution) -> str:
    """The sentence of view ``key`` for ``solution`` ("" for a view without one)."""
    say = SENTENCES.get(key)
    return "" if say is None else say(solution)
