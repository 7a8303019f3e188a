"""The snapshots for ParaView and OVITO (`[output] format = hdf5, vtk, xyz`),
read back by the viewers' own readers: VTK's vtkXMLPolyDataReader (the
`vtk` package) and OVITO's import_file (the `ovito` package), each compared
with the HDF5 snapshot of the same step.

- VTK's arrays are raw doubles: equal to the HDF5 bits.
- OVITO parses text with its own number parser, which can be off by one unit
  in the last place, and keeps the radius in single precision: positions and
  velocities to 1e-15 relative, radii to 2^-22 (two units of a float).

The cases: a periodic fluid (positions wrapped into the box), frictional
grains with walls, a probe group and rotation, and the hydrate pore, whose
disks grow and split (the particle count changes between snapshots). Then a
resume from an earlier checkpoint: the files after it go, the time index is
rebuilt and ends with exactly the snapshots of an uninterrupted run.
"""
import configparser
import shutil
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from dem2d_analysis import io

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_resume import run_ok, write_grains  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
FORMATS = ["--set", "output.format=hdf5, vtk, xyz"]

vtkIOXML = pytest.importorskip("vtkmodules.vtkIOXML", reason="the vtk package (make test installs it)")
numpy_support = pytest.importorskip("vtkmodules.util.numpy_support")
ovito_io = pytest.importorskip("ovito.io", reason="the ovito package (make test installs it)")


def read_vtp(path):
    r = vtkIOXML.vtkXMLPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    assert r.GetErrorCode() == 0, path
    poly = r.GetOutput()
    arr = numpy_support.vtk_to_numpy
    pd = poly.GetPointData()
    out = {name: arr(pd.GetArray(name)) for name in
           (pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays()))}
    n = poly.GetNumberOfPoints()
    out["points"] = arr(poly.GetPoints().GetData()) if n else np.zeros((0, 3))
    out["n"] = n
    out["verts"] = poly.GetNumberOfVerts()
    out["time"] = float(arr(poly.GetFieldData().GetArray("TimeValue"))[0])
    out["step"] = int(arr(poly.GetFieldData().GetArray("step"))[0])
    return out


def read_h5(path):
    """The HDF5 snapshot's particle arrays, with its time, step, group count
    and material names (io.read_snapshot)."""
    snap = io.read_snapshot(path)
    return {**snap.particles, "time": snap.time, "step": snap.step, "groups": len(snap.groups),
            "materials": snap.materials["name"]}


def check_vtp(vtp, h5):
    v, h = read_vtp(vtp), read_h5(h5)
    n = len(h["id"])
    assert v["n"] == v["verts"] == n
    assert v["step"] == h["step"] and v["time"] == h["time"]
    assert_array_equal(v["id"], h["id"])
    assert_array_equal(v["points"][:, 0], h["x"])
    assert_array_equal(v["points"][:, 1], h["y"])
    assert_array_equal(v["points"][:, 2], 0.0)
    assert_array_equal(v["radius"], h["radius"])
    assert_array_equal(v["velocity"][:, :2], np.column_stack([h["vx"], h["vy"]]))
    assert_array_equal(v["force"][:, :2], np.column_stack([h["fx"], h["fy"]]))
    assert_array_equal(v["omega"], h["omega"])
    assert_array_equal(v["material"], h["material"])
    if h["groups"]:
        assert_array_equal(v["group"], h["group"])
    else:
        assert "group" not in v
    return n


