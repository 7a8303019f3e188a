"""Capillary growth (docs/model.md §13, "Capillary growth"): `[growth] rule =
capillary` grows each disk's area at `area_rate` times its keyed spread
factor, bounded on the crystal's face by `crystallisation_pressure`; and
the thermostat's `reduced_temperature`, which keeps a growing liquid at
one kT / (g sigma) whatever its disks' size.

Each law against an independent computation: the recursion of a lone
disk to rounding, a disk between two fixed grains stopping where its
face stress (normal force over the arc it wets) reaches the bound, the
energy of one capillary expansion booked to 1e-12, the thermostat's mean
kinetic energy, and every new key's bad values.
"""
import math
import shutil

import numpy as np
import pytest

from dem2d_analysis import io
from test_growth import BOX, GAMMA, K_FACTOR, RHO, run_ok, snapshots, write_case

M64 = (1 << 64) - 1
PURPOSE_RATE = 0x6a09e667f3bcc909


def _mix(z):
    """splitmix64's finaliser (src/physics/thermostat.c)."""
    z = (z + 0x9E3779B97F4A7C15) & M64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M64
    return z ^ (z >> 31)


def keyed_uniform(seed, ident, step, purpose):
    """thermostat_uniform(seed, id, step, purpose): a number in (0, 1)."""
    h = _mix(_mix(_mix(_mix(seed) ^ (ident & M64)) ^ (step & M64)) ^ purpose)
    return ((h >> 11) + 0.5) / 9007199254740992.0


def spread(seed, ident):
    """A disk's growth-rate factor under rule = capillary: 0.5 + u in (0.5, 1.5)."""
    return 0.5 + keyed_uniform(seed, ident, 0, PURPOSE_RATE)


def capillary_radii(r0, rate, w, dt, n, fract=0.2):
    """r <- r sqrt(1 + rate w dt), the step at most dr_E (docs/model.md §13),
    written r x / (1 + sqrt(1 + x)) as dem2d does (no cancellation as x -> 0)."""
    r = [r0]
    for _ in range(n):
        sigma = 2 * r[-1]
        D = K_FACTOR * GAMMA / sigma
        drE = math.sqrt(fract * GAMMA * sigma / (2 * D))
        x = rate * w * dt
        r.append(r[-1] + min(r[-1] * x / (1 + math.sqrt(1 + x)), drE))
    return np.array(r)


@pytest.mark.parametrize("rate,steps", [(0.4, 200), (400.0, 40)])
def test_lone_disk_follows_the_capillary_recursion(run_dem2d, tmp_path, rate, steps):
    """A slow rate (the area's own, 1e-12) and a fast one that the energy
    limit dr_E bounds at every step."""
    dt = 5e-4
    write_case(tmp_path, [(0.5, 0.5, 0.001, "hydrate")],
               f"[growth]\nmaterial = hydrate\nmax_radius = 0.5\nrule = capillary\narea_rate = {rate}\n",
               steps=steps, dt=dt, log_every=10, snap=20, seed=3)
    out = run_ok(run_dem2d, tmp_path)
    want = capillary_radii(0.001, rate, spread(3, 0), dt, steps)
    for s in snapshots(out):
        assert s.particles["radius"][0] == pytest.approx(want[s.step], rel=1e-12)
    if rate > 100:
        # every step was the energy limit's: r_{n+1} = r_n (1 + 2 sqrt(fract / (2 k_factor)))
        assert want[-1] == pytest.approx(0.001 * (1 + 2 * math.sqrt(0.2 / (2 * K_FACTOR))) ** steps, rel=1e-9)


def test_the_spread_differs_between_disks_and_repeats_with_the_seed(run_dem2d, tmp_path):
    rows = [(0.2 + 0.3 * k, 0.5, 0.001, "hydrate") for k in range(3)]
    growth = "[growth]\nmaterial = hydrate\nmax_radius = 0.5\nrule = capillary\narea_rate = 2\n"
    write_case(tmp_path, rows, growth, steps=100, dt=1e-3, log_every=50, snap=100, seed=11)
    last = snapshots(run_ok(run_dem2d, tmp_path))[-1].particles
    for k in range(3):
        want = capillary_radii(0.001, 2.0, spread(11, k), 1e-3, 100)[-1]
        assert last["radius"][list(last["id"]).index(k)] == pytest.approx(want, rel=1e-12)
    assert len(set(np.round(last["radius"], 15))) == 3


