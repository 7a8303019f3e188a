"""OpenMP threads: the same thread count repeats bit for bit, and another
thread count gives the same trajectory to rounding (docs/model.md,
neighbour search)."""
from pathlib import Path

import numpy as np

from dem2d_analysis.io import list_snapshots, read_energy, read_snapshot

REPO = Path(__file__).resolve().parent.parent
# the melt of configs/melt.ini, twice as wide (2080 disks), 300 steps
ARGS = ["--quiet", "--set", "run.steps=300", "--set", "domain.xmax=84", "--set", "output.snapshot_every=0",
        "--set", "output.log_every=50"]


def run(run_dem2d, tmp_path, name, threads):
    res = run_dem2d([REPO / "configs" / "melt.ini", "-o", name, *ARGS, "--set", f"run.threads={threads}"],
                    cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return read_snapshot(list_snapshots(tmp_path / name)[-1]).particles, read_energy(tmp_path / name)


def test_same_thread_count_is_bit_identical(run_dem2d, tmp_path):
    a, ea = run(run_dem2d, tmp_path, "a", 2)
    b, eb = run(run_dem2d, tmp_path, "b", 2)
    assert len(a["x"]) == 2080
    for key in ("x", "y", "vx", "vy", "fx", "fy", "pe"):
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    np.testing.assert_array_equal(ea["total"], eb["total"])


def test_other_thread_counts_agree_to_rounding(run_dem2d, tmp_path):
    one, e1 = run(run_dem2d, tmp_path, "one", 1)
    two, e2 = run(run_dem2d, tmp_path, "two", 2)
    np.testing.assert_array_equal(one["id"], two["id"])
    np.testing.assert_allclose(two["x"], one["x"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(two["vx"], one["vx"], rtol=0, atol=1e-9 * np.abs(one["vx"]).max())
    np.testing.assert_allclose(e2["total"], e1["total"], rtol=1e-10)
