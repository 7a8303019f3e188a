"""Small periodic boxes: a side shorter than twice the interaction range.

A pair then interacts through several periodic images of the second disk,
and a disk with its own images when a side is shorter than its cutoff
(docs/model.md, Neighbour search). dem2d's per-particle forces (fx, fy) and
energy shares (pe) in the snapshot of step 0, and the totals of energy.csv
(mie, spring, potential and the pressure tensor p_xx, p_yy, p_xy, all
velocities zero so that it is the pair virial over the area), must match
to 1e-10 relative a numpy brute force of the box replicated explicitly:
every image n = (nx, ny) of every disk j, each interaction once, the
disk's own images (n != 0) included, with the pair law of
dem2d_analysis.mie (checked against analytic values in test_analysis.py).

The cases: the issue's 14 x 12.1 box of 196 disks of radii 0.5 and 0.7 at
cutoff 6 sigma (one material, and two with fixed disks), a slab so thin
that images 2 and more boxes away interact, a lone disk with only its own
images, a film between walls, size classes (radius ratio 5) and grains
with contacts across the edge beside the fluid. Also: energy is conserved
by a melted fluid in a thin box, a resume is bit-identical there, and the
box rules that remain are reported.
"""
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from dem2d_analysis import io, mie
from test_forces_bruteforce import snapshot_particles
from test_resume import assert_same_run

TOL = 1e-10
FLUID = dict(density=1000.0, gamma=0.078, correction=0.8, cutoff_factor=6.0, stiffness_factor=4.0)
OTHER = dict(density=2500.0, gamma=0.039, correction=1.0, cutoff_factor=4.0, stiffness_factor=2.0)
PAIR_AB = dict(gamma=0.05, cutoff_factor=5.0)
SAND = dict(density=2650.0, attraction=False, kn=1e5)
WALL_K = 5.0


# ------------------------------------------------------------ brute force

def disk_kn(m, r):
    """A disk's normal stiffness (materials_disk_kn): kn, or its Mie spring."""
    if m.get("kn"):
        return m["kn"]
    return m["stiffness_factor"] * mie.K_MIE * m["gamma"] * m["correction"] / (2.0 * r)


