"""Hydrate growing in a pore (the paper's 3.4; dem2d_analysis.pore,
configs/paper/pore_packing.ini, hydrate_sand.ini, hydrate_silt.ini).

- The pore's geometry against exact values: the void of three touching equal
  disks is (sqrt 3 - pi / 2) r^2; the gap to a disk is the distance less its
  radius; the convex hull of one disk is a circle and of two touching ones a
  stadium, 4 pi (pi + 4) / (2 pi + 4)^2.
- The shipped samples are what pore-sample makes of pore_packing.ini's
  packing, and the configurations' target areas are 0.8 of their pores.
- The physics: confinement decides. The silt's hydrate with no effective
  stress pushes its pore's grains apart by more than the threshold; the
  sand's under 100 kPa (the shipped configuration, 35 times its capillary
  pressure of about gamma / r = 2.8 kPa) leaves them within it, and its
  pore grows by 5 % less.
"""
import configparser
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dem2d_analysis import io, pore

PAPER = Path(__file__).resolve().parent.parent / "configs" / "paper"


def test_three_touching_disks_leave_the_exact_void():
    r = 1.5
    x = np.array([0.0, 2 * r, r])
    y = np.array([0.0, 0.0, r * math.sqrt(3)])
    rad = np.full(3, r)
    tris, area = pore.find_pore(x, y, rad, np.array([7, 8, 9]), (r, r / math.sqrt(3)))
    assert len(tris) == 1 and sorted(tris[0]) == [7, 8, 9]
    assert area == pytest.approx((math.sqrt(3) - math.pi / 2) * r * r, rel=1e-12)
    # the widest point of that pore is its centroid, at 2 r / sqrt 3 - r from every surface
    px, py, gap = pore.widest_point(x, y, rad, None, (0.5 * r, 1.5 * r, 0.2 * r, 1.0 * r), 101)
    assert gap == pytest.approx(r * (2 / math.sqrt(3) - 1), rel=1e-3)
    assert (px, py) == pytest.approx((r, r / math.sqrt(3)), abs=2e-3 * r)


def test_gap_is_the_distance_less_the_radius_through_the_periodic_edge():
    from dem2d_analysis.box import Box

    box = Box(0.0, 10.0, 0.0, 10.0, periodic_x=True)
    g = pore.gap_field([0.5, 5.0], [5.0, 5.0], np.array([9.5]), np.array([5.0]), np.array([0.25]), box)
    assert g == pytest.approx([1.0 - 0.25, 4.5 - 0.25])


def test_hull_circularity_of_a_disk_and_of_a_stadium():
    t = pore.hull_shape(np.array([0.0]), np.array([0.0]), np.array([2.0]), points_per_disk=720)
    assert t[2] == pytest.approx(1.0, abs=1e-4)
    assert t[0] == pytest.approx(math.pi * 4.0, rel=1e-4)
    a, p, c = pore.hull_shape(np.array([0.0, 2.0]), np.array([0.0, 0.0]), np.array([1.0, 1.0]), 720)
    assert a == pytest.approx(math.pi + 4, rel=1e-4) and p == pytest.approx(2 * math.pi + 4, rel=1e-4)
    assert c == pytest.approx(4 * math.pi * (math.pi + 4) / (2 * math.pi + 4) ** 2, rel=1e-4)


def test_the_boundary_is_interpolated_in_log_stress():
    # 2 % at 1 kPa, 0 % at 100 kPa: 1 % half way in log stress, at 10 kPa
    assert pore.crossing_stress([1e3, 1e5, 1e6], [0.02, 0.0, -0.01]) == pytest.approx(1e4, rel=1e-12)
    assert pore.crossing_stress([1e5, 1e3], [0.0, 0.02]) == pytest.approx(1e4, rel=1e-12)   # any order
    assert pore.crossing_stress([1e3, 1e4], [0.02, 0.03]) is None        # never falls through
    assert pore.crossing_stress([1e3, 1e4], [0.001, 0.002]) is None


