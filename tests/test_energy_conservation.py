"""The melted Mie fluid of configs/melt.ini (1040 disks, periodic box,
velocity Verlet without damping, dt = 0.4 s ~ sqrt(m/k_rep)/21.7, energy
shifted at the 6 sigma cutoff): over 20 000 steps the total energy stays
within 1e-4 of |potential energy| and total momentum is conserved to
rounding."""
from pathlib import Path

import h5py
import numpy as np

from dem2d_analysis.io import read_energy

REPO = Path(__file__).resolve().parent.parent


def test_melted_fluid_conserves_energy_and_momentum(run_dem2d, tmp_path):
    res = run_dem2d([REPO / "configs" / "melt.ini", "-o", tmp_path / "melt", "--quiet",
                     "--set", "output.snapshot_every=0"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    e = read_energy(tmp_path / "melt")
    assert e["step"][-1] == 20000 and len(e) == 201
    assert np.all(e["n_particles"] == 1040)
    pot0 = abs(e["potential"][0])
    drift = np.max(np.abs(e["total"] - e["total"][0])) / pot0
    assert drift < 1e-4, f"energy drift {drift:.3g} of |potential|"
    # the lattice has melted: half the initial kinetic energy went into the potential
    assert 0.3 < e["kinetic"][-1] / e["kinetic"][0] < 0.7

    with h5py.File(tmp_path / "melt" / "snapshots" / "snap_0000000000.h5", "r") as h:
        p = h["particles"]
        density = h["materials"]["density"][()][p["material"][()]]
        m = density * np.pi * p["radius"][()] ** 2
        scale = np.sum(m * np.hypot(p["vx"][()], p["vy"][()]))
    momentum = np.hypot(e["px"], e["py"])
    assert np.max(momentum) < 1e-12 * scale, f"momentum {np.max(momentum):.3g} of sum m|v| {scale:.3g}"
