"""Thermostats in a run (issue 13, first step; docs/model.md §11).

- kick: 1040 Mie disks with viscous damping, melted from a lattice, hold
  the target mean kinetic energy within 2 % (time average over the second
  half), and the energy balance closes with work_thermostat to 1e-3 of the
  energy exchanged;
- langevin: a dilute gas of disks that interact with nothing reaches the
  target within its statistical error, and its velocity components are
  Gaussian (normality test);
- the same seed repeats the run bit for bit, another seed gives another
  run, and a run of 2N steps equals N + N resumed.
"""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from dem2d_analysis import io
from cases import GHOST_GAS

MELT = """[run]
steps = {steps}
dt = 0.4
seed = {seed}
[domain]
xmin = 0
xmax = 42
ymin = 0
ymax = 23.642493523315173
periodic_x = true
periodic_y = true
[material.fluid]
density = 1000
gamma = 0.078
correction = 0.8
cutoff_factor = 6
stiffness_factor = 4
energy_shift = true
viscous_damping = 0.002
[particles.lattice]
generator = hex
material = fluid
radius = 0.5
spacing = 1.05
[thermostat.melt]
method = kick
kinetic_energy = 0.1
[output]
log_every = 20
snapshot_every = 1000
checkpoint_every = 1000
"""

GAS = GHOST_GAS + """[output]
log_every = 10
snapshot_every = 3000
"""


def run(run_dem2d, tmp_path, text, out, *sets):
    cfg = tmp_path / f"{out}.ini"
    cfg.write_text(text)
    res = run_dem2d([cfg, "-o", out, "--quiet", *sets], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return tmp_path / out


def balance(e, cols):
    """total - total_0 - (in - in_0) + (out - out_0) at each row."""
    b = e["total"] - e["total"][0]
    for c in cols:
        sign = {"in": -1, "out": 1}.get(c["role"])
        if sign:
            b = b + sign * (e[c["name"]] - e[c["name"]][0])
    return b


def test_kicks_hold_the_target_and_the_balance_closes(run_dem2d, tmp_path):
    d = run(run_dem2d, tmp_path, MELT.format(steps=4000, seed=1), "melt")
    e = io.read_energy(d)
    ke = e["kinetic"] / e["n_particles"]
    half = ke[len(ke) // 2:]
    assert abs(half.mean() / 0.1 - 1) < 0.02, half.mean()
    assert e["work_thermostat"][-1] > 100  # the damping took that much, the kicks put it back
    b = balance(e, io.read_energy_columns(d))
    assert np.max(np.abs(b)) < 1e-3 * e["work_thermostat"][-1], np.max(np.abs(b))


def test_langevin_gas_reaches_the_target_with_gaussian_velocities(run_dem2d, tmp_path):
    d = run(run_dem2d, tmp_path, GAS, "gas")
    e = io.read_energy(d)
    ke = e["kinetic"] / e["n_particles"]
    # relaxed after 10 / damping = 20 s = 400 steps; rows every 10 steps (0.5 s), correlated over 2 s
    late = ke[e["step"] >= 1000]
    n_eff = len(late) * 0.5 / 2.0
    sd = 0.01 / np.sqrt(800) / np.sqrt(n_eff)  # the per-disk kinetic energy in 2D has sd = mean
    assert abs(late.mean() - 0.01) < 4 * sd, (late.mean(), sd)
    s = io.read_snapshot(io.list_snapshots(d)[-1])
    m = s.particles["mass"] if "mass" in s.particles else 1000 * np.pi * s.particles["radius"] ** 2
    z = np.concatenate([s.particles["vx"], s.particles["vy"]] * 1) * np.sqrt(np.concatenate([m, m]) / 0.01)
    assert abs(z.std() - 1) < 0.05
    assert stats.normaltest(z).pvalue > 1e-3
    assert stats.kstest(z, "norm").pvalue > 1e-3


def test_same_seed_same_bits_other_seed_other_run(run_dem2d, tmp_path):
    a = run(run_dem2d, tmp_path, MELT.format(steps=600, seed=1), "a")
    b = run(run_dem2d, tmp_path, MELT.format(steps=600, seed=1), "b")
    c = run(run_dem2d, tmp_path, MELT.format(steps=600, seed=2), "c")
    assert (a / "energy.csv").read_bytes() == (b / "energy.csv").read_bytes()
    assert (a / "energy.csv").read_bytes() != (c / "energy.csv").read_bytes()


def test_a_thermostatted_run_resumes_to_the_bit(run_dem2d, tmp_path):
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from test_resume import assert_same_run
    full = run(run_dem2d, tmp_path, MELT.format(steps=2000, seed=1), "full")
    part = run(run_dem2d, tmp_path, MELT.format(steps=2000, seed=1), "part", "--set", "run.steps=1000")
    res = run_dem2d(["--resume", part, "--quiet", "--set", "run.steps=2000"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert_same_run(full, part)


def test_thread_count_does_not_change_the_kicks(run_dem2d, tmp_path):
    """Equal disks give the same force bits on 1 and 2 threads
    (test_threads.py); the keyed kicks add nothing that depends on them."""
    a = run(run_dem2d, tmp_path, MELT.format(steps=600, seed=1), "t1", "--set", "run.threads=1")
    b = run(run_dem2d, tmp_path, MELT.format(steps=600, seed=1), "t2", "--set", "run.threads=2")
    assert (a / "energy.csv").read_bytes() == (b / "energy.csv").read_bytes()
