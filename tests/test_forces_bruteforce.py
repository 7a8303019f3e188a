"""dem2d's forces and energies against an O(N^2) numpy brute force.

300 polydisperse disks (radius ratio 3) of two materials with a [pair.a.b]
override, some overlapping each other, some fixed or prescribed, a few thrown
at the walls, run for STEPS steps. Pairs of two fixed disks, and fixed disks
against the edges, are not computed (neither side moves). In the snapshots of step 0 and of the last
step (when the thrown disks are in the walls) the per-particle force (fx, fy)
and energy share (pe), and in energy.csv the totals (mie, spring, potential,
kinetic, px, py) must match the brute force of the snapshot's own
positions to 1e-10 relative, on every kernel set the processor runs
(DEM2D_SIMD; the others are skipped with the reason). The brute force uses minimum images on periodic
edges, the pair law of dem2d_analysis.mie (checked against analytic values
in test_analysis.py) and walls F = wall_stiffness * overlap.
"""
import numpy as np
import pytest
from numpy.testing import assert_allclose

from dem2d_analysis import io, mie

N = 300
DOMAIN = dict(xmin=-30.0, xmax=30.0, ymin=0.0, ymax=50.0)
WALL_K = 5.0          # N/m
WALL_SPEED = 0.1      # m/s of the disks thrown at the walls
STEPS, DT = 10, 0.1   # 1 s: they reach about 0.1 m into the walls
RMIN, RMAX = 0.5, 1.5  # m, ratio 3
MATERIALS = {
    "a": dict(density=1000.0, gamma=0.039, correction=0.8, cutoff_factor=4.0,
              stiffness_factor=4.0),
    "b": dict(density=2500.0, gamma=0.078, correction=1 / 1.25,
              cutoff_factor=3.0, stiffness_factor=2.0),
}
PAIR_AB = dict(gamma=0.05, cutoff_factor=5.0)   # correction, stiffness mixed
TOL = 1e-10

CASES = {   # name: (periodic_x, periodic_y, energy_shift of material a)
    "periodic_x_walls_y": (True, False, False),
    "fully_periodic": (True, True, False),
    "walls_all_round": (False, False, False),
    "periodic_x_walls_y_shift": (True, False, True),
    "fully_periodic_shift": (True, True, True),
}


def min_image(d, length, periodic):
    return d - length * np.round(d / length) if periodic else d


def make_particles(rng, periodic_x, periodic_y):
    """Random sequential placement allowing overlaps down to 0.85 sigma.

    Disks lie wholly inside the walls (dem2d refuses others); the first 16
    start 0.02 r from a wall and fly into it at WALL_SPEED.
    """
    lx = DOMAIN["xmax"] - DOMAIN["xmin"]
    ly = DOMAIN["ymax"] - DOMAIN["ymin"]
    radius = rng.uniform(RMIN, RMAX, N)
    radius[:2] = RMIN, RMAX
    x, y = np.empty(N), np.empty(N)
    v = rng.normal(0.0, 0.01, (3, N))
    placed = 0
    while placed < N:
        r = radius[placed]
        lo_x, hi_x = DOMAIN["xmin"], DOMAIN["xmax"]
        lo_y, hi_y = DOMAIN["ymin"], DOMAIN["ymax"]
        if not periodic_x:
            lo_x, hi_x = lo_x + 1.01 * r, hi_x - 1.01 * r
        if not periodic_y:
            lo_y, hi_y = lo_y + 1.01 * r, hi_y - 1.01 * r
        cx, cy = rng.uniform(lo_x, hi_x), rng.uniform(lo_y, hi_y)
        side = placed % 4 if placed < 16 else None
        if side == 0 and not periodic_y:
            cy, v[1, placed] = DOMAIN["ymin"] + 1.02 * r, -WALL_SPEED
        elif side == 1 and not periodic_y:
            cy, v[1, placed] = DOMAIN["ymax"] - 1.02 * r, WALL_SPEED
        elif side == 2 and not periodic_x:
            cx, v[0, placed] = DOMAIN["xmin"] + 1.02 * r, -WALL_SPEED
        elif side == 3 and not periodic_x:
            cx, v[0, placed] = DOMAIN["xmax"] - 1.02 * r, WALL_SPEED
        dx = min_image(cx - x[:placed], lx, periodic_x)
        dy = min_image(cy - y[:placed], ly, periodic_y)
        if np.all(np.hypot(dx, dy) >= 0.85 * (r + radius[:placed])):
            x[placed], y[placed] = cx, cy
            placed += 1
    material = np.where(rng.random(N) < 0.4, "b", "a")
    motion = np.full(N, "free", dtype=object)
    motion[16 + rng.choice(N - 16, 12, replace=False)] = "fixed"
    motion[16 + np.flatnonzero(motion[16:] == "free")[:4]] = "prescribed"
    return dict(x=x, y=y, radius=radius, material=material, vx=v[0], vy=v[1],
                omega=v[2] / radius, motion=motion)


