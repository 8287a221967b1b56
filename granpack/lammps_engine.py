"""LAMMPS as granpack's soft-contact DEM engine, shared by the 3-D cylinder and the 2-D column.

The PyPI wheels ``lammps`` (the library with GRANULAR) and ``mpich`` (``libmpi.so.12``,
``mpiexec``) are enough: :func:`load_lammps` preloads the wheel's MPI library, so no
``LD_LIBRARY_PATH`` is needed. Landry, Grest, Silbert and Plimpton, Phys. Rev. E 67,
041303 (2003) is the model: Hertzian spheres with tangential history in a frictional
container.

Contact model
-------------
``pair_style granular``: ``hertz/material`` with Young's modulus E (below), Poisson's
ratio ``POISSON`` = 0.3, ``damping tsuji`` with a restitution coefficient
``RESTITUTION`` = 0.3, ``tangential mindlin`` (stiffness from the material, tangential
history) with the Coulomb coefficient of each pair: tan(eps) grain-grain and
grain-base (the base acts as a grain), tan(phi) grain-wall. No rolling resistance.

Stiffness (Pa)
--------------
E is far below glass's 63 GPa on purpose: it sets the time step (as 1 / sqrt(E)), and
the answer does not depend on it while the grains overlap little. So each pile gets
the softest modulus that keeps its grains' overlap small (:func:`young_modulus`): at
least ``YOUNG`` = 1e6 Pa, and stiff enough that a grain at the base, carrying the pile's
whole weight over its share (2 r)^2 of the base, would overlap at most ``OVERLAP`` =
5 % of its radius. Shallow piles, the shipped cylinders among them, stay at 1e6 Pa
(about 2-5 % overlap); a 2-D column of 7.5 mm discs eight widths deep needs about 2e7
Pa. Softer than that, at depth, the answer is another: at 1e6 Pa the column of m = 10
never mobilises its walls (their grains stick and slip as they slide, and base load
over weight wanders between 0.37 and 0.50 as the slide goes on), and one of m = 4, 7.8
widths deep, settles at 0.21 against 0.33 (``tests/test_lammps_engine.py``). At the
rule, m = 10 eight widths deep gives 0.403, 0.406 and 0.397 at ``OVERLAP`` = 0.1, 0.05
and 0.025 (three seeds each, within 2.2 % of each other; ``benchmarks/convergence.py``,
in ``assets/fidelity.md``). At m = 20, as many widths deep (202 rows), the rule is not
converged: seed 0 gives 0.444, 0.429, 0.415 and 0.398 at 0.05, 0.025, 0.0125 and
0.00625, and three seeds' mean at 0.00625, 0.388, meets the rigid engine's 0.388
(``benchmarks/ladder.py``): there the default grains are too soft.

Time step
---------
``dt = DT_FRACTION * t_R`` with the Rayleigh time of the smallest grain,
``t_R = pi r_min sqrt(rho / G) / (0.1631 nu + 0.8766)``, ``G = E / (2 (1 + nu))``: the
Hertzian contact lasts several Rayleigh times, so ``DT_FRACTION`` = 0.15 resolves every
collision with tens of steps (6.2e-5 s for 1.5 mm glass grains).

Settling rule (seconds)
-----------------------
Time runs in blocks of ``BLOCK_SECONDS`` = 0.01 s. A fill has settled when, at the end of
a block, the kinetic energy per grain (translation and rotation) is below ``KE_TOL`` =
1e-5 of m g d (a mean grain's weight times its diameter) AND the base force, block by
block, has varied by less than ``FORCE_TOL`` = 1 % of its mean over the last
``WINDOW`` = 4 quiet blocks, within ``SETTLE_SECONDS`` = 2 s per fill. A fill that
misses it is flagged unsettled; its numbers are those of the last window.

Protocols
---------
``"poured"``: each fill's new grains are placed at rest in a loose stack above the pile
(rows in 2-D, ``RELEASE_GAP`` = 2.2 radii apart; in 3-D jittered hexagonal layers or,
with ``RAIN`` = "random", a random stack), fall, and settle. ``"mobilised"``
(Vanel and Clement 1999): after settling, the wall (a moving region of ``fix
wall/gran/region``) slides upward at ``SLIDE_SPEED`` sqrt(g r) until its friction reaches
``MOBILISED`` = 0.9 of tan(phi) times its normal force (at least ``SLIDE_MIN_SECONDS`` =
0.2 s, at most ``SLIDE_SECONDS`` = 2 s); the forces are the means over the next
``MEASURE_SECONDS`` = 0.4 s, still sliding; then it stops. A fill below ``MOBILISED``
is flagged unsettled. These are the pymunk engine's times, so that a 2-D column is
measured the same way on both engines: with the shorter slide this engine had before
(0.04-0.4 s, measured over 0.08 s) a column of m = 10 eight widths deep put 3 % more
of its weight on the base, its walls 0.93 mobilised instead of 0.98.

Measurement
-----------
The walls' and base's per-atom contact forces (``fix wall/gran/region ... contacts``) are
summed over all ranks by ``compute reduce`` and averaged block by block by ``fix
ave/time``: base load = vertical force of the base on the grains, wall friction =
vertical force of the walls, wall normal = the walls' force towards the axis, all in N.
The contacts of the last fill are a snapshot at its end: grain-grain from ``compute
pair/local``, written by ``dump local`` so that every rank's pairs are in it.
"""

