"""Checkpoints, --resume and clean stops (issue 5).

- a run of 2N steps and a run of N steps resumed for N more give the same
  bytes in energy.csv and the same bits in every field of the final
  snapshot: for a Mie fluid, and for frictional grains with dt = auto, a
  moving wall, a servo lid and a moving probe, stopped at several points
  (during the probe's motion and in the middle of frictional contacts);
- SIGTERM mid-run: exit 143, a checkpoint and a snapshot, the resume
  command printed; resuming gives the bits of the uninterrupted run;
- a checkpoint truncated on purpose is detected, the one before it is used,
  and the result is still that of the uninterrupted run;
- a write that fails (a file-size limit, as a full disk) stops the run with
  exit 1 and a message, every snapshot already written reads back, and the
  run resumes from its last checkpoint to the same bits;
- resuming with a changed physical key is refused, naming the key;
- the layered probe rows of probes.h5 of a resumed run are those of the
  uninterrupted one (none lost, none twice).
"""
import resource
import signal
import subprocess
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from dem2d_analysis import io

GRAINS = """[run]
steps = {steps}
dt = auto
seed = 4
[domain]
xmin = 0
xmax = 1
ymin = 0
ymax = 1
wall_stiffness = 1e6
gravity_y = -9.81
[material.grain]
density = 2650
attraction = false
kn = 1e6
ks = 5e5
friction = 0.5
normal_damping = 0.2
local_damping = 0.05
[wall.floor]
x1 = 0
y1 = 0.05
x2 = 1
y2 = 0.05
kn = 1e6
ks = 5e5
friction = 0.5
[wall.pusher]
x1 = 0.02
y1 = 0
x2 = 0.02
y2 = 1
kn = 1e6
ks = 5e5
friction = 0.3
motion = velocity
vx = 0.1
[wall.lid]
x1 = 1
y1 = 0.75
x2 = 0
y2 = 0.75
kn = 1e6
ks = 5e5
friction = 0.3
motion = servo
target_stress = 1e3
gain = 1e-5
max_speed = 0.5
[group.probe]
motion = prescribed
vx = -0.1
vy = -0.5
stop_step = 500
layers = 2
[particles.g]
generator = random
material = grain
radius_min = 0.02
radius_max = 0.04
count = 30
kinetic_energy = 0.5
xmin = 0.05
xmax = 0.95
ymin = 0.06
ymax = 0.45
[particles.p]
generator = hex
material = grain
radius = 0.03
xmin = 0.6
xmax = 0.72
ymin = 0.47
ymax = 0.53
group = probe
[output]
log_every = 50
checkpoint_every = 100
"""


def melt_config():
    return Path(__file__).resolve().parent.parent / "configs" / "melt.ini"


def write_grains(tmp_path, steps):
    path = tmp_path / "grains.ini"
    path.write_text(GRAINS.format(steps=steps))
    return path


def run_ok(run_dem2d, args, cwd):
    res = run_dem2d([*args, "--quiet"], cwd=cwd)
    assert res.returncode == 0, res.stderr
    return res


def assert_same_run(a, b, stop=None):
    """Same bytes in energy.csv, same bits in the final snapshot and in the
    layered probe rows of probes.h5 (when there is one). ``stop``: the step
    b stopped at, which its log has as its last row then and a's log may
    not; that row is left out of the comparison."""
    rows_b = (b / "energy.csv").read_bytes().splitlines(keepends=True)
    rows_a = (a / "energy.csv").read_bytes().splitlines(keepends=True)
    if stop is not None and str(stop).encode() not in {r.split(b",")[0] for r in rows_a}:
        rows_b = [r for r in rows_b if r.split(b",")[0] != str(stop).encode()]
    assert rows_a == rows_b
    assert (a / "probes.h5").exists() == (b / "probes.h5").exists()
    if (a / "probes.h5").exists():
        with h5py.File(a / "probes.h5", "r") as ha, h5py.File(b / "probes.h5", "r") as hb:
            for g in ha:
                for k in ha[g]:
                    np.testing.assert_array_equal(ha[g][k][()], hb[g][k][()], err_msg=f"probes.h5 {g}/{k}")
    sa, sb = Path(io.list_snapshots(a)[-1]), Path(io.list_snapshots(b)[-1])
    assert sa.name == sb.name
    with h5py.File(sa, "r") as ha, h5py.File(sb, "r") as hb:
        assert set(ha["particles"]) == set(hb["particles"])
        for k in ha["particles"]:
            np.testing.assert_array_equal(ha["particles"][k][()], hb["particles"][k][()], err_msg=k)