def test_the_shipped_samples_are_the_packings_pore(run_dem2d, tmp_path):
    res = run_dem2d([PAPER / "pore_packing.ini", "-o", "pack", "--force", "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    for name, scale in (("sand", "1"), ("silt", "0.1")):
        csv = tmp_path / f"{name}.csv"
        out = subprocess.run([sys.executable, "-m", "dem2d_analysis", "pore-sample", str(tmp_path / "pack"),
                              "--scale", scale, "-o", str(csv), "--json",
                              "--config-from", str(PAPER / "hydrate_sand.ini"),
                              "--config", str(tmp_path / f"{name}.ini")],
                             capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        s = json.loads(out.stdout)
        assert csv.read_text() == (PAPER / f"hydrate_{name}.csv").read_text(), name
        cp = configparser.ConfigParser(inline_comment_prefixes=(";",))
        cp.read(PAPER / f"hydrate_{name}.ini")
        assert float(cp["growth"]["target_area"]) == pytest.approx(s["target_area"], rel=1e-15)
        assert s["target_area"] == pytest.approx(0.8 * s["pore_area"], rel=1e-15)
        # the lid sits on the packing, and the written configuration is the shipped one's numbers
        assert float(cp["wall.lid"]["y1"]) == pytest.approx(s["packing_top"], rel=1e-12)
        made = configparser.ConfigParser()
        made.read(tmp_path / f"{name}.ini")
        for sec, key in (("domain", "xmax"), ("domain", "ymax"), ("wall.lid", "x1"), ("growth", "target_area")):
            assert float(made[sec][key]) == pytest.approx(float(cp[sec][key]), rel=1e-12), (name, sec, key)
        # the lid sits on the packing's top; the seed is where the sample says
        rows = (PAPER / f"hydrate_{name}.csv").read_text().splitlines()
        seed = [r for r in rows if r.endswith(",hydrate")]
        assert len(seed) == 1 and [float(v) for v in seed[0].split(",")[:3]] == pytest.approx(s["seed"], rel=1e-15)


def grow(run_dem2d, tmp_path, name, stress, steps=30000):
    res = run_dem2d([PAPER / f"hydrate_{name}.ini", "-o", f"{name}_{stress:g}", "--force", "--quiet",
                     "--set", f"wall.lid.target_stress={stress}", "--set", f"run.steps={steps}",
                     "--set", "output.snapshot_every=10000"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return tmp_path / f"{name}_{stress:g}"


def test_confinement_decides_whether_the_hydrate_pushes_the_grains(run_dem2d, tmp_path):
    free = pore.texture(grow(run_dem2d, tmp_path, "silt", 0))
    held = pore.texture(grow(run_dem2d, tmp_path, "sand", 1e5))
    # measured (avx2, skin = auto of 2026-12-25): the silt free 1.93 % (its
    # pore +16 %), the sand at 100 kPa 0.35 % (+2.7 %)
    assert free["texture"] == "grain-displacing" and free["opening"] > pore.DISPLACING_OPENING
    assert held["texture"] == "pore-filling" and held["opening"] < pore.DISPLACING_OPENING
    assert free["opening"] > 2 * held["opening"]
    assert free["pore_area_change"] > held["pore_area_change"] + 0.05
    for t in (free, held):
        # grown to its target (0.8 of the pore) and stopped, each disk below its split radius
        assert t["saturation_initial"] == pytest.approx(0.8, abs=0.01)
        assert t["n_hydrate"] > 500
        assert 0 < t["circularity"] <= 1 and 0 < t["solidity"] <= 1
    # the command gives the same numbers
    out = subprocess.run([sys.executable, "-m", "dem2d_analysis", "hydrate-texture",
                          str(tmp_path / "silt_0"), "--json"], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout)["opening"] == free["opening"]


def test_texture_refuses_a_run_without_growth_or_its_start(run_dem2d, tmp_path):
    res = run_dem2d([PAPER / "pore_packing.ini", "-o", "pack", "--force", "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    with pytest.raises(ValueError, match="no \\[growth\\]"):
        pore.texture(tmp_path / "pack")
    out = grow(run_dem2d, tmp_path, "silt", 0, steps=2000)
    with pytest.raises(ValueError, match="no snapshot at step 10000"):
        pore.texture(out)
    with pytest.raises(ValueError, match="saturation"):
        pore.make_sample(tmp_path / "pack", saturation=1.5)


def test_a_control_is_its_growth_run_without_growth_and_the_map_measures_against_it(run_dem2d, tmp_path):
    """[growth] control = true: the seed does not grow, and up to start_step
    the control is the growth run bit for bit; texture-map pairs the two and
    reports the opening relative to the control, whose own numbers are
    texture() of the control; a point whose runs all have controls says so."""
    camp = tmp_path / "camp"
    for name, extra in (("grown", []), ("control", ["--set", "growth.control=true"])):
        res = run_dem2d([PAPER / "hydrate_silt.ini", "-o", camp / name, "--force", "--quiet",
                         "--set", "run.steps=14000", "--set", "wall.lid.target_stress=0",
                         "--set", "output.snapshot_every=2000", *extra], cwd=tmp_path)
        assert res.returncode == 0, res.stderr
    at = {name: {s.step: s for s in (io.read_snapshot(f) for f in io.list_snapshots(camp / name))}
          for name in ("grown", "control")}
    for key in ("x", "y", "radius", "vx"):
        assert np.array_equal(at["grown"][10000].particles[key], at["control"][10000].particles[key])
    c_last = at["control"][14000].particles
    hyd = c_last["material"] == at["control"][14000].materials["name"].index("hydrate")
    assert np.sum(hyd) == 1 and c_last["radius"][hyd][0] == at["control"][0].particles["radius"][hyd][0]
    g_last = at["grown"][14000]
    assert np.sum(g_last.particles["material"] == g_last.materials["name"].index("hydrate")) > 100
    grown = pore.texture(camp / "grown")
    # the control is read at the growth run's end time (a growing hydrate changes dt = auto)
    step = pore.snapshot_at_time(pore._run(camp / "control"), grown["time"])
    control = pore.texture(camp / "control", step=step)
    assert at["control"][step].time >= grown["time"] > at["control"][step - 2000].time
    tm = pore.texture_map(camp)
    (row,) = tm["runs"]
    assert row["run"] == "grown" and row["control"] == "control"
    assert row["control_opening"] == control["opening"] and row["control_time"] == control["time"]
    assert row["opening_rel"] == grown["opening"] - control["opening"]
    assert row["control_settled"] == (abs(control["opening"]) < 1e-3 and abs(control["pore_area_change"]) < 5e-3)
    (p,) = tm["points"]
    assert tm["opening_basis"] == p["opening_basis"] == "control"
    assert p["opening_rel"] == row["opening_rel"] and all(math.isnan(v) for v in p["opening_ci"])  # one replicate
    assert [c["run"] for c in tm["controls"]] == ["control"] and tm["controls"][0]["matched"]
    # a measured tension (the capillary liquid's, half the input) enters Psi in its place
    half = pore.texture_map(camp, gamma_ratio=0.5)
    assert half["runs"][0]["gamma_eff"] == 0.039 and half["runs"][0]["gamma"] == 0.078
    with pytest.raises(ValueError, match="gamma_ratio"):
        pore.texture_map(camp, gamma_ratio=0)
    # a control that ends before its growth run says nothing of the rest: the map reads from the start, and says why
    import shutil
    shutil.rmtree(camp / "control")
    res = run_dem2d([PAPER / "hydrate_silt.ini", "-o", camp / "control", "--force", "--quiet", "--set", "run.steps=10200",
                     "--set", "wall.lid.target_stress=0", "--set", "output.snapshot_every=2000",
                     "--set", "growth.control=true"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    short = pore.texture_map(camp)
    assert short["opening_basis"] == "start" and short["runs"][0]["opening_rel"] is None
    assert short["runs"][0]["control_covers"] is False and not short["controls"][0]["settled"]
    assert [u["run"] for u in short["uncontrolled"]] == ["grown"] and "ends at" in short["uncontrolled"][0]["reason"]
    # without the control the map reads from the start, and says so
    shutil.rmtree(camp / "control")
    tm = pore.texture_map(camp)
    assert tm["opening_basis"] == "start" and tm["runs"][0]["opening_rel"] is None and tm["controls"] == []


def test_the_bootstrap_interval_of_a_crossing_lies_between_its_extremes():
    """Two stresses whose replicates open 2-3 % and 0-0.1 %: every resample
    crosses 1 %, between 10^(3 + 0.01 / 0.02) and 10^(3 + 0.02 / 0.029) Pa
    (linear in log stress); the point intervals hold their means."""
    from dem2d_analysis import stats
    pts = [{"stress": 1e3, "_values": np.array([0.02, 0.03])}, {"stress": 1e4, "_values": np.array([0.0, 0.001])}]
    lo, hi, share = pore._boundary_interval(pts)
    assert share == 1.0
    assert 10 ** (3 + 0.01 / 0.02) - 1e-6 <= lo <= hi <= 10 ** (3 + 0.02 / 0.029) + 1e-6
    assert pore._boundary_interval(pts) == (lo, hi, share)
    psi_lo, psi_hi = pore.psi_interval(0.078, (lo, hi), 1e-5)
    assert psi_lo == pytest.approx(0.078 / (hi * 1e-5)) and psi_lo <= 0.078 / (10 ** 3.6 * 1e-5) <= psi_hi
    x = np.random.default_rng(5).normal(2.0, 1.0, size=200)
    a, b = stats.bootstrap_interval(x)
    half = 1.96 * np.std(x, ddof=1) / math.sqrt(x.size)
    assert a < np.mean(x) < b and (b - a) / 2 == pytest.approx(half, rel=0.1)
    assert all(math.isnan(v) for v in stats.bootstrap_interval([1.0]))
    with pytest.raises(ValueError, match="finite"):
        stats.bootstrap_interval([1.0, float("nan")])


def test_a_sample_of_another_size_keeps_the_hydrates_rates_against_its_own_time(tmp_path):
    """sample_config scales what carries a time with the hydrate's own time,
    s^1.5 (docs/model.md §15): area_rate, a thermostat's damping and the
    hydrate's viscous damping by s^-1.5, a kinetic_energy by s (g sigma);
    the grains' damping stays; gravity is refused."""
    text = (PAPER / "hydrate_sand.ini").read_text().replace("[growth]\n", "[growth]\nrule = capillary\narea_rate = 3e4\n")
    text = text.replace("local_damping = 0.7\n\n[pair", "local_damping = 0.7\nviscous_damping = 50\n\n[pair")
    text = text.replace("friction = 0.3\nlocal_damping = 0.7\n", "friction = 0.3\nlocal_damping = 0.7\nviscous_damping = 7\n", 1)
    text += ("\n[thermostat.liquid]\nmaterial = hydrate\nmethod = langevin\nkinetic_energy = 1e-9\ndamping = 6e4\n")
    (tmp_path / "t.ini").write_text(text)
    sample = {"packing_top": 1e-4, "target_area": 1e-12}
    s = 0.1
    sec = pore.sample_config(tmp_path / "t.ini", sample, s, "p.csv")
    assert sec["growth"]["area_rate"] == pytest.approx(3e4 * s ** -1.5, rel=1e-15)
    assert sec["thermostat.liquid"]["damping"] == pytest.approx(6e4 * s ** -1.5, rel=1e-15)
    assert sec["thermostat.liquid"]["kinetic_energy"] == pytest.approx(1e-9 * s, rel=1e-15)
    assert sec["material.hydrate"]["viscous_damping"] == pytest.approx(50 * s ** -1.5, rel=1e-15)
    assert sec["material.quartz"]["viscous_damping"] == 7          # the grains' own time is another
    assert sec["domain"]["xmax"] == pytest.approx(9.2e-4 * s, rel=1e-15)
    assert sec["material.hydrate"]["gamma"] == 0.078 and sec["pair.quartz.hydrate"]["kn"] == 1e8
    (tmp_path / "g.ini").write_text(text.replace("wall_stiffness", "gravity_y = -9.81\nwall_stiffness"))
    with pytest.raises(ValueError, match="gravity"):
        pore.sample_config(tmp_path / "g.ini", sample, s, "p.csv")


def test_the_capillary_pore_configurations_are_one_sample_at_two_sizes():
    """hydrate_sand_capillary.ini is hydrate_silt_capillary.ini ten times
    larger: lengths x 10, the target area x 100, area_rate and the
    thermostat's damping x 10^-1.5 (the hydrate's own time goes as the
    length^1.5), the rest equal, its settled sample the silt's times 10;
    each with the paper configuration's domain and grains, its lid on the
    settled grains, and its thermostat starting with its growth."""
    def read(name):
        cp = configparser.ConfigParser(interpolation=None, inline_comment_prefixes=(";", "#"))
        cp.optionxform = str
        cp.read(PAPER / name)
        return {s: dict(cp[s]) for s in cp.sections()}
    silt, sand = read("hydrate_silt_capillary.ini"), read("hydrate_sand_capillary.ini")
    assert silt.keys() == sand.keys()
    scaled = {("domain", k): 10 for k in ("xmax", "ymax")} | {("wall.lid", k): 10 for k in ("x1", "y1", "y2")}
    scaled |= {("growth", "target_area"): 100, ("growth", "area_rate"): 10 ** -1.5,
               ("thermostat.liquid", "damping"): 10 ** -1.5}
    scaled |= {("wall.lid", "y1"): 10, ("wall.lid", "y2"): 10}
    differ = {("run", "steps"), ("particles", "file"), ("output", "dir")}
    for sec in silt:
        assert silt[sec].keys() == sand[sec].keys(), sec
        for k, v in silt[sec].items():
            if (sec, k) in scaled:
                assert float(sand[sec][k]) == pytest.approx(scaled[sec, k] * float(v), rel=1e-4), (sec, k)
            elif (sec, k) not in differ:
                assert sand[sec][k] == v, (sec, k)
    # the sand's sample is the silt's ten times larger
    rows = {n: np.loadtxt(PAPER / f"hydrate_{n}_capillary.csv", delimiter=",", skiprows=1, usecols=(0, 1, 2))
            for n in ("silt", "sand")}
    assert rows["sand"] == pytest.approx(10 * rows["silt"], rel=1e-14)
    for name, cap in (("silt", silt), ("sand", sand)):
        paper = read(f"hydrate_{name}.ini")
        assert cap["growth"]["rule"] == "capillary" and cap["particles"]["file"] == f"hydrate_{name}_capillary.csv"
        for sec in ("domain", "material.quartz", "pair.quartz.hydrate"):
            assert cap[sec] == paper[sec], (name, sec)
        # the lid on the settled grains
        top = np.max(rows[name][:-1, 1] + rows[name][:-1, 2])
        assert float(cap["wall.lid"]["y1"]) == float(cap["wall.lid"]["y2"]) == pytest.approx(top, rel=1e-12)
        # the liquid's thermostat starts with growth: a seed held at kT through the settling wanders off
        assert cap["thermostat.liquid"]["start_step"] == cap["growth"]["start_step"]


def test_pore_sample_seeds_the_pore_a_settled_run_left(run_dem2d, tmp_path):
    """pore-sample --drop hydrate: a run that settled a sample (its seed
    held back by [growth] control) is sampled again, its grains where they
    settled, a new seed in its widest middle pore and the target from that
    pore; without --drop its two materials are refused."""
    res = run_dem2d([PAPER / "hydrate_silt.ini", "-o", "settle", "--force", "--quiet", "--set", "run.steps=3000",
                     "--set", "growth.control=true", "--set", "output.snapshot_every=3000"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    with pytest.raises(ValueError, match="free disks of one grain material"):
        pore.make_sample(tmp_path / "settle")
    with pytest.raises(ValueError, match="no material 'ice'"):
        pore.make_sample(tmp_path / "settle", drop="ice")
    s = pore.make_sample(tmp_path / "settle", saturation=0.6, drop="hydrate")
    last = io.read_snapshot(io.list_snapshots(tmp_path / "settle")[-1])
    g = last.particles["material"] == last.materials["name"].index("quartz")
    assert np.array_equal(s["x"][:-1], last.particles["x"][g]) and s["material"][-1] == "hydrate"
    assert s["target_area"] == pytest.approx(0.6 * s["pore_area"], rel=1e-12)
    assert s["packing_top"] == pytest.approx(float(np.max(last.particles["y"][g] + last.particles["radius"][g])))
