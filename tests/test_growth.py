"""Growth, splitting and decay (docs/model.md §13, docs/model.md "Growth"):

- a lone disk's radius follows r <- r + min(dr_E, dr_t) step by step,
  computed here independently, to 1e-12 relative, until it passes
  max_radius; then three equal children of radius R / (1 + 2/sqrt 3),
  mutually tangent, centred on the parent, with its velocity, and
  mass_split = density pi (R^2 - 3 r_child^2);
- a seed in an empty periodic box grows to target_area and stops: count,
  radii and area agree with the log, mass is balanced, the cluster is
  compact;
- the split radius follows the smallest grain near the disk;
- decay takes the area to zero and deletes every disk, leaving no stale id,
  list entry or contact;
- bad [growth] and [decay] inputs are refused with file, line and key.
"""
import math

import numpy as np
import pytest
from scipy.spatial import ConvexHull

from dem2d_analysis import io

RHO = 1000.0
GAMMA = 0.078
K_FACTOR = 4 * 42  # stiffness_factor 4 (default) times 42

BOX = """[run]
steps = {steps}
dt = {dt}
seed = {seed}
[domain]
xmin = 0
xmax = {L}
ymin = 0
ymax = {L}
periodic_x = true
periodic_y = true
[output]
log_every = {log_every}
snapshot_every = {snap}
checkpoint_every = 0
[particles]
file = p.csv
[material.hydrate]
density = 1000
gamma = 0.078
cutoff_factor = 2.5
"""


def write_case(tmp_path, rows, growth, steps, dt=5e-4, L=1.0, log_every=1, snap=1, seed=1, extra=""):
    (tmp_path / "p.csv").write_text("x,y,radius,material\n" + "".join(f"{x},{y},{r},{m}\n" for x, y, r, m in rows))
    (tmp_path / "c.ini").write_text(BOX.format(steps=steps, dt=dt, L=L, log_every=log_every, snap=snap, seed=seed)
                                    + extra + growth)


