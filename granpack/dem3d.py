"""A 3-D soft-contact DEM of a cylinder of spheres on LAMMPS: the 3-D model's ground truth.

The spheres of a :class:`~granpack.cylinder.Cylinder` poured into a vertical cylinder
with frictional walls onto a flat base, as Landry, Grest, Silbert and Plimpton, Phys.
Rev. E 67, 041303 (2003) do: the reference for the 3-D mean-field model (eq. 12-20,
``Cylinder.meanfield()``) and for Janssen. Contact model, time step, settling rule and
protocols: :mod:`granpack.lammps_engine`.

Scene
-----
- The wall is a ``region cylinder`` of radius R about the z axis, open at both ends,
  with ``fix wall/gran/region`` (tan(phi)); it moves only under "mobilised". The base is
  ``fix wall/gran zplane`` at z = 0 (tan(eps)).
- Pouring: each fill's new spheres are placed at rest on jittered hexagonal layers
  ``RELEASE_GAP`` = 2.2 r_max apart (r_max the largest radius) inside R - 1.05 r_max,
  the first layer 1.1 r_max above the pile top, and fall together. With
  ``lammps_engine.RAIN = "random"`` they are a random stack instead: each sphere at a
  uniformly random place in the same disc, as low as it can go without coming within
  ``RELEASE_GAP`` r_max of a sphere placed before it. Positions come from
  ``numpy.random.default_rng([seed, first sphere])``; radii in pouring order from the
  cylinder.

Run on several ranks with ``mpiexec -n 2 python -m granpack.dem3d R r_a phi eps spheres
--out run.npz`` (:func:`main`): LAMMPS splits the box between the ranks.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from . import lammps_engine as engine
from .checks import check_choice, check_dem_fills
from .contactkinds import KINDS
from .cylinder import Cylinder

PROTOCOLS = ("poured", "mobilised")
#: The protocol whose answer is converged, the one the model is measured against: a
#: poured pile's base load moves with the grains' stiffness (docs/model.md section 3b).
REFERENCE_PROTOCOL = "mobilised"
__all__ = ["KINDS", "PROTOCOLS", "REFERENCE_PROTOCOL", "Dem3DRun", "layer_sites", "main",
           "simulate"]
#: Fills measured when none are given.
DEFAULT_FILLS = 4
WALL_GAP = 1.05  # of r_max: the release's clearance from the wall


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Dem3DRun:
    """One simulated cylinder, measured at each fill. Arrays have shape (fills,) unless noted.

    Attributes
    ----------
    cylinder : Cylinder
    protocol : {"poured", "mobilised"}
    fills : int array
        Spheres poured at each measurement.
    weight, base_load, wall_friction : float arrays
        Weight poured and the upward forces of the base and of the wall on the grains, N
        (means over the measuring window).
    residual : float array
        (base_load + wall_friction - weight) / weight: the balance of the pile.
    mobilisation : float array
        wall_friction / (tan(phi) times the wall's normal force); 1 where phi = 0.
    height : float array
        Top of the highest sphere above the base, m.
    settled : bool array
        Whether the fill met the settling rule (and, mobilised, the friction threshold).
    seconds : float
        Wall time of the run, s.
    engine : tuple of (name, value) pairs
        The engine's signature when the run was made
        (:func:`granpack.lammps_engine.engine_signature`): ``granpack.demstore`` keys
        stored runs by it.
    contacts : mapping of arrays
        Contacts at the end of the last fill: ``x0, y0, z0`` the sphere, ``x1, y1, z1``
        the other sphere's centre or the contact point on the wall or base, m;
        ``normal`` (N, the force pressing them together), ``tangential`` (N, magnitude of
        the friction force), ``kind`` int codes into :data:`KINDS`.
    spheres : mapping of arrays
        Spheres at the last fill: ``x``, ``y``, ``z``, ``radius``, m.
    ranks : int
        MPI ranks LAMMPS ran on.
    """

    cylinder: Cylinder
    protocol: str
    fills: np.ndarray
    weight: np.ndarray
    base_load: np.ndarray
    wall_friction: np.ndarray
    residual: np.ndarray
    mobilisation: np.ndarray
    height: np.ndarray
    settled: np.ndarray
    seconds: float
    engine: tuple[tuple[str, object], ...] = field(repr=False)
    contacts: Mapping[str, np.ndarray] = field(repr=False)
    spheres: Mapping[str, np.ndarray] = field(repr=False)
    ranks: int = 1

    @property
    def pressure(self) -> np.ndarray:
        """Mean pressure on the base, Pa: base_load / (pi R^2)."""
        return self.base_load / self.cylinder.base_area

    @property
    def depth(self) -> np.ndarray:
        """Height of the pile at each fill, m (the depth of its base below the top)."""
        return self.height


def layer_sites(cylinder: Cylinder) -> np.ndarray:
    """Insertion sites of one layer, (k, 2), m: a hexagonal grid inside R - 1.05 r_max."""
    r_max = float(cylinder.radii.max())
    step = engine.RELEASE_GAP * r_max
    reach = cylinder.R - WALL_GAP * r_max
    n = int(reach // step) + 1
    i, j = np.meshgrid(np.arange(-n, n + 1), np.arange(-n - 1, n + 2), indexing="ij")
    xy = np.stack([(i + 0.5 * (j % 2)).ravel() * step,
                   j.ravel() * step * math.sqrt(3.0) / 2.0], axis=1)
    return xy[np.hypot(xy[:, 0], xy[:, 1]) <= reach - 0.1 * r_max]


def _random_stack(rng: np.random.Generator, n: int, reach: float, gap: float,
                  bottom: float) -> np.ndarray:
    """``n`` centres (n, 3), m: uniform in the disc of radius ``reach - 0.05 gap``, each
    as low as ``bottom`` allows without coming within ``gap`` of an earlier one."""
    rho = (reach - 0.05 * gap) * np.sqrt(rng.uniform(0.0, 1.0, n))
    turn = rng.uniform(0.0, 2.0 * math.pi, n)
    xy = np.column_stack([rho * np.cos(turn), rho * np.sin(turn)])
    z = np.full(n, bottom)
    for k in range(1, n):
        d2 = ((xy[:k] - xy[k]) ** 2).sum(axis=1)
        near = d2 < gap * gap
        if near.any():  # rest on the highest reach of the spheres below
            z[k] = max(bottom, float((z[:k][near] + np.sqrt(gap * gap - d2[near])).max()))
    return np.column_stack([xy, z])


def _geometry(cylinder: Cylinder, sites: int, young: float) -> engine.Geometry:
    r_max = float(cylinder.radii.max())
    R = cylinder.R
    layers = math.ceil(cylinder.spheres / sites) + 1
    # The pile and the last stack (a random stack is looser than the lattice's layers).
    loose = 2.0 if engine.RAIN == "lattice" else 6.0
    top = loose * layers * engine.RELEASE_GAP * r_max + 10.0 * r_max
    grain, wall = (engine.contact_model(math.tan(math.radians(a)), young)
                   for a in (cylinder.eps, cylinder.phi))
    half = 1.02 * R
    setup = f"""
units si
atom_style sphere
dimension 3
boundary f f f
newton off
comm_modify vel yes
atom_modify map array
region box block {-half:.17g} {half:.17g} {-half:.17g} {half:.17g} &
    {-2 * r_max:.17g} {top:.17g} units box
create_box 1 box
pair_style granular
pair_coeff * * {grain}
fix grav all gravity {cylinder.g:.17g} vector 0 0 -1
fix integ all nve/sphere
variable zw equal 0.0
region wall cylinder z 0 0 {R:.17g} {-4 * top:.17g} {5 * top:.17g} side in open 1 open 2 &
    move NULL NULL v_zw units box
fix wall all wall/gran/region granular {wall} region wall contacts
fix base all wall/gran granular {grain} zplane 0.0 NULL contacts
"""
    return engine.Geometry(
        dimension=3, setup=setup, walls=("wall",),
        normal="-(f_{f}[2]*x+f_{f}[3]*y)/sqrt(x*x+y*y+1e-300)",
        density=f"density {cylinder.density:.17g}")


def simulate(cylinder: Cylinder, *, protocol: str = "mobilised",
             fills: Sequence[int] | None = None,
             progress: Callable[[float], None] | None = None) -> Dem3DRun:
    """Pour ``cylinder``'s spheres and measure its base load at each fill (LAMMPS).

    Parameters
    ----------
    cylinder : Cylinder
        Container radius R and sphere radius r_a (m), phi and eps (degrees), spheres,
        spread, density (kg/m^3), seed, g (m/s^2).
    protocol : {"poured", "mobilised"}
        Wall friction as the pour leaves it, or fully mobilised by sliding the wall
        upward (the state the 3-D model's eq. 12-20 assume, Vanel and Clement 1999).
        **"poured" is not a reference**: a deep poured pile's base load rises with the
        grains' stiffness (0.55, 0.62, 0.65 of the weight at 1, 10, 30 MPa, D/d = 7 at
        3.9 D; ``benchmarks/convergence.py``), and on to 0.87 at 3 GPa with no limit in
        reach (``benchmarks/poured_stiffness.py``), where a mobilised one's does not
        move (``REFERENCE_PROTOCOL``).
    fills : sequence of int, optional
        Spheres poured at each measurement, strictly increasing in [1, spheres]; default
        ``DEFAULT_FILLS`` counts evenly spread, ending at all spheres.
    progress : callable, optional
        Called with the fraction of fills done after each fill; an exception it raises
        propagates (no partial run).

    Returns
    -------
    Dem3DRun
        Forces per fill (N), contacts and spheres at the last fill. Time step
        (``DT_FRACTION`` of the Rayleigh time) and settling rule (kinetic energy per
        grain under ``KE_TOL`` m g d and a steady base force, in seconds):
        :mod:`granpack.lammps_engine`.
    """
    if not isinstance(cylinder, Cylinder):
        raise TypeError(f"cylinder must be a Cylinder; got {type(cylinder).__name__}")
    protocol = check_choice("protocol", protocol, PROTOCOLS)
    fills = check_dem_fills(fills, cylinder.spheres, DEFAULT_FILLS, "sphere")
    check_choice("lammps_engine.RAIN", engine.RAIN, engine.RAINS)
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be a callable or None; got {type(progress).__name__}")
    start = time.perf_counter()
    signature = engine.engine_signature()
    radii = cylinder.radii
    r_max = float(radii.max())
    sites = layer_sites(cylinder)
    young = engine.young_modulus(cylinder.weight / cylinder.base_area)
    pile = engine.Pile(_geometry(cylinder, len(sites), young), radii=radii,
                       masses=cylinder.masses, g=cylinder.g,
                       dt=engine.time_step(float(radii.min()), cylinder.density, young),
                       mu_wall=math.tan(math.radians(cylinder.phi)), grain_size=2.0 * r_max)

    def place(first: int, stop: int) -> np.ndarray:
        rng = np.random.default_rng([cylinder.seed, first])
        if engine.RAIN == "random":
            return _random_stack(rng, stop - first, cylinder.R - WALL_GAP * r_max,
                                 engine.RELEASE_GAP * r_max,
                                 pile.top() + 1.1 * r_max + r_max)
        k = np.arange(stop - first)
        layer, site = np.divmod(k, len(sites))
        turn = rng.uniform(0.0, 2.0 * math.pi, layer.max() + 1)  # each layer's own angle
        c, s = np.cos(turn[layer]), np.sin(turn[layer])
        x, y = sites[site, 0], sites[site, 1]
        xy = np.stack([c * x - s * y, s * x + c * y], axis=1)
        xy += rng.uniform(-0.05, 0.05, xy.shape) * r_max
        z = pile.top() + 1.1 * r_max + r_max + layer * engine.RELEASE_GAP * r_max
        return np.column_stack([xy, z])

    try:
        speed = engine.SLIDE_SPEED * math.sqrt(cylinder.g * cylinder.r_a)
        rows = engine.run_fills(pile, fills, place, protocol, speed, progress)
        base, wall, weight, mobilisation, height, settled = np.array(rows, dtype=float).T
        contacts = pile.contacts()
        pos = pile.positions()
        ranks = pile.ranks
    finally:
        pile.close()
    return Dem3DRun(
        cylinder=cylinder, protocol=protocol, fills=_frozen(fills), weight=_frozen(weight),
        base_load=_frozen(base), wall_friction=_frozen(wall),
        residual=_frozen((base + wall - weight) / weight),
        mobilisation=_frozen(mobilisation), height=_frozen(height),
        settled=_frozen(settled.astype(bool)), seconds=time.perf_counter() - start,
        engine=signature, contacts={k: _frozen(v) for k, v in contacts.items()},
        spheres={"x": _frozen(pos[:, 0]), "y": _frozen(pos[:, 1]), "z": _frozen(pos[:, 2]),
                 "radius": _frozen(radii[: len(pos)])},
        ranks=ranks,
    )


def main(argv: Sequence[str] | None = None) -> None:
    """``python -m granpack.dem3d R r_a phi eps spheres [...]``: one run, saved as .npz.

    Under ``mpiexec -n N`` every rank runs the same script and LAMMPS splits the work;
    rank 0 prints the summary and writes ``--out`` (fills, weight, base_load,
    wall_friction, residual, settled, seconds, ranks).
    """
    p = argparse.ArgumentParser(prog="python -m granpack.dem3d", description=main.__doc__)
    p.add_argument("R", type=float, help="container radius, m")
    p.add_argument("r_a", type=float, help="mean sphere radius, m")
    p.add_argument("phi", type=float, help="wall friction angle, degrees")
    p.add_argument("eps", type=float, help="grain friction angle, degrees")
    p.add_argument("spheres", type=int)
    p.add_argument("--spread", type=float, default=0.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--protocol", choices=PROTOCOLS, default="mobilised")
    p.add_argument("--fills", type=int, nargs="+")
    p.add_argument("--out", help="path of the .npz to write")
    a = p.parse_args(argv)
    cyl = Cylinder(a.R, a.r_a, a.phi, a.eps, spheres=a.spheres, spread=a.spread, seed=a.seed)
    run = simulate(cyl, protocol=a.protocol, fills=a.fills)
    if engine.world_rank() != 0:
        return
    print(f"{run.ranks} rank(s), {run.seconds:.1f} s; base load / weight:",
          " ".join(f"{b / w:.4f}" for b, w in zip(run.base_load, run.weight, strict=True)))
    if a.out:
        np.savez(a.out, fills=run.fills, weight=run.weight, base_load=run.base_load,
                 wall_friction=run.wall_friction, residual=run.residual, settled=run.settled,
                 seconds=run.seconds, ranks=run.ranks)


if __name__ == "__main__":
    main()