def brute_force(p, periodic_x, periodic_y, shift):
    """Forces [N], pe [J] per particle and total mie, spring energies [J]."""
    lx = DOMAIN["xmax"] - DOMAIN["xmin"]
    ly = DOMAIN["ymax"] - DOMAIN["ymin"]
    names = sorted(MATERIALS)
    mats = {k: dict(v, energy_shift=shift and k == "a")
            for k, v in MATERIALS.items()}
    law = {(a, b): mie.pair_parameters(mats[a], mats[b],
                                       PAIR_AB if {a, b} == {"a", "b"} else None)
           for a in names for b in names}

    def table(key):
        m = np.array([[law[a, b][key] for b in names] for a in names])
        idx = np.searchsorted(names, p["material"])
        return m[idx[:, None], idx[None, :]]

    dx = min_image(p["x"][:, None] - p["x"][None, :], lx, periodic_x)
    dy = min_image(p["y"][:, None] - p["y"][None, :], ly, periodic_y)
    r = np.hypot(dx, dy)
    sigma = p["radius"][:, None] + p["radius"][None, :]
    # pairs of two fixed disks are not computed (neither moves: docs/model.md)
    fixed = np.asarray(p["motion"]) == "fixed"
    other = ~np.eye(N, dtype=bool) & ~(fixed[:, None] & fixed[None, :])
    kw = dict(stiffness_factor=table("stiffness_factor"),
              cutoff_factor=table("cutoff_factor"))
    f = mie.force(r, sigma, table("g"), **kw) * other
    e_mie, e_spring = mie.energy_parts(r, sigma, table("g"),
                                       shift=table("energy_shift"), **kw)
    e_mie, e_spring = e_mie * other, e_spring * other
    f_over_r = np.divide(f, r, out=np.zeros_like(f), where=other)
    fx = np.sum(f_over_r * dx, axis=1)
    fy = np.sum(f_over_r * dy, axis=1)
    pe = 0.5 * np.sum(e_mie + e_spring, axis=1)
    mie_total, spring_total = 0.5 * e_mie.sum(), 0.5 * e_spring.sum()
    walls = [(not periodic_x, p["x"] - DOMAIN["xmin"], fx, +1),
             (not periodic_x, DOMAIN["xmax"] - p["x"], fx, -1),
             (not periodic_y, p["y"] - DOMAIN["ymin"], fy, +1),
             (not periodic_y, DOMAIN["ymax"] - p["y"], fy, -1)]
    n_wall = 0
    for active, gap, comp, sign in walls:
        if active:
            ov = np.where(fixed, 0.0, np.maximum(p["radius"] - gap, 0.0))   # fixed disks feel no edge
            comp += sign * WALL_K * ov
            pe += 0.5 * WALL_K * ov**2
            spring_total += 0.5 * WALL_K * np.sum(ov**2)
            n_wall += np.count_nonzero(ov)
    n_overlap = np.count_nonzero((r < sigma) & other) // 2
    n_fixed_pairs = np.count_nonzero((r < 4 * sigma) & fixed[:, None] & fixed[None, :]) // 2
    return dict(fx=fx, fy=fy, pe=pe, mie=mie_total, spring=spring_total,
                n_overlap=n_overlap, n_wall=n_wall, n_fixed_pairs=n_fixed_pairs)


