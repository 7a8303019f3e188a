"""Where particles are made and where one run hands over to the next
(issue 11's bugs, each of which fails on the engine before it):

- --force leaves nothing of the old run: a resume after it goes on from the
  new run's checkpoint, and gives the bits of an uninterrupted run;
- a [particles.NAME] generator = file block gives its disks their mass
  (density pi r^2): the kinetic energy of their given velocities is logged;
- ids are unique across blocks: a file's given ids are kept and the
  generated disks are numbered after them;
- a disk from a file touching a wall edge by less than [particles]
  edge_tolerance (0.1) of its radius is accepted (a settled pack presses into
  its floor and sides), and one beyond it is refused saying by how much;
- pairs of two fixed disks are not computed: overlapping fixed floor disks
  add no spring energy and trip no blow-up check, and a probe pushed
  through fixed disks is no blow-up;
- the snapshot force is the whole force on a disk but the kicks' damping:
  a disk falling freely has fy = m g.
"""
from pathlib import Path

import numpy as np
import pytest

from dem2d_analysis import io, layout

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
BOX = """[run]
steps = {steps}
dt = {dt}
seed = 5
max_overlap = {limit}
[domain]
xmin = 0
xmax = 10
ymin = 0
ymax = 10
wall_stiffness = 100
gravity_y = {g}
[material.fluid]
density = 1000
gamma = 0.078
[output]
log_every = 1
"""


def run_ok(run_dem2d, args, cwd):
    res = run_dem2d([*args, "--quiet"], cwd=cwd)
    assert res.returncode == 0, res.stderr
    return res


def test_force_leaves_no_checkpoint_a_resume_could_take(run_dem2d, tmp_path):
    """2000 steps into DIR, 500 into DIR with --force, then --resume to 2500:
    the same bytes as one run of 2500 steps (before: resumed from the old
    run's step 2000, rows 550 to 2000 missing)."""
    melt = ["--set", "output.log_every=50", "--set", "output.checkpoint_every=500"]
    run_ok(run_dem2d, [CONFIGS / "melt.ini", "-o", "dir", "--set", "run.steps=2000", *melt], tmp_path)
    assert (tmp_path / "dir" / "checkpoints" / "ckpt_0000002000.h5").exists()
    run_ok(run_dem2d, [CONFIGS / "melt.ini", "-o", "dir", "--force", "--set", "run.steps=500", *melt], tmp_path)
    assert sorted(p.name for p in (tmp_path / "dir" / "checkpoints").iterdir()) == ["ckpt_0000000500.h5"]
    run_ok(run_dem2d, ["--resume", "dir", "--set", "run.steps=2500"], tmp_path)
    run_ok(run_dem2d, [CONFIGS / "melt.ini", "-o", "ref", "--set", "run.steps=2500", *melt], tmp_path)
    e = io.read_energy(tmp_path / "dir")
    np.testing.assert_array_equal(e["step"], np.arange(0, 2501, 50))
    assert (tmp_path / "dir" / "energy.csv").read_bytes() == (tmp_path / "ref" / "energy.csv").read_bytes()
    # a snapshot written before the resume keeps its configuration (run.steps 500), which a resume may change
    assert layout.check_run(tmp_path / "dir") == []
    # the snapshot of step 2000 is the resumed run's own, as in one run of 2500 steps
    assert [io.snapshot_step(s) for s in io.list_snapshots(tmp_path / "dir")] == [0, 500, 2000, 2500]
    for step in (2000, 2500):
        a, b = (io.read_snapshot(tmp_path / d / "snapshots" / f"snap_{step:010d}.h5").particles for d in ("dir", "ref"))
        np.testing.assert_array_equal(a["x"], b["x"])


def test_file_block_gives_its_disks_their_mass(run_dem2d, tmp_path):
    (tmp_path / "extra.csv").write_text("x,y,radius,material,vx,vy\n8,8,0.5,fluid,0.01,0\n6,8,0.5,fluid,0,-0.02\n")
    (tmp_path / "c.ini").write_text(BOX.format(steps=20, dt=0.01, limit=1.9, g=0)
                                    + "[particles.extra]\ngenerator = file\nfile = extra.csv\n")
    run_ok(run_dem2d, ["c.ini", "-o", "out"], tmp_path)
    e = io.read_energy(tmp_path / "out")
    m = 1000 * np.pi * 0.25
    np.testing.assert_allclose(e["kinetic"][0], 0.5 * m * (0.01**2 + 0.02**2), rtol=1e-12)
    p = io.read_snapshot(io.list_snapshots(tmp_path / "out")[-1]).particles
    np.testing.assert_allclose(p["x"], [8.0 + 0.01 * 0.2, 6.0], rtol=0, atol=1e-4)   # they moved as given
    assert np.all(np.isfinite(p["x"]))


def test_ids_are_unique_across_blocks(run_dem2d, tmp_path):
    """A hex block, then a file block whose CSV gives ids 0 and 1: the file's
    disks keep them and the lattice's are numbered after (before: ids
    [0, 0, 1, 1, 2, ...])."""
    (tmp_path / "extra.csv").write_text("x,y,radius,material,id\n8,8,0.5,fluid,0\n6,8,0.5,fluid,1\n")
    (tmp_path / "c.ini").write_text(BOX.format(steps=0, dt=0.01, limit=1.9, g=0)
                                    + "[particles.lattice]\ngenerator = hex\nmaterial = fluid\nradius = 0.5\n"
                                    "xmin = 0\nxmax = 3\nymin = 0\nymax = 3\n"
                                    "[particles.extra]\ngenerator = file\nfile = extra.csv\n")
    run_ok(run_dem2d, ["c.ini", "-o", "out"], tmp_path)
    p = io.read_snapshot(io.list_snapshots(tmp_path / "out")[0]).particles
    n = len(p["id"])
    np.testing.assert_array_equal(p["id"], np.arange(n))     # unique, listed by id
    np.testing.assert_allclose(p["x"][:2], [8, 6])           # ids 0 and 1: the file's disks
    assert np.all(p["x"][2:] < 3) and n > 4