def test_fluid_resume_is_bit_identical(run_dem2d, tmp_path):
    sets = ["--set", "output.log_every=100", "--set", "output.checkpoint_every=0"]
    run_ok(run_dem2d, [melt_config(), "-o", "full", "--set", "run.steps=1200", *sets], tmp_path)
    run_ok(run_dem2d, [melt_config(), "-o", "part", "--set", "run.steps=600", *sets], tmp_path)
    run_ok(run_dem2d, ["--resume", "part", "--set", "run.steps=1200"], tmp_path)
    assert_same_run(tmp_path / "full", tmp_path / "part")


def test_fluid_resume_at_a_step_the_log_does_not_write(run_dem2d, tmp_path, kernel_set):
    """The stopped run computes energies at its last step (650), the full run
    does not there (it logs every 100): the forces, and so the continuation,
    must have the same bits all the same, on every kernel set."""
    sets = ["--set", "output.log_every=100", "--set", "output.checkpoint_every=0"]
    run_ok(run_dem2d, [melt_config(), "-o", "full", "--set", "run.steps=1200", *sets], tmp_path)
    run_ok(run_dem2d, [melt_config(), "-o", "part", "--set", "run.steps=650", *sets], tmp_path)
    assert list(io.read_energy(tmp_path / "part")["step"])[-2:] == [600, 650]
    run_ok(run_dem2d, ["--resume", "part", "--set", "run.steps=1200"], tmp_path)
    assert_same_run(tmp_path / "full", tmp_path / "part", stop=650)


@pytest.mark.parametrize("stop", [150, 333, 400, 650])
def test_grains_resume_is_bit_identical(stop, run_dem2d, tmp_path):
    """Stops while the probe moves (150, 333, 400) and after (650), with the
    grains in frictional contact with each other and the walls; 333 is a
    step the log (every 50) does not write."""
    total = 800
    cfg = write_grains(tmp_path, total)
    run_ok(run_dem2d, [cfg, "-o", "full"], tmp_path)
    run_ok(run_dem2d, [cfg, "-o", "part", "--set", f"run.steps={stop}"], tmp_path)
    e = io.read_energy(tmp_path / "part")
    # the stop falls inside frictional contacts, with the servo lid moving
    assert e["shear"][-1] > 0 and e["dissipated_slip"][-1] > 0
    assert e["wall_lid_dy"][-1] != 0
    res = run_ok(run_dem2d, ["--resume", "part", "--set", f"run.steps={total}"], tmp_path)
    assert_same_run(tmp_path / "full", tmp_path / "part", stop=stop)
    full = io.read_energy(tmp_path / "full")
    assert full["probe_work_total"][-1] != 0


def test_sigterm_stops_cleanly_and_resumes(dem2d, run_dem2d, tmp_path):
    args = [melt_config(), "--set", "run.steps=8000", "--set", "output.log_every=100",
            "--set", "output.checkpoint_every=2000", "--quiet"]
    proc = subprocess.Popen([str(dem2d), *map(str, args), "-o", "stopped"], cwd=tmp_path,
                            stderr=subprocess.PIPE, text=True)
    log = tmp_path / "stopped" / "energy.csv"
    end = time.monotonic() + 60
    while time.monotonic() < end and (not log.exists() or log.read_text().count("\n") < 12):
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert "dem2d --resume stopped" in err
    ckpts = sorted((tmp_path / "stopped" / "checkpoints").glob("ckpt_*.h5"))
    step = int(ckpts[-1].stem.split("_")[1])
    assert 1000 <= step < 8000
    assert (tmp_path / "stopped" / "snapshots" / f"snap_{step:010d}.h5").exists()
    run_ok(run_dem2d, ["--resume", "stopped"], tmp_path)
    run_ok(run_dem2d, [*args[:-1], "-o", "full"], tmp_path)
    # the stop left one snapshot more; the log and the last snapshot agree to the bit
    assert_same_run(tmp_path / "full", tmp_path / "stopped")


