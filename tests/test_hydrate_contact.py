"""A hydrate disk against grains (docs/model.md, "Hydrate against grains").

- configs/hydrate_pressed.ini: a hydrate disk of 1/30 of the grain radius
  pressed between two quartz grains of the paper's sand by a servo lid at
  1 MPa, and the same ten times smaller (silt): under the pair's kn = 1e9 N/m
  the largest hydrate-grain overlap, at every step, stays below the stated
  bound of 0.1 of the hydrate radius (the run's own blow-up check at
  max_overlap = 0.1 and the snapshots), and at rest it is F / kn with F the
  lid's force; dt = auto is that of the hydrate's two contacts;
- under the default law (the hydrate's Mie spring in series with the grain's
  kn) the same disk is crushed through: the grains meet;
- the pair's kn and ks are the contact's stiffnesses: a static overlap gives
  kn * overlap and the spring energy kn overlap^2 / 2, a tangential slide
  ks * slide;
- dt = auto bounds a hydrate disk by the pair's kn before it touches a
  grain, so that it rebounds instead of being thrown off.
"""
import configparser
from pathlib import Path

import numpy as np
import pytest

from dem2d_analysis.io import list_snapshots, read_energy, read_snapshot

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
SAND = 4.55e-5            # grain radius of the paper's sand, 0.091 mm diameter [m]
RATIO = 30.0              # grain radius / hydrate radius (docs/model.md §13: 1/30)
STRESS = 1e6              # the largest effective stress of the samples [Pa]
KN_PAIR = 1e9             # the hydrate-grain kn of the shipped config [N/m]
KN_GRAIN = 3.8e10         # the paper's quartz [N/m]
BOUND = 0.1               # the stated bound: overlap / hydrate radius
RHO_H = 920.0


def pressed(run_dem2d, tmp_path, scale=1.0, extra=(), pair=True):
    """Run configs/hydrate_pressed.ini with every length times `scale`;
    returns (result, energy log, snapshots, hydrate radius)."""
    cfg = configparser.ConfigParser()
    cfg.read(CONFIGS / "hydrate_pressed.ini")
    sets = []
    for key in ("xmin", "xmax", "ymin", "ymax"):
        sets.append(f"domain.{key}={float(cfg['domain'][key]) * scale!r}")
    for key in ("x1", "y1", "x2", "y2"):
        sets.append(f"wall.lid.{key}={float(cfg['wall.lid'][key]) * scale!r}")
    rows = (CONFIGS / "hydrate_pressed.csv").read_text().splitlines()
    out = [rows[0]]
    for row in rows[1:]:
        x, y, r, rest = row.split(",", 3)
        out.append(f"{float(x) * scale!r},{float(y) * scale!r},{float(r) * scale!r},{rest}")
    (tmp_path / "p.csv").write_text("\n".join(out) + "\n")
    ini = (CONFIGS / "hydrate_pressed.ini").read_text()
    if not pair:
        ini = ini.replace("[pair.quartz.hydrate]\n", "").replace("kn = 1e9\n", "")
        assert "[pair." not in ini and "\nkn = 1e9" not in ini
    (tmp_path / "case.ini").write_text(ini)
    sets.append(f"particles.file={tmp_path / 'p.csv'}")
    args = ["case.ini", "-o", "out", "--quiet"]
    for s in sets + list(extra):
        args += ["--set", s]
    res = run_dem2d(args, cwd=tmp_path)
    e = read_energy(tmp_path / "out") if (tmp_path / "out" / "energy.csv").exists() else None
    snaps = [read_snapshot(s) for s in list_snapshots(tmp_path / "out")] if e is not None else []
    return res, e, snaps, SAND * scale / RATIO


def hydrate_overlap(snap):
    """The larger of the hydrate's two overlaps (the column is along y, ids
    0 the fixed grain, 1 the hydrate, 2 the upper grain), / its radius."""
    p = snap.particles
    y, r = p["y"], p["radius"]
    assert list(p["id"]) == [0, 1, 2]
    return max(r[0] + r[1] - (y[1] - y[0]), r[1] + r[2] - (y[2] - y[1])) / r[1]