def replicated(p, box, materials, pair=None):
    """Forces, energy shares, totals and the pair virial of the box replicated.

    box: (lx, ly, periodic_x, periodic_y). Sums over every image shift n
    up to ceil(r_cut / L) + 1 boxes away along each periodic axis, over
    all ordered (i, j, n) but i = j at n = 0, halving the energies and the
    virial: each interaction once, a disk's pair {+n, -n} with its own
    image once with the full pair energy. Mie pairs between attracting
    materials; contact-law pairs (a material without attraction) as the
    normal spring kn (overlap) of a fresh contact at rest. Pairs of two
    fixed disks (a fixed disk and its own image too) are not computed.
    """
    lx, ly, px, py = box
    n = len(p["x"])
    names = sorted(set(p["material"]))
    idx = np.searchsorted(names, p["material"])
    mats = {k: {**mie.MATERIAL_DEFAULTS, **materials[k]} for k in names}

    def table(f):
        return np.array([[f(a, b) for b in names] for a in names])[idx[:, None], idx[None, :]]

    attract = {k: mats[k].get("attraction", True) for k in names}
    law = {(a, b): mie.pair_parameters(mats[a], mats[b], pair if a != b else None)
           for a in names for b in names if attract[a] and attract[b]}
    is_mie = table(lambda a, b: attract[a] and attract[b])
    g = table(lambda a, b: law[a, b]["g"] if (a, b) in law else 0.0)
    cf = table(lambda a, b: law[a, b]["cutoff_factor"] if (a, b) in law else 2.0)  # 2: not used
    sf = table(lambda a, b: law[a, b]["stiffness_factor"] if (a, b) in law else 1.0)
    shift = table(lambda a, b: law[a, b]["energy_shift"] if (a, b) in law else False)
    radius = np.asarray(p["radius"], float)
    sigma = radius[:, None] + radius[None, :]
    kn_i = np.array([disk_kn(mats[m], r) for m, r in zip(p["material"], radius)])
    kn = kn_i[:, None] * kn_i[None, :] / (kn_i[:, None] + kn_i[None, :])
    fixed = np.asarray(p["motion"]) == "fixed"
    computed = ~(fixed[:, None] & fixed[None, :])
    rc = float(np.max(np.where(is_mie, cf, 1.0) * sigma))
    nx = math.ceil(rc / lx) + 1 if px else 0
    ny = math.ceil(rc / ly) + 1 if py else 0
    out = dict(fx=np.zeros(n), fy=np.zeros(n), pe=np.zeros(n), mie=0.0, spring=0.0,
               w=np.zeros(3), pair_f=0.0, reach_x=0, reach_y=0, self_pairs=0)
    images = np.zeros((n, n), dtype=int)   # the images of j within reach of i
    for my in range(-ny, ny + 1):
        for mx in range(-nx, nx + 1):
            dx = p["x"][:, None] - p["x"][None, :] - mx * lx
            dy = p["y"][:, None] - p["y"][None, :] - my * ly
            r = np.hypot(dx, dy)
            ok = computed.copy()
            if mx == 0 and my == 0:
                np.fill_diagonal(ok, False)
            rs = np.where(ok, r, sigma)   # the law is not evaluated at r = 0
            # within the cutoff as dem2d decides it, r^2 < cutoff_factor^2 sigma^2 (a lattice has
            # pairs at the cutoff to rounding); the law evaluated an ulp inside where r rounds to it
            cut = (dx * dx + dy * dy) < (cf * cf) * sigma * sigma
            r_law = np.where(cut, np.minimum(rs, np.nextafter(cf * sigma, 0)), rs)
            f = mie.force(r_law, sigma, g, stiffness_factor=sf, cutoff_factor=cf) * cut
            e_mie, e_spring = mie.energy_parts(r_law, sigma, g, stiffness_factor=sf, cutoff_factor=cf,
                                               shift=shift)
            e_mie, e_spring = e_mie * cut, e_spring * cut
            touch = rs < sigma
            f = np.where(is_mie, f, np.where(touch, kn * (sigma - rs), 0.0)) * ok
            e_mie = np.where(is_mie, e_mie, 0.0) * ok
            e_spring = np.where(is_mie, e_spring, np.where(touch, 0.5 * kn * (sigma - rs) ** 2, 0.0)) * ok
            inside = ok & np.where(is_mie, cut, touch)
            f_over_r = np.divide(f, rs, out=np.zeros_like(f), where=ok)
            out["fx"] += np.sum(f_over_r * dx, axis=1)
            out["fy"] += np.sum(f_over_r * dy, axis=1)
            out["pe"] += 0.5 * np.sum(e_mie + e_spring, axis=1)
            out["mie"] += 0.5 * e_mie.sum()
            out["spring"] += 0.5 * e_spring.sum()
            out["w"] += 0.5 * np.array([np.sum(f_over_r * dx * dx), np.sum(f_over_r * dy * dy),
                                        np.sum(f_over_r * dx * dy)])
            images += inside
            if np.any(inside):
                out["pair_f"] = max(out["pair_f"], float(np.max(np.abs(f))))
                out["reach_x"] = max(out["reach_x"], abs(mx))
                out["reach_y"] = max(out["reach_y"], abs(my))
                out["self_pairs"] += int(np.count_nonzero(np.diag(inside)))
    out["multi_image_pairs"] = int(np.count_nonzero(np.triu(images, 1) >= 2))
    assert abs(nx) == 0 or out["reach_x"] < nx, "the brute force must reach past the last interacting image"
    assert abs(ny) == 0 or out["reach_y"] < ny
    return out


# ------------------------------------------------------------ cases

def hex_issue(rng):
    """The issue's box: 14 x 14 disks on a hexagonal lattice of spacing 1
    in 14 x 12.1 m, jittered, radii 0.5 and (one in four) 0.7."""
    rows, cols = np.divmod(np.arange(196), 14)
    x = (cols + 0.5 * (rows % 2) + 0.25) + rng.uniform(-0.05, 0.05, 196)
    y = (rows + 0.5) * 12.1 / 14 + rng.uniform(-0.05, 0.05, 196)
    radius = np.where(rng.random(196) < 0.25, 0.7, 0.5)
    return (14.0, 12.1, True, True), dict(x=x, y=y, radius=radius)


def scatter(rng, box, radius, placed=(), margin_y=False):
    """Random sequential placement of disks of the given radii down to 0.85
    sigma from the nearest image of each other (the nearest is the closest,
    whatever the box), after the (x, y) of `placed` for the first ones;
    inside the walls along y with margin_y."""
    lx, ly = box[0], box[1]
    radius = np.asarray(radius, float)
    x, y = [c[0] for c in placed], [c[1] for c in placed]
    for _ in range(100000):
        if len(x) == len(radius):
            break
        r = radius[len(x)]
        cx = rng.uniform(0, lx)
        cy = rng.uniform(1.01 * r, ly - 1.01 * r) if margin_y else rng.uniform(0, ly)
        dx = np.array(x) - cx
        dy = np.array(y) - cy
        dx -= lx * np.round(dx / lx)
        if box[3]:
            dy -= ly * np.round(dy / ly)
        if np.all(np.hypot(dx, dy) >= 0.85 * (r + radius[:len(x)])):
            x.append(cx)
            y.append(cy)
    else:
        raise RuntimeError(f"placed {len(x)} of {len(radius)} disks")
    return dict(x=np.array(x), y=np.array(y), radius=radius)