def test_damaged_checkpoint_falls_back_to_the_one_before(run_dem2d, tmp_path):
    cfg = write_grains(tmp_path, 800)
    run_ok(run_dem2d, [cfg, "-o", "full"], tmp_path)
    run_ok(run_dem2d, [cfg, "-o", "part", "--set", "run.steps=600"], tmp_path)
    ckpts = sorted((tmp_path / "part" / "checkpoints").glob("ckpt_*.h5"))
    assert [c.name for c in ckpts] == ["ckpt_0000000500.h5", "ckpt_0000000600.h5"]
    data = ckpts[-1].read_bytes()
    ckpts[-1].write_bytes(data[: len(data) // 2])
    res = run_dem2d(["--resume", "part", "--set", "run.steps=800"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "ckpt_0000000600.h5 is damaged or incomplete" in res.stderr
    assert "resuming at step 500" in res.stderr
    assert_same_run(tmp_path / "full", tmp_path / "part")


def test_failed_write_stops_the_run_and_keeps_what_was_written(dem2d, run_dem2d, tmp_path):
    """A file-size limit makes energy.csv's writes fail part way, as a full
    disk would: exit 1, a message, every snapshot written so far complete."""
    limit = 400_000  # bytes per file: snapshots (~30 kB) and checkpoints (~190 kB) fit, the log outgrows it

    def limited():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    cfg = write_grains(tmp_path, 3000)
    sets = ["--set", "output.log_every=1", "--set", "output.snapshot_every=100",
            "--set", "output.checkpoint_every=100"]
    res = subprocess.run([str(dem2d), str(cfg), "-o", "part", "--quiet", *sets], cwd=tmp_path,
                         capture_output=True, text=True, preexec_fn=limited, timeout=300)
    assert res.returncode == 1, res.stderr
    assert "energy.csv: write failed" in res.stderr and "File too large" in res.stderr
    snaps = io.list_snapshots(tmp_path / "part")
    assert len(snaps) >= 2
    n = io.read_snapshot(snaps[0]).n
    assert n > 30
    for s in snaps:
        assert io.read_snapshot(s).n == n
    # without the limit the run goes on from its last checkpoint to the same end
    run_ok(run_dem2d, ["--resume", "part"], tmp_path)
    run_ok(run_dem2d, [cfg, "-o", "full", *sets], tmp_path)
    assert_same_run(tmp_path / "full", tmp_path / "part")


def test_resume_refuses_a_changed_physical_key(run_dem2d, tmp_path):
    cfg = write_grains(tmp_path, 200)
    run_ok(run_dem2d, [cfg, "-o", "part"], tmp_path)
    res = run_dem2d(["--resume", "part", "--set", "material.grain.friction=0.4",
                     "--set", "run.steps=400"], cwd=tmp_path)
    assert res.returncode == 2
    assert "material.grain.friction (0.5 -> 0.40000000000000002)" in res.stderr or \
        "material.grain.friction (0.5 -> 0.4)" in res.stderr, res.stderr
    res = run_dem2d(["--resume", "part", "--set", "run.steps=100"], cwd=tmp_path)
    assert res.returncode == 2 and "before the checkpoint's step 200" in res.stderr
    res = run_dem2d(["--resume", "nowhere"], cwd=tmp_path)
    assert res.returncode == 2 and "nowhere: no such directory" in res.stderr


GROWTH = """[run]
steps = {steps}
dt = auto
seed = 11
[domain]
xmin = 0
xmax = 0.3
ymin = 0
ymax = 0.3
periodic_x = true
periodic_y = true
[output]
log_every = 1
checkpoint_every = 0
[particles]
file = p.csv
[material.hydrate]
density = 1000
gamma = 0.078
cutoff_factor = 2.5
viscous_damping = 10
[material.sand]
density = 2650
attraction = false
kn = 2e4
ks = 1e4
friction = 0.5
[thermostat.warm]
method = kick
material = hydrate
kinetic_energy = 1e-9
[growth]
material = hydrate
target_area = 3e-5
[decay]
material = sand
rate = 5e-2
min_radius = 0.02
start_step = 100
"""


def write_growth(tmp_path):
    """A seed in the pore between four sand grains of two sizes (split at
    1/30 of the smaller, 1 mm), kicked by a thermostat; the grains decay
    from step 100 and the two small ones are deleted when they pass 2 cm."""
    rows = ["x,y,radius,material", "0.15,0.15,0.0004,hydrate"]
    for (x, y, r) in [(0.15 - 0.065, 0.15, 0.06), (0.15 + 0.065, 0.15, 0.06), (0.15, 0.15 - 0.035, 0.03),
                      (0.15, 0.15 + 0.035, 0.03)]:
        rows.append(f"{x},{y},{r},sand")
    (tmp_path / "p.csv").write_text("\n".join(rows) + "\n")
    (tmp_path / "g.ini").write_text(GROWTH.format(steps=1))


def first_step_where(run, column):
    e = io.read_energy(run)
    return [int(s) for s, a, b in zip(e["step"][1:], e[column][1:], e[column][:-1]) if a != b]


@pytest.mark.parametrize("event", ["split", "deletion"])
def test_growth_resume_is_bit_identical_right_after_a_split_and_a_deletion(event, run_dem2d, tmp_path):
    write_growth(tmp_path)
    total = 6000
    run_ok(run_dem2d, ["g.ini", "-o", "full", "--set", f"run.steps={total}"], tmp_path)
    splits, deletions = first_step_where(tmp_path / "full", "n_splits"), first_step_where(tmp_path / "full", "n_deleted")
    assert len(splits) >= 3 and len(deletions) == 1  # the two small grains go in one step
    stop = splits[2] if event == "split" else deletions[0]
    assert stop < total - 100
    run_ok(run_dem2d, ["g.ini", "-o", "part", "--set", f"run.steps={stop}"], tmp_path)
    run_ok(run_dem2d, ["--resume", "part", "--set", f"run.steps={total}"], tmp_path)
    assert_same_run(tmp_path / "full", tmp_path / "part")


PASSING_GRAIN = """[run]
steps = {steps}
dt = 1e-4
[domain]
xmin = 0
xmax = 1
ymin = 0
ymax = 1
wall_stiffness = 1e4
[output]
log_every = 100
checkpoint_every = 3000
[particles]
file = p.csv
[material.hydrate]
density = 1000
gamma = 0.078
cutoff_factor = 2.5
[material.sand]
density = 2650
attraction = false
kn = 1e4
[growth]
material = hydrate
grain_search = 0.01
"""


def test_a_grain_passing_a_seed_sets_its_split_radius_whenever_the_run_was_resumed(run_dem2d, tmp_path):
    """A grain of 3 cm crosses the box at 1 m/s and passes 7.5 mm from a
    seed of 0.5 mm (within grain_search of 1 cm) around step 7000: the seed,
    grown past 1 mm (1/30 of the grain) by then, splits as the grain comes
    near, in the run and in one resumed at step 6000 alike (the grain grid
    must follow the grain between list builds)."""
    (tmp_path / "p.csv").write_text("x,y,radius,material,vx\n0.8,0.5,0.0005,hydrate,0\n0.1,0.538,0.03,sand,1\n")
    (tmp_path / "g.ini").write_text(PASSING_GRAIN.format(steps=9000))
    run_ok(run_dem2d, ["g.ini", "-o", "full"], tmp_path)
    e = io.read_energy(tmp_path / "full")
    assert e["n_splits"][e["step"] == 6000][0] == 0 and e["n_splits"][-1] > 0
    (tmp_path / "g.ini").write_text(PASSING_GRAIN.format(steps=6000))
    run_ok(run_dem2d, ["g.ini", "-o", "part"], tmp_path)
    run_ok(run_dem2d, ["--resume", "part", "--set", "run.steps=9000"], tmp_path)
    assert_same_run(tmp_path / "full", tmp_path / "part")


def test_capillary_resume_is_bit_identical_with_an_adhesive_grain(run_dem2d, tmp_path):
    """configs/paper/contact_angle.ini (the capillary rule without a face
    bound, its Langevin liquid, an adhesive hydrate-grain pair), stopped
    while it grows and resumed: the run it would have been, bit for bit.
    Its own config.ini must read back: a face_window written without
    crystallisation_pressure was refused."""
    ini = Path(__file__).resolve().parent.parent / "configs" / "paper" / "contact_angle.ini"
    sets = ["--set", "output.log_every=100", "--set", "output.snapshot_every=1000",
            "--set", "output.checkpoint_every=0", "--set", "growth.area_rate=4e6"]
    run_ok(run_dem2d, [ini, "-o", "full", "--set", "run.steps=12000", *sets], tmp_path)
    run_ok(run_dem2d, [ini, "-o", "part", "--set", "run.steps=6000", *sets], tmp_path)
    assert "\nface_window =" not in (tmp_path / "part" / "config.ini").read_text()
    run_ok(run_dem2d, ["--resume", "part", "--set", "run.steps=12000"], tmp_path)
    assert_same_run(tmp_path / "full", tmp_path / "part")
    assert io.read_energy(tmp_path / "full")["n_particles"][-1] > 12      # it grew and split