# fixed grains without attraction, and the hydrate-grain contact's own kn
GRAIN = "[material.grain]\ndensity = 2650\nattraction = false\nkn = 1e6\n[pair.grain.hydrate]\nkn = 1e3\n"


def face_case(tmp_path, P, steps, dt=0.05, window=1, far=False, extra="", r0=0.09, fraction=1):
    """A hydrate disk of r0 = 0.09 m midway between two fixed grains of 1 m
    whose surfaces are 2 h = 0.2 m apart (a contact law of kn = K with
    them), and optionally a second hydrate disk far from both. The split
    radius is fraction times the grains' radius; a disk dissolves no
    smaller than a split's child of it."""
    h, R = 0.1, 1.0
    rows = "x,y,radius,material,vx,vy,omega,motion\n" + "".join(
        f"{x},{y},{r},{m},0,0,0,{mo}\n" for x, y, r, m, mo in (
            (5.0, 5.0, r0, "hydrate", "free"), (5.0 - R - h, 5.0, R, "grain", "fixed"),
            (5.0 + R + h, 5.0, R, "grain", "fixed")) + (((5.0, 8.5, 0.05, "hydrate", "free"),) if far else ()))
    (tmp_path / "p.csv").write_text(rows)
    growth = (f"[growth]\nmaterial = hydrate\nmax_radius_fraction = {fraction}\nrule = capillary\n"
              f"area_rate = 1\n"
              f"nucleus = 1\ncrystallisation_pressure = {P}\nface_window = {window}\n{extra}")
    (tmp_path / "c.ini").write_text(BOX.format(steps=steps, dt=dt, L=10.0, log_every=100, snap=steps, seed=1)
                                    + GRAIN + growth)


def face_stress(r, h=0.1, R=1.0, K=1e3):
    """The disk's force on one grain over the arc it wets there: K (r - h)
    over 2 R asin(r / (R + h))."""
    return np.where(r > h, K * (r - h), 0.0) / (2 * R * np.arcsin(r / (R + h)))


def test_a_disk_between_fixed_grains_grows_until_its_face_stress_is_the_bound(run_dem2d, tmp_path):
    """Growth slows as (1 - p / P) and stops where p = P: the radius there,
    solved from the face stress, to 1e-9; the disk stays centred."""
    from scipy.optimize import brentq
    P = 30.0
    face_case(tmp_path, P, steps=2000)
    out = run_ok(run_dem2d, tmp_path)
    snap = snapshots(out)[-1]
    last = snap.particles
    r_star = brentq(lambda r: face_stress(np.array(r)) - P, 0.1 + 1e-9, 0.2)
    hyd = last["material"] == snap.materials["name"].index("hydrate")
    assert last["radius"][hyd][0] == pytest.approx(r_star, rel=1e-9)
    assert float(face_stress(last["radius"][hyd])[0]) == pytest.approx(P, rel=1e-8)
    assert last["x"][hyd][0] == pytest.approx(5.0, abs=1e-9)
    # without the bound it grows on through the grains (in 25 steps: past r* in about 7)
    face_case(tmp_path, P, steps=25)
    text = (tmp_path / "c.ini").read_text().replace(f"crystallisation_pressure = {P}\nface_window = 1\n", "")
    (tmp_path / "c.ini").write_text(text)
    free = snapshots(run_ok(run_dem2d, tmp_path, "--force"))[-1].particles
    assert free["radius"][hyd][0] > 1.2 * r_star