def case(name, rng):
    """(box, particles, materials, pair override, extra domain keys, threads)."""
    mats = {"a": FLUID}
    pair, domain, threads = None, {}, 1
    if name in ("issue", "issue_threads", "issue_two_materials"):
        box, p = hex_issue(rng)
        p["material"] = np.full(196, "a", dtype=object)
        threads = 3 if name == "issue_threads" else 1
        if name == "issue_two_materials":
            mats, pair = {"a": FLUID, "b": OTHER}, PAIR_AB
            p["material"] = np.where(rng.random(196) < 0.4, "b", "a")
            p["motion"] = np.full(196, "free", dtype=object)
            p["motion"][rng.choice(196, 12, replace=False)] = "fixed"
    elif name == "thin_slab":
        # 1.7 m across, r_cut up to 6.6 m: images up to 4 boxes away, each disk with its own
        box = (1.7, 20.0, True, True)
        p = scatter(rng, box, rng.uniform(0.45, 0.55, 24))
        p["material"] = np.where(np.arange(24) % 3 == 0, "b", "a")
        mats, pair = {"a": FLUID, "b": OTHER}, PAIR_AB
    elif name == "own_images":
        # one disk alone: its only pairs are with its own images, up to 3 boxes away
        box = (2.2, 2.6, True, True)
        p = dict(x=np.array([0.7]), y=np.array([1.9]), radius=np.array([0.5]), material=np.array(["a"]))
    elif name == "film_between_walls":
        box = (1.3, 15.0, True, False)
        p = scatter(rng, box, rng.uniform(0.4, 0.6, 14), margin_y=True)
        p["material"] = np.full(14, "a", dtype=object)
        domain = dict(wall_stiffness=WALL_K)
    elif name == "size_classes":
        # radii 0.5 and 0.1 (ratio 5): the large and the small disks in grids of their own
        box = (2.2, 10.0, True, True)
        p = scatter(rng, box, [0.5] * 8 + [0.1] * 60)
        p["material"] = np.where(p["radius"] > 0.3, "a", "b")
        mats, pair = {"a": FLUID, "b": OTHER}, PAIR_AB
    elif name == "grains_and_fluid":
        # contacts need 3 m >= 2 (2 x 0.5 + skin 0.3); the fluid's reach 6.3 m takes two images
        # grains 0 and 1 touch across the x edge, 2 and 3 touch, 2 presses on fluid disk 4
        box = (3.0, 8.0, True, True)
        p = scatter(rng, box, [0.5] * 16, placed=[(0.05, 7.0), (2.2, 7.2), (1.5, 5.0), (1.5, 4.12), (1.5, 5.9)])
        p["material"] = np.where(np.arange(16) < 4, "s", "a")
        mats = {"a": FLUID, "s": SAND}
    else:
        raise ValueError(name)
    n = len(p["x"])
    p.setdefault("motion", np.full(n, "free", dtype=object))
    p.update(vx=np.zeros(n), vy=np.zeros(n), omega=np.zeros(n))
    return box, p, mats, pair, domain, threads


CASES = ["issue", "issue_threads", "issue_two_materials", "thin_slab", "own_images", "film_between_walls",
         "size_classes", "grains_and_fluid"]


def write_run(tmp_path, box, p, mats, pair, domain, threads, steps=0):
    lx, ly, px, py = box
    io.write_particles_csv(tmp_path / "particles.csv", **p)
    sections = {
        "run": dict(steps=steps, dt=0.1, seed=3, threads=threads),
        "domain": dict(xmin=0.0, xmax=lx, ymin=0.0, ymax=ly, periodic_x=px, periodic_y=py, **domain),
        "output": dict(dir="out", snapshot_every=0, log_every=1),
        **{f"material.{k}": v for k, v in mats.items()},
        "particles": dict(file="particles.csv"),
    }
    if pair:
        sections["pair.a.b"] = pair
    io.write_config(tmp_path / "case.ini", sections)