from __future__ import annotations

import atexit
import ctypes
import math
import os
import sys
import tempfile
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache
from importlib import metadata
from typing import Any

import numpy as np

from .contactkinds import GRAIN_BASE, GRAIN_GRAIN, GRAIN_WALL, KIND_DTYPE

YOUNG, POISSON, RESTITUTION = 1e6, 0.3, 0.3  # Pa (the softest grains), -, -
OVERLAP = 0.05  # of a grain's radius: the most a grain at the base may overlap (young_modulus)
DT_FRACTION = 0.15  # of the Rayleigh time
BLOCK_SECONDS, WINDOW, SETTLE_SECONDS = 0.01, 4, 2.0  # s, blocks, s
KE_TOL, FORCE_TOL = 1e-5, 1e-2  # of m g d per grain; of the mean base force
SLIDE_SPEED, MOBILISED = 0.03, 0.9  # of sqrt(g r); of tan(phi) times the wall's normal force
#: The slide's times are those of the pymunk engine (``dem.SLIDE_MIN_TIME`` ...): the same
#: protocol on both engines.
SLIDE_MIN_SECONDS, SLIDE_SECONDS, MEASURE_SECONDS = 0.2, 2.0, 0.4
#: Release: rows (2-D) or layers (3-D) RELEASE_GAP grain radii apart (of r_m in 2-D, of the
#: largest radius in 3-D); in 3-D on a jittered lattice ("lattice") or as a random stack
#: ("random": each sphere at a random place, as low as it goes without touching another).
RELEASE_GAP, RAIN = 2.2, "lattice"
RAINS = ("lattice", "random")


@cache
def _mpi_library() -> str | None:
    """Path of the mpich wheel's libmpi.so.12, or None if it is not installed."""
    try:
        files = metadata.files("mpich") or ()
    except metadata.PackageNotFoundError:
        files = ()
    for f in files:
        if f.name == "libmpi.so.12":
            return str(f.locate())
    path = os.path.join(sys.prefix, "lib", "libmpi.so.12")
    return path if os.path.exists(path) else None


@cache
def load_lammps() -> type:
    """The ``lammps.lammps`` class, with the mpich wheel's MPI library loaded first.

    liblammps.so needs libmpi.so.12 and the wheel does not put it on the loader's path:
    loading it once with RTLD_GLOBAL lets the loader find it already in the process.

    Raises
    ------
    ImportError
        If the ``lammps`` or ``mpich`` package is missing (``pip install lammps mpich``).
    """
    lib = _mpi_library()
    if lib is None:
        raise ImportError("the DEM on LAMMPS needs the mpich wheel: pip install lammps mpich")
    ctypes.CDLL(lib, mode=ctypes.RTLD_GLOBAL)
    try:
        from lammps import lammps
    except ImportError as exc:
        raise ImportError("the DEM on LAMMPS needs the lammps wheel: "
                          "pip install lammps mpich") from exc
    return lammps


#: The MPI finalisation registered to run at this process's exit (one at most).
_FINALIZE_AT_EXIT: list[Callable[[], None]] = []