@pytest.mark.parametrize("fraction", [0.15, 0.25])
def test_a_disk_pressed_above_the_bound_dissolves_back_to_it(run_dem2d, tmp_path, fraction):
    """The face is two-way: a disk that starts at 0.12 m, pressing the
    grains with three times the bound, dissolves as (1 - p / P), at most
    -1, until p = P (the same r* as growth reaches from below), or until it
    is a split's child of its split radius (0.25 m: child 0.116 m, above
    r*), no smaller. The net mass grown is negative."""
    from scipy.optimize import brentq
    P = 30.0
    face_case(tmp_path, P, steps=2000, r0=0.12, fraction=fraction)
    assert float(face_stress(np.array(0.12))) > 3 * P
    out = run_ok(run_dem2d, tmp_path)
    snap = snapshots(out)[-1]
    hyd = snap.particles["material"] == snap.materials["name"].index("hydrate")
    r_star = brentq(lambda r: face_stress(np.array(r)) - P, 0.1 + 1e-9, 0.2)
    child = fraction / (1 + 2 / math.sqrt(3))
    want = max(r_star, child)
    assert (child < r_star) == (fraction == 0.15)
    assert snap.particles["radius"][hyd][0] == pytest.approx(want, rel=1e-9)
    e = io.read_energy(out)
    assert e["mass_grown"][-1] == pytest.approx(RHO * math.pi * (want ** 2 - 0.12 ** 2), rel=1e-9)


def test_a_disk_away_from_every_grain_stops_with_the_face(run_dem2d, tmp_path):
    """A disk that wets no grain grows by the factor of all the grains
    together: it stops when the face does, although nothing presses it."""
    face_case(tmp_path, 30.0, steps=3000, far=True)
    out = run_ok(run_dem2d, tmp_path)
    snaps = snapshots(out)
    face_case(tmp_path, 30.0, steps=3100, far=True)
    later = snapshots(run_ok(run_dem2d, tmp_path, "--force"))[-1].particles
    last = snaps[-1].particles
    far_now = last["radius"][last["id"] == 3][0]
    far_later = later["radius"][later["id"] == 3][0]
    assert far_now > 0.05 * 1.05               # it grew while the face was below the bound
    assert far_later == pytest.approx(far_now, rel=1e-9)