def run_ok(run_dem2d, tmp_path, *extra):
    res = run_dem2d(["c.ini", "-o", "out", "--quiet", *extra], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return tmp_path / "out"


def expected_radii(r0, dt, n):
    """The recursion of docs/model.md §13 for one disk of the default material."""
    r = [r0]
    for _ in range(n):
        sigma = 2 * r[-1]
        D = K_FACTOR * GAMMA / sigma
        drE = math.sqrt(0.2 * GAMMA * sigma / (2 * D))
        m = RHO * math.pi * r[-1] ** 2
        drt = D * drE * dt * dt / (2 * m)
        r.append(r[-1] + min(drE, drt))
    return np.array(r)


def snapshots(run):
    return [io.read_snapshot(s) for s in io.list_snapshots(run)]


@pytest.mark.parametrize("dt", [5e-4, 2e-3])
def test_lone_disk_follows_the_recursion_then_splits_into_three(run_dem2d, tmp_path, dt):
    """dt 5e-4 s: the motion limit dr_t decides; 2e-3 s: the energy limit dr_E."""
    r0, rmax = 0.001, 0.0015
    want = expected_radii(r0, dt, 400)
    first = int(np.argmax(want > rmax))  # the step at which it passes max_radius
    assert 3 < first < 390
    # a few steps past the split: the children's next splits, at this dt, are not what is tested
    write_case(tmp_path, [(0.5, 0.5, r0, "hydrate")], f"[growth]\nmaterial = hydrate\nmax_radius = {rmax}\n",
               steps=first + 3, dt=dt)
    # give the seed a velocity and spin, which the children must take
    (tmp_path / "p.csv").write_text("x,y,radius,material,vx,vy,omega\n0.5,0.5,0.001,hydrate,0.01,-0.02,3\n")
    run = run_ok(run_dem2d, tmp_path)
    snaps = snapshots(run)
    for s in snaps[:first]:
        assert s.n == 1
        r = s.particles["radius"][0]
        assert abs(r - want[s.step]) <= 1e-12 * want[s.step], (s.step, r, want[s.step])
    split = snaps[first]
    assert split.n == 3 and split.step == first
    R = want[first]
    rc = R / (1 + 2 / math.sqrt(3))
    p = split.particles
    np.testing.assert_allclose(p["radius"], rc, rtol=1e-14)
    # the split is at the end of the step, after the drift: the centroid is the parent's centre then; positions
    # near 0.5 m carry rounding of 1.1e-16 m, so "to rounding" is 1e-15 m here
    tol = 1e-15
    parent = snaps[first - 1].particles
    cx, cy = parent["x"][0] + 0.01 * dt, parent["y"][0] - 0.02 * dt
    assert abs(p["x"].mean() - cx) < tol and abs(p["y"].mean() - cy) < tol
    for a in range(3):
        for b in range(a):
            d = math.hypot(p["x"][a] - p["x"][b], p["y"][a] - p["y"][b])
            assert abs(d - 2 * rc) < tol, (d, 2 * rc)
        d = math.hypot(p["x"][a] - cx, p["y"][a] - cy)
        assert abs(d + rc - R) < tol  # inside the parent, touching its rim
    np.testing.assert_array_equal(p["vx"], 0.01)
    np.testing.assert_array_equal(p["vy"], -0.02)
    np.testing.assert_array_equal(p["omega"], 3.0)
    assert sorted(p["id"]) == [1, 2, 3]  # new ids; the parent's 0 is never used again
    e = io.read_energy(run)
    row = e[e["step"] == first][0]
    assert row["n_splits"] == 1 and row["n_particles"] == 3
    assert abs(row["mass_split"] - RHO * math.pi * (R * R - 3 * rc * rc)) <= 1e-12 * RHO * math.pi * R * R
    assert abs(row["mass_split"] / (RHO * math.pi * R * R) - 0.3538) < 1e-4  # docs/model.md §13: 35.4 % lost
    grown = RHO * math.pi * (R * R - r0 * r0)
    assert abs(row["mass_grown"] - grown) <= 1e-12 * grown
    # the kinetic energy of the changes of mass: 1/2 dm v^2 + 1/2 dI w^2, over growth and the split
    v2, w2 = 0.01 ** 2 + 0.02 ** 2, 9.0
    k_growth = 0.5 * grown * v2 + 0.5 * 0.5 * RHO * math.pi * (R ** 4 - r0 ** 4) * w2
    k_split = -0.5 * row["mass_split"] * v2 - 0.5 * 0.5 * RHO * math.pi * (R ** 4 - 3 * rc ** 4) * w2
    assert abs(row["kinetic_growth"] - (k_growth + k_split)) <= 1e-10 * abs(k_growth)


def test_seed_grows_to_target_area_and_stops(run_dem2d, tmp_path):
    """A seed of 1 mm in a 0.2 m periodic box, split at 2 mm, target 1.5e-3
    m^2 (about 120 times the seed's area at its split), dt = auto (a fixed
    dt near the critical step lets the growing crystal shatter)."""
    target = 1.5e-3
    write_case(tmp_path, [(0.1, 0.1, 0.001, "hydrate")],
               f"[growth]\nmaterial = hydrate\nmax_radius = 0.002\ntarget_area = {target}\n",
               steps=4000, dt="auto", L=0.2, log_every=10, snap=1000)
    # the fluid cools: damping removes the energy the expansions put in (the paper's runs are damped)
    text = (tmp_path / "c.ini").read_text().replace("cutoff_factor = 2.5\n",
                                                    "cutoff_factor = 2.5\nviscous_damping = 20\n")
    (tmp_path / "c.ini").write_text(text)
    run = run_ok(run_dem2d, tmp_path)
    e = io.read_energy(run)
    area = e["growth_area"]
    reached = int(np.argmax(area >= target))
    assert area[reached] >= target and area[reached - 1] < target
    # it stopped: nothing grows or splits after the first row at or above the target (one row is 10 steps)
    # (the step that passes the target is the last that grows: the next one starts at or above it)
    after = e[reached:]
    assert len(after) > 100
    np.testing.assert_array_equal(after["growth_area"], area[reached])
    np.testing.assert_array_equal(after["n_splits"], after["n_splits"][0])
    # by no more than one step's growth of every disk past the target
    last = io.read_snapshot(io.list_snapshots(run)[-1]).particles
    n = len(last["radius"])
    assert n == e["n_particles"][-1] == 1 + 2 * e["n_splits"][-1]
    a = np.sum(np.pi * last["radius"] ** 2)
    assert abs(a - area[-1]) <= 1e-12 * a
    assert target <= a < target * 1.05
    # mass: the seed's plus what expansion made minus what splits lost
    m0 = RHO * np.pi * 0.001 ** 2
    assert abs(RHO * a - (m0 + e["mass_grown"][-1] - e["mass_split"][-1])) <= 1e-9 * RHO * a
    # sizes: every disk between a child of the smallest split and the split radius
    assert last["radius"].max() <= 0.002 * (1 + 0.05)
    assert last["radius"].min() >= 0.002 / (1 + 2 / math.sqrt(3)) * 0.99
    # compact: the disks' area over the area of the convex hull of their centres (unwrapped around the cluster's
    # centre) grown by a mean radius. A perfect hexagonal crystal fills 0.907 of it; this one, polycrystalline with
    # a vacancy void and a rough rim, fills 0.75; one that shattered (a fixed dt of 5e-4 s) fills 0.52, and a
    # branched or scattered cloud less still: above 0.65 it is one compact cluster
    L = 0.2
    x, y = last["x"], last["y"]
    cx = np.angle(np.mean(np.exp(2j * np.pi * x / L))) * L / (2 * np.pi)
    cy = np.angle(np.mean(np.exp(2j * np.pi * y / L))) * L / (2 * np.pi)
    ux = (x - cx + L / 2) % L - L / 2
    uy = (y - cy + L / 2) % L - L / 2
    hull = ConvexHull(np.c_[ux, uy])
    rim = hull.area * last["radius"].mean() + np.pi * last["radius"].mean() ** 2  # hull.area is the perimeter in 2D
    ratio = a / (hull.volume + rim)
    assert ratio > 0.65, ratio


def test_split_radius_follows_the_smallest_grain_near(run_dem2d, tmp_path):
    """A seed between a grain of radius 0.03 and one of 0.06, both within
    grain_search: it splits at 1/30 of 0.03 = 1 mm (not of 0.06, 2 mm); a
    third grain of 0.015 beyond grain_search does not count."""
    grains = [(0.5 - 0.0305 - 0.0006, 0.5, 0.03, "sand"), (0.5 + 0.0605 + 0.0006, 0.5, 0.06, "sand"),
              (0.5, 0.5 + 0.2, 0.015, "sand")]
    extra = "[material.sand]\ndensity = 2650\nattraction = false\nkn = 1e4\n[group.grains]\nmotion = fixed\n"
    want = expected_radii(0.0005, 1e-4, 2000)
    first = int(np.argmax(want > 0.03 / 30))
    assert 10 < first < 1990 and want[first] < 0.06 / 30
    write_case(tmp_path, [(0.5, 0.5, 0.0005, "hydrate")] + grains,
               "[growth]\nmaterial = hydrate\ngrain_search = 0.01\n", steps=first + 5, dt=1e-4, extra=extra)
    rows = (tmp_path / "p.csv").read_text().splitlines()
    rows = ["x,y,radius,material,motion"] + [r + (",fixed" if "sand" in r else ",free") for r in rows[1:]]
    (tmp_path / "p.csv").write_text("\n".join(rows) + "\n")
    text = (tmp_path / "c.ini").read_text().replace("[group.grains]\nmotion = fixed\n", "")
    (tmp_path / "c.ini").write_text(text)
    run = run_ok(run_dem2d, tmp_path)
    e = io.read_energy(run)
    assert e["n_splits"][first - 1] == 0 and e["n_splits"][first] == 1
    R = want[first]
    rc = R / (1 + 2 / math.sqrt(3))
    assert abs(e["mass_split"][first] - RHO * math.pi * (R * R - 3 * rc * rc)) <= 1e-9 * RHO * math.pi * R * R


def test_no_grain_in_reach_and_no_max_radius_warns(run_dem2d, tmp_path):
    extra = "[material.sand]\ndensity = 2650\nattraction = false\nkn = 1e4\n"
    write_case(tmp_path, [(0.2, 0.2, 0.0005, "hydrate"), (0.7, 0.7, 0.03, "sand")],
               "[growth]\nmaterial = hydrate\ngrain_search = 0.01\n", steps=50, extra=extra, snap=0)
    res = run_dem2d(["c.ini", "-o", "out"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "no non-growing disk within grain_search" in res.stderr
    assert io.read_energy(tmp_path / "out")["n_splits"][-1] == 0


DECAY_BOX = """[run]
steps = 4000
dt = 2e-4
[domain]
xmin = 0
xmax = 0.02
ymin = 0
ymax = 0.05
wall_stiffness = 1e3
gravity_y = -9.81
[output]
log_every = 20
snapshot_every = 1000
checkpoint_every = 1000
[particles]
file = p.csv
[material.sand]
density = 2650
attraction = false
kn = 1e3
ks = 1e3
friction = 0.5
viscous_damping = 20
[decay]
material = sand
rate = 1e-3
min_radius = 1e-4
start_step = 1000
"""


def test_decay_deletes_every_disk_cleanly(run_dem2d, tmp_path):
    """A pile of 26 sand disks of 1 mm settles under gravity for 1000 steps
    (frictional contacts with shear history), then decays at 1 mm/s: after
    4500 more steps of 0.2 ms they would be gone (min_radius 0.1 mm), and
    go while still pressed on each other. The log's n_deleted counts them,
    the area they leave is zero, and the last checkpoint holds no particle
    and no contact."""
    rows = []
    for k in range(3):
        for i in range(9 - k % 2):
            rows.append((0.001 + 0.002 * i + 0.001 * (k % 2), 0.001 + 0.00175 * k, 0.001))
    (tmp_path / "p.csv").write_text("x,y,radius,material\n" + "".join(f"{x},{y},{r},sand\n" for x, y, r in rows))
    (tmp_path / "c.ini").write_text(DECAY_BOX.replace("steps = 4000", "steps = 6000"))
    run = run_ok(run_dem2d, tmp_path)
    e = io.read_energy(run)
    assert e["n_deleted"][-1] == len(rows) == 26
    assert e["n_particles"][-1] == 0
    # contacts with shear history were there when decay began
    assert e["shear"][e["step"] == 1000][0] > 0 and e["n_deleted"][e["step"] == 1000][0] == 0
    # every disk shrinks by rate dt a step and goes in the step that takes it below min_radius: 0.9 mm at
    # 0.2 um a step is 4500 steps after step 1000, the last landing on min_radius to rounding
    gone = e["step"][np.argmax(e["n_deleted"] > 0)]
    assert 1000 + 4500 - 1 <= gone < 1000 + 4500 + 21
    assert e["n_deleted"][e["step"] == gone - 20][0] == 0
    # their contacts went with them
    import h5py
    with h5py.File(run / "checkpoints" / "ckpt_0000006000.h5", "r") as f:
        assert f["particles/id"].shape == (0,)
        # (an empty slot of the table has a == b)
        assert (f["contacts/a"][:] == f["contacts/b"][:]).all()
    assert e["shear"][-1] == 0 and e["spring"][-1] == 0


BAD = [
    ("[growth]\nmaterial = nosuch\nmax_radius = 0.01\n", "[growth] material: 'nosuch' is not a [material.NAME]"),
    ("[growth]\nmaterial = hydrate\n", "[growth] max_radius: required: no disk is of another material"),
    ("[growth]\nmaterial = hydrate\nmax_radius = 0.01\nstart_step = 10\nstop_step = 5\n",
     "[growth] stop_step: must be larger than start_step"),
    ("[growth]\nmaterial = hydrate\nmax_radius = 0.01\n[decay]\nmaterial = hydrate\nrate = 1\nmin_radius = 1e-4\n",
     "[decay] start_step: [growth] grows material 'hydrate' with no stop_step"),
    ("[growth]\nmaterial = hydrate\nmax_radius = 0.01\nfract = 0\n", "[growth] fract"),
    ("[decay]\nmaterial = hydrate\nmin_radius = 1e-4\n", "[decay] rate"),
    ("[growth]\n", "[growth] material: required key is missing"),
    ("[growth]\nmaterial = sand\nmax_radius = 0.01\n[material.sand]\ndensity = 1\nattraction = false\nkn = 1\n",
     "[growth] material: 'sand' does not attract itself under the Mie law"),
    # an expansion of 1.2 radii: the children would outgrow their parent in their first step
    ("[growth]\nmaterial = hydrate\nmax_radius = 0.01\nfract = 1\n[pair.hydrate.hydrate]\nstiffness_factor = 0.03\n",
     "[growth] fract: with the overlap spring of 'hydrate' (stiffness_factor 0.03) one expansion would be 1.26"),
    ("[growth]\nmaterial = hydrate\nmax_radius = 1e-4\n", "[growth] max_radius: seed id 0 has radius 0.001 m, above its split"),
]


@pytest.mark.parametrize("section,message", BAD)
def test_bad_growth_input_is_refused(run_dem2d, tmp_path, section, message):
    write_case(tmp_path, [(0.5, 0.5, 0.001, "hydrate")], section, steps=10)
    res = run_dem2d(["c.ini", "-o", "out"], cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert message in res.stderr
    assert "c.ini:" in res.stderr
    assert not (tmp_path / "out").exists()


def test_growth_of_a_fixed_disk_is_refused(run_dem2d, tmp_path):
    write_case(tmp_path, [], "[growth]\nmaterial = hydrate\nmax_radius = 0.01\n", steps=10)
    (tmp_path / "p.csv").write_text("x,y,radius,material,motion\n0.5,0.5,0.001,hydrate,fixed\n")
    res = run_dem2d(["c.ini", "-o", "out"], cwd=tmp_path)
    assert res.returncode == 2
    assert "[growth] material: disk id 0 of this material does not move freely" in res.stderr


def test_growth_past_half_the_periodic_box_goes_on_through_the_images(run_dem2d, tmp_path):
    """Growth raises the interaction range: 2 (cutoff 2.5 * 2 r + skin) passes
    the 0.5 m side at r = 0.0498 m, which used to stop the run. It goes on
    (a pair then acts through several images), and once the cutoff passes
    the side (r > 0.1 m) the disk meets its own images, with the energy of
    the box replicated (tests/test_small_box.py)."""
    from test_forces_bruteforce import snapshot_particles
    from test_small_box import replicated
    # growth stops 10 steps before the snapshot: the forces of its last step are then those of its radii
    write_case(tmp_path, [(0.25, 0.25, 0.01, "hydrate")],
               "[growth]\nmaterial = hydrate\nmax_radius = 1\nstop_step = 4990\n",
               steps=5000, dt=0.05, L=0.5, snap=5000, log_every=10)
    (tmp_path / "c.ini").write_text((tmp_path / "c.ini").read_text().replace("[domain]", "skin = 0.001\n[domain]"))
    res = run_dem2d(["c.ini", "-o", "out", "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    e = io.read_energy(tmp_path / "out")
    assert e["step"][-1] == 5000 and np.all(e["n_particles"] == 1)
    got = snapshot_particles(io.read_snapshot(io.list_snapshots(tmp_path / "out")[-1]))
    assert 0.1 < got["radius"][0] < 0.25
    ref = replicated(got, (0.5, 0.5, True, True), {"hydrate": dict(density=RHO, gamma=GAMMA, cutoff_factor=2.5)})
    assert ref["self_pairs"] > 0 and ref["mie"] < 0
    np.testing.assert_allclose(e["mie"][-1], ref["mie"], rtol=1e-10)
    np.testing.assert_allclose(got["pe"], ref["pe"], rtol=1e-10)
    assert abs(got["fx"][0]) + abs(got["fy"][0]) < 1e-12 * ref["pair_f"]   # the images' pulls cancel


def test_growth_into_the_contact_limit_stops_with_a_clear_error(run_dem2d, tmp_path):
    """A hydrate seed grows beside a grain of radius 0.06 m in a 0.3 m box
    (hydrate against grain is a contact law): once twice the contact
    distance plus skin, 2 (r + 0.06 + 0.001), passes the side (at r = 0.089
    m) the hydrate could touch two images of the grain under one shear
    history, and the run stops with the rule's message, not with wrong
    forces. The grain alone keeps the rule (2 (0.12 + 0.001) < 0.3)."""
    sand = "[material.sand]\ndensity = 2650\nattraction = false\nkn = 1e3\n"
    write_case(tmp_path, [(0.15, 0.15, 0.01, "hydrate"), (0.0, 0.0, 0.06, "sand")],
               "[growth]\nmaterial = hydrate\nmax_radius = 1\ngrain_search = 1e-6\n",
               steps=20000, dt=0.02, L=0.3, snap=0, log_every=10, extra=sand)
    (tmp_path / "c.ini").write_text((tmp_path / "c.ini").read_text().replace("[domain]", "skin = 0.001\n[domain]"))
    res = run_dem2d(["c.ini", "-o", "out", "--quiet"], cwd=tmp_path)
    assert res.returncode == 1, res.stderr
    assert ("growth: a periodic side (0.3 x 0.3 m) is shorter than twice the largest contact distance plus skin"
            in res.stderr), res.stderr
    # it stopped at the first list build past the rule: the disk grows by at most skin / (2 cutoff_factor)
    # = 0.0002 m between builds (so that, with the skin in the rule, it never touches two images at once)
    e = io.read_energy(tmp_path / "out")
    r = math.sqrt(e["growth_area"][-1] / math.pi)
    assert 0.089 - 0.0005 < r <= 0.089 + 0.0002, r


def test_split_orientation_repeats_with_the_seed_and_changes_with_another(run_dem2d, tmp_path):
    """The children's orientation is a keyed random number of the run's
    seed: seed 1 twice gives the same bits, seed 2 another orientation (the
    same radii and centroid)."""
    out = {}
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        d = tmp_path / name
        d.mkdir()
        write_case(d, [(0.5, 0.5, 0.001, "hydrate")], "[growth]\nmaterial = hydrate\nmax_radius = 0.0015\n",
                   steps=70, seed=seed, snap=0)
        out[name] = io.read_snapshot(io.list_snapshots(run_ok(run_dem2d, d))[-1]).particles
    assert len(out["a"]["x"]) == 3
    for k in ("x", "y", "radius", "id"):
        np.testing.assert_array_equal(out["a"][k], out["b"][k])
    angle = {n: np.sort(np.mod(np.arctan2(p["y"] - p["y"].mean(), p["x"] - p["x"].mean()), 2 * np.pi / 3))
             for n, p in out.items()}
    np.testing.assert_array_equal(out["a"]["radius"], out["c"]["radius"])
    assert abs(out["a"]["x"].mean() - out["c"]["x"].mean()) < 1e-15
    assert np.ptp(angle["a"]) < 1e-9 and np.ptp(angle["c"]) < 1e-9  # three at 120 degrees
    assert abs(angle["a"][0] - angle["c"][0]) > 1e-3


@pytest.mark.parametrize("field, value, message", [
    ("growth/n_splits", -1, "growth/n_splits is negative"),
    ("growth/done", 2, "growth/done is neither 0 nor 1"),
    ("growth/mass_grown", np.nan, "growth/mass_grown is not a finite mass"),
    ("growth/grain_search", -1.0, "growth/grain_search is not a length"),
    ("neighbours/skin", np.nan, "neighbours/skin is nan, not a positive length"),
    # a skin that reaches 1000 boxes of 1 m away: more image shifts than the lists encode (a skin past half
    # the box alone is no longer refused: the pairs then act through several images)
    ("neighbours/skin", 1000.0, "the saved state (neighbours/skin 1000 m): the largest interaction range plus skin"),
])
def test_a_crafted_growth_state_is_refused_on_resume(run_dem2d, tmp_path, field, value, message):
    """A lone seed without grains (grain_search = auto is 0 then) resumes as
    it is, and refuses each counter or skin no run could have saved."""
    import sumblock
    write_case(tmp_path, [(0.5, 0.5, 0.001, "hydrate")], "[growth]\nmaterial = hydrate\nmax_radius = 0.0015\n",
               steps=80, snap=0)
    run_ok(run_dem2d, tmp_path)
    good = tmp_path / "good"
    import shutil
    shutil.copytree(tmp_path / "out", good)
    res = run_dem2d(["--resume", "good", "--set", "run.steps=90", "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    with sumblock.edit(tmp_path / "out" / "checkpoints" / "ckpt_0000000080.h5") as h:
        h[field][...] = value
    res = run_dem2d(["--resume", "out", "--set", "run.steps=90"], cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert message in res.stderr


@pytest.mark.parametrize("law", ["contact", "mie"])
def test_max_pressure_stops_a_pressed_disk_where_its_overlaps_reach_it(run_dem2d, tmp_path, law):
    # A hydrate disk between two fixed grains, 2 h apart: it follows the
    # recursion until it touches them, and at the first step at whose start
    # it presses them harder than max_pressure, with a force of K (r - h) on
    # each over its width 2 r, it stops for good (nothing else moves: it is
    # centred). K is the hydrate-grain pair's kn (a grain
    # without attraction), or the Mie spring k_factor g / (r + R) (a grain
    # that attracts, g = 0.078 J/m^2 by the mixing rule)
    h, R, K, dt, steps = 0.1, 1.0, 1e3, 0.05, 1500
    P = 30.0 if law == "contact" else 0.3         # the Mie spring is 84 times softer
    rows = "x,y,radius,material,vx,vy,omega,motion\n" + "".join(
        f"{x},5,{r},{m},0,0,0,{mo}\n" for x, r, m, mo in ((5.0, 0.09, "hydrate", "free"),
                                                         (5.0 - R - h, R, "grain", "fixed"),
                                                         (5.0 + R + h, R, "grain", "fixed")))
    (tmp_path / "p.csv").write_text(rows)
    if law == "contact":
        extra = f"[material.grain]\ndensity = 2650\nattraction = false\nkn = 1e6\n[pair.grain.hydrate]\nkn = {K}\n"
    else:
        extra = "[material.grain]\ndensity = 2650\ngamma = 0.078\ncutoff_factor = 2.5\n"
    growth = "[growth]\nmaterial = hydrate\nmax_radius_fraction = 1\n"
    (tmp_path / "c.ini").write_text(BOX.format(steps=steps, dt=dt, L=10.0, log_every=100, snap=0, seed=1)
                                    + extra + growth + f"max_pressure = {P}\n")
    out = run_ok(run_dem2d, tmp_path)
    r = expected_radii(0.09, dt, steps)
    k_pair = K if law == "contact" else K_FACTOR * GAMMA / (r + R)
    pressure = np.where(r > h, 2 * k_pair * (r - h) / (2 * r), 0.0)
    k = int(np.argmax(pressure > P))          # the first radius that presses past P
    assert 0 < k < steps - 100
    snap = snapshots(out)[-1]
    last = snap.particles
    hyd = snap.materials["name"].index("hydrate")
    grown = last["radius"][last["material"] == hyd]
    assert grown == pytest.approx([r[k]], rel=1e-12)
    assert last["x"][last["material"] == hyd] == pytest.approx([5.0], abs=1e-9)
    # without the key it grows on through the grains (the paper's rule)
    (tmp_path / "c.ini").write_text(BOX.format(steps=steps, dt=dt, L=10.0, log_every=100, snap=0, seed=1)
                                    + extra + growth)
    free = snapshots(run_ok(run_dem2d, tmp_path, "--force"))[-1].particles
    assert free["radius"][free["material"] == hyd] == pytest.approx([r[-1]], rel=1e-12)
    assert r[-1] > r[k] * 1.05