def _finalize_mpi_at_exit(lib: ctypes.CDLL) -> None:
    """Finalise MPI when this process exits (registered once, with the library handle of
    the first instance: each LAMMPS instance opens its own; LAMMPS initialises MPI and
    leaves it).

    Without it a rank that had finished left without ``MPI_Finalize``: mpich's launcher
    then killed the ranks still running (rank 0 writing the result among them), and every
    process left its shared-memory segment in /dev/shm. ``lammps_mpi_finalize`` waits at
    a barrier for the other ranks, so the first to finish waits for the last.
    """
    if not _FINALIZE_AT_EXIT:
        _FINALIZE_AT_EXIT.append(lib.lammps_mpi_finalize)
        atexit.register(lib.lammps_mpi_finalize)


def mpiexec() -> str:
    """Path of the mpich wheel's ``mpiexec`` (next to this Python), for runs on several ranks."""
    path = os.path.join(os.path.dirname(sys.executable), "mpiexec")
    if not os.path.exists(path):
        raise FileNotFoundError("mpiexec not found next to python: pip install mpich")
    return path


def world_rank() -> int:
    """This process's MPI rank as the launcher set it (0 outside ``mpiexec``)."""
    for name in ("PMI_RANK", "OMPI_COMM_WORLD_RANK", "PMIX_RANK"):
        if name in os.environ:
            return int(os.environ[name])
    return 0


def young_modulus(pressure: float) -> float:
    """Young's modulus of a pile's grains, Pa, for its weight over its base ``pressure`` (Pa).

    The larger of ``YOUNG`` and the modulus at which a grain at the base, carrying
    ``pressure`` over its share (2 r)^2 of the base, overlaps ``OVERLAP`` of its radius r
    in Hertz contact with a grain like it: ``F = 4/3 E* sqrt(r / 2) delta^1.5`` with
    ``E* = E / (2 (1 - nu^2))`` and ``F = 4 r^2 pressure`` give ``delta / r = (6 sqrt(2)
    (1 - nu^2) pressure / E)^(2/3)``, whatever r. The pile's friction carries part of the
    weight, so its real overlap is smaller.
    """
    if not math.isfinite(pressure) or pressure < 0.0:
        raise ValueError(f"pressure must be a finite number >= 0 Pa; got {pressure!r}")
    needed = 6.0 * math.sqrt(2.0) * (1.0 - POISSON**2) * pressure / OVERLAP**1.5
    return max(YOUNG, needed)


def overlap(pressure: float, young: float) -> float:
    """The Hertz overlap of :func:`young_modulus`, of a radius, at ``pressure`` and
    ``young`` (Pa): ``(6 sqrt(2) (1 - nu^2) pressure / young)^(2/3)``."""
    return (6.0 * math.sqrt(2.0) * (1.0 - POISSON**2) * pressure / young) ** (2.0 / 3.0)


def time_step(r_min: float, density: float, young: float | None = None,
              poisson: float | None = None) -> float:
    """Time step, s: ``DT_FRACTION`` of the Rayleigh time of a grain of radius ``r_min`` (m).

    ``t_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766)``, ``G = E / (2 (1 + nu))``, with
    ``density`` in kg/m^3 and ``young`` in Pa (default the module's ``YOUNG`` and
    ``POISSON`` as they are at the call).
    """
    young = YOUNG if young is None else young
    poisson = POISSON if poisson is None else poisson
    shear = young / (2.0 * (1.0 + poisson))
    return DT_FRACTION * math.pi * r_min * math.sqrt(density / shear) / (0.1631 * poisson + 0.8766)


def contact_model(mu: float, young: float) -> str:
    """The granular model's words for one Coulomb coefficient ``mu`` (pair and walls
    alike) between grains of Young's modulus ``young`` (Pa)."""
    return (f"hertz/material {young:.17g} {RESTITUTION:.17g} {POISSON:.17g} damping tsuji "
            f"tangential mindlin NULL 1.0 {mu:.17g}")


@dataclass(frozen=True)
class Geometry:
    """What differs between the 3-D cylinder and the 2-D channel, as LAMMPS words.

    ``setup`` creates the box, the walls (fix IDs listed in ``walls``, each a moving region
    displaced by the variable ``zw``) and the base (fix ``base``); ``axis`` is the vertical
    axis (1 y, 2 z); ``normal`` an atom-style expression of one wall contact's force
    towards the axis, with ``{f}`` for the fix ID; ``density`` the ``set`` keyword and
    value that give the grains their masses.
    """

    dimension: int
    setup: str
    walls: tuple[str, ...]
    normal: str
    density: str