def check_xyz(xyz, h5, periodic):
    h = read_h5(h5)
    data = ovito_io.import_file(str(xyz)).compute()
    p = data.particles
    assert p.count == len(h["id"])
    assert data.attributes["Timestep"] == h["step"]
    assert_array_equal(np.asarray(p["Particle Identifier"]), h["id"])
    pos, vel = np.asarray(p.positions), np.asarray(p["Velocity"])
    for got, want in ((pos[:, 0], h["x"]), (pos[:, 1], h["y"]), (vel[:, 0], h["vx"]), (vel[:, 1], h["vy"])):
        assert_allclose(got, want, rtol=1e-15, atol=0)
    assert_array_equal(pos[:, 2], 0.0)
    assert_allclose(np.asarray(p["Radius"]), h["radius"], rtol=2.0**-22, atol=0)
    assert_allclose(np.asarray(p["Angular Velocity"])[:, 2], h["omega"], rtol=1e-15, atol=0)
    assert_allclose(np.asarray(p["Force"])[:, :2], np.column_stack([h["fx"], h["fy"]]), rtol=1e-15, atol=0)
    assert_array_equal(np.asarray(p["material"]), h["material"])
    # the species column: OVITO's particle types, named after the materials
    types = p.particle_types
    assert [types.type_by_id(t).name for t in np.asarray(types)] == [h["materials"][m] for m in h["material"]]
    cell = np.asarray(data.cell[...])
    dom = configparser.ConfigParser(inline_comment_prefixes=(";",))
    dom.read(Path(h5).parent.parent / "config.ini")
    box = [dom.getfloat("domain", k) for k in ("xmin", "xmax", "ymin", "ymax")]
    assert_allclose(cell[:2, 3], [box[0], box[2]], rtol=1e-15, atol=1e-300)
    assert_allclose([cell[0, 0], cell[1, 1]], [box[1] - box[0], box[3] - box[2]], rtol=1e-15)
    assert tuple(data.cell.pbc) == (*periodic, False)
    # every particle inside the cell along its periodic axes
    for axis in (0, 1):
        if periodic[axis]:
            lo, hi = cell[axis, 3], cell[axis, 3] + cell[axis, axis]
            assert np.all((pos[:, axis] >= lo) & (pos[:, axis] <= hi))


def check_run(run, periodic):
    snaps = [Path(s) for s in io.list_snapshots(run)]
    assert len(snaps) >= 3
    counts = set()
    for s in snaps:
        counts.add(check_vtp(run / "vtk" / s.with_suffix(".vtp").name, s))
        check_xyz(run / "xyz" / s.with_suffix(".xyz").name, s, periodic)
    # the time index: every snapshot, in order, with its time
    pvd = ET.parse(run / "snapshots.pvd").getroot()
    sets = pvd.find("Collection").findall("DataSet")
    assert [d.get("file") for d in sets] == [f"vtk/{s.with_suffix('.vtp').name}" for s in snaps]
    assert [float(d.get("timestep")) for d in sets] == [read_h5(s)["time"] for s in snaps]
    assert sorted(p.name for p in (run / "vtk").iterdir()) == [s.with_suffix(".vtp").name for s in snaps]
    assert sorted(p.name for p in (run / "xyz").iterdir()) == [s.with_suffix(".xyz").name for s in snaps]
    # OVITO reads the folder as one trajectory, a frame per snapshot
    pipe = ovito_io.import_file(str(run / "xyz" / "snap_*.xyz"))
    assert pipe.source.num_frames == len(snaps)
    assert pipe.compute(len(snaps) - 1).attributes["Timestep"] == read_h5(snaps[-1])["step"]
    return counts


def test_periodic_fluid(run_dem2d, tmp_path):
    run_ok(run_dem2d, [REPO / "configs" / "melt.ini", "-o", "melt", "--set", "run.steps=300",
                       "--set", "output.snapshot_every=100", *FORMATS], tmp_path)
    check_run(tmp_path / "melt", (True, True))


def test_grains_walls_probe_rotation(run_dem2d, tmp_path):
    cfg = write_grains(tmp_path, 400)
    run_ok(run_dem2d, [cfg, "-o", "grains", "--set", "output.snapshot_every=100", *FORMATS], tmp_path)
    h = read_h5(Path(io.list_snapshots(tmp_path / "grains")[-1]))
    assert h["groups"] and np.any(h["omega"] != 0) and np.any(h["group"] >= 0)
    check_run(tmp_path / "grains", (False, False))


def test_growing_hydrate_changes_the_count(run_dem2d, tmp_path):
    cfg = REPO / "configs" / "paper" / "hydrate_silt.ini"
    run_ok(run_dem2d, [cfg, "-o", "pore", "--set", "run.steps=12000", "--set", "output.snapshot_every=1000",
                       "--set", "growth.start_step=10000", *FORMATS], tmp_path)
    counts = check_run(tmp_path / "pore", (True, False))
    assert len(counts) > 1, counts


