"""The Kirkwood-Buff tension of a free slab (dem2d_analysis.tension,
``dem2d-analysis slab-tension``) on runs of configs/paper/slab.ini:

- a homogeneous fluid (no interface: the box filled, above the critical
  temperature) has p_xx = p_yy, so no tension: zero within 4 blocked errors;
- the liquid slab at a kinetic energy of 0.03 J per disk has a positive
  tension, more than 3 blocked errors below the input
  g = correction x gamma = 0.0624 J/m^2 (heat lowers it: docs/model.md §11,
  docs/reproduction.md);
- the normal is found from the density profile, along y or along x;
- the blocked error exceeds the naive one (the rows are correlated);
- a walled box and a log too short for blocking are refused with a reason.
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dem2d_analysis import tension
from dem2d_analysis.run import Run

SLAB = Path(__file__).resolve().parent.parent / "configs" / "paper" / "slab.ini"


def run_slab(run_dem2d, tmp_path, name, *sets):
    args = [SLAB, "-o", name, "--force", "--quiet"]
    for s in sets:
        args += ["--set", s]
    res = run_dem2d(args, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return tmp_path / name


def test_a_homogeneous_fluid_has_no_tension(run_dem2d, tmp_path):
    out = run_slab(run_dem2d, tmp_path, "fluid", "run.steps=20000", "domain.ymax=40", "particles.slab.ymin=0",
                   "particles.slab.ymax=40", "particles.slab.spacing=1.35",
                   "particles.slab.kinetic_energy=0.08", "thermostat.heat.kinetic_energy=0.08")
    t = tension.SlabTension(normal="y").compute(out)
    assert abs(t.gamma) < 4 * t.gamma_se, (t.gamma, t.gamma_se)
    # the box is filled: the area fraction is flat across both axes
    snap = Run(out).snapshots[-1]
    for axis in ("x", "y"):
        prof = tension.density_profile(snap, axis, 8)
        assert np.ptp(prof) < 0.35 * prof.mean(), (axis, prof)  # a slab's is 2 times its mean
    # x as the normal: the other sign, and L_x = 42 m for L_y = 40 m
    assert tension.SlabTension(normal="x").compute(out).gamma == pytest.approx(-t.gamma * 42 / 40, rel=1e-12)
    # and without a slab the normal is not guessed
    with pytest.raises(ValueError, match="give the normal"):
        tension.SlabTension().compute(out)


def test_a_liquid_slab_has_a_tension_below_the_input(run_dem2d, tmp_path):
    # 200 000 steps of one seed put it at 0.023 +- 0.003 J/m^2 (ten blocks of
    # 20 000 steps: 0.007 to 0.033, a spread of 0.009, so about 0.006 for the
    # 50 000 steps counted here): both bounds lie about 4 of those away
    out = run_slab(run_dem2d, tmp_path, "slab", "run.steps=100000", "output.log_every=20")
    t = tension.SlabTension().compute(out)
    assert t.normal_axis == "y"
    assert 0 < t.gamma < 0.8 * 0.078 - 3 * t.gamma_se, (t.gamma, t.gamma_se)
    assert t.gamma_se > 1.5 * t.gamma_se_naive  # correlated rows
    assert t.kinetic_energy == pytest.approx(0.03, rel=0.03)
    assert t.from_step_used == 50000 and t.n_samples == 2501
    # the slab is there: dense in the middle, vapour at the top and bottom
    prof = tension.density_profile(Run(out).snapshots[-1], "y", 12)
    assert prof[5:7].min() > 0.6 and max(prof[0], prof[-1]) < 0.1, prof
    # the command prints the same numbers
    res = subprocess.run([sys.executable, "-m", "dem2d_analysis", "slab-tension", str(out), "--json"],
                         capture_output=True, text=True, check=True)
    d = json.loads(res.stdout)
    assert {"gamma", "gamma_se", "normal_axis", "kinetic_energy", "n_blocks"} <= d.keys()
    assert d["gamma"] == t.gamma and d["normal_axis"] == "y"


def test_the_normal_is_found_along_x(run_dem2d, tmp_path):
    out = run_slab(run_dem2d, tmp_path, "across", "run.steps=2000", "domain.xmax=60", "domain.ymax=42",
                   "particles.slab.ymin=0", "particles.slab.ymax=42", "particles.slab.xmin=18",
                   "particles.slab.xmax=42", "output.snapshot_every=1000")
    t = tension.SlabTension().compute(out)
    assert t.normal_axis == "x"


def test_bad_runs_are_refused_with_a_reason(run_dem2d, tmp_path):
    out = run_slab(run_dem2d, tmp_path, "short", "run.steps=200")
    with pytest.raises(ValueError, match="logged rows"):
        tension.SlabTension().compute(out)
    walled = run_slab(run_dem2d, tmp_path, "walled", "run.steps=200", "domain.periodic_y=false",
                      "domain.wall_stiffness=100")
    with pytest.raises(ValueError, match="both axes periodic"):
        tension.SlabTension().compute(walled)
    # a prescribed group pushes from outside the tensor
    held = tmp_path / "held.ini"
    held.write_text(SLAB.read_text() + "\n[group.plate]\nmotion = fixed\n[particles.plate]\ngenerator = hex\n"
                    "material = fluid\nradius = 0.5\nspacing = 1.05\nxmin = 0\nxmax = 6\nymin = 50\n"
                    "ymax = 52\ngroup = plate\n")
    res = run_dem2d([held, "-o", "held", "--force", "--quiet", "--set", "run.steps=400"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    with pytest.raises(ValueError, match="forces from outside"):
        tension.SlabTension(normal="y").compute(tmp_path / "held")
    for bad in (dict(from_step=-1), dict(from_step=1.5), dict(min_blocks=1)):
        with pytest.raises(ValueError):
            tension.SlabTension(**bad)
    with pytest.raises(ValueError, match="normal"):
        tension.SlabTension(normal="z")
    res = subprocess.run([sys.executable, "-m", "dem2d_analysis", "slab-tension", str(walled)],
                         capture_output=True, text=True)
    assert res.returncode == 1 and "both axes periodic" in res.stderr


def test_the_correction_is_calibrated_against_the_tensions_fall_with_heat(tmp_path):
    # a law whose slab ratio falls linearly, gamma_slab / g = 1 - T*: the
    # correction c that gives the tension gamma at kT solves
    # c (1 - kT / (c gamma sigma)) = 1, so c = 1 + kT / (gamma sigma)
    pts = [(t, 1 - t) for t in (0.1, 0.2, 0.3)] + [(0.2, 0.8)]
    cal = tension.calibrate_correction(pts, gamma=0.05, kinetic_energy=0.01, sigma=1.0)
    assert cal["correction"] == pytest.approx(1.2, rel=1e-9)
    assert cal["reduced_temperature"] == pytest.approx(0.01 / (1.2 * 0.05), rel=1e-9)
    # seeds of one point at slightly different temperatures count as one, at their mean
    near = [(0.1249, 0.8751), (0.1251, 0.8749), (0.2249, 0.7751), (0.2251, 0.7749), (0.3249, 0.6751),
            (0.3251, 0.6749)]
    assert tension.calibrate_correction(near, gamma=0.05, kinetic_energy=0.01, sigma=1.0)["correction"] == \
        pytest.approx(1.2, rel=1e-9)
    # asked for more than the liquid can give within the scan: refused with the most it gives
    with pytest.raises(ValueError, match="the most is .* heat the fluid"):
        tension.calibrate_correction(pts, gamma=0.05, kinetic_energy=0.001, sigma=1.0)
    # and for less than it gives everywhere in the scan: the least it gives
    with pytest.raises(ValueError, match="the least is .* cool the fluid"):
        tension.calibrate_correction(pts, gamma=0.05, kinetic_energy=0.1, sigma=1.0)
    # a solid's surface stress (above g) is no tension
    with pytest.raises(ValueError, match="surface stress"):
        tension.calibrate_correction(pts + [(0.05, 5.3)], gamma=0.05, kinetic_energy=0.01, sigma=1.0)
    # written into a copy of the configuration, its comments kept
    out = tension.write_calibrated(SLAB, tmp_path / "cal.ini", "fluid", cal["correction"], "calibrated\nby a test")
    text = out.read_text()
    assert "; calibrated\n; by a test\ncorrection = 1.2" in text
    assert text.count("\ncorrection =") == 1 and text.startswith("; The fluid's own surface tension")
    import configparser

    cp = configparser.ConfigParser(inline_comment_prefixes=(";",))
    cp.read(out)
    assert float(cp["material.fluid"]["correction"]) == pytest.approx(1.2, rel=1e-9)
    assert cp["material.fluid"]["gamma"] == "0.078"


def test_capillary_heights_and_the_slope_of_the_width():
    # a slab of a square lattice of disks (spacing 1, area fraction pi/4), 40
    # long, its upper half 6 rows high in every column but 8 in columns 10-19:
    # the Gibbs heights are the rows' extent, and their variance is exact
    from dem2d_analysis import io

    xs, ys = [], []
    for i in range(40):
        top = 8 if 10 <= i < 20 else 6
        for j in range(-6, top):
            xs.append(i + 0.5)
            ys.append(30.5 + j)
    n = len(xs)
    cfg = "[domain]\nxmin = 0\nxmax = 40\nymin = 0\nymax = 60\nperiodic_x = true\nperiodic_y = true\n"
    snap = io.Snapshot(path="synthetic", step=0, time=0.0, config=cfg, version="", seed=1, attrs={},
                       particles={"x": np.array(xs), "y": np.array(ys), "radius": np.full(n, 0.5)},
                       materials={}, units={})
    up, down, w = tension.interface_heights(snap, column=2.0)
    assert w == 2.0 and len(up) == 20
    # the heights differ by the two extra rows where the columns are taller
    # (to the liquid fraction's estimate from the rows in the slab's middle,
    # 2 % here) and are equal elsewhere
    assert np.allclose(up[5:10] - up[0:5], 2.0, rtol=0.03)
    assert np.allclose(up[0:5], up[0]) and np.allclose(up[10:], up[0]) and np.allclose(down, down[0])
    # the slope of w^2 over L gives gamma = kT / (12 slope)
    class Fake(tension.CapillaryWaves):
        def width(self, run):
            L = run
            return {"run": str(L), "length": L, "w2": 0.7 + 0.03 * L / (12 * 0.02) + (0.01 if L == 42 else -0.01),
                    "w2_se": 0.0, "n_samples": 10, "kinetic_energy": 0.03}
    c = Fake().compute([42.0, 84.0, 42.0, 84.0, 126.0])
    assert c["gamma"] == pytest.approx(0.02, rel=0.02) and c["gamma_se"] > 0
    with pytest.raises(ValueError, match="two box lengths"):
        Fake().compute([42.0, 42.0, 42.0])
    with pytest.raises(ValueError, match="three runs"):
        Fake().compute([42.0, 84.0])


REFERENCE = SLAB.parent / "slab_reference.ini"


def test_the_reference_table_pairs_the_cutoffs_on_the_same_seeds(run_dem2d, tmp_path):
    """paper.slab_reference_table on a small campaign of
    configs/paper/slab_reference.ini (two seeds at 6 and 8 sigma, 2000 steps,
    the tension from step 1000): the mean, error and paired difference are
    those of the runs' own tensions, recomputed here."""
    from dem2d_analysis import paper
    runs = tmp_path / "runs"
    state = {}
    for cut in (6, 8):
        for seed in (1, 2):
            name = f"t0.35_c{cut}_s{seed}"
            res = run_dem2d([REFERENCE, "-o", runs / "slab_reference" / name, "--quiet", "--set", "run.steps=2000",
                             "--set", f"run.seed={seed}", "--set", f"material.fluid.cutoff_factor={cut}",
                             "--set", "domain.xmax=21", "--set", "output.snapshot_every=1000"], cwd=tmp_path)
            assert res.returncode == 0, res.stderr
            (runs / "slab_reference" / name / ".done").touch()   # as the campaign marks a finished run
            state[cut, seed] = tension.slab_state(runs / "slab_reference" / name, from_step=1000)
    rows = {r["point"]: r for r in paper.slab_reference_table(str(runs), from_step=1000)}
    assert set(rows) == {"t0.35_c6", "t0.35_c8"}
    for cut in (6, 8):
        ratios = [state[cut, s]["ratio"] for s in (1, 2)]
        r = rows[f"t0.35_c{cut}"]
        assert r["n"] == 2 and r["cutoff"] == cut
        assert r["ratio"] == pytest.approx(np.mean(ratios), rel=1e-12)
        assert r["se"] == pytest.approx(np.std(ratios, ddof=1) / np.sqrt(2), rel=1e-12)
        assert r["reduced_temperature"] == pytest.approx(0.35, rel=0.1)   # the thermostat's, over 1000 steps
    diff = [state[8, s]["ratio"] - state[6, s]["ratio"] for s in (1, 2)]
    assert rows["t0.35_c8"]["minus_6"] == pytest.approx(np.mean(diff), rel=1e-12)
    assert rows["t0.35_c8"]["minus_6_se"] == pytest.approx(np.std(diff, ddof=1) / np.sqrt(2), rel=1e-12)
    assert "minus_6" not in rows["t0.35_c6"]