class Pile:
    """One LAMMPS instance: grains inserted fill by fill, their settling and their forces."""

    def __init__(self, geometry: Geometry, *, radii: np.ndarray, masses: np.ndarray,
                 g: float, dt: float, mu_wall: float, grain_size: float) -> None:
        self.geometry, self.radii, self.masses, self.g = geometry, radii, masses, g
        self.mu_wall, self.dt, self.count = mu_wall, dt, 0
        self.block_steps = max(1, round(BLOCK_SECONDS / dt))
        self.lmp = load_lammps()(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        _finalize_mpi_at_exit(self.lmp.lib)
        self.rank = int(self.lmp.extract_setting("world_rank"))
        self.ranks = int(self.lmp.extract_setting("world_size"))
        self.offset, self.speed, self.t0 = 0.0, 0.0, 0.0
        self._changed = True  # atoms added: the next run needs LAMMPS's setup
        self.weight_scale = float(masses.mean() * g * 2.0 * radii.mean())  # m g d
        up = "xyz"[geometry.dimension - 1]
        cmds = [geometry.setup, f"neighbor {0.3 * grain_size:.17g} bin",
                "neigh_modify delay 0 every 1 check yes",
                f"timestep {dt:.17g}",
                f"compute bz all reduce sum f_base[{1 + geometry.dimension}]",
                "compute ke all ke", "compute er all erotate/sphere",
                f"variable top atom {up}+radius", "compute top all reduce max v_top"]
        for i, w in enumerate(geometry.walls):
            cmds += [f"compute wz{i} all reduce sum f_{w}[{1 + geometry.dimension}]",
                     f"variable wn{i} atom {geometry.normal.format(f=w)}",
                     f"compute wn{i} all reduce sum v_wn{i}"]
        walls = range(len(geometry.walls))
        self._names = ["c_bz"] + [f"c_wz{i}" for i in walls] + [f"c_wn{i}" for i in walls]
        n = self.block_steps
        cmds.append(f"fix avg all ave/time 1 {n} {n} " + " ".join(self._names))
        self.lmp.commands_list(cmds)

    def close(self) -> None:
        self.lmp.close()

    def seconds(self, s: float) -> int:
        """Whole blocks lasting at least ``s`` seconds."""
        return max(1, math.ceil(s / (self.block_steps * self.dt) - 1e-9))

    def insert(self, positions: np.ndarray) -> None:
        """Add grains at rest at ``positions`` (k, 3), m: the next k radii and masses."""
        start = self.count
        cmds = []
        for k, p in enumerate(positions):
            i = start + k
            cmds += [f"create_atoms 1 single {p[0]:.17g} {p[1]:.17g} {p[2]:.17g} units box",
                     f"set atom {i + 1} diameter {2.0 * self.radii[i]:.17g}",
                     f"set atom {i + 1} {self.geometry.density.format(i=i)}"]
        self.lmp.commands_list(cmds)
        self.count += len(positions)
        self._changed = True

    def block(self) -> np.ndarray:
        """Run one block; mean (base load, wall friction, wall normal force) over it, N."""
        pre = "yes" if self._changed else "no"
        self.lmp.command(f"run {self.block_steps} pre {pre} post no")
        self._changed = False
        v = [self.lmp.numpy.extract_fix("avg", 0, 1, i) for i in range(len(self._names))]
        k = len(self.geometry.walls)
        return np.array([v[0], sum(v[1:1 + k]), sum(v[1 + k:])], dtype=float)

    @property
    def weight(self) -> float:
        """Weight of the grains inserted so far, N."""
        return float(self.masses[: self.count].sum() * self.g)

    def kinetic_energy(self) -> float:
        """Kinetic energy per grain over m g d of a mean grain."""
        ke = self.lmp.numpy.extract_compute("ke", 0, 0) + self.lmp.numpy.extract_compute("er", 0, 0)
        return float(ke) / max(self.count, 1) / self.weight_scale

    def top(self) -> float:
        """Top of the highest grain, m."""
        return float(self.lmp.numpy.extract_compute("top", 0, 0)) if self.count else 0.0

    def mobilisation(self, forces: np.ndarray) -> float:
        """Wall friction over its Coulomb limit; 1 where the limit is 0."""
        limit = self.mu_wall * forces[2]
        return float(forces[1] / limit) if limit > 0.0 else 1.0

    def slide(self, speed: float) -> None:
        """Move the walls upward at ``speed``, m/s, from where they are now."""
        now = float(self.lmp.extract_global("atime"))
        self.offset += self.speed * (now - self.t0)
        self.speed, self.t0 = speed, now
        self.lmp.command(f"variable zw equal {self.offset:.17g}+{speed:.17g}*(time-{now:.17g})")

    def settle(self) -> tuple[np.ndarray, bool]:
        """Run blocks until the settling rule holds; mean forces over the last window."""
        window: deque = deque(maxlen=WINDOW)
        recent: deque = deque(maxlen=WINDOW)
        quiet = ok = False
        for _ in range(self.seconds(SETTLE_SECONDS)):
            recent.append(self.block())
            if quiet:
                window.append(recent[-1])
            quiet = self.kinetic_energy() < KE_TOL
            if not quiet:
                window.clear()
            elif len(window) == WINDOW:
                base = np.array([w[0] for w in window])
                if ok := base.max() - base.min() <= FORCE_TOL * abs(base.mean()):
                    break
        return np.mean(window if ok else recent, axis=0), ok

    def mobilise(self, speed: float) -> tuple[np.ndarray, bool]:
        """Slide the walls until friction is mobilised; mean forces over the measure."""
        self.slide(speed)
        for count in range(1, self.seconds(SLIDE_SECONDS) + 1):
            mobilised = self.mobilisation(self.block()) >= MOBILISED
            if mobilised and count >= self.seconds(SLIDE_MIN_SECONDS):
                break
        forces = np.mean([self.block() for _ in range(self.seconds(MEASURE_SECONDS))], axis=0)
        self.slide(0.0)
        return forces, self.mobilisation(forces) >= MOBILISED

    def positions(self) -> np.ndarray:
        """Grain centres (n, 3), m, in insertion order, gathered from every rank."""
        x = self.lmp.gather_atoms("x", 1, 3)
        return np.array(x, dtype=float).reshape(-1, 3)

    def contacts(self) -> dict[str, np.ndarray]:
        """The contacts now: grain centres, other ends, normal and tangential forces, kind.

        ``x0..z0`` the grain (the lower id of a pair), ``x1..z1`` the other grain's centre
        or the contact point on the wall or base, m; ``normal`` (N) the force pressing the
        two ends together; ``tangential`` (N) the friction force on the grain, its
        magnitude in 3-D, in 2-D its component along the normal turned 90 degrees
        counter-clockwise (as ``dem.DemRun``); ``kind`` int codes into
        :data:`granpack.contactkinds.KINDS`.
        """
        d = self.geometry.dimension
        lmp = self.lmp
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "pairs.txt")
            lmp.commands_list([
                "compute pl all pair/local force p1 p2 p3 p10 p11 p12",
                "compute pid all property/local patom1 patom2",
                f"dump pairs all local 1 {path} c_pid[1] c_pid[2] c_pl[1] c_pl[2] c_pl[3] "
                "c_pl[4] c_pl[5] c_pl[6] c_pl[7]",
                "dump_modify pairs format float %.17g",
                "run 0 post no", "undump pairs", "run 0 post no"])
            pairs = _pairs_dumped(path) if self.rank == 0 else np.zeros((0, 9))
            lmp.commands_list(["uncompute pl", "uncompute pid"])
        x = self.positions()
        pairs = pairs.reshape(-1, 9)
        # pair/local lists every neighbour pair; one out of touch has no separation vector.
        pairs = pairs[np.any(pairs[:, 6:9] != 0.0, axis=1)]
        i, j = pairs[:, 0].astype(int) - 1, pairs[:, 1].astype(int) - 1
        sep = pairs[:, 6:9]  # x_i - x_j
        u = sep / np.linalg.norm(sep, axis=1)[:, None]
        ends = [x[i], x[j]]
        normal = [pairs[:, 2]]
        ft = pairs[:, 3:6]  # on i
        tangential = [_tangential(ft, u, d)]
        kinds = [np.full(len(i), GRAIN_GRAIN, dtype=KIND_DTYPE)]
        for kind, fixes in ((GRAIN_WALL, self.geometry.walls), (GRAIN_BASE, ("base",))):
            for f in fixes:
                c = np.array(lmp.gather(f"f_{f}", 1, 8), dtype=float).reshape(-1, 8)
                on = c[:, 0] > 0.0
                force, point = c[on, 1:4], c[on, 4:7]
                arm = x[on] - point  # from the wall towards the grain
                u = arm / np.linalg.norm(arm, axis=1)[:, None]
                fn = (force * u).sum(axis=1)
                ends = [np.concatenate([ends[0], x[on]]), np.concatenate([ends[1], point])]
                normal.append(fn)
                tangential.append(_tangential(force - fn[:, None] * u, u, d))
                kinds.append(np.full(int(on.sum()), kind, dtype=KIND_DTYPE))
        a, b = ends
        out = {"x0": a[:, 0], "y0": a[:, 1], "z0": a[:, 2],
               "x1": b[:, 0], "y1": b[:, 1], "z1": b[:, 2],
               "normal": np.concatenate(normal), "tangential": np.concatenate(tangential),
               "kind": np.concatenate(kinds)}
        if d == 2:
            del out["z0"], out["z1"]
        return out


