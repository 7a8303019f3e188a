"""The run summary: DIR/summary.json and the lines before the headline.

Every number is checked against what else the run wrote: the hash is the
SHA-256 of config.ini (what `sha256sum` prints), the seed and kernels those
of the snapshots, the steps, particle counts and energy those of energy.csv,
the file counts those in the folders, the list builds the checkpoint's
counter; the phases are times that add up to no more than the wall time.
A resumed run says where it resumed, a stopped one that it stopped.
"""
import hashlib
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from dem2d_analysis import io

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_resume import run_ok, write_grains  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
MELT = REPO / "configs" / "melt.ini"
PHASES = ("forces", "neighbour_lists", "integration", "output", "other")


def summary(run):
    return json.loads((run / "summary.json").read_text())


def check_against_files(run, s):
    e = io.read_energy(run)
    snaps = io.list_snapshots(run)
    assert s["config"] == "config.ini"
    assert s["config_sha256"] == hashlib.sha256((run / "config.ini").read_bytes()).hexdigest()
    last = io.read_snapshot(snaps[-1])
    assert s["seed"] == last.seed
    assert s["kernels"] == last.kernels
    assert s["dem2d_version"] == last.version
    assert s["last_step"] == last.step
    assert s["time"] == last.time
    assert s["particles_last"] == last.n
    assert s["last_step"] == int(e["step"][-1])
    assert s["total_energy_last_log_row"] == float(e["total"][-1])
    assert s["particles_last"] == int(e["n_particles"][-1])
    assert s["steps"] == s["last_step"] - s["first_step"]
    assert s["threads"] >= 1
    # the times: each phase non-negative, all of them within the wall time
    ph = s["phases_s"]
    assert set(ph) == set(PHASES)
    assert all(ph[k] >= 0 for k in PHASES)
    assert sum(ph.values()) == pytest.approx(s["wall_s"], rel=1e-9, abs=1e-9)
    assert 0 < s["loop_s"] <= s["wall_s"]
    assert s["steps_per_s"] == pytest.approx(s["steps"] / s["loop_s"], rel=1e-12)
    assert s["peak_memory_bytes"] > 1e6
    return e, snaps


def test_a_run_and_its_summary(run_dem2d, tmp_path):
    res = run_ok(run_dem2d, [MELT, "-o", "melt", "--set", "run.steps=1000", "--set", "output.snapshot_every=250",
                             "--set", "output.checkpoint_every=500"], tmp_path)
    run = tmp_path / "melt"
    s = summary(run)
    e, snaps = check_against_files(run, s)
    assert s["status"] == "complete" and s["resumed_from_step"] is None and s["first_step"] == 0
    assert s["particles_first"] == int(e["n_particles"][0])
    assert s["particle_steps_per_s"] == pytest.approx(s["steps"] * s["particles_first"] / s["loop_s"], rel=1e-12)
    f = s["files"]
    assert f["snapshots"] == len(snaps) == 5
    assert f["snapshot_formats"] == ["hdf5"]
    assert f["log_rows"] == len(e["step"])
    assert f["checkpoints"] == 2
    with h5py.File(run / "checkpoints" / "ckpt_0000001000.h5", "r") as h:
        # the counter includes the build before the first step
        assert s["neighbour_list_builds"] == int(h["neighbours"]["n_builds"][0]) - 1 > 0
    assert res.stderr == ""  # --quiet (run_ok) prints nothing, the summary file is there all the same


def test_the_printed_summary_ends_with_the_headline(run_dem2d, tmp_path):
    res = run_dem2d([MELT, "-o", "melt", "--set", "run.steps=200", "--set", "output.format=hdf5, xyz"],
                    cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    lines = res.stderr.strip().splitlines()
    s = summary(tmp_path / "melt")
    assert lines[-1].startswith(f"dem2d: 200 steps of {s['particles_last']} particles in ")
    assert lines[-3].startswith("dem2d: where the time went: forces ")
    assert f"%, {s['neighbour_list_builds']} builds)" in lines[-3]
    assert lines[-2] == (f"dem2d: wrote 2 snapshots (hdf5, xyz), {s['files']['log_rows']} log rows and 1 checkpoint "
                         f"into melt; summary.json")
    assert s["files"]["snapshot_formats"] == ["hdf5", "xyz"]


def test_a_resumed_run_says_so(run_dem2d, tmp_path):
    cfg = write_grains(tmp_path, 300)
    run_ok(run_dem2d, [cfg, "-o", "part"], tmp_path)
    assert summary(tmp_path / "part")["last_step"] == 300
    run_ok(run_dem2d, ["--resume", "part", "--set", "run.steps=500"], tmp_path)
    s = summary(tmp_path / "part")
    check_against_files(tmp_path / "part", s)
    assert s["status"] == "complete" and s["resumed_from_step"] == 300 and s["first_step"] == 300
    assert s["steps"] == 200


def test_a_stopped_run_says_so(dem2d, tmp_path):
    proc = subprocess.Popen([str(dem2d), str(MELT), "-o", "live", "--quiet", "--set", "run.steps=10000000"],
                            cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    log = tmp_path / "live" / "energy.csv"
    end = time.monotonic() + 60
    while time.monotonic() < end and (not log.exists() or log.read_text().count("\n") < 3):
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    s = summary(tmp_path / "live")
    assert s["status"] == "stopped"
    assert s["last_step"] == int(np.max([int(p.name[5:15]) for p in (tmp_path / "live" / "checkpoints").iterdir()]))
    assert s["files"]["checkpoints"] >= 1


def test_force_removes_an_old_summary(run_dem2d, tmp_path):
    run_ok(run_dem2d, [MELT, "-o", "melt", "--set", "run.steps=10"], tmp_path)
    res = run_dem2d([MELT, "-o", "melt", "--set", "run.steps=10"], cwd=tmp_path)
    assert res.returncode == 2 and "holds the results of an earlier run" in res.stderr
    (tmp_path / "melt" / "energy.csv").unlink()
    for name in ("config.ini", "energy_columns.csv"):
        (tmp_path / "melt" / name).unlink()
    for d in ("snapshots", "checkpoints"):
        for p in (tmp_path / "melt" / d).iterdir():
            p.unlink()
    # the summary alone marks the directory as a run's
    res = run_dem2d([MELT, "-o", "melt", "--set", "run.steps=10"], cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    run_ok(run_dem2d, [MELT, "-o", "melt", "--set", "run.steps=20", "--force"], tmp_path)
    assert summary(tmp_path / "melt")["last_step"] == 20
