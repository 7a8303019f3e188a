"""Blow-ups and resource limits (issue 5).

- the melted fluid at a time step 3 times the stable one: the first
  overlap beyond [run] max_overlap (default 1.9 radii) stops the run, exit 1, naming both
  particles, the step and the time step, with a snapshot of that step
  whose overlap is the one reported;
- a time step so large that positions overflow: the run stops at once
  naming a particle and the non-finite quantity (two disks on the same
  spot, which would give non-finite forces, are refused with the input);
- a configuration asking for more particles or memory than there is gets
  exit 2, the estimate, and no output directory, before anything is built;
- a CSV id column gives the particles their ids.
"""
import re
import resource
import subprocess
from pathlib import Path

import numpy as np

from conftest import needs_plain_build
from dem2d_analysis import io

CONFIGS = Path(__file__).resolve().parent.parent / "configs"

PAIR = """[run]
steps = 10
dt = 0.1
max_overlap = {limit}
[domain]
xmin = 0
xmax = 20
ymin = 0
ymax = 20
periodic_x = true
periodic_y = true
[material.fluid]
density = 1000
gamma = 0.039
[particles]
file = pair.csv
[output]
dir = out
"""


def test_overlap_blowup_names_the_pair_and_leaves_a_snapshot(run_dem2d, tmp_path):
    res = run_dem2d([CONFIGS / "melt.ini", "-o", "out", "--quiet", "--set", "run.dt=8",
                     "--set", "run.steps=2000"], cwd=tmp_path)
    assert res.returncode == 1
    m = re.search(r"blow-up at step (\d+): particles (\d+) and (\d+) overlap by ([0-9.]+) of the smaller "
                  r"radius \(\[run\] max_overlap = 1.9\); the time step \(8 s\) is likely too large", res.stderr)
    assert m, res.stderr
    step, a, b, frac = int(m[1]), int(m[2]), int(m[3]), float(m[4])
    # printed to 3 digits: an overlap just past the limit shows as 1.9
    assert 0 < step < 2000 and frac >= 1.9
    snap = io.read_snapshot(tmp_path / "out" / "snapshots" / f"snap_{step:010d}.h5")
    p = snap.particles
    ia, ib = (int(np.flatnonzero(p["id"] == k)[0]) for k in (a, b))
    lx, ly = 42.0, float(io.read_config(tmp_path / "out")["domain"]["ymax"])
    dx = (p["x"][ia] - p["x"][ib] + lx / 2) % lx - lx / 2
    dy = (p["y"][ia] - p["y"][ib] + ly / 2) % ly - ly / 2
    overlap = p["radius"][ia] + p["radius"][ib] - np.hypot(dx, dy)
    assert abs(overlap / min(p["radius"][ia], p["radius"][ib]) - frac) < 6e-3   # printed to 3 digits


def test_stable_time_step_does_not_trip_the_check(run_dem2d, tmp_path):
    """The same fluid at its own dt runs to the end: the limit is no false alarm."""
    res = run_dem2d([CONFIGS / "melt.ini", "-o", "out", "--quiet", "--set", "run.steps=3000"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr


def test_non_finite_position_stops_the_run(run_dem2d, tmp_path):
    (tmp_path / "pair.csv").write_text("x,y,radius,material\n5,5,0.5,fluid\n5.5,5,0.5,fluid\n")
    (tmp_path / "pair.ini").write_text(PAIR.format(limit=0))
    res = run_dem2d(["pair.ini", "--quiet", "--set", "run.dt=1e200"], cwd=tmp_path)
    assert res.returncode == 1
    assert re.search(r"blow-up at step 1: particle [01] \(radius 0.5 m\) has a non-finite (position|velocity|force)",
                     res.stderr), res.stderr
    assert (tmp_path / "out" / "snapshots" / "snap_0000000001.h5").exists()


def test_too_many_particles_is_refused_before_the_run(run_dem2d, tmp_path):
    ini = (CONFIGS / "melt.ini").read_text()
    (tmp_path / "melt.ini").write_text(ini)
    res = run_dem2d(["melt.ini", "-o", "out", "--set", "domain.xmax=1e6", "--set", "domain.ymax=1e6"],
                    cwd=tmp_path)
    assert res.returncode == 2
    assert re.search(r"asks for about [0-9.e+]+ particles and [0-9.e+]+ GiB of memory; "
                     r"dem2d indexes at most 268435455 particles", res.stderr), res.stderr
    assert not (tmp_path / "out").exists()


@needs_plain_build
def test_more_memory_than_the_limit_is_refused(dem2d, tmp_path):
    """Under a 1.5 GiB address-space limit, a block of about 4 million disks
    (estimated at several GiB) is refused with the estimate."""
    (tmp_path / "melt.ini").write_text((CONFIGS / "melt.ini").read_text())

    def limited():
        resource.setrlimit(resource.RLIMIT_AS, (1_500_000_000, 1_500_000_000))

    res = subprocess.run([str(dem2d), "melt.ini", "-o", "out", "--set", "domain.xmax=2100",
                          "--set", "domain.ymax=2100"], cwd=tmp_path, capture_output=True, text=True,
                         preexec_fn=limited, timeout=120)
    assert res.returncode == 2, res.stderr
    m = re.search(r"asks for about ([0-9.e+]+) particles and ([0-9.e+]+) GiB of memory; more than the machine "
                  r"has available \(available: ([0-9.]+) GiB\)", res.stderr)
    assert m, res.stderr
    assert float(m[1]) > 3e6 and float(m[2]) > float(m[3]) and float(m[3]) <= 1.5
    assert not (tmp_path / "out").exists()


def test_csv_ids_are_kept(run_dem2d, tmp_path):
    (tmp_path / "pair.csv").write_text("x,y,radius,material,id\n2,5,0.5,fluid,40\n7,5,0.5,fluid,3\n")
    (tmp_path / "pair.ini").write_text(PAIR.format(limit=1))
    res = run_dem2d(["pair.ini", "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    p = io.read_snapshot(io.list_snapshots(tmp_path / "out")[-1]).particles
    np.testing.assert_array_equal(p["id"], [3, 40])          # listed by id
    np.testing.assert_allclose(p["x"][1], 2.0, atol=1e-3)    # id 40 is the disk at x = 2
