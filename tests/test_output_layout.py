"""A small dem2d run end to end: the output layout and the numbers it must hold.

A hex block of a few dozen disks with kinetic energy in a walled box. The run
directory must pass layout.check_run, hold snapshots and log rows exactly at
the steps the [output] keys ask for, sum(pe) must equal the logged potential,
every snapshot's config attribute must be the text of config.ini, and the
headline line on stderr must have its documented form.
"""
import re

import numpy as np
import pytest
from numpy.testing import assert_allclose

from dem2d_analysis import io, layout

DT = 0.1           # s
KINETIC = 0.01     # J per particle
HEADLINE = re.compile(r"dem2d: (\d+) steps of (\d+) particles in (\S+) s "
                      r"\((\S+) particle-steps/s\); "
                      r"the final log row, snapshot and checkpoint took (\S+) s")


def expected_steps(steps, every):
    """Step 0, every `every`-th step (none if 0) and the last step."""
    marks = set(range(0, steps + 1, every)) if every else set()
    return sorted(marks | {0, steps})


def write_case(path, steps, snapshot_every, log_every):
    io.write_config(path, {
        "run": dict(steps=steps, dt=DT, seed=11),
        "domain": dict(xmin=0.0, xmax=12.0, ymin=0.0, ymax=12.0,
                       wall_stiffness=10.0),
        "output": dict(dir="out", snapshot_every=snapshot_every,
                       log_every=log_every),
        "material.fluid": dict(density=1000.0, gamma=0.039, correction=0.8),
        "particles.block": dict(generator="hex", material="fluid",
                                xmin=2.0, xmax=10.0, ymin=2.0, ymax=10.0,
                                radius=0.5, spacing=1.02,
                                kinetic_energy=KINETIC),
    })


@pytest.mark.parametrize("steps,snapshot_every,log_every", [
    (50, 10, 5), (50, 0, 5), (47, 10, 5), (0, 10, 5), (12, 1, 1)])
def test_run_layout(tmp_path, run_dem2d, steps, snapshot_every, log_every):
    write_case(tmp_path / "case.ini", steps, snapshot_every, log_every)
    proc = run_dem2d(["case.ini"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    run = tmp_path / "out"
    assert layout.check_run(run) == []

    m = HEADLINE.fullmatch(proc.stderr.strip().splitlines()[-1])
    assert m, proc.stderr
    e = io.read_energy(run)
    n = int(e["n_particles"][0])
    assert (int(m.group(1)), int(m.group(2))) == (steps, n)
    assert float(m.group(3)) >= 0 and float(m.group(4)) >= 0
    assert 20 <= n <= 100

    assert list(e["step"]) == expected_steps(steps, log_every)
    assert_allclose(e["time"], e["step"] * DT, rtol=1e-12)
    assert_allclose(e["potential"], e["mie"] + e["spring"], rtol=1e-12)
    assert_allclose(e["total"], e["kinetic"] + e["potential"], rtol=1e-12)
    assert np.all(e["n_particles"] == n)

    snaps = io.list_snapshots(run)
    assert [io.snapshot_step(s) for s in snaps] == expected_steps(
        steps, snapshot_every)
    config_text = (run / "config.ini").read_text()
    rows = {int(r["step"]): r for r in e}
    for path in snaps:
        s = io.read_snapshot(path)
        assert s.config == config_text
        assert s.seed == 11 and s.version
        assert_allclose(s.time, s.step * DT, rtol=1e-12)
        assert s.n == n and s.materials["name"] == ["fluid"]
        row = rows[s.step]
        assert_allclose(np.sum(s.particles["pe"]), row["potential"],
                        rtol=1e-12)
        moving = s.particles["motion"] != 1
        mass = 1000.0 * np.pi * s.particles["radius"]**2
        px = np.sum((mass * s.particles["vx"])[moving])
        assert_allclose(px, row["px"], rtol=1e-12,
                        atol=1e-12 * np.sum(mass * np.abs(s.particles["vx"])))

    # the block starts with the asked mean kinetic energy and no momentum
    first = io.read_snapshot(snaps[0])
    mass = 1000.0 * np.pi * first.particles["radius"]**2
    speed = np.hypot(first.particles["vx"], first.particles["vy"])
    assert_allclose(e["kinetic"][0] / n, KINETIC, rtol=1e-9)
    assert np.hypot(e["px"][0], e["py"][0]) < 1e-12 * np.sum(mass * speed)
    cp = io.read_config(run)
    assert cp.getint("run", "steps") == steps
    assert cp.getfloat("material.fluid", "density") == 1000.0


def test_quiet_prints_nothing(tmp_path, run_dem2d):
    write_case(tmp_path / "case.ini", 5, 0, 1)
    proc = run_dem2d(["case.ini", "--quiet", "-o", "quiet"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert layout.check_run(tmp_path / "quiet") == []