def check_against_replicated(run_dir, box, mats, pair=None, label=""):
    """dem2d's step-0 forces, energy shares, totals and virial against the
    box replicated; returns the brute force and the errors."""
    got = snapshot_particles(io.read_snapshot(io.list_snapshots(run_dir)[0]))
    row = io.read_energy(run_dir)[0]
    ref = replicated(got, box, mats, pair)
    lx, ly = box[0], box[1]
    f_ref = np.hypot(ref["fx"], ref["fy"])
    # a lone disk feels no net force from its images: then the scale is the largest pair force
    scale = np.max(f_ref) if np.max(f_ref) > 1e-3 * ref["pair_f"] else ref["pair_f"]
    df = np.hypot(got["fx"] - ref["fx"], got["fy"] - ref["fy"])
    i = int(np.argmax(df))
    err = dict(force=df[i] / scale, pe=np.max(np.abs(got["pe"] - ref["pe"])) / np.max(np.abs(ref["pe"])))
    w_got = np.array([row["p_xx"], row["p_yy"], row["p_xy"]]) * lx * ly
    err["virial"] = np.max(np.abs(w_got - ref["w"])) / np.max(np.abs(ref["w"]))
    err["energy"] = abs(row["potential"] / (ref["mie"] + ref["spring"]) - 1)
    print(f"{label}: {len(got['x'])} disks in {lx} x {ly} m, images up to ({ref['reach_x']}, {ref['reach_y']}) "
          f"boxes away, {ref['multi_image_pairs']} pairs through several images, {ref['self_pairs'] // 2} "
          f"with an own image; max relative error: force {err['force']:.2e}, "
          f"pe {err['pe']:.2e}, virial {err['virial']:.2e}, potential energy {err['energy']:.2e}")
    assert err["force"] < TOL, (f"force error {err['force']:.3e} at particle {i}: got ({got['fx'][i]}, "
                                f"{got['fy'][i]}), want ({ref['fx'][i]}, {ref['fy'][i]})")
    assert err["pe"] < TOL, f"pe error {err['pe']:.3e}"
    assert err["virial"] < TOL, f"virial error {err['virial']:.3e}: got {w_got}, want {ref['w']}"
    assert_allclose(row["mie"], ref["mie"], rtol=TOL)
    assert_allclose(row["spring"], ref["spring"], rtol=TOL, atol=TOL * abs(ref["mie"]))
    assert_allclose(row["potential"], ref["mie"] + ref["spring"], rtol=TOL)
    assert_allclose(np.sum(got["pe"]), row["potential"], rtol=1e-12)
    return ref