def write_case(tmp_path, p, periodic_x, periodic_y, shift):
    io.write_particles_csv(tmp_path / "particles.csv", **p)
    mats = {f"material.{k}": dict(v, energy_shift=shift and k == "a")
            for k, v in MATERIALS.items()}
    domain = dict(DOMAIN, periodic_x=periodic_x, periodic_y=periodic_y)
    if not (periodic_x and periodic_y):
        domain["wall_stiffness"] = WALL_K
    io.write_config(tmp_path / "case.ini", {
        "run": dict(steps=STEPS, dt=DT, seed=3),
        "domain": domain,
        "output": dict(dir="out", snapshot_every=0, log_every=STEPS),
        **mats,
        "pair.a.b": PAIR_AB,
        "particles": dict(file="particles.csv"),
    })


def snapshot_particles(snap):
    """Particle arrays of a snapshot in id order, material and motion as names."""
    order = np.argsort(snap.particles["id"])
    got = {k: v[order] for k, v in snap.particles.items()}
    got["material"] = np.array(snap.materials["name"])[got["material"]]
    got["motion"] = np.array(["free", "fixed", "prescribed"])[got["motion"]]
    return got


def check_state(got, row, periodic_x, periodic_y, shift):
    """Compare one snapshot and its energy.csv row with the brute force."""
    ref = brute_force(got, periodic_x, periodic_y, shift)
    df = np.hypot(got["fx"] - ref["fx"], got["fy"] - ref["fy"])
    i = np.argmax(df)
    f_err = df[i] / np.max(np.hypot(ref["fx"], ref["fy"]))
    assert f_err < TOL, (f"force error {f_err:.3e} at particle {i}: got "
                         f"({got['fx'][i]}, {got['fy'][i]}), "
                         f"want ({ref['fx'][i]}, {ref['fy'][i]})")
    dpe = np.abs(got["pe"] - ref["pe"])
    i = np.argmax(dpe)
    pe_err = dpe[i] / np.max(np.abs(ref["pe"]))
    assert pe_err < TOL, (f"pe error {pe_err:.3e} at particle {i}: got "
                          f"{got['pe'][i]}, want {ref['pe'][i]}")

    moving = got["motion"] == "free"   # kinetic energy and momentum of the free disks
    mass = np.array([MATERIALS[m]["density"] for m in got["material"]]) \
        * np.pi * got["radius"]**2
    kinetic = np.sum((0.5 * mass * (got["vx"]**2 + got["vy"]**2)
                      + 0.25 * mass * got["radius"]**2 * got["omega"]**2)[moving])
    want = dict(mie=ref["mie"], spring=ref["spring"],
                potential=ref["mie"] + ref["spring"], kinetic=kinetic,
                total=kinetic + ref["mie"] + ref["spring"])
    for key, value in want.items():
        assert_allclose(row[key], value, rtol=TOL, err_msg=key)
    p_scale = np.sum(mass * np.hypot(got["vx"], got["vy"]))
    for key, v in (("px", got["vx"]), ("py", got["vy"])):
        assert abs(row[key] - np.sum((mass * v)[moving])) < TOL * p_scale, key
    assert_allclose(np.sum(got["pe"]), row["potential"], rtol=1e-12)
    return ref