@pytest.mark.parametrize("excess, ok", [(3e-8, True), (0.04, True), (0.06, False)])
def test_disk_touching_a_wall_edge_within_the_tolerance(excess, ok, run_dem2d, tmp_path):
    """Radius 0.5, [particles] edge_tolerance 0.1: up to 0.05 m past the floor."""
    (tmp_path / "p.csv").write_text(f"x,y,radius,material\n5,{0.5 - excess!r},0.5,fluid\n")
    (tmp_path / "c.ini").write_text(BOX.format(steps=2, dt=0.01, limit=1.9, g=-9.81)
                                    + "[particles]\nfile = p.csv\n")
    res = run_dem2d(["c.ini", "-o", "out"], cwd=tmp_path)
    if ok:
        assert res.returncode == 0, res.stderr
    else:
        assert res.returncode == 2
        assert (f"p.csv:2: disk at (5, {0.5 - excess!r}) with radius 0.5 reaches 0.06 m past a wall edge of the "
                "domain; [particles] edge_tolerance = 0.1 allows 0.05 m") in res.stderr.splitlines(), res.stderr


def fixed_floor(n=12, overlap=0.9):
    """A row of fixed disks of radius 0.5 at spacing 2 r (1 - overlap / 2),
    overlapping their neighbours by `overlap` radii, and a free disk above."""
    x = 1.0 + np.arange(n) * (1.0 - overlap / 2)
    rows = [f"{float(xi)!r},1,0.5,fluid,fixed" for xi in x] + ["4,5,0.5,fluid,free"]
    return "x,y,radius,material,motion\n" + "\n".join(rows) + "\n"


def test_pairs_of_fixed_disks_are_not_computed(run_dem2d, tmp_path):
    """Fixed floor disks overlapping each other by 1.95 radii (beyond the
    blow-up limit 1.9): no spring energy in the log, no blow-up; only the
    free disk's pairs count."""
    (tmp_path / "p.csv").write_text(fixed_floor(overlap=1.95))
    (tmp_path / "c.ini").write_text(BOX.format(steps=50, dt=0.01, limit=1.9, g=0) + "[particles]\nfile = p.csv\n")
    run_ok(run_dem2d, ["c.ini", "-o", "out"], tmp_path)
    e = io.read_energy(tmp_path / "out")
    assert np.all(e["spring"] == 0)                  # the free disk overlaps nothing
    snap = io.read_snapshot(io.list_snapshots(tmp_path / "out")[0])
    p = snap.particles
    free = p["motion"] == 0
    # the potential is the free disk's Mie energy with the floor alone: the fixed pairs' -g sigma is not in it
    np.testing.assert_allclose(np.sum(p["pe"]), e["potential"][0], rtol=1e-12)
    assert abs(e["mie"][0]) < 0.078 * 0.8 * 1.0 * 13     # far below the 12 fixed pairs' 12 g sigma
    assert np.all(p["fx"][~free] * 0 == 0) and abs(p["fy"][free][0]) > 0


def test_probe_pushed_through_fixed_disks_is_no_blowup(run_dem2d, tmp_path):
    """A prescribed probe driven down through a fixed block: overlaps far
    beyond max_overlap, but between disks of which none is free."""
    rows = ["x,y,radius,material,motion,group"]
    rows += [f"{x!r},{y!r},0.5,fluid,fixed," for x in (3.0, 4.0, 5.0, 6.0) for y in (1.0, 2.0)]
    rows += ["4.02,4,0.5,fluid,prescribed,probe"]   # 0.02 m beside two centres: overlaps of 1.96 radii
    (tmp_path / "p.csv").write_text("\n".join(rows) + "\n")
    (tmp_path / "c.ini").write_text(BOX.format(steps=300, dt=0.01, limit=1.9, g=0)
                                    + "[group.probe]\nmotion = prescribed\nvy = -1\n[particles]\nfile = p.csv\n")
    run_ok(run_dem2d, ["c.ini", "-o", "out"], tmp_path)
    p = io.read_snapshot(io.list_snapshots(tmp_path / "out")[-1]).particles
    assert p["y"][p["motion"] == 2][0] < 1.1          # it went right through
    e = io.read_energy(tmp_path / "out")
    assert np.max(np.abs(e["probe_fy"])) > 0           # and felt the block on its way


def test_snapshot_force_is_the_whole_force(run_dem2d, tmp_path):
    """A disk falling freely: the written force is m g (gravity included)."""
    (tmp_path / "p.csv").write_text("x,y,radius,material\n5,8,0.5,fluid\n")
    (tmp_path / "c.ini").write_text(BOX.format(steps=10, dt=0.01, limit=1.9, g=-9.81) + "[particles]\nfile = p.csv\n")
    run_ok(run_dem2d, ["c.ini", "-o", "out"], tmp_path)
    p = io.read_snapshot(io.list_snapshots(tmp_path / "out")[-1]).particles
    np.testing.assert_allclose(p["fy"], [-9.81 * 1000 * np.pi * 0.25], rtol=1e-14)
    np.testing.assert_allclose(p["fx"], [0.0], atol=0)