@pytest.mark.parametrize("name", CASES)
def test_small_box_matches_the_box_replicated(name, tmp_path, run_dem2d):
    rng = np.random.default_rng(CASES.index(name) + 7)
    box, p, mats, pair, domain, threads = case(name, rng)
    write_run(tmp_path, box, p, mats, pair, domain, threads)
    res = run_dem2d(["case.ini", "-o", "out", "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    ref = check_against_replicated(tmp_path / "out", box, mats, pair, name)
    # the case is what it claims: a side shorter than twice the reach, pairs through two images or more
    assert 2 * 6.0 * 2 * np.max(p["radius"]) > min(box[:2])
    assert max(ref["reach_x"], ref["reach_y"]) >= 1
    assert ref["multi_image_pairs"] > 0 or name == "own_images"
    if name == "thin_slab":
        assert ref["reach_x"] >= 2 and ref["self_pairs"] > 0, "images 2 and more boxes away, own images"
    if name == "own_images":
        assert ref["reach_x"] >= 2 and ref["reach_y"] >= 2 and ref["self_pairs"] >= 2 * 8
    if name == "grains_and_fluid":
        assert ref["spring"] > 0 and ref["reach_x"] >= 2


def test_the_box_once_refused_runs_as_the_box_replicated(run_dem2d, tmp_path):
    """tests/data/bad/periodic_too_small.ini used to be this fluid, refused
    for a 10 m side under twice its reach of 6.3 m: it runs now, with the
    forces of the box replicated."""
    (tmp_path / "c.ini").write_text("""[run]
steps = 0
dt = 0.1
[domain]
xmin = 0
xmax = 10
ymin = 0
ymax = 10
periodic_x = true
periodic_y = true
[material.fluid]
density = 1000
gamma = 0.078
[particles.box]
generator = hex
material = fluid
radius = 0.5
spacing = 1.2
[output]
dir = out
log_every = 1
""")
    res = run_dem2d(["c.ini", "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    check_against_replicated(tmp_path / "out", (10.0, 10.0, True, True),
                             {"fluid": dict(density=1000.0, gamma=0.078)}, label="once refused")


# ------------------------------------------------------------ dynamics

THIN_MELT = """[run]
steps = {steps}
; half the dt of configs/melt.ini: 120 disks fluctuate more, relative to their potential, than its 1040
dt = 0.2
seed = 5
[domain]
; 4 lattice constants by 30 rows of spacing 1.05 m: 4.2 m across, the reach
; 6.3 m takes images 2 boxes away along x
xmin = 0
xmax = 4.2
ymin = 0
ymax = {ly!r}
periodic_x = true
periodic_y = true
[material.fluid]
density = 1000
gamma = 0.078
correction = 0.8
cutoff_factor = 6
stiffness_factor = 4
energy_shift = true
[particles.lattice]
generator = hex
material = fluid
radius = 0.5
spacing = 1.05
kinetic_energy = 0.06
[output]
log_every = 50
snapshot_every = 0
checkpoint_every = 0
"""


def write_melt(tmp_path, steps):
    path = tmp_path / "melt.ini"
    path.write_text(THIN_MELT.format(steps=steps, ly=30 * 1.05 * math.sqrt(3) / 2))
    return path


def test_a_thin_box_conserves_energy_and_momentum(run_dem2d, tmp_path):
    """As configs/melt.ini (test_energy_conservation.py) in a box 4.2 m
    across: the melted fluid's total energy stays within 1e-4 of |potential|
    over 10 000 steps (2000 s), and the momentum is conserved to rounding."""
    res = run_dem2d([write_melt(tmp_path, 10000), "-o", "melt", "--quiet",
                     "--set", "output.snapshot_every=10000"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    e = io.read_energy(tmp_path / "melt")
    assert e["step"][-1] == 10000 and np.all(e["n_particles"] == 120)
    pot0 = abs(e["potential"][0])
    drift = np.max(np.abs(e["total"] - e["total"][0])) / pot0
    print(f"thin box NVE: energy drift {drift:.2e} of |potential|, kinetic {e['kinetic'][0]:.3g} -> "
          f"{e['kinetic'][-1]:.3g} J")
    assert drift < 1e-4, f"energy drift {drift:.3g} of |potential|"
    assert 0.3 < e["kinetic"][-1] / e["kinetic"][0] < 0.7, "the lattice has melted"
    snap = io.read_snapshot(io.list_snapshots(tmp_path / "melt")[0])
    m = 1000 * np.pi * snap.particles["radius"] ** 2
    scale = np.sum(m * np.hypot(snap.particles["vx"], snap.particles["vy"]))
    momentum = np.hypot(e["px"], e["py"])
    assert np.max(momentum) < 1e-12 * scale, f"momentum {np.max(momentum):.3g} of sum m|v| {scale:.3g}"


def test_a_thin_box_resumes_to_the_bits(run_dem2d, tmp_path):
    cfg = write_melt(tmp_path, 600)
    for args in (["-o", "full"], ["-o", "part", "--set", "run.steps=300"]):
        res = run_dem2d([cfg, *args, "--quiet", "--set", "output.snapshot_every=300"], cwd=tmp_path)
        assert res.returncode == 0, res.stderr
    res = run_dem2d(["--resume", "part", "--set", "run.steps=600", "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert_same_run(tmp_path / "full", tmp_path / "part")


# ------------------------------------------------------------ the rules that remain

GRAINS = """[run]
steps = 0
dt = 0.01
skin = 0.3
[domain]
xmin = 0
xmax = {lx!r}
ymin = 0
ymax = 10
periodic_x = true
periodic_y = true
[material.sand]
density = 2650
attraction = false
kn = 1e5
friction = 0.3
[particles]
file = p.csv
[output]
dir = out
"""


@pytest.mark.parametrize("lx, ok", [(2.6, True), (2.59, False)])
def test_contacts_need_twice_their_distance_plus_skin(lx, ok, run_dem2d, tmp_path):
    """Grains of radius 0.5 with a skin of 0.3: a side of 2 (1 + 0.3) = 2.6 m
    runs (a grain touches one image of another at a time), 2.59 m is
    refused at the key that made the side periodic, naming the sides and the
    distance."""
    (tmp_path / "c.ini").write_text(GRAINS.format(lx=lx))
    (tmp_path / "p.csv").write_text("x,y,radius,material\n0.3,1,0.5,sand\n1.25,1.2,0.5,sand\n")
    res = run_dem2d(["c.ini", "--quiet"], cwd=tmp_path)
    if ok:
        assert res.returncode == 0, res.stderr
        assert io.read_energy(tmp_path / "out")["spring"][0] > 0   # the two grains touch
    else:
        assert res.returncode == 2
        assert (f"c.ini:10: [domain] periodic_x: a periodic side ({lx:g} x 10 m) is shorter than twice the largest "
                "contact distance plus skin, 1.3 m") in res.stderr, res.stderr
