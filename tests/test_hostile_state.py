"""A checkpoint or snapshot is a file like any other: one that was damaged
or crafted is refused with exit 2 and a message naming it, never a crash, a
hang or a run on wrong values. Each case alters one thing of a real run's
files with h5py and recomputes the file's sum block (tests/sumblock.py: the
checksum matches, the check behind it must find what was changed), then
uses them with --resume or [particles] from.

Also: when [run] stop_ratio ends a run between two log steps, it ends at
the next step, whose checkpoint is that of a run told to stop there (no
forces recomputed after the step), and many copies of one CSV row end at
the first pair.
"""
import shutil
import subprocess

import h5py
import numpy as np
import pytest

import sumblock
from dem2d_analysis import io

RUN = """[run]
steps = {steps}
dt = auto
seed = 3
{extra}
[domain]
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
normal_damping = 0.3
[wall.floor]
x1 = 0
y1 = 0.05
x2 = 1
y2 = 0.05
kn = 1e6
ks = 5e5
friction = 0.5
[group.probe]
motion = prescribed
vy = -0.1
[particles.g]
generator = random
material = quartz
radius_min = 0.03
radius_max = 0.05
count = 40
ymin = 0.06
[particles.p]
generator = hex
material = quartz
radius = 0.03
xmin = 0.4
xmax = 0.5
ymin = 1.8
ymax = 1.9
group = probe
[output]
log_every = 1000
"""
FROM = RUN.format(steps=10, extra="").split("[particles.g]")[0] + "[particles]\nfrom = {source}\n"