@pytest.mark.parametrize("case", sorted(CASES))
def test_forces_match_brute_force(case, tmp_path, run_dem2d, kernel_set):
    """Step 0 and step STEPS, when the thrown disks are in the walls; on
    every kernel set this processor runs."""
    periodic_x, periodic_y, shift = CASES[case]
    rng = np.random.default_rng(sorted(CASES).index(case) + 100)
    p = make_particles(rng, periodic_x, periodic_y)
    write_case(tmp_path, p, periodic_x, periodic_y, shift)
    proc = run_dem2d(["case.ini", "-o", "out"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr

    snaps = io.list_snapshots(tmp_path / "out")
    assert [io.snapshot_step(s) for s in snaps] == [0, STEPS]
    e = io.read_energy(tmp_path / "out")
    assert list(e["step"]) == [0, STEPS] and np.all(e["n_particles"] == N)
    first = snapshot_particles(io.read_snapshot(snaps[0]))
    moving = p["motion"] != "fixed"            # ids follow the file's rows
    for k in ("x", "y", "radius"):
        assert_allclose(first[k], p[k], rtol=0, atol=1e-12 * 60, err_msg=k)
    for k in ("vx", "vy", "omega"):
        assert_allclose(first[k][moving], p[k][moving], rtol=0, atol=1e-15,
                        err_msg=k)
    assert np.all(first["material"] == p["material"])
    assert np.all(first["motion"] == p["motion"])

    ref0 = check_state(first, e[0], periodic_x, periodic_y, shift)
    assert ref0["n_overlap"] >= 10, "the configuration should have overlaps"
    assert ref0["n_fixed_pairs"] >= 1, "the configuration should have fixed disks within reach of each other"
    last = snapshot_particles(io.read_snapshot(snaps[1]))
    ref1 = check_state(last, e[1], periodic_x, periodic_y, shift)
    if not (periodic_x and periodic_y):
        assert ref1["n_wall"] >= 4, "disks should be in the walls by now"


def make_classes(rng):
    """Size classes: 30 fixed grains of material b (radius 3 m) among 270
    free disks of material a (radius 0.5-0.7 m), more than a factor 4 apart:
    the lists are built per size class, and the small disks' class, one
    material with nothing fixed, takes the one-law filter while the grains'
    class, fixed, does not."""
    lx = DOMAIN["xmax"] - DOMAIN["xmin"]
    n_big = 30
    radius = np.concatenate([np.full(n_big, 3.0), rng.uniform(0.5, 0.7, N - n_big)])
    x, y = np.empty(N), np.empty(N)
    placed = 0
    while placed < N:
        r = radius[placed]
        cx = rng.uniform(DOMAIN["xmin"], DOMAIN["xmax"])
        cy = rng.uniform(DOMAIN["ymin"] + 1.01 * r, DOMAIN["ymax"] - 1.01 * r)
        dx = min_image(cx - x[:placed], lx, True)
        dy = cy - y[:placed]
        if np.all(np.hypot(dx, dy) >= 0.9 * (r + radius[:placed])):
            x[placed], y[placed] = cx, cy
            placed += 1
    v = rng.normal(0.0, 0.01, (3, N))
    material = np.where(np.arange(N) < n_big, "b", "a")
    motion = np.where(np.arange(N) < n_big, "fixed", "free").astype(object)
    return dict(x=x, y=y, radius=radius, material=material, vx=v[0], vy=v[1], omega=v[2] / radius, motion=motion)


def test_size_classes_with_fixed_grains_match_brute_force(tmp_path, run_dem2d, kernel_set):
    """A fixed class beside a free one: the free class's fast filter lists
    the same pairs as the brute force finds, at step 0 and after STEPS."""
    rng = np.random.default_rng(7)
    p = make_classes(rng)
    write_case(tmp_path, p, True, False, False)
    proc = run_dem2d(["case.ini", "-o", "out"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    snaps = io.list_snapshots(tmp_path / "out")
    e = io.read_energy(tmp_path / "out")
    for k, snap in enumerate(snaps):
        got = snapshot_particles(io.read_snapshot(snap))
        ref = check_state(got, e[k], True, False, False)
        if k == 0:
            assert ref["n_overlap"] >= 10 and ref["n_fixed_pairs"] >= 1
