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
