"""Snapshots survive SIGKILL: no file with a final name is ever partial.

A run of about 2000 disks writes a snapshot every step; it is killed with
SIGKILL at seeded random moments after the first snapshots appear. Every
snap_<10 digits>.h5 left behind must open with h5py and hold all its root
attributes and complete /particles datasets of one common length. A kill
"hits the write window" when it leaves a temporary file behind; the test
goes on (up to MAX_TRIALS) until WANT_HITS kills have, and warns if too few did.
"""
import os
import random
import shutil
import signal
import subprocess
import time
import warnings

import h5py
import pytest

from dem2d_analysis import io, layout

MIN_TRIALS, MAX_TRIALS, WANT_HITS = 6, 24, 3
FIELDS = ("id", "x", "y", "vx", "vy", "omega", "radius", "fx", "fy", "pe",
          "material", "motion")


def write_case(path):
    io.write_config(path, {
        "run": dict(steps=1_000_000, dt=0.1, seed=5),
        "domain": dict(xmin=0.0, xmax=48.0, ymin=0.0, ymax=42.0,
                       wall_stiffness=10.0),
        "output": dict(dir="out", snapshot_every=1, log_every=1000),
        "material.fluid": dict(density=1000.0, gamma=0.039, cutoff_factor=2.0),
        "particles.block": dict(generator="hex", material="fluid",
                                xmin=1.0, xmax=47.0, ymin=1.0, ymax=41.0,
                                radius=0.5, spacing=1.0, kinetic_energy=0.01),
    })


def check_complete(path):
    """Open one snapshot and read everything; return its particle count."""
    with h5py.File(path, "r") as h:
        for a in layout.ROOT_ATTRS:
            assert a in h.attrs, f"{path}: attribute {a} missing"
        assert int(h.attrs["step"]) == io.snapshot_step(path)
        lengths = {k: len(h["particles"][k][()]) for k in FIELDS}
        assert len(set(lengths.values())) == 1, f"{path}: {lengths}"
        for k in layout.MATERIAL_FLOATS + ("name",):
            h["materials"][k][()]
    return lengths["id"]


def wait_for_snapshots(proc, run, count, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if len(io.list_snapshots(run)) >= count:
            return
        if proc.poll() is not None:
            pytest.fail(f"dem2d ended early with status {proc.returncode}")
        time.sleep(0.002)
    pytest.fail(f"fewer than {count} snapshots after {timeout} s")


def test_sigkill_leaves_only_complete_snapshots(tmp_path, dem2d):
    write_case(tmp_path / "case.ini")
    rng = random.Random(20240611)
    checked = hits = trial = 0
    while trial < MIN_TRIALS or (hits < WANT_HITS and trial < MAX_TRIALS):
        trial += 1
        out = tmp_path / f"kill{trial}"
        proc = subprocess.Popen([str(dem2d), "case.ini", "-o", out.name,
                                 "--quiet"], cwd=tmp_path,
                                stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        try:
            wait_for_snapshots(proc, out, 3)
            time.sleep(rng.uniform(0.0, 0.3))
        finally:
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=30)
        assert proc.returncode == -signal.SIGKILL
        snaps = io.list_snapshots(out)
        assert len(snaps) >= 3
        counts = {check_complete(p) for p in snaps}
        assert len(counts) == 1 and 1500 <= counts.pop() <= 2500
        checked += len(snaps)
        hits += any(not io.SNAPSHOT_RE.fullmatch(n)
                    for n in os.listdir(out / "snapshots"))
        shutil.rmtree(out)
    assert checked >= 3 * trial
    if hits < WANT_HITS:
        warnings.warn(f"only {hits} of {trial} kills hit a snapshot write")