def test_a_resume_continues_the_face_averages_bit_for_bit(run_dem2d, tmp_path):
    face_case(tmp_path, 30.0, steps=60, window=40, far=True)
    text = (tmp_path / "c.ini").read_text().replace("checkpoint_every = 0", "checkpoint_every = 30")
    (tmp_path / "c.ini").write_text(text)
    whole = run_ok(run_dem2d, tmp_path)
    shutil.copytree(whole, tmp_path / "half")
    ck = tmp_path / "half" / "checkpoints"
    for f in ck.iterdir():
        if f.name != "ckpt_0000000030.h5":
            f.unlink()
    res = run_dem2d(["--resume", "half", "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    a = io.read_snapshot(io.list_snapshots(whole)[-1]).particles
    b = io.read_snapshot(io.list_snapshots(tmp_path / "half")[-1]).particles
    for k in ("x", "radius", "vx"):
        np.testing.assert_array_equal(a[k], b[k])


def test_a_grain_that_decay_deletes_leaves_the_face_before_the_checkpoint(run_dem2d, tmp_path):
    """A free disk of another material (a grain to the face bound) shrinks
    under [decay] and is deleted in the first step, long before growth (and
    its face passes) start at step 25: the checkpoint of step 20 holds the
    face of the live grains only, and a resume from it goes on bit for
    bit."""
    ice = ("[material.ice]\ndensity = 900\nattraction = false\nkn = 1e6\n"
           "[decay]\nmaterial = ice\nrate = 2\nmin_radius = 0.01\n")
    face_case(tmp_path, 30.0, steps=30, window=10, extra="start_step = 25\n")
    rows = (tmp_path / "p.csv").read_text() + "8,2,0.06,ice,0,0,0,free\n"
    (tmp_path / "p.csv").write_text(rows)
    text = (tmp_path / "c.ini").read_text().replace("checkpoint_every = 0", "checkpoint_every = 10") + ice
    (tmp_path / "c.ini").write_text(text)
    whole = run_ok(run_dem2d, tmp_path)
    shutil.copytree(whole, tmp_path / "half")
    for f in (tmp_path / "half" / "checkpoints").iterdir():
        if f.name != "ckpt_0000000020.h5":
            f.unlink()
    res = run_dem2d(["--resume", "half", "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    a = (whole / "energy.csv").read_bytes()
    b = (tmp_path / "half" / "energy.csv").read_bytes()
    assert a == b
    assert io.read_snapshot(io.list_snapshots(whole)[-1]).particles["radius"].size == 3


def test_a_crafted_face_state_is_refused_on_resume(run_dem2d, tmp_path):
    import sumblock
    face_case(tmp_path, 30.0, steps=40, window=10)
    text = (tmp_path / "c.ini").read_text().replace("checkpoint_every = 0", "checkpoint_every = 40")
    (tmp_path / "c.ini").write_text(text)
    run_ok(run_dem2d, tmp_path)
    shutil.copytree(tmp_path / "out", tmp_path / "ids")
    with sumblock.edit(tmp_path / "out" / "checkpoints" / "ckpt_0000000040.h5") as h:
        h["growth/face_force"][0] = -1.0
    res = run_dem2d(["--resume", "out", "--set", "run.steps=50"], cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert "growth/face_force or face_arc" in res.stderr
    # ids of no live grain would switch the bound off unseen
    with sumblock.edit(tmp_path / "ids" / "checkpoints" / "ckpt_0000000040.h5") as h:
        h["growth/face_id"][...] = h["growth/face_id"][...] + 100
    res = run_dem2d(["--resume", "ids", "--set", "run.steps=50"], cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert "growth/face_id does not list every live grain" in res.stderr


BAD = [
    ("rule = capillary\n", "[growth] area_rate: required by rule = capillary"),
    ("area_rate = 1\n", "[growth] area_rate: only used by rule = capillary"),
    ("rule = capillary\narea_rate = 1\nmax_pressure = 10\n", "[growth] max_pressure: only used by rule = paper"),
    ("rule = capillary\narea_rate = 1\nface_window = 10\n",
     "[growth] face_window: only used with crystallisation_pressure"),
    ("rule = capillary\narea_rate = 0\n", "[growth] area_rate"),
    ("rule = capillary\narea_rate = 1\ncrystallisation_pressure = -5\n", "[growth] crystallisation_pressure"),
    ("rule = capillary\narea_rate = 1\ncrystallisation_pressure = 5\nface_window = 0\n", "[growth] face_window"),
    ("rule = capillary\narea_rate = 1\nnucleus = 0\n", "[growth] nucleus"),
    ("nucleus = 3\n", "[growth] nucleus: only used by rule = capillary"),
    ("rule = crystal\n", "[growth] rule"),
    ("control = maybe\n", "[growth] control"),
]


@pytest.mark.parametrize("keys,message", BAD)
def test_bad_capillary_input_is_refused(run_dem2d, tmp_path, keys, message):
    write_case(tmp_path, [(0.5, 0.5, 0.001, "hydrate")], "[growth]\nmaterial = hydrate\nmax_radius = 0.01\n" + keys,
               steps=10)
    res = run_dem2d(["c.ini", "-o", "out"], cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert message in res.stderr
    assert "c.ini:" in res.stderr
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------ reduced_temperature

LIQUID = """[run]
steps = {steps}
dt = 0.05
seed = 5
[domain]
xmin = 0
xmax = 24
ymin = 0
ymax = 24
periodic_x = true
periodic_y = true
[material.fluid]
density = 1000
gamma = 0.039
cutoff_factor = 2.5
[particles.gas]
generator = hex
material = fluid
radius = {radius}
spacing = 1.6
[thermostat.heat]
material = fluid
method = langevin
reduced_temperature = {T}
damping = 0.5
[output]
log_every = 10
snapshot_every = 0
checkpoint_every = 0
"""


@pytest.mark.parametrize("radius", [0.3, 0.45])
def test_reduced_temperature_holds_kT_at_its_share_of_g_sigma(run_dem2d, tmp_path, radius):
    """A Langevin thermostat on reduced_temperature T* holds the mean kinetic
    energy per disk at T* g (2 r): the time average over the last 4000 steps
    of 225 disks within 2.5 % (about 4 standard errors), for two sizes whose
    kT differ by 1.5."""
    T = 0.5
    (tmp_path / "c.ini").write_text(LIQUID.format(steps=6000, radius=radius, T=T))
    out = run_ok(run_dem2d, tmp_path)
    e = io.read_energy(out)
    half = e["step"] >= 2000
    ke = e["kinetic"][half] / e["n_particles"][half]
    assert ke.mean() == pytest.approx(T * 0.039 * 2 * radius, rel=0.025)


THERMO_BAD = [
    ("reduced_temperature = 0.4\nkinetic_energy = 1\n",
     "[thermostat.heat] reduced_temperature: give kinetic_energy or reduced_temperature, not both"),
    ("", "[thermostat.heat] kinetic_energy: required (or reduced_temperature)"),
    ("reduced_temperature = -1\n", "[thermostat.heat] reduced_temperature"),
]


@pytest.mark.parametrize("keys,message", THERMO_BAD)
def test_bad_reduced_temperature_is_refused(run_dem2d, tmp_path, keys, message):
    text = LIQUID.format(steps=10, radius=0.3, T=0.5).replace("reduced_temperature = 0.5\n", keys)
    (tmp_path / "c.ini").write_text(text)
    res = run_dem2d(["c.ini", "-o", "out"], cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert message in res.stderr
    assert not (tmp_path / "out").exists()


def test_reduced_temperature_needs_a_material_with_a_mie_law(run_dem2d, tmp_path):
    text = LIQUID.format(steps=10, radius=0.3, T=0.5)
    res_text = text.replace("material = fluid\nmethod", "method")
    (tmp_path / "c.ini").write_text(res_text)
    res = run_dem2d(["c.ini", "-o", "out"], cwd=tmp_path)
    assert res.returncode == 2 and "reduced_temperature: needs material" in res.stderr
    grains = text.replace("gamma = 0.039\ncutoff_factor = 2.5\n", "attraction = false\nkn = 100\n")
    (tmp_path / "c.ini").write_text(grains)
    res = run_dem2d(["c.ini", "-o", "out"], cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert "reduced_temperature: material 'fluid' does not attract itself under the Mie law" in res.stderr


@pytest.mark.parametrize("n_cluster", [12, 9])
def test_only_the_condensed_phase_grows(run_dem2d, tmp_path, n_cluster):
    """A cluster of touching disks and two lone disks beyond the attraction's
    reach (a liquid's vapour): with 12 disks in the cluster (at least 10,
    GROWTH_NUCLEUS) only the cluster grows, every step, and the lone disks
    keep their radius; with 9 no cluster is a nucleus yet and all of them
    grow (docs/model.md §13, "Capillary growth")."""
    r = 0.01
    rows = [(0.3 + 2 * r * (k % 4) + r * ((k // 4) % 2), 0.3 + 2 * r * math.sqrt(0.75) * (k // 4), r, "hydrate")
            for k in range(n_cluster)]
    rows += [(0.8, 0.8, r, "hydrate"), (0.8, 0.1, r, "hydrate")]
    growth = "[growth]\nmaterial = hydrate\nmax_radius = 0.5\nrule = capillary\narea_rate = 2\n"
    write_case(tmp_path, rows, growth, steps=40, dt=1e-3, log_every=10, snap=1)
    snaps = snapshots(run_ok(run_dem2d, tmp_path))
    for a, b in zip(snaps, snaps[1:]):
        ra, rb = a.particles["radius"], b.particles["radius"]
        lone = np.isin(b.particles["id"], [n_cluster, n_cluster + 1])
        assert np.all(rb[~lone] > ra[~lone])
        if n_cluster >= 10:
            np.testing.assert_array_equal(rb[lone], ra[lone])
        else:
            assert np.all(rb[lone] > ra[lone])


def test_a_disk_that_leaves_its_grain_grows_again(run_dem2d, tmp_path):
    """A disk pressed into a fixed grain (a face stress far above the bound)
    and moving off it at 1 m/s: it does not grow while it presses, and grows
    again once it has left, although the grain's averaged force and arc,
    both decaying, keep their ratio (the face is that of the grains the
    crystal wets now)."""
    rows = ("x,y,radius,material,vx,vy,omega,motion\n5,5,1,grain,0,0,0,fixed\n"
            "6.07,5,0.09,hydrate,1,0,0,free\n")
    (tmp_path / "p.csv").write_text(rows)
    growth = ("[growth]\nmaterial = hydrate\nmax_radius = 0.5\nmax_radius_fraction = 1\nrule = capillary\n"
              "area_rate = 1\nnucleus = 1\n"
              "crystallisation_pressure = 1\nface_window = 50\n")
    (tmp_path / "c.ini").write_text(BOX.format(steps=200, dt=0.01, L=10.0, log_every=10, snap=10, seed=1)
                                    + GRAIN + growth)
    snaps = snapshots(run_ok(run_dem2d, tmp_path))
    r = {s.step: float(s.particles["radius"][s.particles["material"] == s.materials["name"].index("hydrate")][0])
         for s in snaps}
    assert r[10] == pytest.approx(0.09, rel=1e-12)        # pressed: no growth
    assert r[200] > 1.3 * 0.09                            # off the grain: it grows on (1.10 if held)


@pytest.mark.parametrize("nucleus, held", [(10, False), (1, True)])
def test_a_lone_seed_has_no_face_until_it_is_a_nucleus(run_dem2d, tmp_path, nucleus, held):
    """A lone seed pressed into a fixed grain, far above the bound: with the
    default nucleus of 10 disks it is not yet a crystal with a face (a seed
    the liquid's temperature sends wandering would otherwise be held by
    every grain it hits) and grows; with nucleus = 1 it is one, and is held."""
    rows = "x,y,radius,material,vx,vy,omega,motion\n5,5,1,grain,0,0,0,fixed\n6.07,5,0.09,hydrate,0,0,0,free\n"
    (tmp_path / "p.csv").write_text(rows)
    growth = ("[growth]\nmaterial = hydrate\nmax_radius = 0.5\nmax_radius_fraction = 1\nrule = capillary\n"
              f"area_rate = 1\nnucleus = {nucleus}\ncrystallisation_pressure = 1\nface_window = 1\n")
    (tmp_path / "c.ini").write_text(BOX.format(steps=10, dt=0.01, L=10.0, log_every=10, snap=10, seed=1)
                                    + GRAIN + growth)
    last = snapshots(run_ok(run_dem2d, tmp_path))[-1]
    r = float(last.particles["radius"][last.particles["material"] == last.materials["name"].index("hydrate")][0])
    if held:
        assert r == pytest.approx(0.09, rel=1e-12)
    else:
        assert r > 0.09 * (1 + 1e-4)


@pytest.mark.parametrize("control", [False, True])
def test_a_controls_seed_is_neither_grown_nor_heated(run_dem2d, tmp_path, control):
    """[growth] control = true: the seed keeps its radius and no thermostat
    acts on it (a heated seed would push the grains: the hydrate's heat is
    its effect, docs/model.md §15); without it the same thermostat heats it
    and it grows."""
    thermo = ("[thermostat.liquid]\nmaterial = hydrate\nmethod = langevin\nkinetic_energy = 1e-6\n"
              "damping = 5\nremove_drift = false\n")
    write_case(tmp_path, [(0.5, 0.5, 0.01, "hydrate")],
               "[growth]\nmaterial = hydrate\nmax_radius = 0.5\nrule = capillary\narea_rate = 1\n"
               + ("control = true\n" if control else ""), steps=200, dt=1e-3, log_every=50, snap=200,
               extra=thermo)
    out = run_ok(run_dem2d, tmp_path)
    e = io.read_energy(out)
    last = snapshots(out)[-1].particles
    if control:
        assert last["radius"][0] == 0.01 and last["vx"][0] == 0 and last["vy"][0] == 0
        assert np.all(e["work_thermostat"] == 0) and np.all(e["kinetic"] == 0)
    else:
        assert last["radius"][0] > 0.01 * (1 + 0.05) and e["kinetic"][-1] > 0 and e["work_thermostat"][-1] != 0