def _tangential(ft: np.ndarray, u: np.ndarray, dimension: int) -> np.ndarray:
    """Tangential force on the grain: its magnitude (3-D) or signed along u turned +90 (2-D)."""
    if dimension == 3:
        return np.linalg.norm(ft, axis=1)
    # u points from the other end to the grain: the direction to the other end is -u.
    return ft[:, 0] * u[:, 1] - ft[:, 1] * u[:, 0]


def run_fills(pile: Pile, fills: Sequence[int], place: Callable[[int, int], np.ndarray],
              protocol: str, speed: float,
              progress: Callable[[float], None] | None) -> list[tuple[Any, ...]]:
    """Insert grains up to each fill, settle (and mobilise); one row of numbers per fill.

    ``place(start, stop)`` gives the rest positions of grains start..stop-1 above the
    pile. Rows: base load, wall friction, weight, mobilisation, height, settled.
    """
    rows = []
    for n, fill in enumerate(fills):
        pile.insert(place(pile.count, fill))
        forces, ok = pile.settle()
        if protocol == "mobilised":
            forces, mobilised = pile.mobilise(speed)
            ok = ok and mobilised
        rows.append((forces[0], forces[1], pile.weight, pile.mobilisation(forces),
                     pile.top(), ok))
        if progress is not None:
            progress((n + 1) / len(fills))
    return rows


