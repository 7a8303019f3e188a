"""The energy growth puts in (docs/model.md, "Growth's energy"): the
`work_growth` column books U(new radii) - U(old radii) at the step's
positions for every pair, wall and edge of the disks growth changed, and
gravity's -dm g.x, so that `balance` holds while disks grow, split and
decay.

Each case grows for one step only (stop_step = 1) and compares the column
with the energies recomputed here, independently of dem2d, from the
snapshots before and after: the Mie law with its overlap spring, the
hydrate-quartz contact spring, a wall's and the domain's edge springs and
gravity, to 1e-12 of the energy changed.
"""
import json
import math

import numpy as np
import pytest
from conftest import KERNEL_SETS, kernels_runnable
from dem2d_analysis import io

GAMMA, RHO_H, KN_Q, K_WALL, K_EDGE, G = 0.078, 1000.0, 1000.0, 2000.0, 3000.0, -9.81
CUTOFF = 2.5

CONFIG = """[run]
steps = 3
dt = 0.01
seed = 7
[domain]
xmin = 0
xmax = 1
ymin = 0
ymax = 1
wall_stiffness = {K_EDGE}
gravity_y = {G}
[material.hydrate]
density = {RHO_H}
gamma = {GAMMA}
cutoff_factor = {CUTOFF}
[material.quartz]
density = 2650
attraction = false
kn = {KN_Q}
[wall.side]
x1 = 0.553
y1 = 1
x2 = 0.553
y2 = 0
kn = {K_WALL}
[growth]
material = hydrate
stop_step = 1
max_radius_fraction = 1
{extra}
[particles]
file = p.csv
[output]
log_every = 1
snapshot_every = 1
checkpoint_every = 0
"""

# hydrate A near hydrate B (Mie, 5 mm apart), on quartz Q (fixed, 2 mm overlap);
# B against the wall at x = 0.553 (2 mm); hydrate C on the floor edge (1 mm overlap)
DISKS = """x,y,radius,material,motion
0.5,0.5,0.02,hydrate,free
0.54,0.5,0.015,hydrate,free
0.5,0.432,0.05,quartz,fixed
0.3,0.019,0.015,hydrate,free
"""


def mie(sigma, r):
    g = GAMMA
    if r >= CUTOFF * sigma:
        return 0.0
    if r < sigma:
        return -g * sigma + 0.5 * 4 * 42 * g / sigma * (sigma - r) ** 2
    s = sigma / r
    return g * sigma * (-7 * s ** 6 + 6 * s ** 7)


def disk_kn(material, r):
    return KN_Q if material == "quartz" else 4 * 42 * GAMMA / (2 * r)


def series(a, b):
    return a * b / (a + b)


def adhesion(a, sigma, d, w, q):
    """The adhesion of a hydrate disk of radius a at distance d of a grain
    (docs/model.md §5): -e under overlap, the tail beyond, 0 past it."""
    ell = q * sigma
    e = 2 * math.pi * w * a * a / ell
    if d < sigma:
        return -e
    x = (d - sigma) / ell
    return -e * (1 - 3 * x * x + 2 * x ** 3) if x < 1 else 0.0


def energy(x, y, r, mat, free, adh=None):
    """Pairs, the wall, the edges and gravity of disks at x, y with radii r;
    adh = (W, range): the hydrate-quartz pair's adhesion."""
    u = 0.0
    n = len(x)
    for i in range(n):
        for j in range(i):
            if not (free[i] or free[j]):
                continue
            d = math.hypot(x[i] - x[j], y[i] - y[j])
            if mat[i] == "hydrate" and mat[j] == "hydrate":
                u += mie(r[i] + r[j], d)
            else:
                if d < r[i] + r[j]:
                    u += 0.5 * series(disk_kn(mat[i], r[i]), disk_kn(mat[j], r[j])) * (r[i] + r[j] - d) ** 2
                if adh and mat[i] != mat[j]:
                    u += adhesion(r[i] if mat[i] == "hydrate" else r[j], r[i] + r[j], d, *adh)
        if not free[i]:
            continue
        if abs(x[i] - 0.553) < r[i]:
            u += 0.5 * series(K_WALL, disk_kn(mat[i], r[i])) * (r[i] - abs(x[i] - 0.553)) ** 2
        for o in (r[i] - x[i], x[i] + r[i] - 1, r[i] - y[i], y[i] + r[i] - 1):
            if o > 0:
                u += 0.5 * K_EDGE * o * o
        rho = RHO_H if mat[i] == "hydrate" else 2650.0
        u -= rho * math.pi * r[i] ** 2 * G * y[i]
    return u


