"""The hydrate's pressure measurements (dem2d_analysis.capillary,
docs/model.md "The hydrate's pressure on its pore"), each against a value
known without them:

- the capillary curve of three touching equal grains: the largest disk
  that fits is the inscribed circle, r_in = R (2/sqrt 3 - 1), which fills
  0.466 of the void (pi r_in^2 over sqrt 3 R^2 - pi R^2 / 2), and at half
  that radius the void less three corners, each computed in closed form;
- the face stress of three hydrate disks pressed into a fixed grain: the
  force is kn times the overlaps (the pair's kn, or the disks' in series,
  as dem2d's own force on the grain says) and the wetted arc the union of
  the angles they subtend;
- the per-disk virial summed over a periodic box equals dem2d's own
  pressure tensor (energy.csv p_xx + p_yy) to 1e-9;
- the pore-stress and laplace commands run from any directory and print
  the keys others script against.
"""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from dem2d_analysis import capillary, io, pore

BOX = """[run]
steps = 0
dt = 1e-6
seed = 1
[domain]
xmin = 0
xmax = {L}
ymin = 0
ymax = {L}
periodic_x = {per}
periodic_y = {per}
{walls}[material.quartz]
density = 2650
attraction = false
kn = {kn_q}
[material.hydrate]
density = 920
gamma = 0.078
cutoff_factor = 2.5
{extra}
[particles]
file = p.csv
[output]
log_every = 1
snapshot_every = 1
checkpoint_every = 0
"""