@pytest.mark.parametrize("sample, scale", [("sand", 1.0), ("silt", 0.1)])
def test_pressed_hydrate_stays_below_the_bound(sample, scale, run_dem2d, tmp_path):
    res, e, snaps, rh = pressed(run_dem2d, tmp_path, scale)
    # max_overlap = BOUND in the config: a single step beyond it would stop the run
    assert res.returncode == 0, res.stderr
    assert "max_overlap = 0.1" in (tmp_path / "out" / "config.ini").read_text().splitlines()
    largest = max(hydrate_overlap(s) for s in snaps)
    assert largest < BOUND, largest
    # the lid reached its stress and the hydrate carries the lid's force: overlap = F / kn
    stress = e["wall_lid_stress"][-1]
    assert abs(stress / STRESS - 1) < 0.01, stress
    force = stress * 2 * SAND * scale
    final = hydrate_overlap(snaps[-1])
    np.testing.assert_allclose(final, force / KN_PAIR / rh, rtol=0.01)
    # the fraction depends on the radius ratio and the stress only: 2 RATIO STRESS / kn
    np.testing.assert_allclose(final, 2 * RATIO * STRESS / KN_PAIR, rtol=0.01)
    # dt = auto: the hydrate between its two contacts of the pair's kn bounds it
    m_h = RHO_H * np.pi * rh**2
    np.testing.assert_allclose(e["dt"][-1], 0.8 * np.sqrt(m_h / (2 * KN_PAIR)), rtol=1e-9)


def test_the_series_law_crushes_the_hydrate_through(run_dem2d, tmp_path):
    """Without the pair's kn the contact is the hydrate's spring
    4 * 42 g / (2 r_h) = 4.3e6 N/m in series with the grain's: the hydrate
    would need 14 radii of overlap to carry 91 N, so the grains meet
    through it, and the bound stops the run."""
    (tmp_path / "a").mkdir()
    res, *_ = pressed(run_dem2d, tmp_path / "a", extra=["run.steps=2000"], pair=False)
    assert res.returncode == 1, res.stderr
    assert "blow-up" in res.stderr and "particles 0 and 1 overlap" in res.stderr and "max_overlap = 0.1" in res.stderr
    (tmp_path / "b").mkdir()
    res, e, snaps, rh = pressed(run_dem2d, tmp_path / "b", extra=["run.steps=2000", "run.max_overlap=1.9"],
                                pair=False)
    assert res.returncode == 0, res.stderr
    assert hydrate_overlap(snaps[-1]) > 1.0       # through: the grains touch
    k_h = 4 * 42 * 0.078 / (2 * rh)
    assert 2 * SAND * STRESS / (k_h * KN_GRAIN / (k_h + KN_GRAIN)) / rh > 13