ENGINE_REVISION = 2


def engine_signature() -> tuple[tuple[str, object], ...]:
    """Every setting besides the column and protocol that changes a run's numbers.

    ``(name, value)`` pairs, the first naming the engine ("lammps"), so that a stored run
    of the pymunk engine never matches one of this engine (``dem.DemRun.engine``).
    """
    from importlib.metadata import version

    return (("engine", "lammps"), ("lammps", version("lammps")),
            ("revision", ENGINE_REVISION), ("young", YOUNG), ("overlap", OVERLAP),
            ("poisson", POISSON),
            ("restitution", RESTITUTION), ("dt_fraction", DT_FRACTION),
            ("block_seconds", BLOCK_SECONDS), ("window", WINDOW),
            ("settle_seconds", SETTLE_SECONDS), ("ke_tol", KE_TOL), ("force_tol", FORCE_TOL),
            ("slide_speed", SLIDE_SPEED), ("mobilised", MOBILISED),
            ("slide_min_seconds", SLIDE_MIN_SECONDS), ("slide_seconds", SLIDE_SECONDS),
            ("measure_seconds", MEASURE_SECONDS), ("release_gap", RELEASE_GAP),
            ("rain", RAIN))


def column_young_modulus(column: Any) -> float:
    """Young's modulus (Pa) of a 2-D column's discs: :func:`young_modulus` of their weight
    over the base."""
    from .dem import column_discs

    _, masses = column_discs(column)
    return young_modulus(float(masses.sum()) * column.g / column.base_area)


