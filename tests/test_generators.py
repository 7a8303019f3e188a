"""The particle generators and motion kinds: lattice counts and spacing,
non-overlapping random fills, random velocities with the exact mean kinetic
energy and zero momentum, repeatable with the same seed; fixed disks never
move, prescribed disks keep their velocity exactly."""
import numpy as np
import pytest

from dem2d_analysis.io import list_snapshots, read_energy, read_snapshot

SQ3 = np.sqrt(3.0)


def config(domain, blocks, steps=0, dt=0.1, materials=None, extra=""):
    mats = materials or "[material.a]\ndensity = 1000\ngamma = 0.078\ncutoff_factor = 2\n"
    return f"[run]\nsteps = {steps}\ndt = {dt}\nseed = 7\n\n[domain]\n{domain}\n\n{mats}\n{blocks}\n{extra}"


def run(run_dem2d, tmp_path, text, *args, name="out"):
    (tmp_path / f"{name}.ini").write_text(text)
    res = run_dem2d([f"{name}.ini", "-o", name, "--quiet", *args], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return [read_snapshot(s) for s in list_snapshots(tmp_path / name)]


def particles(snap):
    return snap.particles


def test_hex_lattice_fills_a_periodic_box(run_dem2d, tmp_path):
    a, nx, ny = 1.1, 12, 8
    dom = f"xmin = 0\nxmax = {nx * a!r}\nymin = 0\nymax = {float(ny * a * SQ3 / 2)!r}\nperiodic_x = true\nperiodic_y = true"
    p = particles(run(run_dem2d, tmp_path, config(dom, f"[particles.h]\ngenerator = hex\nmaterial = a\n"
                                                       f"radius = 0.5\nspacing = {a}\n"))[0])
    x, y = p["x"], p["y"]
    assert len(x) == nx * ny
    dx = x[:, None] - x[None, :]
    dy = y[:, None] - y[None, :]
    dx -= nx * a * np.round(dx / (nx * a))
    dy -= ny * a * SQ3 / 2 * np.round(dy / (ny * a * SQ3 / 2))
    d = np.hypot(dx, dy) + np.eye(len(x)) * 1e9
    # every disk has exactly six neighbours at the lattice constant, none closer
    np.testing.assert_allclose(d.min(axis=1), a, rtol=1e-12)
    assert np.all(np.sum(np.abs(d - a) < 1e-9, axis=1) == 6)


def test_hex_lattice_between_walls_stays_inside(run_dem2d, tmp_path):
    dom = "xmin = 0\nxmax = 10\nymin = 0\nymax = 5\nwall_stiffness = 10"
    p = particles(run(run_dem2d, tmp_path, config(dom, "[particles.h]\ngenerator = hex\nmaterial = a\nradius = 0.5\n"))[0])
    # rows at y = 0.5 + j sqrt(3)/2 up to 4.5; 10 disks in even rows, 9 in odd rows
    rows = int(np.floor((5 - 1) / (SQ3 / 2))) + 1
    assert len(p["x"]) == sum(10 if j % 2 == 0 else 9 for j in range(rows))
    assert p["x"].min() >= 0.5 - 1e-12 and p["x"].max() <= 9.5 + 1e-12
    # touching disks and walls: no overlap beyond rounding of the positions
    e = read_energy(tmp_path / "out")
    assert e["spring"][0] < 1e-25 * abs(e["mie"][0])


def random_fill(seed_args=()):
    dom = "xmin = 0\nxmax = 20\nymin = 0\nymax = 10\nperiodic_x = true\nwall_stiffness = 10"
    blocks = ("[particles.r]\ngenerator = random\nmaterial = a\nradius_min = 0.1\nradius_max = 0.4\ncount = 300\n"
              "kinetic_energy = 0.02\n\n[particles.s]\ngenerator = random\nmaterial = a\nradius_min = 0.05\n"
              "radius_max = 0.05\ncount = 200\nxmin = 5\nxmax = 8\n")
    return config(dom, blocks)


def test_random_fill_has_no_overlap_and_exact_kinetic_energy(run_dem2d, tmp_path):
    p = particles(run(run_dem2d, tmp_path, random_fill())[0])
    x, y, r = p["x"], p["y"], p["radius"]
    assert len(x) == 500
    dx = x[:, None] - x[None, :]
    dx -= 20 * np.round(dx / 20)
    d = np.hypot(dx, y[:, None] - y[None, :]) - (r[:, None] + r[None, :]) + np.eye(500) * 1e9
    assert d.min() >= 0, "random fill overlaps"
    big = np.arange(500) < 300
    assert np.all((r[big] >= 0.1) & (r[big] <= 0.4)) and np.all(r[~big] == 0.05)
    assert np.all(y - r >= 0) and np.all(y + r <= 10)
    assert np.all((x[~big] >= 5.05 - 1e-12) & (x[~big] <= 7.95 + 1e-12))
    m = 1000 * np.pi * r ** 2
    ke = 0.5 * m * (p["vx"] ** 2 + p["vy"] ** 2)
    np.testing.assert_allclose(ke[big].mean(), 0.02, rtol=1e-12)
    scale = np.sum(m[big] * np.hypot(p["vx"][big], p["vy"][big]))
    assert abs(np.sum(m[big] * p["vx"][big])) < 1e-13 * scale
    assert abs(np.sum(m[big] * p["vy"][big])) < 1e-13 * scale
    assert np.all(p["vx"][~big] == 0)


def test_same_seed_same_system(run_dem2d, tmp_path):
    a = particles(run(run_dem2d, tmp_path, random_fill(), name="a")[0])
    b = particles(run(run_dem2d, tmp_path, random_fill(), name="b")[0])
    c = particles(run(run_dem2d, tmp_path, random_fill(), "--set", "run.seed=8", name="c")[0])
    for k in ("x", "y", "radius", "vx", "vy"):
        np.testing.assert_array_equal(a[k], b[k])
    assert not np.array_equal(a["x"], c["x"])


def test_fixed_and_prescribed_motion(run_dem2d, tmp_path):
    (tmp_path / "p.csv").write_text("x,y,radius,material,vx,vy,motion\n"
                                    "2,5,0.5,a,0,0,fixed\n"
                                    "3.2,5,0.5,a,0.01,-0.002,prescribed\n"
                                    "4.3,5,0.5,a,0,0,free\n"
                                    "10,5,0.5,a,0.003,0.001,free\n")
    dom = "xmin = 0\nxmax = 20\nymin = 0\nymax = 10\nwall_stiffness = 10"
    snaps = run(run_dem2d, tmp_path, config(dom, "[particles]\nfile = p.csv\n", steps=400, dt=0.05,
                                            extra="[output]\nsnapshot_every = 200\n"))
    assert [s.step for s in snaps] == [0, 200, 400]
    p0, p1 = particles(snaps[0]), particles(snaps[-1])
    t = 400 * 0.05
    # fixed: never moves, although the prescribed disk pulls on it
    assert p1["x"][0] == 2 and p1["y"][0] == 5 and p1["vx"][0] == 0
    assert p0["fx"][0] != 0
    # prescribed: keeps its velocity, drifts by v t (to rounding)
    assert p1["vx"][1] == 0.01 and p1["vy"][1] == -0.002
    np.testing.assert_allclose([p1["x"][1], p1["y"][1]], [3.2 + 0.01 * t, 5 - 0.002 * t], rtol=1e-13)
    # free and attracted: it has moved towards the others
    assert p1["vx"][2] != 0
    # free and alone (beyond every cutoff): ballistic
    np.testing.assert_allclose([p1["x"][3], p1["y"][3]], [10 + 0.003 * t, 5 + 0.001 * t], rtol=1e-13)
