"""Walls, probes and the energy account (docs/model.md §6 and §7 and §8).

- a servo wall holds its target stress on a granular sample within 1 %,
  with the default (automatic) gain at any contact stiffness from 1e6 to
  1e11 N/m, and the energy balance holds while it does; a gain too high for
  the stiffness is warned about;
- a pile at rest on a floor wall: the wall carries the pile's weight;
- the energy balance of a damped, frictional run with a moving wall and a
  moving probe (kinetic + potential + dissipated - work of walls and probes)
  holds within 1 % of the dissipated energy, better at smaller dt;
- contact history is keyed by particle ids: reordering the particles in
  memory mid-contact leaves the trajectory unchanged to rounding;
- a probe disk pulled off a fixed disk at constant speed: probe_work_attractive
  is g sigma, the depth of the Mie well, within 0.1 %;
- layered probe forces in probes.h5 add up to the probe force of energy.csv.
"""
from pathlib import Path

import h5py
import numpy as np
import pytest

from dem2d_analysis.io import list_snapshots, read_energy, read_snapshot

CONFIGS = Path(__file__).resolve().parent.parent / "configs"

GRAIN = ("[material.grain]\ndensity = 2650\nattraction = false\nkn = 1e7\nks = 5e6\nfriction = 0.5\n"
         "{extra}\n")


