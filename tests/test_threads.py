"""OpenMP threads: the same thread count repeats bit for bit; a system on one
cell grid gives the same bits on any thread count, and one with size classes
the same trajectory to rounding (docs/model.md, neighbour search)."""
from pathlib import Path

import numpy as np

from dem2d_analysis.io import list_snapshots, read_energy, read_snapshot

REPO = Path(__file__).resolve().parent.parent
# the melt of configs/melt.ini, twice as wide (2080 disks), 300 steps
ARGS = ["--quiet", "--set", "run.steps=300", "--set", "domain.xmax=84", "--set", "output.snapshot_every=0",
        "--set", "output.log_every=50"]


def run_config(run_dem2d, tmp_path, name, config, *args):
    """Run config into tmp_path/name; return the last snapshot's particles and the energy log."""
    res = run_dem2d([config, "-o", name, *args], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return read_snapshot(list_snapshots(tmp_path / name)[-1]).particles, read_energy(tmp_path / name)


def run(run_dem2d, tmp_path, name, threads):
    return run_config(run_dem2d, tmp_path, name, REPO / "configs" / "melt.ini", *ARGS,
                      "--set", f"run.threads={threads}")


def test_same_thread_count_is_bit_identical(run_dem2d, tmp_path):
    a, ea = run(run_dem2d, tmp_path, "a", 2)
    b, eb = run(run_dem2d, tmp_path, "b", 2)
    assert len(a["x"]) == 2080
    for key in ("x", "y", "vx", "vy", "fx", "fy", "pe"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    np.testing.assert_array_equal(ea["total"], eb["total"])


def assert_same_bits(a, b, ea, eb, keys=("x", "y", "vx", "vy", "fx", "fy", "pe")):
    for key in keys:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    for key in ea.dtype.names:
        np.testing.assert_array_equal(ea[key], eb[key], err_msg=key)


def test_one_grid_gives_the_same_bits_on_any_thread_count(run_dem2d, tmp_path):
    one, e1 = run(run_dem2d, tmp_path, "one", 1)
    for threads in (2, 3):
        other, e = run(run_dem2d, tmp_path, f"t{threads}", threads)
        assert_same_bits(one, other, e1, e)


def test_damped_lattice_gives_the_same_bits_on_any_thread_count(run_dem2d, tmp_path):
    # 12 480 disks with local damping: the kick's dissipation sums run on the threads too
    args = ["--quiet", "--set", "run.steps=40", "--set", "domain.xmax=504", "--set", "output.snapshot_every=0",
            "--set", "output.log_every=10", "--set", "material.fluid.local_damping=0.2"]
    res = {}
    for threads in (1, 2, 3):
        res[threads] = run_config(run_dem2d, tmp_path, f"t{threads}", REPO / "configs" / "melt.ini", *args,
                                  "--set", f"run.threads={threads}")
    one, e1 = res[1]
    assert len(one["x"]) == 12480 and e1["dissipated_local"][-1] > 0
    for threads in (2, 3):
        assert_same_bits(one, res[threads][0], e1, res[threads][1])


# grains with hydrate disks ten times smaller: size classes (a grid each),
# frictional contacts with history, the vectorised kick with contact damping
MIX = """\
[run]
steps = 200
dt = 0.002
seed = 5
threads = {threads}
max_overlap = 0

[domain]
xmin = 0.0
xmax = 12.0
ymin = 0.0
ymax = 12.0
periodic_x = true
periodic_y = true

[material.grain]
density = 2650.0
attraction = false
kn = 100000.0
ks = 50000.0
friction = 0.3
normal_damping = 0.1

[material.hydrate]
density = 920.0
gamma = 0.078
cutoff_factor = 3.0

[particles.grains]
generator = random
material = grain
radius_min = 0.4
radius_max = 0.6
count = 60
kinetic_energy = 0.5

[particles.hydrate]
generator = random
material = hydrate
radius_min = 0.045
radius_max = 0.055
count = 2500
kinetic_energy = 0.002

[output]
snapshot_every = 0
log_every = 50
"""


def run_mix(run_dem2d, tmp_path, name, threads):
    (tmp_path / f"{name}.ini").write_text(MIX.format(threads=threads))
    return run_config(run_dem2d, tmp_path, name, tmp_path / f"{name}.ini", "--quiet")


def test_grains_with_hydrate_same_thread_count_is_bit_identical(run_dem2d, tmp_path):
    a, ea = run_mix(run_dem2d, tmp_path, "a", 2)
    b, eb = run_mix(run_dem2d, tmp_path, "b", 2)
    assert len(a["x"]) == 2560
    # contacts act: grains turn, the contact damping and friction dissipate
    assert np.abs(a["omega"]).max() > 0
    assert ea["dissipated_contact"][-1] > 0 and ea["dissipated_slip"][-1] > 0
    for key in ("x", "y", "vx", "vy", "fx", "fy", "omega"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    np.testing.assert_array_equal(ea["total"], eb["total"])


def test_grains_with_hydrate_other_thread_counts_agree_to_rounding(run_dem2d, tmp_path):
    one, e1 = run_mix(run_dem2d, tmp_path, "one", 1)
    two, e2 = run_mix(run_dem2d, tmp_path, "two", 2)
    np.testing.assert_array_equal(one["id"], two["id"])
    np.testing.assert_allclose(two["x"], one["x"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(two["vx"], one["vx"], rtol=0, atol=1e-9 * np.abs(one["vx"]).max())
    np.testing.assert_allclose(e2["total"], e1["total"], rtol=1e-10)


def contact_table(run_dir):
    """The contact history of the run's last checkpoint: its slots (contacts/a, b, fs, ks) and cur_cap."""
    import h5py
    path = sorted((Path(run_dir) / "checkpoints").glob("ckpt_*.h5"))[-1]
    with h5py.File(path, "r") as h:
        return {k: h[f"contacts/{k}"][()] for k in ("a", "b", "fs", "ks", "cur_cap")}


def assert_same_table(a, b):
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=f"contacts/{key}")


# frictional grains on one cell grid (coloured bands): a dense random pack
# (area fraction 0.84, 1688 disks) shaken, its contacts sliding and damped,
# their shear history carried from step to step
GRAINS = """\
[run]
steps = 300
dt = 0.002
seed = 7
threads = {threads}
max_overlap = 0

[domain]
xmin = 0.0
xmax = 40.0
ymin = 0.0
ymax = 40.0
periodic_x = true
periodic_y = true

[material.grain]
density = 2650.0
attraction = false
kn = 100000.0
ks = 50000.0
friction = 0.3
normal_damping = 0.1

[particles.grains]
generator = expand
material = grain
radius_min = 0.4
radius_max = 0.6
area_fraction = 0.84
kinetic_energy = 0.5

[output]
snapshot_every = 100
log_every = 50
"""

CONTACT_KEYS = ("x", "y", "vx", "vy", "omega", "fx", "fy", "pe")


def run_text(run_dem2d, tmp_path, name, text):
    (tmp_path / f"{name}.ini").write_text(text)
    return run_config(run_dem2d, tmp_path, name, tmp_path / f"{name}.ini", "--quiet")


def test_frictional_grains_give_the_same_bits_on_any_thread_count(run_dem2d, tmp_path):
    res = {t: run_text(run_dem2d, tmp_path, f"t{t}", GRAINS.format(threads=t)) for t in (1, 2, 3)}
    one, e1 = res[1]
    assert len(one["x"]) == 1688
    # the contacts act: the grains turn, slide and are damped, shear springs hold energy
    assert np.abs(one["omega"]).max() > 0 and e1["shear"][-1] > 0
    assert e1["dissipated_contact"][-1] > 0 and e1["dissipated_slip"][-1] > 0
    table = contact_table(tmp_path / "t1")
    assert np.count_nonzero(table["a"] != table["b"]) > 1000
    for t in (2, 3):
        other, e = res[t]
        assert_same_bits(one, other, e1, e, keys=CONTACT_KEYS)
        assert_same_table(table, contact_table(tmp_path / f"t{t}"))
        # every snapshot, not only the last
        for s1, s in zip(list_snapshots(tmp_path / "t1"), list_snapshots(tmp_path / f"t{t}"), strict=True):
            a, b = read_snapshot(s1).particles, read_snapshot(s).particles
            for key in CONTACT_KEYS:
                np.testing.assert_array_equal(a[key], b[key], err_msg=f"{Path(s).name} {key}")


# grains with hydrate disks 30 times smaller (the radius ratio of docs/model.md §13,
# as bench/lammps_compare.py --mix): size classes, the grains' contact rows
# all in the last block; the hydrate slides on the grains with friction of
# its own (a grain-hydrate shear history)
MIX30 = MIX.replace("radius_min = 0.045\nradius_max = 0.055\ncount = 2500\nkinetic_energy = 0.002",
                    "radius_min = 0.0158\nradius_max = 0.0175\ncount = 20000\nkinetic_energy = 0.02").replace(
    "[particles.grains]", "[pair.grain.hydrate]\nks = 300.0\nfriction = 0.2\n\n[particles.grains]")


def test_grains_with_hydrate_30_times_smaller_repeat_and_agree_with_one_thread(run_dem2d, tmp_path):
    assert "count = 20000" in MIX30 and "[pair.grain.hydrate]" in MIX30
    one, e1 = run_text(run_dem2d, tmp_path, "one", MIX30.format(threads=1))
    assert len(one["x"]) == 20060
    assert np.abs(one["omega"]).max() > 0 and e1["dissipated_slip"][-1] > 0 and e1["shear"][-1] > 0
    for t in (2, 3):
        a, ea = run_text(run_dem2d, tmp_path, f"t{t}", MIX30.format(threads=t))
        b, eb = run_text(run_dem2d, tmp_path, f"t{t}b", MIX30.format(threads=t))
        assert_same_bits(a, b, ea, eb, keys=CONTACT_KEYS)
        assert_same_table(contact_table(tmp_path / f"t{t}"), contact_table(tmp_path / f"t{t}b"))
        np.testing.assert_array_equal(a["id"], one["id"])
        for key in CONTACT_KEYS:
            np.testing.assert_allclose(a[key], one[key], rtol=0, atol=1e-12 * np.abs(one[key]).max(), err_msg=key)
        for key in ("total", "kinetic", "potential", "spring", "shear", "dissipated_contact", "dissipated_slip",
                    "p_xx", "p_yy", "p_xy"):
            np.testing.assert_allclose(ea[key], e1[key], rtol=0, atol=1e-12 * np.abs(e1[key]).max(), err_msg=key)


def test_a_runtime_that_gives_fewer_threads_than_asked_skips_no_rows(run_dem2d, tmp_path, monkeypatch):
    """threads = 3 with the OpenMP runtime limited to one thread
    (OMP_THREAD_LIMIT, as a cluster's environment may set it): the lists
    are built for three blocks, each of which one thread then takes in
    turn, with the bits of three threads (Mie and contact loops alike)."""
    three, e3 = run_text(run_dem2d, tmp_path, "three", MIX30.format(threads=3))
    monkeypatch.setenv("OMP_THREAD_LIMIT", "1")
    limited, el = run_text(run_dem2d, tmp_path, "limited", MIX30.format(threads=3))
    assert_same_bits(three, limited, e3, el, keys=CONTACT_KEYS)
    assert_same_table(contact_table(tmp_path / "three"), contact_table(tmp_path / "limited"))