def run0(run_dem2d, tmp_path, rows, L=0.01, per="false", kn_q=1e6, extra=""):
    (tmp_path / "p.csv").write_text("x,y,radius,material,motion,vx,vy\n" + "".join(
        ",".join(str(v) for v in row) + "\n" for row in rows))
    (tmp_path / "c.ini").write_text(BOX.format(L=L, per=per, kn_q=kn_q, extra=extra,
                                              walls="wall_stiffness = 1e6\n" if per == "false" else ""))
    res = run_dem2d(["c.ini", "-o", "out", "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return tmp_path / "out"


def test_three_touching_grains_hold_their_inscribed_circle(run_dem2d, tmp_path):
    R, c = 1e-3, 5e-3
    pts = [(c + 2 * R / math.sqrt(3) * math.cos(a), c + 2 * R / math.sqrt(3) * math.sin(a))
           for a in (math.pi / 2, math.pi / 2 + 2 * math.pi / 3, math.pi / 2 + 4 * math.pi / 3)]
    rows = [(x, y, R, "quartz", "fixed", 0, 0) for x, y in pts] + [(c, c, 1e-5, "hydrate", "free", 0, 0)]
    run = run0(run_dem2d, tmp_path, rows)
    snap = io.read_snapshot(io.list_snapshots(run)[0])
    centre, tris, area = pore.seed_pore(snap)
    assert len(tris) == 1
    void = math.sqrt(3) * R * R - math.pi * R * R / 2
    assert abs(area - void) < 1e-9 * void
    rhos, sat = capillary.capillary_curve(snap, tris, centre, resolution=800)
    r_in = R * (2 / math.sqrt(3) - 1)
    h = 2 * R / math.sqrt(3) * 1.5 / 800  # the grid's spacing, about
    assert abs(rhos[0] - r_in) < 2 * h
    assert abs(sat[0] - math.pi * r_in ** 2 / void) < 0.03  # 0.466, to the grid's resolution
    # below r_in: the void less the three corners no disk of radius rho reaches, each between two
    # grains and the rho-disk tangent to both (centre at y0 from their contact, angle theta at theirs)
    rho = r_in / 2
    y0 = math.sqrt((R + rho) ** 2 - R * R)
    theta = math.atan2(y0, R)
    corner = R * y0 - R * R * theta - 0.5 * rho * rho * (math.pi - 2 * theta)
    assert abs(np.interp(rho, rhos[::-1], sat[::-1]) - (1 - 3 * corner / void)) < 0.01
    assert np.all(np.diff(sat) >= 0)  # a smaller curvature radius wets more
    assert sat[-1] > 0.95
    # a hydrate disk filling the inscribed circle: its envelope is itself (closing a disk adds nothing)
    rows[-1] = (c, c, r_in * 0.999, "hydrate", "free", 0, 0)
    sub = tmp_path / "filled"
    sub.mkdir()
    run = run0(run_dem2d, sub, rows)
    filled = io.read_snapshot(io.list_snapshots(run)[0])
    env = capillary.envelope_saturation(filled, tris, centre, resolution=800)
    assert abs(env - math.pi * (0.999 * r_in) ** 2 / void) < 0.03
    # r_c inverts the curve
    assert abs(capillary.capillary_radius(snap, tris, centre, 0.6, resolution=800)
               - np.interp(0.6, sat, rhos)) < 2 * h


@pytest.mark.parametrize("pair_kn", [None, 1e5])
def test_face_stress_is_the_overlap_force_over_the_wetted_arc(run_dem2d, tmp_path, pair_kn):
    R, r, d, c = 1e-3, 1e-4, 1.08e-3, 5e-3
    angles = (0.0, 0.05, 1.0)
    rows = [(c, c, R, "quartz", "fixed", 0, 0)] + [
        (c + d * math.cos(a), c + d * math.sin(a), r, "hydrate", "free", 0, 0) for a in angles]
    extra = f"[pair.quartz.hydrate]\nkn = {pair_kn}\n" if pair_kn else ""
    run = run0(run_dem2d, tmp_path, rows, extra=extra)
    snap = io.read_snapshot(io.list_snapshots(run)[0])
    cfg = io.config_dict(snap.config)
    force, arc, p_face = capillary.face_stress(snap, cfg, [0])
    kn_h = 4 * 42 * 0.078 / (2 * r)
    kn = pair_kn or 1e6 * kn_h / (1e6 + kn_h)
    want = 3 * kn * (R + r - d)
    assert abs(force - want) <= 1e-12 * want
    # dem2d's own force on the fixed grain: the three contact forces' vector sum
    fx = -sum(kn * (R + r - d) * math.cos(a) for a in angles)
    fy = -sum(kn * (R + r - d) * math.sin(a) for a in angles)
    g = snap.particles["id"] == 0
    assert abs(snap.particles["fx"][g][0] - fx) <= 1e-9 * want
    assert abs(snap.particles["fy"][g][0] - fy) <= 1e-9 * want
    half = math.asin(r / d)
    union = (0.05 + half) - (0.0 - half) + 2 * half  # the first two overlap, the third stands apart
    assert abs(arc - R * union) <= 1e-12 * R * union
    assert abs(p_face - want / (R * union)) <= 1e-12 * p_face


def test_the_virial_summed_over_a_periodic_box_is_dem2ds_pressure(run_dem2d, tmp_path):
    rng = np.random.default_rng(5)
    L, r = 2e-6, 5e-8
    pts = []
    while len(pts) < 150:
        x, y = rng.uniform(0, L, 2)
        if all(min(abs(x - a), L - abs(x - a)) ** 2 + min(abs(y - b), L - abs(y - b)) ** 2 > (1.9 * r) ** 2
               for a, b in pts):
            pts.append((x, y))
    radii = rng.uniform(0.8 * r, 1.1 * r, len(pts))
    v = rng.normal(0, 1e-3, (len(pts), 2))
    rows = [(x, y, rr, "hydrate", "free", vx, vy) for (x, y), rr, (vx, vy) in zip(pts, radii, v)]
    run = run0(run_dem2d, tmp_path, rows, L=L, per="true")
    snap = io.read_snapshot(io.list_snapshots(run)[0])
    vir, kin = capillary._pair_virial(snap, io.config_dict(snap.config), "hydrate")
    e = io.read_energy(run)
    want = 0.5 * (e["p_xx"][0] + e["p_yy"][0])
    got = float(np.sum(kin + vir)) / (2 * L * L)
    assert abs(got - want) <= 1e-9 * abs(want), (got, want)


@pytest.mark.parametrize("command,keys", [
    ("pore-stress", {"p_face", "p_face_se", "r_c", "gamma_eff", "saturation"}),
    ("laplace", {"R", "dp", "dp_se", "gamma_input", "gamma_eff"}),
])
def test_commands_run_from_anywhere_with_their_keys(run_dem2d, tmp_path, command, keys):
    """A short run of each shipped configuration, from another directory."""
    from conftest import REPO

    ini = REPO / "configs" / "paper" / ("pore_rigid.ini" if command == "pore-stress" else "laplace.ini")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    # coarse (1/15) and four times the shipped growth rate, so that the run reaches its target and rests
    over = (["--set", "growth.max_radius_fraction=0.0666666666666667", "--set", "run.steps=60000",
             "--set", "growth.area_rate=4e6"]
            if command == "pore-stress" else ["--set", "run.steps=60000", "--set", "growth.area_rate=4e6"])
    res = run_dem2d([ini, "-o", "out", "--quiet", *over], cwd=elsewhere)
    assert res.returncode == 0, res.stderr
    out = subprocess.run([sys.executable, "-m", "dem2d_analysis", command, "out", "--json"], cwd=elsewhere,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    t = json.loads(out.stdout)
    assert keys <= set(t)
    assert t["gamma_input"] == pytest.approx(0.078)
    if command == "pore-stress":
        # the disks cover 0.6 of the void and their liquid fills its phase at about 0.75
        assert 0.55 < t["saturation_disks"] < 0.65 and 0.7 < t["saturation"] < 0.9 and t["p_face"] > 0
        assert 0 < t["r_c_over_d"] < 0.2 and 0 < t["film"] < 5 * t["hydrate_radius"]
    else:
        # a drop of the phase's radius: the disks' area over its fill fraction
        assert t["R"] == pytest.approx(t["R_disks"] / math.sqrt(t["phi_core"]), rel=0.01)
        # at most 2e-6 m: some of the disks are the drop's vapour, outside R
        assert 1.5e-6 < t["R"] < 2.1e-6 and 0.6 < t["phi_core"] < 0.85 and math.isfinite(t["dp"])


def test_a_hydrate_bridge_presses_with_a_capillary_pressure(run_dem2d, tmp_path):
    """The capillary hydrate (rule = capillary, a liquid at kT = 0.45 g
    sigma) as bridges 6 and 12 um long between two walls 2 um apart
    (configs/paper/laplace_slit.ini, at rest for the last 90 000 of 200 000
    steps): the slope of their force on the walls against their
    length is the pressure of the liquid against them, its menisci taken
    out. It is a capillary pressure, gamma over a radius the slit sets:
    p w/2 between half and two and a half times the tension of its slab,
    0.039 J/m^2 (docs/model.md §14; measured 1.6 times it, the film the
    liquid keeps from the walls shrinking its menisci); the paper's
    athermal rule presses with the disks' own stiffness, megapascals."""
    from conftest import REPO

    ini = REPO / "configs" / "paper" / "laplace_slit.ini"
    runs = []
    for area in (9e-12, 1.8e-11):
        out = tmp_path / f"a{area:g}"
        res = run_dem2d([ini, "-o", out, "--quiet", "--set", "run.steps=200000",
                         "--set", "wall.roof.y1=2e-6", "--set", "wall.roof.y2=2e-6", "--set", "domain.ymax=3e-6",
                         "--set", f"growth.target_area={area}"], cwd=tmp_path)
        assert res.returncode == 0, res.stderr
        runs.append(capillary.slit(out, from_step=110000))
    assert runs[1]["length"] > 1.5 * runs[0]["length"]
    fit = capillary.slit_fit(runs)
    (w,) = fit["widths"]
    assert w["w"] == 2e-6 and w["n"] == 2
    assert 0.5 < w["p_half_w"] / 0.039 < 2.5, w
    assert math.isnan(fit["gamma"])          # one width: no film fitted