def run(run_dem2d, tmp_path, ini, *args, name="out", files=None):
    (tmp_path / f"{name}.ini").write_text(ini)
    for fname, text in (files or {}).items():
        (tmp_path / fname).write_text(text)
    res = run_dem2d([f"{name}.ini", "-o", name, "--quiet", *args], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return read_energy(tmp_path / name)


@pytest.mark.parametrize("stress", [1e4, 3e4])
def test_servo_wall_holds_the_target_stress(stress, run_dem2d, tmp_path):
    """configs/servo_box.ini: 80 grains under a servo lid."""
    res = run_dem2d([CONFIGS / "servo_box.ini", "-o", "out", "--quiet", "--set", f"wall.top.target_stress={stress}"],
                    cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    e = read_energy(tmp_path / "out")
    late = e["step"] > 12000
    got = e["wall_top_stress"][late]
    assert np.all(np.abs(got - stress) < 0.01 * stress), (got.min(), got.max())
    assert e["wall_top_dy"][-1] < -0.3          # it moved down onto the sample
    # the disks push the wall up, against its normal (which points down into the sample)
    np.testing.assert_allclose(e["wall_top_fy"][late] / 1.0, got, rtol=1e-12)


# 48 grains of radius 0.05 m in a hexagonal packing (touching, no overlap) under
# a lid laid on its top row: the sample needs no compaction, so what the lid
# does in its first steps is the servo's doing alone. With every stiffness
# scaled by the same factor and dt = auto, the servo's dynamics counted in
# steps are the same at any kn: the same number of steps tests every kn.
PACK = """[run]
steps = 2000
dt = auto
[domain]
xmin = 0
xmax = 1
ymin = 0
ymax = 1.5
wall_stiffness = {kn}
[material.quartz]
density = 2650
attraction = false
kn = {kn}
ks = {ks}
friction = 0.5
local_damping = 0.7
[wall.top]
x1 = 1
y1 = 0.44641016151377546
x2 = 0
y2 = 0.44641016151377546
kn = {kn}
motion = servo
target_stress = 1e4
{gain}
[particles.sample]
generator = hex
material = quartz
radius = 0.05
ymax = 0.5
[output]
log_every = 10
"""


@pytest.mark.parametrize("kn", [1e6, 1e7, 1e8, 1e9, 1e10, 1e11])
def test_servo_holds_its_stress_at_any_stiffness(kn, run_dem2d, tmp_path):
    """The default gain: within 1 % of the target from step 1000 on (measured:
    2e-5 from step 200, 3e-9 from step 500, at every kn), and the energy
    balance within 1 % of the energy the lid put in and the damping took."""
    (tmp_path / "pack.ini").write_text(PACK.format(kn=kn, ks=kn / 2, gain=""))
    res = run_dem2d(["pack.ini", "-o", "out", "--quiet"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "oscillates" not in res.stderr
    e = read_energy(tmp_path / "out")
    late = e["step"] >= 1000
    np.testing.assert_allclose(e["wall_top_stress"][late], 1e4, rtol=0.01)
    booked = e["dissipated_local"] + e["dissipated_slip"] + e["dissipated_contact"] + np.abs(e["work_walls"])
    assert booked[-1] > 0
    assert np.max(np.abs(e["balance"] - e["balance"][0])) < 0.01 * booked.max()


def test_a_servo_gain_too_high_is_warned_about(run_dem2d, tmp_path):
    """The gain that a new user took from the shipped config (2e-5 m/(s Pa))
    with quartz's kn = 3.8e10 N/m: the lid chatters between 0 and some
    hundred kPa, and the run says so."""
    (tmp_path / "pack.ini").write_text(PACK.format(kn=3.8e10, ks=1.9e10, gain="gain = 2e-5"))
    res = run_dem2d(["pack.ini", "-o", "out"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "dem2d: warning: [wall.top] the servo's stress oscillates between 0 and" in res.stderr, res.stderr
    e = read_energy(tmp_path / "out")
    assert e["wall_top_stress"][e["step"] > 1000].max() > 10 * 1e4


def test_floor_carries_the_weight_of_a_pile(run_dem2d, tmp_path):
    ini = ("[run]\nsteps = 30000\ndt = auto\n[domain]\nxmin = 0\nxmax = 1\nymin = -0.1\nymax = 1.5\n"
           "wall_stiffness = 1e7\ngravity_y = -9.81\n" + GRAIN.format(extra="local_damping = 0.7")
           + "[wall.floor]\nx1 = -0.1\ny1 = 0\nx2 = 1.1\ny2 = 0\nkn = 1e7\nks = 5e6\nfriction = 0.5\n"
           "[particles.g]\ngenerator = random\nmaterial = grain\nradius_min = 0.03\nradius_max = 0.05\n"
           "count = 60\nymin = 0\n[output]\nlog_every = 1000\n")
    e = run(run_dem2d, tmp_path, ini)
    p = read_snapshot(list_snapshots(tmp_path / "out")[-1]).particles
    weight = np.sum(2650 * np.pi * p["radius"] ** 2) * 9.81
    assert e["kinetic"][-1] < 1e-8 * weight
    # the side walls are frictionless springs: all of the weight rests on the floor
    np.testing.assert_allclose(e["wall_floor_fy"][-1], -weight, rtol=1e-3)


BALANCE = """[run]
steps = {steps}
dt = {dt}
seed = 3
; the probe block starts inside the random fill: deep overlaps on purpose
max_overlap = 0
[domain]
xmin = 0
xmax = 1
ymin = 0
ymax = 1
wall_stiffness = 1e6
gravity_y = -9.81
[material.grain]
density = 2650
attraction = false
kn = 1e6
ks = 5e5
friction = 0.5
normal_damping = 0.2
local_damping = 0.05
viscous_damping = 0.5
[wall.floor]
x1 = 0
y1 = 0.05
x2 = 1
y2 = 0.05
kn = 1e6
ks = 5e5
friction = 0.5
[wall.pusher]
x1 = 0.02
y1 = 0
x2 = 0.02
y2 = 1
kn = 1e6
ks = 5e5
friction = 0.3
motion = velocity
vx = 0.1
[group.probe]
motion = prescribed
vx = -0.2
vy = -0.1
stop_step = {stop}
[particles.g]
generator = random
material = grain
radius_min = 0.02
radius_max = 0.05
count = 60
kinetic_energy = 0.5
xmin = 0.05
ymin = 0.06
[particles.p]
generator = hex
material = grain
radius = 0.03
xmin = 0.8
xmax = 0.92
ymin = 0.8
ymax = 0.86
group = probe
[output]
log_every = 100
"""


def test_energy_balance_converges_with_dt(run_dem2d, tmp_path):
    errors = []
    for k, dt in enumerate((4e-4, 2e-4, 1e-4)):
        steps = int(round(2.0 / dt))
        e = run(run_dem2d, tmp_path, BALANCE.format(steps=steps, dt=dt, stop=steps // 2), name=f"dt{k}")
        dissipated = (e["dissipated_local"] + e["dissipated_viscous"] + e["dissipated_contact"]
                      + e["dissipated_slip"])
        for col in ("dissipated_local", "dissipated_viscous", "dissipated_contact", "dissipated_slip"):
            assert e[col][-1] > 0.01 * dissipated[-1], f"{col} takes no part"
        assert abs(e["work_walls"][-1]) > 0.01 * dissipated[-1] and abs(e["work_probes"][-1]) > 0
        np.testing.assert_allclose(e["balance"], e["total"] + dissipated - e["work_walls"] - e["work_probes"],
                                   rtol=1e-12)
        errors.append(np.max(np.abs(e["balance"] - e["balance"][0])) / dissipated[-1])
    assert max(errors) < 0.01, errors
    assert errors[0] > errors[1] > errors[2], errors


def test_history_survives_reordering(run_dem2d, tmp_path):
    """Frictional grains under gravity, in contact with each other and a floor;
    a run that rebuilds its neighbour lists and sorts the particles in memory
    every 7 steps, mid-contact, follows the same trajectory as one that
    rebuilds only when the skin requires."""
    ini = BALANCE.format(steps=600, dt=2e-4, stop=300)
    ea = run(run_dem2d, tmp_path, ini, name="plain")
    eb = run(run_dem2d, tmp_path, ini, "--set", "run.rebuild_every=7", name="sorted")
    assert eb["neighbour_builds"][-1] > 600 // 7 > ea["neighbour_builds"][-1]
    a, b = (read_snapshot(list_snapshots(tmp_path / n)[-1]).particles for n in ("plain", "sorted"))
    np.testing.assert_array_equal(a["id"], b["id"])   # snapshots list particles by id
    for key, scale in (("x", 1.0), ("y", 1.0), ("vx", 1.0), ("vy", 1.0), ("omega", 100.0)):
        np.testing.assert_allclose(a[key], b[key], rtol=0, atol=1e-12 * scale, err_msg=key)
    assert ea["shear"][-1] > 0 and ea["dissipated_slip"][-1] > 0   # there were frictional contacts


def test_probe_work_is_the_well_depth(run_dem2d, tmp_path):
    """configs/probe_pull.ini: disks of diameter 0.5 m with gamma 1 J/m^2, so
    g sigma = 0.5 J. The probe leaves the fixed disk from contact at 0.6 m/s
    until past the cutoff; the energy shift makes w(r_cut) zero, so the work
    tends to g sigma exactly with many steps."""
    def pull(*args):
        res = run_dem2d([CONFIGS / "probe_pull.ini", "-o", "out", "--quiet", "--force", *args], cwd=tmp_path)
        assert res.returncode == 0, res.stderr
        return read_energy(tmp_path / "out")
    e = pull()
    assert e["probe_work_attractive"][-1] == pytest.approx(0.5, rel=1e-3)
    assert e["probe_work_total"][-1] == pytest.approx(e["probe_work_attractive"][-1], rel=1e-12)
    assert e["probe_fx"][-1] == 0 and e["probe_fx_attractive"][0] == 0   # beyond the cutoff; at the minimum
    fine = e["probe_work_attractive"][-1]
    # a coarse pull errs more (the trapezoid of 50 steps)
    coarse = pull("--set", "run.steps=50", "--set", "run.dt=0.1")["probe_work_attractive"][-1]
    assert abs(coarse - 0.5) > abs(fine - 0.5)


def test_layered_probe_forces(run_dem2d, tmp_path):
    ini = ("[run]\nsteps = 200\ndt = 0.05\n[domain]\nxmin = 0\nxmax = 12\nymin = 0\nymax = 12\n"
           "wall_stiffness = 10\n[material.h]\ndensity = 1000\ngamma = 0.078\ncutoff_factor = 3\n"
           "[group.probe]\nmotion = prescribed\nvy = 0.02\nlayers = 3\n"
           "[particles.bath]\ngenerator = hex\nmaterial = h\nradius = 0.5\nxmin = 1\nxmax = 11\nymin = 1\n"
           "ymax = 5\nmotion = fixed\n"
           "[particles.probe]\ngenerator = hex\nmaterial = h\nradius = 0.5\nxmin = 3\nxmax = 9\n"
           "ymin = 4.464101615137754\nymax = 7.1\ngroup = probe\n"
           "[output]\nlog_every = 1\nsnapshot_every = 50\n")
    e = run(run_dem2d, tmp_path, ini)
    with h5py.File(tmp_path / "out" / "probes.h5", "r") as h:
        g = h["probe"]
        assert g["fy"].shape == (201, 3) and g["fy_attractive"].shape == (201, 3)
        np.testing.assert_array_equal(g["step"][()], np.arange(201))
        assert g["fy"].attrs["units"] == "N"
        for col, ds in (("probe_fx", "fx"), ("probe_fy", "fy"), ("probe_fx_attractive", "fx_attractive"),
                        ("probe_fy_attractive", "fy_attractive")):
            np.testing.assert_allclose(g[ds][()].sum(axis=1), e[col], rtol=1e-12, atol=1e-15)
        fy = g["fy_attractive"][()]
        edges = g["y_edges"][()]
    assert len(edges) == 4 and edges[0] < edges[-1]
    # the bath pulls the probe down, hardest on its lowest layer
    assert np.all(fy[:, 0] < 0) and np.all(fy[:, 0] < fy[:, 2])