def simulate_column(column: Any, *, protocol: str = "mobilised",
                    fills: Sequence[int] | None = None,
                    progress: Callable[[float], None] | None = None) -> Any:
    """The 2-D column of :func:`granpack.dem.simulate` as soft discs on LAMMPS.

    Same scene as the pymunk engine: row ``k`` from the bottom holds ``m + k % 2`` discs
    with the same radii (``default_rng(column.seed)``, uniform in [r_m (1 - spread),
    r_m]) and masses (density pi r^2 disc_thickness), the walls at x = 0 and x = width
    (moving ``region plane``\\ s, tan(phi)), the base at y = 0 (tan(eps)). LAMMPS runs in
    ``dimension 2`` with ``fix enforce2d``; ``set density/disc`` gives the discs their
    masses and moments. Each fill's rows are placed at rest ``RELEASE_GAP`` r_m apart above the pile
    and fall together. Contact model, time step, settling and protocols: this module's
    docstring. Returns a :class:`granpack.dem.DemRun` with ``engine`` from
    :func:`engine_signature`; its contacts are a snapshot at the end of the last fill.
    """
    from .dem import DemRun, checked_inputs, column_discs

    protocol, rows_at = checked_inputs(column, protocol, fills, progress)
    start = time.perf_counter()
    signature = engine_signature()
    r_m, width, m = column.r_m, column.width, column.m
    radii, masses = column_discs(column)
    firsts = np.concatenate(([0], np.cumsum(column.counts)))  # first disc of each row
    top = RELEASE_GAP * r_m * (2 * column.layers + 4)
    young = young_modulus(float(masses.sum()) * column.g / column.base_area)
    grain, wall = (contact_model(math.tan(a), young) for a in (column.eps_rad, column.phi_rad))
    setup = f"""
units si
atom_style sphere
dimension 2
boundary f f p
newton off
comm_modify vel yes
atom_modify map array
region box block {-0.01 * r_m:.17g} {width + 0.01 * r_m:.17g} {-2 * r_m:.17g} {top:.17g} &
    {-r_m:.17g} {r_m:.17g} units box
create_box 1 box
pair_style granular
pair_coeff * * {grain}
fix grav all gravity {column.g:.17g} vector 0 -1 0
fix integ all nve/sphere disc
fix flat all enforce2d
variable zw equal 0.0
region left plane 0 0 0 1 0 0 side in move NULL v_zw NULL units box
region right plane {width:.17g} 0 0 -1 0 0 side in move NULL v_zw NULL units box
fix left all wall/gran/region granular {wall} region left contacts
fix right all wall/gran/region granular {wall} region right contacts
fix base all wall/gran granular {grain} yplane 0.0 NULL contacts
"""
    areal = column.density * column.disc_thickness  # kg/m^2: density/disc's mass per area
    geometry = Geometry(dimension=2, setup=setup, walls=("left", "right"),
                        normal="abs(f_{f}[2])", density=f"density/disc {areal:.17g}")
    pile = Pile(geometry, radii=radii, masses=masses, g=column.g,
                dt=time_step(float(radii.min()), column.density, young),
                mu_wall=math.tan(column.phi_rad), grain_size=2.0 * r_m)

    def place(first: int, stop: int) -> np.ndarray:
        k0, k1 = (int(np.searchsorted(firsts, v)) for v in (first, stop))
        base = pile.top() + 1.1 * r_m + r_m
        out = [(r_m * (2 * j + 2 - k % 2), base + RELEASE_GAP * r_m * (k - k0), 0.0)
               for k in range(k0, k1) for j in range(m + k % 2)]
        return np.array(out, dtype=float).reshape(-1, 3)

    try:
        speed = SLIDE_SPEED * math.sqrt(column.g * r_m)
        rows = run_fills(pile, [int(firsts[f]) for f in rows_at], place, protocol, speed,
                         progress)
        base, wall, weight, mobilisation, height, settled = np.array(rows, dtype=float).T
        contacts = pile.contacts()
        pos = pile.positions()
    finally:
        pile.close()
    frozen = _frozen
    return DemRun(
        engine=signature, column=column, protocol=protocol, fills=frozen(rows_at),
        base_load=frozen(base),
        weight=frozen(weight), wall_friction=frozen(wall),
        residual=frozen((base + wall - weight) / weight),
        layer_weight=frozen(weight / rows_at), mobilisation=frozen(mobilisation),
        height=frozen(height), settled=frozen(settled.astype(bool)),
        seconds=time.perf_counter() - start,
        contacts={k: frozen(v) for k, v in contacts.items()},
        discs={"x": frozen(pos[:, 0]), "y": frozen(pos[:, 1]), "radius": frozen(radii)},
    )


def _frozen(a: Any) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


def _pairs_dumped(path: str) -> np.ndarray:
    """The rows of a LAMMPS local dump at ``path`` (its 9 header lines skipped), (n, 9):
    none, without numpy's warning naming the temporary file, when no pair touches."""
    with open(path) as dump:
        rows = dump.read().splitlines()[9:]
    if not rows:
        return np.zeros((0, 9))
    return np.loadtxt(rows, ndmin=2)