@pytest.fixture(scope="module")
def earlier(tmp_path_factory, dem2d):
    """A run of 600 steps with contacts: its directory (checkpoint and snapshot at 600)."""
    d = tmp_path_factory.mktemp("hostile")
    (d / "run.ini").write_text(RUN.format(steps=600, extra=""))
    res = subprocess.run([str(dem2d), "run.ini", "-o", "run", "--quiet"], cwd=d, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    return d


def copy_run(earlier, tmp_path):
    shutil.copytree(earlier / "run", tmp_path / "run")
    return tmp_path / "run"


def ckpt(run):
    return sorted((run / "checkpoints").glob("ckpt_*.h5"))[-1]


def snap(run):
    return sorted((run / "snapshots").glob("snap_*.h5"))[-1]


def start_from(run_dem2d, tmp_path, source):
    (tmp_path / "from.ini").write_text(FROM.format(source=source))
    res = run_dem2d(["from.ini", "-o", "new"], cwd=tmp_path, timeout=60)
    assert not (tmp_path / "new").exists()
    return res


def resume(run_dem2d, tmp_path):
    return run_dem2d(["--resume", "run", "--set", "run.steps=700"], cwd=tmp_path, timeout=60)


def set_attr(path, name, value):
    with sumblock.edit(path) as h:
        del h.attrs[name]
        h.attrs[name] = value


def replace(h, name, data):
    del h[name]
    h.create_dataset(name, data=data)


def test_an_untouched_earlier_run_starts_a_new_one(earlier, run_dem2d, tmp_path):
    run = copy_run(earlier, tmp_path)
    (tmp_path / "from.ini").write_text(FROM.format(source="run"))
    assert run_dem2d(["from.ini", "-o", "new", "--quiet"], cwd=tmp_path).returncode == 0
    assert resume(run_dem2d, tmp_path).returncode == 0, "the cases below each break only one thing"
    assert run.exists()


@pytest.mark.parametrize("where", ["snapshot", "checkpoint"])
def test_an_attribute_that_is_an_array_is_refused(where, earlier, run_dem2d, tmp_path):
    """(before: read past a variable on the stack, SIGSEGV)"""
    run = copy_run(earlier, tmp_path)
    if where == "snapshot":
        set_attr(snap(run), "next_id", np.full(512, 7, dtype=np.int64))
        res = start_from(run_dem2d, tmp_path, snap(run))
        assert res.returncode == 2 and "[particles] from:" in res.stderr, res.stderr
    else:
        set_attr(ckpt(run), "step", np.arange(64))
        res = resume(run_dem2d, tmp_path)
        assert res.returncode == 2, res.stderr
        assert "is damaged or incomplete" in res.stderr and "no complete checkpoint" in res.stderr


def test_a_dataset_larger_than_its_file_is_damage(earlier, run_dem2d, tmp_path):
    """2^61 doubles in a 200 kB file (before: a size that wrapped to 0, heap overflow)."""
    run = copy_run(earlier, tmp_path)
    with sumblock.edit(ckpt(run)) as h:
        h.create_dataset("zzz", shape=(2**61,), dtype="f8", chunks=(1024,))
    res = resume(run_dem2d, tmp_path)
    assert res.returncode == 2 and "is damaged or incomplete" in res.stderr, res.stderr
    res = start_from(run_dem2d, tmp_path, ckpt(run))
    assert res.returncode == 2 and "a dem2d checkpoint that is damaged" in res.stderr, res.stderr


def test_a_full_contact_table_is_refused_not_probed_forever(earlier, run_dem2d, tmp_path):
    """Two slots, both used (before: --resume spun at 100 % CPU, deaf to SIGTERM)."""
    run = copy_run(earlier, tmp_path)
    with sumblock.edit(ckpt(run)) as h:
        replace(h, "contacts/a", np.array([1000, 1001], dtype=np.int64))
        replace(h, "contacts/b", np.array([2000, 2001], dtype=np.int64))
        replace(h, "contacts/fs", np.array([1.0, 1.0]))
        replace(h, "contacts/ks", np.array([1.0, 1.0]))
    res = resume(run_dem2d, tmp_path)
    assert res.returncode == 2 and "the saved contact table holds 2 contacts in 2 slots" in res.stderr, res.stderr


@pytest.mark.parametrize("field, value, message", [
    ("id", 2**63 - 1, "has a motion, id (0 .. 2^62)"),
    ("radius", -0.04, "radius (> 0)"),
    ("radius", 0.0, "radius (> 0)"),
    ("x", np.nan, "a position, velocity or spin (finite)"),
    ("motion", 7, "has a motion"),
])
def test_particles_from_a_snapshot_are_checked(field, value, message, earlier, run_dem2d, tmp_path):
    """(before: a negative radius ran with wrong physics; a huge id overflowed the counter)"""
    run = copy_run(earlier, tmp_path)
    with sumblock.edit(snap(run)) as h:
        h[f"particles/{field}"][0] = value
    res = start_from(run_dem2d, tmp_path, snap(run))
    assert res.returncode == 2 and message in res.stderr, res.stderr


def test_an_id_counter_beyond_the_limit_is_refused(earlier, run_dem2d, tmp_path):
    run = copy_run(earlier, tmp_path)
    set_attr(snap(run), "next_id", np.int64(2**63 - 1))
    res = start_from(run_dem2d, tmp_path, snap(run))
    assert res.returncode == 2 and "its id counter 9223372036854775807 is beyond 2^62 + 1" in res.stderr, res.stderr


@pytest.mark.parametrize("field, value", [("particles/material", 9), ("particles/id", 10**6),
                                          ("particles/layer", 3), ("neighbours/x0", np.nan)])
def test_particles_of_a_checkpoint_are_checked_on_resume(field, value, earlier, run_dem2d, tmp_path):
    run = copy_run(earlier, tmp_path)
    with sumblock.edit(ckpt(run)) as h:
        h[field][0] = value
    res = resume(run_dem2d, tmp_path)
    assert res.returncode == 2 and ("the saved particles:" in res.stderr or "list build" in res.stderr), res.stderr


def test_an_id_of_unsigned_type_is_not_taken_for_one(earlier, run_dem2d, tmp_path):
    run = copy_run(earlier, tmp_path)
    with sumblock.edit(snap(run)) as h:
        replace(h, "particles/id", h["particles/id"][()].astype(np.uint64))
    res = start_from(run_dem2d, tmp_path, snap(run))
    assert res.returncode == 2 and "cannot be read whole" in res.stderr, res.stderr


def test_a_missing_array_of_a_checkpoint_is_named_at_the_from_key(earlier, run_dem2d, tmp_path):
    """The reason is one counted error at [particles] from, not a bare message."""
    run = copy_run(earlier, tmp_path)
    with sumblock.edit(ckpt(run)) as h:
        replace(h, "particles/x", np.zeros((2, 2)))
    res = start_from(run_dem2d, tmp_path, "run")
    lines = res.stderr.splitlines()
    assert res.returncode == 2
    assert any(":  [particles] from:" not in line and "[particles] from:" in line and
               "particles/x is missing or not a one-dimensional array" in line for line in lines), res.stderr
    assert lines[-1] == "dem2d: 1 error in the input; nothing was run"


def test_prescribed_disks_without_their_group_are_refused(earlier, run_dem2d, tmp_path):
    """The new configuration has no [group.probe]: nothing would say how they move."""
    copy_run(earlier, tmp_path)
    (tmp_path / "from.ini").write_text(FROM.format(source="run").replace("[group.probe]\nmotion = prescribed\n"
                                                                         "vy = -0.1\n", ""))
    res = run_dem2d(["from.ini", "-o", "new"], cwd=tmp_path)
    assert res.returncode == 2
    assert "the earlier run's disks of group probe are prescribed" in res.stderr, res.stderr


def test_stop_ratio_ends_with_the_state_of_a_run_told_to_stop_there(run_dem2d, tmp_path):
    """The stop falls between log steps: the run ends one step later, and its
    checkpoint is, array for array, that of the same run with steps set to
    that step (before: forces recomputed after the step changed the contact
    damping and doubled the stiffness sums)."""
    (tmp_path / "a.ini").write_text(RUN.format(steps=60000, extra="stop_ratio = 1e-3").replace(
        "[group.probe]\nmotion = prescribed\nvy = -0.1\n", "[group.probe]\nmotion = fixed\n"))
    res = run_dem2d(["a.ini", "-o", "a"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "the run ends at the next step, with its energies" in res.stderr
    stop = int(io.read_energy(tmp_path / "a")["step"][-1])
    assert stop % 1000 != 0
    (tmp_path / "b.ini").write_text((tmp_path / "a.ini").read_text().replace("steps = 60000", f"steps = {stop}")
                                    .replace("stop_ratio = 1e-3", ""))
    assert run_dem2d(["b.ini", "-o", "b", "--quiet"], cwd=tmp_path).returncode == 0
    with h5py.File(ckpt(tmp_path / "a"), "r") as ha, h5py.File(ckpt(tmp_path / "b"), "r") as hb:
        names = []
        # all but the configuration, which differs by the stop_ratio key
        ha.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) and n != "config" else None)
        assert "particles/fdx" in names and "walls/floor/stress" in names
        for n in names:
            np.testing.assert_array_equal(ha[n][()], hb[n][()], err_msg=n)


def test_many_copies_of_one_row_are_counted_in_linear_time(run_dem2d, tmp_path):
    """5000 free disks on one centre: the first pair is the error (the grid
    check stops there, issue 12; 60 000 rows took 4.6 s before)."""
    (tmp_path / "p.csv").write_text("x,y,radius,material\n" + "0.5,1,0.03,quartz\n" * 5000)
    (tmp_path / "c.ini").write_text(FROM.format(source="x").replace("from = x", "file = p.csv")
                                    .replace("[group.probe]\nmotion = prescribed\nvy = -0.1\n", ""))
    res = run_dem2d(["c.ini", "-o", "new", "--check"], cwd=tmp_path, timeout=60)
    assert res.returncode == 2
    assert "p.csv:3: the disk at (0.5, 1) has the same centre as the disk of line 2" in res.stderr
    assert res.stderr.splitlines()[-1] == "dem2d: 1 error in the input; nothing was run"
