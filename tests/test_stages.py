"""Runs in stages: a new run starts from an earlier run's state
([particles] from, docs/model.md "Runs in stages").

Stage 1 settles 60 frictional quartz-like grains under gravity on a floor
wall and ends by [run] stop_ratio (PFC's solve ratio). Stage 2 starts from
stage 1's directory with a servo lid added:

- at its step 0 every disk has the position, velocity, spin, radius, id,
  material, group and motion, and the force (contact shear included), that
  it had at stage 1's last step: the contact histories carried over;
- started from a snapshot instead, the positions are the same but the
  forces are not (a static frictional pack leans on its shear forces), and
  a snapshot written back as a particle CSV by dem2d_analysis gives exactly
  that same start;
- the lid then holds its target stress on the pack within 1 %;
- disks added in stage 2 take ids above every id of stage 1;
- an earlier run's material that the configuration lacks is an error
  naming it.
"""
import re

import numpy as np
import pytest

from dem2d_analysis import io

COMMON = """[domain]
xmin = 0
xmax = 1
ymin = 0
ymax = 2
wall_stiffness = 1e6
gravity_y = -9.81
[material.quartz]
density = 2650
attraction = false
kn = 1e6
ks = 5e5
friction = 0.5
local_damping = 0.7
[wall.floor]
x1 = 0
y1 = 0.05
x2 = 1
y2 = 0.05
kn = 1e6
ks = 5e5
friction = 0.5
[group.grains]
motion = free
"""
SETTLE = """[run]
steps = 60000
dt = auto
seed = 3
stop_ratio = 1e-3
""" + COMMON + """[particles.g]
generator = random
material = quartz
radius_min = 0.03
radius_max = 0.05
count = 60
ymin = 0.06
group = grains
[output]
log_every = 1000
"""
LOAD = """[run]
steps = {steps}
dt = auto
""" + COMMON + """[wall.lid]
x1 = 1
y1 = 0.6
x2 = 0
y2 = 0.6
kn = 1e6
motion = servo
target_stress = 1e3
[particles]
{source}
[output]
log_every = 500
"""


def run_ok(run_dem2d, args, cwd):
    res = run_dem2d([*args, "--quiet"], cwd=cwd)
    assert res.returncode == 0, res.stderr
    return res


@pytest.fixture(scope="module")
def settled(tmp_path_factory, dem2d):
    """Stage 1, run once for the module: (its directory, its last snapshot)."""
    import subprocess
    d = tmp_path_factory.mktemp("stages")
    (d / "settle.ini").write_text(SETTLE)
    res = subprocess.run([str(dem2d), "settle.ini", "-o", "settle"], cwd=d, capture_output=True, text=True,
                         timeout=600)
    assert res.returncode == 0, res.stderr
    assert re.search(r"step \d+: the mean unbalanced force is below \[run\] stop_ratio = 0.001", res.stderr)
    return d, io.read_snapshot(io.list_snapshots(d / "settle")[-1])


def stage(run_dem2d, d, name, source, steps=0):
    (d / f"{name}.ini").write_text(LOAD.format(steps=steps, source=source))
    run_ok(run_dem2d, [f"{name}.ini", "-o", name], d)
    return io.read_snapshot(io.list_snapshots(d / name)[0]).particles


def test_stage_one_ends_settled(settled):
    """stop_ratio ended it between two log steps: the last row and snapshot
    are of that step, with its energies, and the logged unbalanced force is
    the mean force of the snapshot's free disks (gravity included)."""
    d, last = settled
    e = io.read_energy(d / "settle")
    assert 0 < e["step"][-1] < 60000 and e["step"][-1] == last.step and e["step"][-1] % 1000 != 0
    assert e["unbalanced_force"][-1] < 1e-3 * e["contact_force"][-1]
    assert e["kinetic"][-1] < 1e-6 * abs(e["gravity"][-1])
    p = last.particles
    np.testing.assert_allclose(np.sum(p["pe"]), e["potential"][-1] - e["gravity"][-1], rtol=1e-10)
    free = p["motion"] == 0
    np.testing.assert_allclose(np.mean(np.hypot(p["fx"], p["fy"])[free]), e["unbalanced_force"][-1], rtol=1e-10)
    assert (d / "settle" / "checkpoints" / f"ckpt_{last.step:010d}.h5").exists()


def test_second_stage_starts_with_the_forces_the_first_ended_with(settled, run_dem2d):
    d, last = settled
    a = last.particles
    b = stage(run_dem2d, d, "load", "from = settle")
    for k in ("id", "x", "y", "vx", "vy", "omega", "radius", "material", "group", "motion"):
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    scale = np.max(np.hypot(a["fx"], a["fy"]))
    assert scale > 1.0      # the pack carries its weight (a few newtons per disk)
    np.testing.assert_allclose(b["fx"], a["fx"], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(b["fy"], a["fy"], rtol=0, atol=1e-12 * scale)


def test_a_snapshot_start_has_no_contact_history(settled, run_dem2d):
    d, last = settled
    a = last.particles
    b = stage(run_dem2d, d, "load_snap", f"from = {last.path}")
    np.testing.assert_array_equal(a["x"], b["x"])
    df = np.hypot(a["fx"] - b["fx"], a["fy"] - b["fy"])
    assert np.max(df) > 10 * np.max(np.hypot(a["fx"], a["fy"]))   # the shear forces it leaned on are gone
    # the snapshot written back as a particle file starts exactly the same
    io.write_snapshot_csv(last, d / "pack.csv")
    c = stage(run_dem2d, d, "load_csv", "file = pack.csv")
    for k in ("id", "x", "y", "vx", "vy", "omega", "radius", "group", "motion", "fx", "fy", "pe"):
        np.testing.assert_array_equal(b[k], c[k], err_msg=k)


def test_lid_holds_its_stress_on_the_settled_pack(settled, run_dem2d):
    d, _ = settled
    stage(run_dem2d, d, "load_run", "from = settle", steps=20000)
    e = io.read_energy(d / "load_run")
    late = e["step"] >= 10000
    np.testing.assert_allclose(e["wall_lid_stress"][late], 1e3, rtol=0.01)
    assert e["wall_lid_dy"][-1] < -0.05      # it came down onto the pack


def test_disks_added_later_take_new_ids(settled, run_dem2d):
    d, last = settled
    b = stage(run_dem2d, d, "load_more", "from = settle\n[particles.extra]\ngenerator = hex\nmaterial = quartz\n"
                                         "radius = 0.03\nxmin = 0.1\nxmax = 0.4\nymin = 1.5\nymax = 1.6")
    old = last.particles["id"]
    new = np.setdiff1d(b["id"], old)
    assert len(new) >= 4 and new.min() > old.max() and len(np.unique(b["id"])) == len(b["id"])


def test_a_material_the_configuration_lacks_is_an_error(settled, run_dem2d):
    d, _ = settled
    (d / "other.ini").write_text(LOAD.format(steps=0, source="from = settle").replace("quartz", "sand"))
    res = run_dem2d(["other.ini", "-o", "other"], cwd=d)
    assert res.returncode == 2
    assert re.search(r"other.ini:\d+: \[particles\] from: settle/checkpoints/ckpt_\d{10}.h5: this configuration has "
                     r"no \[material.quartz\] for the earlier run's disks", res.stderr), res.stderr
    assert not (d / "other").exists()