def two_disks(run_dem2d, tmp_path, pair, rows, steps=1, dt=1e-9, friction=""):
    ini = (f"[run]\nsteps = {steps}\ndt = {dt}\n"
           "[domain]\nxmin = -1e-3\nxmax = 1e-3\nymin = -1e-3\nymax = 1e-3\nwall_stiffness = 1e6\n"
           f"[material.quartz]\ndensity = 2650\nattraction = false\nkn = {KN_GRAIN}\nks = {KN_GRAIN}\n"
           f"friction = 0.3\n"
           f"[material.hydrate]\ndensity = {RHO_H}\ngamma = 0.078\n"
           f"{pair}\n[group.probe]\nmotion = prescribed\n{friction}"
           "[particles]\nfile = p.csv\n[output]\nlog_every = 1\nsnapshot_every = 0\n")
    (tmp_path / "case.ini").write_text(ini)
    (tmp_path / "p.csv").write_text(rows)
    res = run_dem2d(["case.ini", "-o", "out", "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return read_energy(tmp_path / "out")


@pytest.mark.parametrize("pair_kn", [KN_PAIR, None])
def test_the_pairs_kn_is_the_contact_stiffness(pair_kn, run_dem2d, tmp_path):
    """A hydrate disk (a probe held still) overlapping a fixed grain by d:
    the force on it is kn d and the spring energy kn d^2 / 2, with kn the
    pair's own, or without it the two disks' in series."""
    rg, rh, d = SAND, SAND / RATIO, 1e-8
    pair = f"[pair.quartz.hydrate]\nkn = {pair_kn}\n" if pair_kn else ""
    rows = f"x,y,radius,material,motion,group\n0,0,{rg},quartz,fixed,\n{rg + rh - d!r},0,{rh},hydrate,prescribed,probe\n"
    e = two_disks(run_dem2d, tmp_path, pair, rows)
    k_h = 4 * 42 * 0.078 / (2 * rh)
    kn = pair_kn or k_h * KN_GRAIN / (k_h + KN_GRAIN)
    overlap = rg + rh - float(repr(rg + rh - d))   # the overlap the CSV's rounded centre gives
    np.testing.assert_allclose(e["probe_fx"][0], kn * overlap, rtol=1e-6)
    np.testing.assert_allclose(e["spring"][0], 0.5 * kn * overlap**2, rtol=1e-6)
    assert e["probe_fy"][0] == 0


@pytest.mark.parametrize("pair_ks", [1e8, None])
def test_the_pairs_ks_is_the_shear_stiffness(pair_ks, run_dem2d, tmp_path):
    """The probe slides along the grain by s = v t: the shear force is ks s
    with the pair's ks; without it the hydrate's ks = 0 makes the series 0,
    so a frictional hydrate-grain pair has no shear force at all."""
    rg, rh, d, v, dt, steps = SAND, SAND / RATIO, 1e-8, 1e-3, 1e-9, 100
    pair = "[pair.quartz.hydrate]\nkn = 1e9\nfriction = 0.3\n" + (f"ks = {pair_ks}\n" if pair_ks else "")
    rows = f"x,y,radius,material,motion,group\n0,0,{rg},quartz,fixed,\n{rg + rh - d!r},0,{rh},hydrate,prescribed,probe\n"
    e = two_disks(run_dem2d, tmp_path, pair, rows, steps=steps, dt=dt, friction=f"vy = {v}\n")
    slide = v * dt * steps
    # the force along the tangent at the probe's last position (x0, slide)
    x0 = float(repr(rg + rh - d))
    r = np.hypot(x0, slide)
    tangential = abs(-e["probe_fx"][-1] * slide / r + e["probe_fy"][-1] * x0 / r)
    if pair_ks:
        np.testing.assert_allclose(tangential, pair_ks * slide, rtol=5e-3)
    else:
        assert tangential < 1e-3 * 1e8 * slide, tangential


def test_dt_auto_bounds_a_hydrate_by_the_pair_before_it_touches(run_dem2d, tmp_path):
    """A hydrate disk flies at 1 m/s onto a free grain under dt = auto. Its
    own springs alone would allow a step 8 times the critical one of its
    contact with the grain, and the first step of that contact would throw
    it off (16 km/s, a blow-up); bounded by the pair's kn from the start it
    rebounds at its speed."""
    rg, rh = SAND, SAND / RATIO
    ini = ("[run]\nsteps = 12000\ndt = auto\n"
           "[domain]\nxmin = -5e-4\nxmax = 5e-4\nymin = -5e-4\nymax = 5e-4\nwall_stiffness = 3.8e10\n"
           f"[material.quartz]\ndensity = 2650\nattraction = false\nkn = {KN_GRAIN}\n"
           f"[material.hydrate]\ndensity = {RHO_H}\ngamma = 0.078\n"
           f"[pair.quartz.hydrate]\nkn = {KN_PAIR}\n"
           "[particles]\nfile = p.csv\n[output]\nlog_every = 100\nsnapshot_every = 12000\n")
    (tmp_path / "case.ini").write_text(ini)
    (tmp_path / "p.csv").write_text(f"x,y,radius,material,vx\n0,0,{rg},quartz,0\n-6e-5,0,{rh},hydrate,1\n")
    res = run_dem2d(["case.ini", "-o", "out", "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    e = read_energy(tmp_path / "out")
    m_h = RHO_H * np.pi * rh**2
    np.testing.assert_allclose(e["dt"][0], 0.8 * np.sqrt(m_h / KN_PAIR), rtol=1e-9)
    p = read_snapshot(list_snapshots(tmp_path / "out")[-1]).particles
    restitution = (p["vx"][0] - p["vx"][1]) / 1.0
    assert p["vx"][1] < 0 and abs(restitution - 1) < 0.1, p["vx"]
    # a contact of about four steps at 0.8 of the critical one: the energy within 10 %
    assert abs(e["balance"][-1] / e["balance"][0] - 1) < 0.1
