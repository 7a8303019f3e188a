"""The adhesion of a repulsive hydrate-grain law (docs/model.md §5).

`[pair.A.B] adhesion = W` with `adhesion_range = q` gives the repulsive law
an attraction over the last l = q sigma beyond contact: at a gap h, with
x = h / l, the energy -e (1 - 3 x^2 + 2 x^3) and the normal force
-6 e x (1 - x) / l, e = 2 pi W a^2 / l the binding at contact of the
attracting disk of radius a; under overlap the spring kn d^2 / 2 - e.

- a hydrate probe held at gaps across the tail and in overlap feels that
  force and stores that energy (the log's probe force and mie column);
- a free hydrate disk released inside the tail oscillates in the well,
  its energy conserved to the integrator's order;
- growth books the change of the adhesion in work_growth
  (tests/test_growth_energy.py, to 1e-12);
- without adhesion the law is today's, bit for bit;
- bad inputs: adhesion on a law that is not repulsive between an
  attracting material and one that does not, adhesion without its range,
  a range without adhesion (with adhesion = 0 it is allowed: a sweep's
  control), a range out of (0, 1].
"""
import numpy as np
import pytest

from dem2d_analysis.io import read_energy

RG = 4.55e-6          # grain radius [m] (the silt's)
RH = RG / 30.0        # hydrate radius
KN = 1e8              # the pair's kn [N/m]
W = 0.02              # work of adhesion [J/m^2]
Q = 0.05              # adhesion_range
RHO_H = 920.0


def binding(a, sigma, w=W, q=Q):
    ell = q * sigma
    return 2 * np.pi * w * a * a / ell, ell


def case(tmp_path, rows, steps=1, dt=1e-10, pair=None, probe="", extra_mat="", growth=""):
    pair = (f"[pair.quartz.hydrate]\nkn = {KN}\nadhesion = {W}\nadhesion_range = {Q}\n"
            if pair is None else pair)
    ini = (f"[run]\nsteps = {steps}\ndt = {dt}\n"
           "[domain]\nxmin = -1e-4\nxmax = 1e-4\nymin = -1e-4\nymax = 1e-4\nwall_stiffness = 1e6\n"
           "[material.quartz]\ndensity = 2650\nattraction = false\nkn = 3.8e10\n"
           f"[material.hydrate]\ndensity = {RHO_H}\ngamma = 0.078\n{extra_mat}"
           f"{pair}{probe}{growth}"
           "[particles]\nfile = p.csv\n[output]\nlog_every = 1\nsnapshot_every = 0\n")
    (tmp_path / "case.ini").write_text(ini)
    (tmp_path / "p.csv").write_text(rows)


