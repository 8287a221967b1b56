"""The 3-D DEM on LAMMPS: force balance, the silo effect, Janssen's form, MPI, inputs."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import granpack as gp
from granpack import dem3d, lammps_engine
from granpack.contactkinds import GRAIN_GRAIN, KINDS
from granpack.cylinder import Cylinder
from granpack.lammps_engine import mpiexec

# Narrow tubes keep each run to a few seconds: R / r_a = 3.55.
R, R_A = 5.325e-3, 1.5e-3


@pytest.fixture(scope="module")
def mobilised() -> dem3d.Dem3DRun:
    cyl = Cylinder(R, R_A, 10.0, 20.0, spheres=200, seed=1)
    return dem3d.simulate(cyl, protocol="mobilised")


@pytest.mark.slow
def test_frictionless_wall_puts_the_weight_on_the_base() -> None:
    cyl = Cylinder(R, R_A, 0.0, 20.0, spheres=120, seed=2)
    run = dem3d.simulate(cyl, protocol="poured", fills=[60, 120])
    assert run.settled.all()
    assert np.allclose(run.weight, np.cumsum(cyl.masses)[run.fills - 1] * cyl.g, rtol=1e-12)
    assert np.all(np.abs(run.base_load / run.weight - 1.0) < 0.01)
    assert np.all(np.abs(run.wall_friction) < 0.01 * run.weight)


@pytest.mark.slow
def test_mobilised_wall_carries_the_load_in_janssen_form(mobilised: dem3d.Dem3DRun) -> None:
    run, cyl = mobilised, mobilised.cylinder
    assert run.settled.all() and np.all(run.mobilisation >= 0.9)
    assert np.all(np.abs(run.residual) < 0.01)  # base + wall = weight
    ratio = run.base_load / run.weight
    assert np.all(np.diff(ratio) < 0.0) and ratio[-1] < 0.5  # the silo effect
    # Janssen with the run's own bulk density: one K fits every fill within its error.
    rho = run.weight[-1] / (cyl.g * cyl.base_area * run.height[-1])
    fit = gp.fit_janssen(run.height, run.pressure, width=2 * R, rho=rho,
                         mu_w=math.tan(math.radians(cyl.phi)))
    assert fit.determined and not fit.at_bound
    scatter = np.abs(fit.residuals).max() / run.pressure[-1]
    assert scatter < 0.1
    # Hydrostatics (no wall friction) misses the deepest fill by a factor of two or more.
    assert rho * cyl.g * run.height[-1] > 2 * run.pressure[-1]


@pytest.mark.slow
def test_a_poured_pile_screens_once_it_is_deep() -> None:
    """Poured, a pile about one diameter deep puts its weight on the base, as the shipped
    poured runs do; four diameters deep its settling under the new layers has dragged
    the wall grains down, and the wall carries a share (benchmarks/poured3d.py)."""
    cyl = Cylinder(6 * R_A, R_A, 15.0, 15.0, spheres=700, spread=0.05, seed=0)
    run = dem3d.simulate(cyl, protocol="poured")
    assert run.settled.all() and np.all(np.abs(run.residual) < 0.01)
    depth, ratio = run.height / (2 * cyl.R), run.base_load / run.weight
    assert depth[0] < 1.5 and ratio[0] > 0.85
    assert depth[-1] > 3.5 and ratio[-1] < 0.7  # the silo effect, poured
    # Partly mobilised, as Landry et al. 2003 found for poured cylinders: the slid
    # wall's Coulomb limit is not reached.
    assert 0.15 < run.mobilisation[-1] < 0.9


@pytest.mark.slow
def test_a_poured_piles_screening_rises_as_its_grains_soften(monkeypatch) -> None:
    """Why poured is not a reference (dem3d.REFERENCE_PROTOCOL): the same pile poured
    four diameters deep with grains 30 times stiffer puts more of its weight on the base,
    its wall's friction less used (0.59-0.60 against 0.71-0.77, three seeds each, in a
    probe; benchmarks/convergence.py measures it on the shipped D/d = 7 pile)."""
    cyl = Cylinder(6 * R_A, R_A, 15.0, 15.0, spheres=700, spread=0.05, seed=0)
    soft = dem3d.simulate(cyl, protocol="poured")
    monkeypatch.setattr(lammps_engine, "YOUNG", 30 * lammps_engine.YOUNG)
    stiff = dem3d.simulate(cyl, protocol="poured")
    assert soft.settled.all() and stiff.settled.all()
    soft_ratio, stiff_ratio = (r.base_load[-1] / r.weight[-1] for r in (soft, stiff))
    assert stiff_ratio > soft_ratio + 0.06  # far past the seeds' 3 % scatter
    assert stiff.mobilisation[-1] < soft.mobilisation[-1] - 0.05
    assert dem3d.REFERENCE_PROTOCOL == "mobilised"


@pytest.mark.slow
def test_contacts_balance_and_kinds(mobilised: dem3d.Dem3DRun) -> None:
    c, run = mobilised.contacts, mobilised
    kinds = np.bincount(c["kind"], minlength=len(KINDS))
    assert kinds.min() > 0
    assert np.all(c["normal"] > 0.0) and np.all(c["tangential"] >= 0.0)
    # Wall contact points lie on the cylinder, base ones on the base.
    wall, base = c["kind"] == 1, c["kind"] == 2
    assert np.allclose(np.hypot(c["x1"][wall], c["y1"][wall]), R, rtol=1e-6)
    assert np.allclose(c["z1"][base], 0.0, atol=1e-12)
    # The base's normal forces are the base load (the snapshot is near the window mean).
    assert abs(c["normal"][base].sum() / run.base_load[-1] - 1.0) < 0.1
    assert len(run.spheres["z"]) == run.cylinder.spheres


@pytest.mark.slow
def test_two_mpi_ranks_agree_with_one_and_finalise_mpi(tmp_path) -> None:
    """One rank and two give the same run; both launches exit cleanly and leave no MPI
    shared memory behind (each rank finalises MPI: one leaving without it had made
    mpich's launcher kill the rank still writing the result)."""
    args = [sys.executable, "-m", "granpack.dem3d", str(R), str(R_A), "10", "20", "150",
            "--seed", "3", "--fills", "150"]
    shm = Path("/dev/shm")
    before = set(shm.glob("mpich_shm_*"))
    out = {}
    for n in (1, 2):
        path = tmp_path / f"run{n}.npz"
        command = [mpiexec(), "-n", str(n), *args, "--out", str(path)]
        done = subprocess.run(command, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, (f"mpiexec -n {n} exited {done.returncode}:\n"
                                      f"{done.stdout[-3000:]}\n{done.stderr[-3000:]}")
        assert "Warning" not in done.stderr, done.stderr  # one copy of the module a rank
        out[n] = np.load(path)
    assert set(shm.glob("mpich_shm_*")) <= before
    assert int(out[2]["ranks"]) == 2 and int(out[1]["ranks"]) == 1
    one, two = (out[n]["base_load"] / out[n]["weight"] for n in (1, 2))
    assert np.allclose(one, two, atol=0.05)  # rank order of sums only: noise, not a bias
    assert np.all(np.abs(out[2]["residual"]) < 0.01)


def test_bad_inputs_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match="r_a"):
        Cylinder(1e-2, 6e-3, 10.0, 20.0, spheres=10)
    with pytest.raises(ValueError, match="phi"):
        Cylinder(1e-2, 1e-3, 90.0, 20.0, spheres=10)
    with pytest.raises(ValueError, match="spheres"):
        Cylinder(1e-2, 1e-3, 10.0, 20.0, spheres=0)
    with pytest.raises(TypeError, match="spheres"):
        Cylinder(1e-2, 1e-3, 10.0, 20.0, spheres=1.5)
    with pytest.raises(ValueError, match="spread"):
        Cylinder(1e-2, 1e-3, 10.0, 20.0, spheres=10, spread=0.5)
    with pytest.raises(ValueError, match="R"):
        Cylinder(-1.0, 1e-3, 10.0, 20.0, spheres=10)
    cyl = Cylinder(1e-2, 1e-3, 10.0, 20.0, spheres=10)
    with pytest.raises(ValueError, match="protocol"):
        dem3d.simulate(cyl, protocol="shaken")
    with pytest.raises(ValueError, match=r"fills\[1\]"):
        dem3d.simulate(cyl, fills=[5, 11])
    with pytest.raises(ValueError, match="increasing"):
        dem3d.simulate(cyl, fills=[5, 5])
    with pytest.raises(TypeError, match="cylinder"):
        dem3d.simulate(gp.Column2D(m=2, layers=2, phi=10.0, eps=10.0))


def test_cylinder_radii_and_model() -> None:
    cyl = Cylinder(1e-2, 1e-3, 10.0, 20.0, spheres=5000, spread=0.2, seed=4)
    assert cyl.radii.min() >= 0.8e-3 and cyl.radii.max() <= 1.2e-3
    assert abs(cyl.radii.mean() / 1e-3 - 1.0) < 0.01
    assert np.allclose(cyl.masses, 2500.0 * 4.0 / 3.0 * np.pi * cyl.radii**3)
    model = cyl.meanfield()
    assert (model.R, model.r_a, model.phi, model.eps) == (cyl.R, cyl.r_a, 10.0, 20.0)
    # Insertion sites keep a sphere's clearance from the wall and from each other.
    sites = dem3d.layer_sites(cyl)
    r_max = cyl.radii.max()
    assert np.hypot(sites[:, 0], sites[:, 1]).max() <= cyl.R - 1.05 * r_max
    d = np.hypot(*(sites[:, None, :] - sites[None, :, :]).transpose(2, 0, 1))
    assert d[~np.eye(len(sites), dtype=bool)].min() >= 2.2 * r_max * (1 - 1e-12)


def test_a_random_stack_keeps_its_spheres_apart_and_inside() -> None:
    rng = np.random.default_rng(7)
    gap, reach = 3.3e-3, 9e-3
    xyz = dem3d._random_stack(rng, 300, reach, gap, 0.02)
    assert np.hypot(xyz[:, 0], xyz[:, 1]).max() <= reach
    assert xyz[:, 2].min() >= 0.02
    d = np.linalg.norm(xyz[:, None, :] - xyz[None, :, :], axis=2)
    assert d[~np.eye(len(xyz), dtype=bool)].min() >= gap * (1 - 1e-12)
    # As low as it goes: each sphere rests on the base level or on one placed before it.
    for k in range(1, len(xyz)):
        assert xyz[k, 2] == 0.02 or np.isclose(d[k, :k].min(), gap, rtol=1e-9)


def test_an_unknown_rain_is_refused_by_name(monkeypatch) -> None:
    from granpack import lammps_engine

    monkeypatch.setattr(lammps_engine, "RAIN", "hail")
    with pytest.raises(ValueError, match="RAIN"):
        dem3d.simulate(Cylinder(1e-2, 1e-3, 10.0, 20.0, spheres=10))


def test_a_pile_with_no_grain_pair_touching_warns_of_nothing():
    """Eight spheres poured apart: LAMMPS dumps no pair, and numpy's loadtxt warned of an
    empty file, naming the run's temporary folder."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        run = dem3d.simulate(Cylinder(0.005, 1e-3, 15.0, 15.0, spheres=8), protocol="poured",
                             fills=[8])
    assert not np.any(run.contacts["kind"] == GRAIN_GRAIN)  # the case it is about
    assert np.all(run.contacts["normal"] >= 0.0)  # the walls and base hold them
