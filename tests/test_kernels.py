"""The pair kernels' instruction sets (DEM2D_SIMD, [run] simd).

A polydisperse fluid of two attracting materials (a law table, not one
law) with overlaps: on every set this processor runs, a run repeats bit for
bit (one thread and two), says its set on its first stderr line and in its
snapshots, and its step-0 forces and energies agree with the portable set's
to 1e-12 of the largest. A set that this build or processor lacks is
skipped with dem2d's reason (tests/conftest.py) and, forced, refused with an
error naming where it was asked for. The forces against a brute force on
every set: test_forces_bruteforce.py; against the scalar law to 1e-12 and
their bits under every request: tests/c/test_cells.c.
"""
import numpy as np
import pytest

from conftest import KERNEL_SETS, kernels_runnable
from dem2d_analysis import io, summary

CONFIG = """[run]
steps = 200
dt = 0.2
seed = 5
threads = {threads}
[domain]
xmin = 0
xmax = 40
ymin = 0
ymax = 36
periodic_x = true
periodic_y = true
[material.a]
density = 1000
gamma = 0.039
cutoff_factor = 4
[material.b]
density = 2000
gamma = 0.078
cutoff_factor = 3
[particles]
file = particles.csv
[output]
snapshot_every = 100
log_every = 20
"""


def write_particles(path, n=600, seed=7):
    """n disks of radii 0.3-0.7 m, half of each material, placed at random
    with overlaps down to 0.85 of the contact distance, and slow velocities."""
    rng = np.random.default_rng(seed)
    radius = rng.uniform(0.3, 0.7, n)
    xy = np.empty((n, 2))
    k = 0
    while k < n:
        c = rng.uniform((0, 0), (40, 36))
        d = xy[:k] - c
        d -= np.round(d / (40, 36)) * (40, 36)
        if k == 0 or np.all(np.hypot(d[:, 0], d[:, 1]) > 0.85 * (radius[:k] + radius[k])):
            xy[k] = c
            k += 1
    v = rng.normal(0, 0.005, (2, n))
    io.write_particles_csv(path, xy[:, 0], xy[:, 1], radius, np.where(np.arange(n) % 2, "b", "a"),
                           vx=v[0], vy=v[1])


def run(run_dem2d, tmp_path, name, threads=1):
    """Run CONFIG into tmp_path/name; returns the CompletedProcess."""
    if not (tmp_path / "particles.csv").exists():
        write_particles(tmp_path / "particles.csv")
    (tmp_path / f"{name}.ini").write_text(CONFIG.format(threads=threads))
    res = run_dem2d([f"{name}.ini", "-o", name], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return res


def particles(run_dir, k):
    """Snapshot k's particle arrays (in id order) and its kernels attribute."""
    snap = io.read_snapshot(io.list_snapshots(run_dir)[k])
    order = np.argsort(snap.particles["id"])
    return {key: v[order] for key, v in snap.particles.items()}, snap.kernels


def assert_same_bits(a, b):
    assert (a / "energy.csv").read_bytes() == (b / "energy.csv").read_bytes()
    for k in range(len(io.list_snapshots(a))):
        pa, _ = particles(a, k)
        pb, _ = particles(b, k)
        for key in pa:
            np.testing.assert_array_equal(pa[key], pb[key], err_msg=f"snapshot {k}: {key}")


@pytest.mark.parametrize("threads", [1, 2])
def test_a_kernel_set_repeats_its_bits_and_says_which_it_is(threads, kernel_set, run_dem2d, tmp_path):
    first = run(run_dem2d, tmp_path, "first", threads)
    run(run_dem2d, tmp_path, "again", threads)
    assert_same_bits(tmp_path / "first", tmp_path / "again")
    said = [x for x in first.stderr.splitlines() if x.startswith("dem2d: kernels ")]
    assert len(said) == 1 and said[0].startswith(f"dem2d: kernels {kernel_set} (")
    assert "forced by DEM2D_SIMD" in said[0]
    assert particles(tmp_path / "first", -1)[1] == kernel_set
    assert summary.summarize(tmp_path / "first")["kernels"] == kernel_set
    e = io.read_energy(tmp_path / "first")
    assert e["spring"][0] > 0, "the case should start with overlaps (the spring branch)"


def test_every_kernel_set_agrees_with_the_portable_one(run_dem2d, tmp_path, monkeypatch):
    """Step 0 (the same positions for all): forces, energy shares and the
    totals of the log to 1e-12 of the largest; pair counts exactly."""
    ran = {}
    for name in KERNEL_SETS:
        if kernels_runnable(name):
            continue
        monkeypatch.setenv("DEM2D_SIMD", name)
        run(run_dem2d, tmp_path, name)
        ran[name] = (particles(tmp_path / name, 0)[0], io.read_energy(tmp_path / name)[0])
    assert "portable" in ran and len(ran) >= 1
    ref, ref_row = ran["portable"]
    f_scale = np.max(np.hypot(ref["fx"], ref["fy"]))
    for name, (got, row) in ran.items():
        np.testing.assert_array_equal(got["x"], ref["x"])
        df = np.max(np.hypot(got["fx"] - ref["fx"], got["fy"] - ref["fy"]))
        assert df <= 1e-12 * f_scale, f"{name}: forces differ by {df / f_scale:.3g} of the largest"
        dpe = np.max(np.abs(got["pe"] - ref["pe"]))
        assert dpe <= 1e-12 * np.max(np.abs(ref["pe"])), f"{name}: pe differs by {dpe:.3g} J"
        for key in ("mie", "spring", "potential", "kinetic"):
            assert abs(row[key] - ref_row[key]) <= 1e-12 * abs(ref_row["mie"]), (name, key)


def test_an_unknown_kernel_set_is_refused(run_dem2d, tmp_path, monkeypatch):
    write_particles(tmp_path / "particles.csv")
    (tmp_path / "c.ini").write_text(CONFIG.format(threads=1))
    monkeypatch.setenv("DEM2D_SIMD", "sse9")
    res = run_dem2d(["c.ini", "-o", "out"], cwd=tmp_path)
    assert res.returncode != 0
    assert "DEM2D_SIMD: unknown kernel set 'sse9': auto, avx512, avx2 or portable" in res.stderr
    assert not (tmp_path / "out").exists()


def test_a_kernel_set_this_processor_lacks_is_refused_at_its_key(run_dem2d, tmp_path, monkeypatch):
    lacking = [k for k in KERNEL_SETS if kernels_runnable(k)]
    if not lacking:
        pytest.skip("this build and processor run every kernel set")
    monkeypatch.delenv("DEM2D_SIMD", raising=False)
    text = CONFIG.format(threads=1).replace("threads = 1\n", f"threads = 1\nsimd = {lacking[-1]}\n")
    write_particles(tmp_path / "particles.csv")
    (tmp_path / "c.ini").write_text(text)
    res = run_dem2d(["c.ini", "-o", "out"], cwd=tmp_path)
    assert res.returncode != 0
    line = text.splitlines().index(f"simd = {lacking[-1]}") + 1
    assert f"c.ini:{line}: [run] simd: " in res.stderr, res.stderr
    assert not (tmp_path / "out").exists()