def run(run_dem2d, tmp_path, *args):
    res = run_dem2d(["case.ini", "-o", "out", "--quiet", *args], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return read_energy(tmp_path / "out")


@pytest.mark.parametrize("x", [-0.2, 0.0, 0.25, 0.5, 0.8, 1.1])
def test_the_probe_feels_the_tail(x, run_dem2d, tmp_path):
    """A hydrate probe held at the gap x l from a fixed grain (x < 0: an
    overlap of -x l): the force along the line of centres and the pair's
    energy are the law's."""
    sigma = RG + RH
    e, ell = binding(RH, sigma)
    xc = float(repr(sigma + x * ell))
    rows = f"x,y,radius,material,motion,group\n0,0,{RG},quartz,fixed,\n{xc!r},0,{RH},hydrate,prescribed,probe\n"
    case(tmp_path, rows, probe="[group.probe]\nmotion = prescribed\n")
    log = run(run_dem2d, tmp_path)
    h = xc - sigma
    if h < 0:
        f, w = KN * (-h), -e
        spring = 0.5 * KN * h * h
    elif h < ell:
        t = h / ell
        f, w, spring = -6 * e * t * (1 - t) / ell, -e * (1 - 3 * t * t + 2 * t ** 3), 0.0
    else:
        f = w = spring = 0.0
    np.testing.assert_allclose(log["probe_fx"][0], f, rtol=1e-9, atol=1e-12 * e / ell)
    np.testing.assert_allclose(log["mie"][0], w, rtol=1e-9, atol=1e-15 * e)
    np.testing.assert_allclose(log["spring"][0], spring, rtol=1e-9, atol=1e-15 * e)
    assert log["probe_fy"][0] == 0


def energy_error(run_dem2d, tmp_path, dt, steps):
    sigma = RG + RH
    e, ell = binding(RH, sigma)
    rows = f"x,y,radius,material,motion\n0,0,{RG},quartz,fixed\n{sigma + 0.7 * ell!r},0,{RH},hydrate,free\n"
    case(tmp_path, rows, steps=steps, dt=dt)
    log = run(run_dem2d, tmp_path)
    ke = log["kinetic"]
    assert ke.max() > 0.3 * e            # it fell into the well and moved through it
    return np.abs(log["balance"] - log["balance"][0]).max() / e


def test_a_disk_in_the_well_keeps_its_energy(run_dem2d, tmp_path):
    """Released at rest at 0.7 l it falls into the well, hits the grain's
    spring and swings back: the energy is conserved to the velocity
    Verlet's order, its error a quarter to an eighth at half the step
    (the force's slope jumps at contact, from 6 e / l^2 to kn, which
    each crossing pays for). A binding booked wrong at contact would err
    by e itself."""
    m = RHO_H * np.pi * RH ** 2
    dt = 0.05 * np.sqrt(m / KN)
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    err1 = energy_error(run_dem2d, tmp_path / "a", dt, 4000)
    err2 = energy_error(run_dem2d, tmp_path / "b", dt / 2, 8000)
    assert err1 < 1e-3, err1
    assert 3 < err1 / err2 < 10, (err1, err2)


def test_without_adhesion_the_law_is_todays(run_dem2d, tmp_path):
    """adhesion = 0 is the repulsive law bit for bit."""
    sigma = RG + RH
    rows = f"x,y,radius,material,motion\n0,0,{RG},quartz,fixed\n{sigma - 1e-9!r},0,{RH},hydrate,free\n"
    out = []
    for k, pair in enumerate([f"[pair.quartz.hydrate]\nkn = {KN}\n",
                              f"[pair.quartz.hydrate]\nkn = {KN}\nadhesion = 0\n"]):
        d = tmp_path / str(k)
        d.mkdir()
        case(d, rows, steps=300, pair=pair)
        out.append((d / "out" / "energy.csv") if run(run_dem2d, d) is not None else None)
    a, b = (p.read_text().splitlines() for p in out)
    assert a == b


@pytest.mark.parametrize("pair, at, key, words", [
    ("[pair.hydrate.hydrate2]\nadhesion = 0.01\nadhesion_range = 0.05\n", "adhesion =", "adhesion",
     "only used by law = repulsive"),
    ("[pair.quartz.hydrate]\nlaw = contact\nadhesion = 0.01\nadhesion_range = 0.05\n", "adhesion =", "adhesion",
     "only used by law = repulsive"),
    ("[pair.quartz.quartz2]\nadhesion = 0.01\nadhesion_range = 0.05\n", "adhesion =", "adhesion",
     "only used by law = repulsive"),
    ("[pair.hydrate.hydrate2]\nlaw = repulsive\nadhesion = 0.01\nadhesion_range = 0.05\n", "adhesion =",
     "adhesion", "both materials attract"),
    ("[pair.quartz.hydrate]\nadhesion = 0.01\n", "adhesion =", "adhesion_range", "required with adhesion"),
    ("[pair.quartz.hydrate]\nadhesion_range = 0.05\n", "adhesion_range =", "adhesion_range",
     "has no effect without adhesion"),
    ("[pair.quartz.hydrate]\nadhesion_range = 0.05\nadhesion = 0\n[run]\nbogus = 1\n", "bogus =", "bogus", "unknown key"),
    ("[pair.quartz.hydrate]\nadhesion = 0.01\nadhesion_range = 1.5\n", "adhesion_range =", "adhesion_range", "1.5"),
    ("[pair.quartz.hydrate]\nadhesion = 0.01\nadhesion_range = 0\n", "adhesion_range =", "adhesion_range", "0"),
    ("[pair.quartz.hydrate]\nadhesion = -0.01\nadhesion_range = 0.05\n", "adhesion =", "adhesion", "-0.01"),
    ("[pair.quartz.hydrate]\nadhesion = nan\nadhesion_range = 0.05\n", "adhesion =", "adhesion", "nan"),
    ("[pair.quartz.hydrate]\nadhesion = 1e300\nadhesion_range = 1e-300\n", "adhesion =", "adhesion", "1e300"),
    ("[pair.quartz.hydrate]\nadhesion = 0.04\nadhesion_range = 1e-300\n", "adhesion_range =", "adhesion_range",
     "1e-300"),
])
def test_bad_adhesion(pair, at, key, words, run_dem2d, tmp_path):
    """Each names the file, the line of the key it concerns and the key,
    and nothing is written."""
    rows = f"x,y,radius,material\n0,0,{RG},quartz\n{3 * RG},0,{RH},hydrate\n"
    case(tmp_path, rows, pair=pair, extra_mat="[material.hydrate2]\ndensity = 920\ngamma = 0.078\n"
         "[material.quartz2]\ndensity = 2650\nattraction = false\nkn = 1e9\n")
    res = run_dem2d(["case.ini", "-o", "out", "--quiet"], cwd=tmp_path)
    assert res.returncode != 0
    line = next(n for n, t in enumerate((tmp_path / "case.ini").read_text().splitlines(), 1) if t.startswith(at))
    assert f"case.ini:{line}" in res.stderr and key in res.stderr, res.stderr
    assert words in res.stderr, res.stderr
    if at == "bogus =":
        assert "adhesion" not in res.stderr, res.stderr   # adhesion = 0 with its range is no error
    assert not (tmp_path / "out" / "energy.csv").exists()


# ---------------------------------------------------------------- the analysis

def _box_run(run_dem2d, tmp_path, rows, extra="", L=0.01):
    import test_capillary
    return test_capillary.run0(run_dem2d, tmp_path, rows, L=L, extra=extra)


def test_face_stress_counts_the_adhesions_pull(run_dem2d, tmp_path):
    """One hydrate disk pressed into a fixed grain and two in its tail:
    face_stress's force is kn times the overlap plus the two pulls, and
    it is the grain's own force from dem2d projected on each normal."""
    import math
    from dem2d_analysis import capillary, io
    R, r, c, q, w = 1e-3, 1e-4, 5e-3, 0.05, 0.03
    sigma = R + r
    ell = q * sigma
    dists, angles = (sigma - 2e-6, sigma + 0.3 * ell, sigma + 0.6 * ell), (0.0, 0.4, 1.2)
    rows = [(c, c, R, "quartz", "fixed", 0, 0)] + [
        (c + d * math.cos(a), c + d * math.sin(a), r, "hydrate", "free", 0, 0) for d, a in zip(dists, angles)]
    extra = f"[pair.quartz.hydrate]\nkn = 1e5\nadhesion = {w}\nadhesion_range = {q}\n"
    run = _box_run(run_dem2d, tmp_path, rows, extra=extra)
    snap = io.read_snapshot(io.list_snapshots(run)[0])
    cfg = io.config_dict(snap.config)
    force, arc, _ = capillary.face_stress(snap, cfg, [0])
    e, _ = binding(r, sigma, w, q)
    pulls = [-6 * e * x * (1 - x) / ell for x in ((d - sigma) / ell for d in dists[1:])]
    want = 1e5 * (sigma - dists[0]) + sum(pulls)
    assert abs(force - want) <= 1e-9 * abs(want)
    g = snap.particles["id"] == 0
    fx = -sum(f * math.cos(a) for f, a in zip([1e5 * (sigma - dists[0])] + pulls, angles))
    fy = -sum(f * math.sin(a) for f, a in zip([1e5 * (sigma - dists[0])] + pulls, angles))
    assert abs(snap.particles["fx"][g][0] - fx) <= 1e-9 * abs(want)
    assert abs(snap.particles["fy"][g][0] - fy) <= 1e-9 * abs(want)


@pytest.mark.parametrize("theta", [90.0, 120.0, 150.0, 180.0])
def test_contact_angle_of_a_lattice_cap(theta, run_dem2d, tmp_path):
    """A cap of disks on a triangular lattice cut from a circle of radius
    rho that meets the grain at theta (centre at D^2 = R^2 + rho^2 -
    2 R rho cos theta from the grain's): drop_angle gives theta back,
    within 4 degrees (the lattice's steps along the face), and its radius
    within 5 %. Below 90 degrees the cap is thin and its free face short
    (at 60 degrees it reads 68: docs/analysis.md says so)."""
    import math
    from dem2d_analysis import capillary, io
    R, c = 1e-3, 5e-3
    rho, a = 0.4 * R, R / 100
    D = math.sqrt(R * R + rho * rho - 2 * R * rho * math.cos(math.radians(theta)))
    if theta == 180.0:
        D += 4 * a          # off the grain: a drop on a film
    fx, fy = c, c + D
    rows = [(c, c, R, "quartz", "fixed", 0, 0)]
    n = int(rho / a) + 2
    for j in range(-n, n + 1):
        for i in range(-n, n + 1):
            x = fx + 2 * a * (i + 0.5 * (j % 2))
            y = fy + math.sqrt(3) * a * j
            if math.hypot(x - fx, y - fy) <= rho and math.hypot(x - c, y - c) >= R + a:
                rows.append((x, y, a * (1 - 1e-9), "hydrate", "free", 0, 0))
    run = _box_run(run_dem2d, tmp_path, rows)
    snap = io.read_snapshot(io.list_snapshots(run)[0])
    t = capillary.drop_angle(snap, bins=48)
    assert abs(t["theta_deg"] - theta) < 4.0, t
    assert abs(t["rho"] / rho - 1) < 0.05, t


@pytest.mark.parametrize("w", [0.0, 0.06])
def test_the_shipped_drop_wets_with_adhesion_and_dries_without(w, run_dem2d, tmp_path):
    """configs/paper/contact_angle.ini, from another directory, shortened
    (growth four times faster, 160 000 steps): without adhesion the drop
    dries off its grain (180 degrees, a gap of vapour between them); with
    W = 0.06 J/m^2 it lies on the grain at an angle well below 180 (118 +-
    2 degrees in the full run, docs/model.md §5)."""
    import json
    import subprocess
    import sys
    from conftest import REPO
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    res = run_dem2d([REPO / "configs" / "paper" / "contact_angle.ini", "-o", "out", "--quiet",
                     "--set", "run.steps=160000", "--set", "growth.area_rate=4e6",
                     "--set", f"pair.quartz.hydrate.adhesion={w}"], cwd=elsewhere)
    assert res.returncode == 0, res.stderr
    out = subprocess.run([sys.executable, "-m", "dem2d_analysis", "contact-angle", "out", "--json",
                          "--from-step", "100000"], cwd=elsewhere, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    t = json.loads(out.stdout)
    assert {"theta_deg", "theta_se_deg", "cos_theta", "rho", "gap", "adhesion"} <= set(t)
    assert t["adhesion"] == w
    if w == 0:
        assert t["theta_deg"] == 180.0 and t["gap_over_r"] > 1.0, t
    else:
        assert 95 < t["theta_deg"] < 150 and abs(t["gap_over_r"]) < 0.5, t


def test_the_tail_on_two_threads_is_the_tail_on_one(run_dem2d, tmp_path):
    """Four fixed grains, each ringed by hydrate disks, every other one in
    the tail and the rest pressed in (376 pairs: the contact loop's
    threads share them): the forces and energies of one step on two
    threads are those on one, to rounding."""
    import math
    from dem2d_analysis import io
    R, r, q = 1e-3, 1e-3 / 30, Q
    sigma = R + r
    rows = ["x,y,radius,material,motion"]
    for gx, gy in ((2.5e-3, 2.5e-3), (7.5e-3, 2.5e-3), (2.5e-3, 7.5e-3), (7.5e-3, 7.5e-3)):
        rows.append(f"{gx},{gy},{R},quartz,fixed")
        n = int(2 * math.pi * sigma / (2.1 * r))
        for k in range(n):
            d = sigma + (0.4 * q * sigma if k % 2 else -0.02 * r)
            a = 2 * math.pi * k / n
            rows.append(f"{gx + d * math.cos(a)!r},{gy + d * math.sin(a)!r},{r},hydrate,free")
    out = []
    for t in (1, 2):
        d = tmp_path / str(t)
        d.mkdir()
        case(d, "\n".join(rows) + "\n", pair=f"[pair.quartz.hydrate]\nkn = 1e5\nadhesion = {W}\nadhesion_range = {q}\n")
        ini = (d / "case.ini").read_text().replace("xmin = -1e-4\nxmax = 1e-4\nymin = -1e-4\nymax = 1e-4",
                                                   "xmin = 0\nxmax = 1e-2\nymin = 0\nymax = 1e-2")
        (d / "case.ini").write_text(ini.replace("snapshot_every = 0", "snapshot_every = 1"))
        run(run_dem2d, d, "--set", f"run.threads={t}")
        s = io.read_snapshot(io.list_snapshots(d / "out")[0]).particles
        order = np.argsort(s["id"])
        out.append({k: np.asarray(s[k])[order] for k in ("fx", "fy", "pe")})
    a, b = out
    assert len(a["fx"]) > 370
    scale = np.abs(a["fx"]).max()
    for k in ("fx", "fy"):
        assert np.abs(a[k] - b[k]).max() <= 1e-12 * scale, k
    assert np.abs(a["pe"] - b["pe"]).max() <= 1e-12 * np.abs(a["pe"]).max()
    # the tail pulls: a ring disk in it feels the grain's pull toward the grain
    assert np.any(a["pe"] < 0)


def test_dt_auto_holds_the_tail_before_the_disk_is_in_it(run_dem2d, tmp_path):
    """A short tail (q = 0.005) is far stiffer than the pair's kn: under
    dt = auto a hydrate disk flying into it takes steps sized for the tail
    from its first step, before it is in it (the step was the pair kn's
    until then, a hundred times too long: a review found the balance
    jump by 1e-6 J at the first step inside), and its energy error then
    falls with dt_safety as the integrator's does (measured: 0.17, 0.024,
    0.011 of the binding at 0.8, 0.4, 0.2)."""
    rg, rh, q, w = 2e-6, 1e-6, 0.005, 0.06
    sigma = rg + rh
    e, ell = binding(rh, sigma, w, q)
    rows = f"x,y,radius,material,motion,vx\n0,0,{rg},quartz,fixed,0\n{sigma + 1.5 * ell!r},0,{rh},hydrate,free,-0.1\n"
    pair = f"[pair.quartz.hydrate]\nkn = {KN}\nadhesion = {w}\nadhesion_range = {q}\n"
    m = RHO_H * np.pi * rh ** 2
    k_tail = 6 * e / ell ** 2
    assert k_tail > 1000 * KN
    errs = []
    for safety, steps in ((0.8, 20000), (0.2, 80000)):
        d = tmp_path / str(safety)
        d.mkdir()
        case(d, rows, steps=steps, dt="auto", pair=pair)
        log = run(run_dem2d, d, "--set", f"run.dt_safety={safety}")
        assert log["mie"][0] == 0                      # it starts outside the tail
        assert log["dt"][0] <= safety * np.sqrt(m / k_tail) * (1 + 1e-9)
        assert log["mie"].min() < -0.99 * e            # and falls into it
        errs.append(np.abs(log["balance"] - log["balance"][0]).max() / e)
    assert errs[1] < 0.02 and errs[0] / errs[1] > 8, errs