def test_the_other_formats_change_nothing_else(run_dem2d, tmp_path):
    sets = ["--set", "run.steps=200", "--set", "output.snapshot_every=100"]
    run_ok(run_dem2d, [REPO / "configs" / "melt.ini", "-o", "plain", *sets], tmp_path)
    run_ok(run_dem2d, [REPO / "configs" / "melt.ini", "-o", "views", *sets, *FORMATS], tmp_path)
    assert (tmp_path / "plain" / "energy.csv").read_bytes() == (tmp_path / "views" / "energy.csv").read_bytes()
    a, b = read_h5(Path(io.list_snapshots(tmp_path / "plain")[-1])), read_h5(
        Path(io.list_snapshots(tmp_path / "views")[-1]))
    for k in ("x", "y", "vx", "vy", "fx", "fy"):
        assert_array_equal(a[k], b[k])
    assert not (tmp_path / "plain" / "vtk").exists() and not (tmp_path / "plain" / "snapshots.pvd").exists()


def test_a_resume_rebuilds_the_index(run_dem2d, tmp_path):
    """Resumed from its checkpoint at step 200 after it wrote to 400: the
    files after 200 go, and the run ends with the files and index of one
    that never stopped."""
    cfg = write_grains(tmp_path, 400)
    sets = ["--set", "output.snapshot_every=50", "--set", "output.checkpoint_every=200", *FORMATS]
    run_ok(run_dem2d, [cfg, "-o", "full", *sets, "--set", "run.steps=600"], tmp_path)
    run_ok(run_dem2d, [cfg, "-o", "part", *sets], tmp_path)
    part = tmp_path / "part"
    (part / "checkpoints" / "ckpt_0000000400.h5").unlink()
    stale = part / "vtk" / ".snap_0000000450.vtp.4242.tmp"
    stale.write_text("x")
    run_ok(run_dem2d, ["--resume", "part", "--set", "run.steps=600"], tmp_path)
    assert not stale.exists()
    check_run(part, (False, False))
    full = tmp_path / "full"
    assert (part / "snapshots.pvd").read_bytes() == (full / "snapshots.pvd").read_bytes()
    for folder in ("vtk", "xyz"):
        for f in (full / folder).iterdir():
            assert (part / folder / f.name).read_bytes() == f.read_bytes(), f.name


def test_force_clears_the_viewer_files(run_dem2d, tmp_path):
    cfg = write_grains(tmp_path, 100)
    run_ok(run_dem2d, [cfg, "-o", "out", "--set", "output.snapshot_every=50", *FORMATS], tmp_path)
    mine = tmp_path / "out" / "vtk" / "notes.txt"
    mine.write_text("mine")
    run_ok(run_dem2d, [cfg, "-o", "out", "--force"], tmp_path)
    assert not (tmp_path / "out" / "snapshots.pvd").exists()
    assert sorted(p.name for p in (tmp_path / "out" / "vtk").iterdir()) == ["notes.txt"]
    assert not any((tmp_path / "out" / "xyz").iterdir())
    shutil.rmtree(tmp_path / "out")


@pytest.mark.parametrize("value,message", [
    ("vtk", "leaves out hdf5"),
    ("hdf5, vtk, vtk", "names 'vtk' twice"),
    ("hdf5,,xyz", "has an empty item"),
    ("hdf5, pdb", "names 'pdb', which is not a known choice"),
])
def test_bad_format_lists(run_dem2d, tmp_path, value, message):
    cfg = write_grains(tmp_path, 10)
    res = run_dem2d([cfg, "-o", "out", "--set", f"output.format={value}"], cwd=tmp_path)
    assert res.returncode == 2
    assert "[output] format: " in res.stderr and message in res.stderr, res.stderr
    assert not (tmp_path / "out").exists()


def test_a_full_disk_leaves_no_damaged_viewer_file(dem2d, tmp_path):
    """A file-size limit that the XYZ file passes (but not the HDF5 and VTK ones): the
    run stops with an error naming it, and no file under a snapshot's name
    is cut short, nor a temporary file left."""
    import resource
    import subprocess

    def limited():
        resource.setrlimit(resource.RLIMIT_FSIZE, (150_000, 150_000))
    res = subprocess.run([str(dem2d), str(REPO / "configs" / "melt.ini"), "-o", "out", "--quiet",
                          "--set", "run.steps=10", *FORMATS], cwd=tmp_path, capture_output=True, text=True,
                         preexec_fn=limited, timeout=300)
    assert res.returncode == 1, res.stderr
    assert "xyz/.snap_0000000000.xyz." in res.stderr and "write failed" in res.stderr, res.stderr
    out = tmp_path / "out"
    assert list((out / "xyz").iterdir()) == []
    check_vtp(out / "vtk" / "snap_0000000000.vtp", out / "snapshots" / "snap_0000000000.h5")