def run_case(run_dem2d, tmp_path, extra="", disks=DISKS, args=()):
    (tmp_path / "p.csv").write_text(disks)
    (tmp_path / "c.ini").write_text(CONFIG.format(K_EDGE=K_EDGE, G=G, RHO_H=RHO_H, GAMMA=GAMMA, CUTOFF=CUTOFF,
                                                  KN_Q=KN_Q, K_WALL=K_WALL, extra=extra))
    res = run_dem2d(["c.ini", "-o", "out", "--quiet", *args], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    run = tmp_path / "out"
    snaps = {s.step: s for s in (io.read_snapshot(f) for f in io.list_snapshots(run))}
    return snaps, io.read_energy(run)


def columns(s):
    p = s.particles
    mats = [s.materials["name"][m] for m in p["material"]]
    return p, mats


@pytest.mark.parametrize("rule", ["", "rule = capillary\narea_rate = 30\n"])
def test_one_expansion_is_booked_to_1e12(run_dem2d, tmp_path, rule):
    """The paper's rule, and the capillary rule (docs/model.md §13): one
    booking whatever made the radii change."""
    snaps, e = run_case(run_dem2d, tmp_path, extra=rule)
    before, after = columns(snaps[0]), columns(snaps[1])
    p0, mats = before
    p1, _ = after
    np.testing.assert_array_equal(p0["id"], p1["id"])
    assert np.all(p1["radius"][np.array(mats) == "hydrate"] > p0["radius"][np.array(mats) == "hydrate"])
    free = [m == "hydrate" for m in mats]
    # the growth of step 0 -> 1 at the positions of step 1
    want = (energy(p1["x"], p1["y"], p1["radius"], mats, free)
            - energy(p1["x"], p1["y"], p0["radius"], mats, free))
    assert abs(want) > 1e-6  # something to book: the pairs' and gravity's energy changed
    got = e["work_growth"][e["step"] == 2][0]
    assert abs(got - want) <= 1e-12 * abs(want), (got, want)
    # no growth after stop_step: nothing more is booked
    assert e["work_growth"][e["step"] == 3][0] == got


def test_the_adhesion_of_one_expansion_is_booked_to_1e12(run_dem2d, tmp_path):
    """An adhesive hydrate-quartz pair (docs/model.md §5): A's binding in
    its overlap with Q, and a fourth hydrate disk D in Q's tail, half its
    reach from contact: the change of both as they grow, to 1e-12."""
    w, q = 0.05, 0.1
    disks = DISKS + "0.437,0.432,0.01,hydrate,free\n"
    pair = f"[pair.hydrate.quartz]\nadhesion = {w}\nadhesion_range = {q}\n"
    snaps, e = run_case(run_dem2d, tmp_path, extra=pair, disks=disks)
    (p0, mats), (p1, _) = columns(snaps[0]), columns(snaps[1])
    np.testing.assert_array_equal(p0["id"], p1["id"])
    free = [m == "hydrate" for m in mats]
    d = next(k for k, i in enumerate(p1["id"]) if i == 4)
    gap = math.hypot(p1["x"][d] - 0.5, p1["y"][d] - 0.432) - p1["radius"][d] - 0.05
    assert 0 < gap < q * (p1["radius"][d] + 0.05)           # D is in the tail
    want = (energy(p1["x"], p1["y"], p1["radius"], mats, free, (w, q))
            - energy(p1["x"], p1["y"], p0["radius"], mats, free, (w, q)))
    without = (energy(p1["x"], p1["y"], p1["radius"], mats, free)
               - energy(p1["x"], p1["y"], p0["radius"], mats, free))
    assert abs(want - without) > 1e-3 * abs(want)          # the adhesion is a part of it
    got = e["work_growth"][e["step"] == 2][0]
    assert abs(got - want) <= 1e-12 * abs(want), (got, want)


# 64 hydrate disks of radii 0.018-0.022 m, 2 mm apart on a square lattice,
# left of the wall: each has its 8 lattice neighbours within the cutoff
BLOCK = "x,y,radius,material,motion\n" + "".join(
    f"{0.1 + 0.044 * i},{0.1 + 0.044 * j},{0.018 + 0.004 * ((3 * i + 5 * j) % 7) / 6},hydrate,free\n"
    for i in range(8) for j in range(8))


@pytest.mark.parametrize("kernel_set", KERNEL_SETS)
@pytest.mark.parametrize("skin", ["0.05", "1e-9"])
def test_a_block_is_booked_to_1e12_on_every_kernel_set(run_dem2d, tmp_path, monkeypatch, kernel_set, skin):
    """The pairs of disks that were there before are booked through the
    step's neighbour lists and the set's booking kernel when the lists hold
    every pair at both radii (a skin of 5 cm), and through a grid of their
    own when they do not (a skin of 1 nm, less than one step's growth): the
    same energy either way, against the brute force to 1e-12."""
    why = kernels_runnable(kernel_set)
    if why:
        pytest.skip(why)
    monkeypatch.setenv("DEM2D_SIMD", kernel_set)
    snaps, e = run_case(run_dem2d, tmp_path, "max_radius = 0.05", disks=BLOCK, args=("--set", f"run.skin={skin}"))
    (p0, mats), (p1, _) = columns(snaps[0]), columns(snaps[1])
    order0, order1 = np.argsort(p0["id"]), np.argsort(p1["id"])
    x, y, r1, r0 = p1["x"][order1], p1["y"][order1], p1["radius"][order1], p0["radius"][order0]
    assert np.all(r1 > r0)
    free = [True] * len(x)
    want = energy(x, y, r1, ["hydrate"] * len(x), free) - energy(x, y, r0, ["hydrate"] * len(x), free)
    assert abs(want) > 1e-3
    got = e["work_growth"][e["step"] == 2][0]
    assert abs(got - want) <= 1e-12 * abs(want), (got, want)
    # the one step of growth took the path the skin allows
    booking = json.loads((tmp_path / "out" / "summary.json").read_text())["growth_booking"]
    assert booking == ({"by_lists": 1, "by_grid": 0} if skin == "0.05" else {"by_lists": 0, "by_grid": 1})


def test_one_split_is_booked_to_1e12(run_dem2d, tmp_path):
    # A passes max_radius in its first expansion and splits; B and C grow
    snaps, e = run_case(run_dem2d, tmp_path, "max_radius = 0.020005")
    p0, m0 = columns(snaps[0])
    p1, m1 = columns(snaps[1])
    assert snaps[0].n == 4 and snaps[1].n == 6
    assert e["n_splits"][e["step"] == 1][0] == 1
    kids = np.isin(p1["id"], [4, 5, 6])
    # the parent's centre after the drift: the children's centroid (they sit at 120 degrees)
    cx, cy = p1["x"][kids].mean(), p1["y"][kids].mean()
    rest = [k for k, i in enumerate(p1["id"]) if i in (1, 2, 3)]
    ids0 = list(p0["id"])
    x_b = [cx] + [p1["x"][k] for k in rest]
    y_b = [cy] + [p1["y"][k] for k in rest]
    r_b = [p0["radius"][ids0.index(0)]] + [p0["radius"][ids0.index(p1["id"][k])] for k in rest]
    m_b = ["hydrate"] + [m1[k] for k in rest]
    x_a = list(p1["x"][kids]) + [p1["x"][k] for k in rest]
    y_a = list(p1["y"][kids]) + [p1["y"][k] for k in rest]
    r_a = list(p1["radius"][kids]) + [p1["radius"][k] for k in rest]
    m_a = ["hydrate"] * 3 + [m1[k] for k in rest]
    want = (energy(x_a, y_a, r_a, m_a, [m == "hydrate" for m in m_a])
            - energy(x_b, y_b, r_b, m_b, [m == "hydrate" for m in m_b]))
    # three children, tangent (-g sigma each), replace one parent on a grain: a large change
    assert abs(want) > 1e-3
    got = e["work_growth"][e["step"] == 2][0]
    assert abs(got - want) <= 1e-12 * abs(want), (got, want)


DECAY = """[run]
steps = {steps}
dt = {dt}
seed = 3
[domain]
xmin = 0
xmax = 1
ymin = 0
ymax = 1
periodic_x = true
periodic_y = true
[material.hydrate]
density = 1000
gamma = 0.078
cutoff_factor = 2.5
[decay]
material = hydrate
rate = 0.002
min_radius = 0.005
start_step = {start}
[particles]
file = p.csv
[output]
log_every = 10
snapshot_every = 0
checkpoint_every = 0
"""


def test_balance_holds_while_a_cluster_shrinks_and_its_drift_is_the_integrators(run_dem2d, tmp_path):
    """A hexagonal cluster of 49 disks shrinks by decay at a rate per second
    (the same physics at any dt) for 3 s: without work_growth the balance
    would move by all of the 0.14 J the shrinking takes out of the pairs.
    What is left is the integrator's error, which the first half-kick after
    a change of radius makes with the forces of the old radii: first order,
    it halves with dt."""
    rows = "x,y,radius,material\n" + "".join(
        f"{0.5 + 0.03 * i + 0.015 * (j % 2)},{0.5 + 0.026 * j},0.015,hydrate\n"
        for i in range(-3, 4) for j in range(-3, 4))
    (tmp_path / "p.csv").write_text(rows)
    drift = {}
    for dt in (0.01, 0.005):
        (tmp_path / "c.ini").write_text(DECAY.format(steps=round(4 / dt), dt=dt, start=round(1 / dt)))
        res = run_dem2d(["c.ini", "-o", f"out{dt}", "--quiet"], cwd=tmp_path)
        assert res.returncode == 0, res.stderr
        e = io.read_energy(tmp_path / f"out{dt}")
        booked = e["work_growth"][-1]
        assert abs(booked) > 0.1  # the pairs' energy the shrinking took out
        drift[dt] = np.abs(e["balance"] - e["balance"][0]).max()
        assert drift[dt] < 0.1 * abs(booked), (dt, drift[dt], booked)
    assert drift[0.005] < 0.6 * drift[0.01], drift


LATTICE = """[run]
steps = 300
dt = auto
seed = 1
[domain]
xmin = 0
xmax = 40e-6
ymin = 0
ymax = 36e-6
periodic_x = true
periodic_y = true
[material.hydrate]
density = 920
gamma = 0.078
local_damping = 0.7
[growth]
material = hydrate
max_radius = 6e-7
target_area = 1.3e-9
[particles.block]
generator = hex
material = hydrate
radius = 4e-7
spacing = 8.4e-7
[output]
log_every = 10
snapshot_every = 0
"""


def test_the_booking_is_the_same_on_any_thread_count(run_dem2d, tmp_path):
    """2375 growing disks on one dense cell grid, whose forces are the same
    bits on 1 and 2 threads: the booking, summed in pieces of a fixed size
    on as many threads as the run has, gives the same work_growth too."""
    (tmp_path / "g.ini").write_text(LATTICE)
    logs = []
    for t in (1, 2):
        res = run_dem2d(["g.ini", "-o", f"t{t}", "--quiet", "--set", f"run.threads={t}"], cwd=tmp_path)
        assert res.returncode == 0, res.stderr
        logs.append((tmp_path / f"t{t}" / "energy.csv").read_bytes())
    e = io.read_energy(tmp_path / "t1")
    assert e["n_particles"][-1] == 2375 and e["work_growth"][-1] != 0   # more than one piece of 512 disks
    assert logs[0] == logs[1]
