"""What a served room allows: the bounds of a scene and what one redraw may cost.

Each bound lies far inside the model's own limits (granpack refuses past those with a
:class:`~granpack.checks.ModelLimitError`); these are the explorer's, for a room of
sessions sharing two cores. :mod:`.scene` puts them on the parameters.
"""

from __future__ import annotations

#: Caps for a served room, far inside the model's own limits (m <= 1e5, layers <= 1e7):
#: 1000 grains per layer is already past what the 420 px map can show, and a column
#: saturates within a few hundred layers, so 1e5 layers is far past it.
MAX_SCENE_M = 1000
MAX_SCENE_LAYERS = 100_000
#: The explorer solves and draws at most this many contacts (layers x 2m): a redraw of
#: one session runs on the event loop every session shares, and at a million contacts
#: it held the others up for 0.4 to 0.5 s on a laptop's core; at this cap, about 0.1 s.
MAX_DRAWN_CONTACTS = 250_000
#: Compared base curves cost a solve and a drawn curve each: at most this many
#: contacts x (1 + compared curves, ``scene.COMPARED_CURVES``), so that "other loads"
#: on the deepest column does not cost five pictures' time.
MAX_DRAWN_COST = 500_000
#: A million grain weights on each top grain: far beyond any load worth drawing, and
#: inside the model's 1e12 N for every column the explorer draws.
MAX_MAGNITUDE = 1e6
#: The largest whole number a browser holds exactly (JavaScript's safe integers): a
#: larger seed would be shown in its box, and sent back, rounded. Column2D itself takes
#: up to 2**63 - 1.
MAX_SEED = 2**53 - 1
#: Containers up to 1000 mean grain radii (granpack's own bound on R / r_a); the
#: experiments span about 7 to 35.
MAX_R_RATIO = 1000.0
#: The ensemble for a served room: at most this many packings (granpack takes 1e6), of
#: a column at most MAX_ENSEMBLE_LAYERS deep (its sweep costs about 0.2 ms a row whatever
#: K, so one chunk of packings takes at most about a second and a superseded ensemble
#: stops within it); at most MAX_ENSEMBLE_CONTACTS contact forces (about 2 s of one
#: worker at 1e8 a second) and MAX_ENSEMBLE_ENTRIES curve entries K x layers (16 MB).
MAX_ROOM_PACKINGS = 1000
MAX_ENSEMBLE_LAYERS = 5000
MAX_ENSEMBLE_CONTACTS = 200_000_000
MAX_ENSEMBLE_ENTRIES = 2_000_000
#: Grain diameter, mm, and density, kg/m^3: a room's range of real grains (glass
#: beads, sand, seeds, pellets); the paper's example is 15 mm glass discs.
MAX_GRAIN_MM = 100.0
MAX_DENSITY = 20_000.0
#: Discs of a DEM the explorer runs for a served room, at most (granpack takes
#: ``dem.MAX_DISCS``). A run's cost grows faster than its discs (granpack's
#: ``dem.MEASURED_SECONDS``): at this cap a run takes about MAX_DEM_SECONDS, so the
#: room's one DEM worker (``dem_runner``) is never held for minutes by one student.
MAX_DEM_DISCS = 1000
#: Seconds of a DEM run at MAX_DEM_DISCS on two busy cores, about (messages quote it).
MAX_DEM_SECONDS = 30
#: Characters of one value in a link, at most: the longest a scene needs is a seed of
#: 16 digits; a longer value is refused, never read.
MAX_LINK_CHARS = 32
#: The 3-D DEM of Fig. 7 for a served room: a cylinder of at most this many spheres,
#: poured about DEM3D_DEPTH diameters deep (``grains.dem3d_spheres``), of grains at
#: least MIN_DEM3D_GRAIN_MM across: LAMMPS's time step shrinks with the grain, so
#: smaller grains cost more steps. At the cap, 1 mm grains took 57 s on two cores shared
#: with one other run (2 mm grains 42 s, 3 mm grains 20 s; 2026-12-23, the walls sliding
#: as long as the 2-D engine's): MAX_DEM3D_SECONDS, about.
MAX_DEM3D_SPHERES = 800
MIN_DEM3D_GRAIN_MM = 1.0
MAX_DEM3D_SECONDS = 60
#: How deep the 3-D DEM pours its cylinder, in container diameters: deep enough for
#: Janssen's exponential to be fitted to its fills, as the shipped runs (0.8-1.6 D).
DEM3D_DEPTH = 1.5
#: The spheres' share of the pile's volume in a narrow cylinder, about (measured 0.5-0.55
#: at R / r_a 3 to 9): it turns a depth into a number of spheres.
DEM3D_PACKING = 0.55
