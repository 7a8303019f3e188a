"""Nothing lost, round two (issue 12): one writer per run directory, a
resume that checks before it changes anything, a log that is durable up to
every checkpoint and ends at a complete row, and a run that never dies of
its own progress output.

Each test reproduces a way the engine lost or mixed results before:
- two runs into one directory, a --resume or a --force while the run in the
  directory goes on: the second process is refused (exit 2, the holder's
  pid named) and the live run's files stay its own;
- a resume whose energy.csv is missing or not its own, or whose probes.h5
  does not read: refused with every file as it was (before, snapshots were
  deleted first);
- a log cut back by a power loss (rows missing, a NUL-filled tail): the
  resume goes on from the newest checkpoint the log reaches, and the log
  ends with the bytes of an uninterrupted run (no gap);
- a write that fails part way (a file-size limit, as a full disk): the log
  ends at a complete row that numpy and read_energy read;
- a reader of stderr that goes away: the run goes on to its end.
"""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from dem2d_analysis import io

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_resume import assert_same_run, run_ok, write_grains  # noqa: E402

MELT = Path(__file__).resolve().parent.parent / "configs" / "melt.ini"


def tree(d):
    """Every file under d with its bytes (the lock file aside)."""
    return {p.relative_to(d): p.read_bytes() for p in sorted(Path(d).rglob("*"))
            if p.is_file() and p.name != ".dem2d.lock"}


def start_live(dem2d, cwd, name, seed=1):
    """A long melt into cwd/name, running once its log has a row."""
    proc = subprocess.Popen([str(dem2d), str(MELT), "-o", name, "--quiet", "--set", "run.steps=10000000",
                             "--set", f"run.seed={seed}", "--set", "output.log_every=10",
                             "--set", "output.snapshot_every=200", "--set", "output.checkpoint_every=400"],
                            cwd=cwd, stderr=subprocess.PIPE, text=True)
    log = Path(cwd) / name / "energy.csv"
    end = time.monotonic() + 60
    while time.monotonic() < end and (not log.exists() or log.read_text().count("\n") < 3):
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.02)
    return proc


def stop_live(proc):
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err


def snapshot_seeds(run):
    import h5py
    return {h5py.File(s, "r").attrs["seed"] for s in io.list_snapshots(run)}


@pytest.mark.parametrize("second", ["run", "force", "resume", "check"])
def test_a_second_writer_is_refused(second, dem2d, run_dem2d, tmp_path):
    live = start_live(dem2d, tmp_path, "live")
    try:
        args = {"run": [MELT, "-o", "live", "--set", "run.seed=2"],
                "force": [MELT, "-o", "live", "--set", "run.seed=2", "--force"],
                "resume": ["--resume", "live"],
                "check": [MELT, "-o", "live", "--force", "--check"]}[second]
        res = run_dem2d(args, cwd=tmp_path, timeout=60)
        assert res.returncode == 2, res.stderr
        assert f"another dem2d is writing there (pid {live.pid} on" in res.stderr, res.stderr
        assert live.poll() is None
    finally:
        stop_live(live)
    run = tmp_path / "live"
    assert "seed = 1" in (run / "config.ini").read_text()
    assert snapshot_seeds(run) == {1}
    # the live run's log is the file in the directory, up to its stop
    e = io.read_energy(run)
    ckpt = sorted((run / "checkpoints").glob("ckpt_*.h5"))[-1]
    assert e["step"][-1] >= int(ckpt.stem.split("_")[1]) - 10
    # once it has stopped, the directory is free again
    run_ok(run_dem2d, ["--resume", "live", "--set", f"run.steps={int(e['step'][-1]) + 20}"], tmp_path)


def test_two_runs_started_together_one_writes(dem2d, tmp_path):
    """Six tries of two runs started at once into one directory: each time
    one runs and one is refused, and the directory is the winner's."""
    for k in range(6):
        out = f"both{k}"
        procs = [subprocess.Popen([str(dem2d), str(MELT), "-o", out, "--quiet", "--set", "run.steps=300",
                                   "--set", f"run.seed={seed}", "--set", "output.snapshot_every=100"],
                                  cwd=tmp_path, stderr=subprocess.PIPE, text=True) for seed in (1, 2)]
        codes = [p.wait(timeout=120) for p in procs]
        errs = [p.stderr.read() for p in procs]
        if codes == [0, 0]:
            # the first had finished before the second began: the second found results
            pytest.fail(f"both ran: {errs}")
        assert sorted(codes) == [0, 2], errs
        loser = codes.index(2)
        assert "another dem2d is writing there" in errs[loser] or "holds the results" in errs[loser]
        seed = 1 + codes.index(0)
        run = tmp_path / out
        assert f"seed = {seed}\n" in (run / "config.ini").read_text()
        assert snapshot_seeds(run) == {seed}
        assert not [p for p in run.iterdir() if p.name.endswith(".tmp")]


def test_a_stale_lock_file_does_not_block(run_dem2d, tmp_path):
    """The lock is the flock, not the file: a file left by a killed run
    (with its pid) lets the next run in."""
    run = tmp_path / "r"
    run.mkdir()
    (run / ".dem2d.lock").write_text("pid 999999 on elsewhere\n")
    run_ok(run_dem2d, [MELT, "-o", "r", "--set", "run.steps=20"], tmp_path)
    assert (run / ".dem2d.lock").read_text().startswith("pid ")


def test_force_removes_other_processes_temporaries(run_dem2d, tmp_path):
    run_ok(run_dem2d, [MELT, "-o", "r", "--set", "run.steps=20"], tmp_path)
    left = [tmp_path / "r" / n for n in (".config.ini.12345.tmp", ".config.ini.tmp", ".energy_columns.csv.7.tmp")]
    for p in left:
        p.write_text("x")
    mine = tmp_path / "r" / ".notes.tmp"
    mine.write_text("the user's")
    res = run_dem2d([MELT, "-o", "r", "--set", "run.steps=20"], cwd=tmp_path)
    assert res.returncode == 2 and "holds the results" in res.stderr
    run_ok(run_dem2d, [MELT, "-o", "r", "--set", "run.steps=20", "--force"], tmp_path)
    assert not any(p.exists() for p in left)
    assert mine.read_text() == "the user's"


def grains_run(run_dem2d, tmp_path, name, steps, *sets):
    cfg = write_grains(tmp_path, 800)
    run_ok(run_dem2d, [cfg, "-o", name, "--set", f"run.steps={steps}", *sets], tmp_path)
    return cfg


@pytest.mark.parametrize("damage", ["no log", "foreign header", "empty log", "probes.h5", "no snapshots folder"])
def test_a_resume_changes_nothing_before_it_knows_it_can(damage, run_dem2d, tmp_path):
    grains_run(run_dem2d, tmp_path, "part", 600, "--set", "output.snapshot_every=100")
    run = tmp_path / "part"
    if damage == "no log":
        (run / "energy.csv").unlink()
    elif damage == "foreign header":
        text = (run / "energy.csv").read_text()
        (run / "energy.csv").write_text("step,something_else" + text[text.index(","):])
    elif damage == "empty log":
        (run / "energy.csv").write_bytes(b"")
    elif damage == "probes.h5":
        (run / "probes.h5").write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 64)
    else:
        for s in (run / "snapshots").iterdir():
            s.unlink()
        (run / "snapshots").rmdir()
        (run / "snapshots").write_text("not a folder")
    before = tree(run)
    res = run_dem2d(["--resume", "part", "--set", "run.steps=800"], cwd=tmp_path)
    assert res.returncode in (1, 2), res.stderr
    if damage != "no snapshots folder":
        assert res.returncode == 2, res.stderr
    assert "not resuming" in res.stderr or "cannot" in res.stderr, res.stderr
    assert tree(run) == before


def power_loss(log, keep_step, nul_bytes=300):
    """energy.csv as a power loss leaves it: cut after the row of keep_step,
    part of the next row, then NUL bytes (blocks allocated, never written)."""
    text = log.read_bytes()
    cut = text.index(f"\n{keep_step + 50},".encode()) + 1
    log.write_bytes(text[:cut] + text[cut:cut + 17] + b"\0" * nul_bytes)


def test_a_log_cut_by_a_power_loss_resumes_without_a_gap(run_dem2d, tmp_path):
    """Checkpoints at 500 and 600 (grains: log_every 50, checkpoint_every
    100); the log lost its rows after 550: the resume goes on from 500 and
    the log is that of the uninterrupted run, byte for byte."""
    cfg = grains_run(run_dem2d, tmp_path, "part", 600)
    run_ok(run_dem2d, [cfg, "-o", "full"], tmp_path)
    power_loss(tmp_path / "part" / "energy.csv", 550)
    res = run_dem2d(["--resume", "part", "--set", "run.steps=800"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "ckpt_0000000600.h5: energy.csv ends at step 550, before step 600" in res.stderr
    assert "resuming at step 500" in res.stderr
    assert_same_run(tmp_path / "full", tmp_path / "part")


def test_a_log_behind_every_checkpoint_is_refused(run_dem2d, tmp_path):
    grains_run(run_dem2d, tmp_path, "part", 600)
    power_loss(tmp_path / "part" / "energy.csv", 400)
    before = tree(tmp_path / "part")
    res = run_dem2d(["--resume", "part", "--set", "run.steps=800"], cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert "no checkpoint left that energy.csv reaches" in res.stderr
    assert tree(tmp_path / "part") == before


def test_rows_after_the_checkpoint_are_cut_before_appending(run_dem2d, tmp_path):
    """A run killed after rows it logged past its last checkpoint, the last
    one half written: the resume cuts them and writes them again."""
    cfg = grains_run(run_dem2d, tmp_path, "part", 650, "--set", "output.checkpoint_every=300")
    run_ok(run_dem2d, [cfg, "-o", "full"], tmp_path)
    log = tmp_path / "part" / "energy.csv"
    log.write_bytes(log.read_bytes()[:-40])
    for c in (tmp_path / "part" / "checkpoints").glob("ckpt_0000000650.h5"):
        c.unlink()
    run_ok(run_dem2d, ["--resume", "part", "--set", "run.steps=800", "--set", "output.checkpoint_every=100"],
           tmp_path)
    assert_same_run(tmp_path / "full", tmp_path / "part")


def test_a_full_disk_leaves_the_log_at_a_complete_row(dem2d, tmp_path):
    """A file-size limit that falls inside a row: the log ends with the row
    before it, and every reader reads it."""
    cfg = write_grains(tmp_path, 3000)
    sets = ["--set", "output.log_every=1", "--set", "output.snapshot_every=0", "--set", "output.checkpoint_every=0"]
    for limit in (200_003, 200_111, 250_017):
        import resource

        def limited():
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
        out = f"full{limit}"
        res = subprocess.run([str(dem2d), str(cfg), "-o", out, "--quiet", *sets], cwd=tmp_path,
                             capture_output=True, text=True, preexec_fn=limited, timeout=300)
        assert res.returncode == 1, res.stderr
        data = (tmp_path / out / "energy.csv").read_bytes()
        assert data.endswith(b"\n") and len(data) <= limit, data[-80:]
        rows = np.loadtxt(tmp_path / out / "energy.csv", delimiter=",", skiprows=1)
        e = io.read_energy(tmp_path / out)
        assert len(e["step"]) == rows.shape[0] > 100
        np.testing.assert_array_equal(e["step"], np.arange(rows.shape[0]))
        assert "energy.csv: write failed" in res.stderr and "the log ends at the row before" in res.stderr


def test_a_closed_stderr_pipe_does_not_kill_the_run(dem2d, tmp_path):
    """`dem2d ... 2>&1 | head -1`: the progress lines go to a pipe whose
    reader has gone; the run goes on to its end and writes everything."""
    proc = subprocess.Popen([str(dem2d), str(MELT), "-o", "piped", "--set", "run.steps=3000",
                             "--set", "output.checkpoint_every=1000"],
                            cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    proc.stderr.readline()
    proc.stderr.close()
    assert proc.wait(timeout=300) == 0
    assert io.read_energy(tmp_path / "piped")["step"][-1] == 3000
    assert (tmp_path / "piped" / "checkpoints" / "ckpt_0000003000.h5").exists()


def test_the_lock_file_names_its_holder(dem2d, tmp_path):
    live = start_live(dem2d, tmp_path, "live")
    try:
        text = (tmp_path / "live" / ".dem2d.lock").read_text()
        assert text == f"pid {live.pid} on {os.uname().nodename}\n"
    finally:
        stop_live(live)


def test_a_resume_removes_what_a_killed_writer_left(run_dem2d, tmp_path):
    """Temporary files of a run killed while writing: under the lock no
    other process writes them, so the resume removes them (and nothing of
    the user's)."""
    grains_run(run_dem2d, tmp_path, "part", 600)
    run = tmp_path / "part"
    stale = [run / "checkpoints" / ".ckpt_0000000700.h5.99999.tmp", run / ".config.ini.99999.tmp",
             run / ".probes.h5.4242.tmp"]
    mine = [run / ".notes.tmp", run / "checkpoints" / "mine.tmp"]
    for p in stale + mine:
        p.write_text("x")
    run_ok(run_dem2d, ["--resume", "part", "--set", "run.steps=700"], tmp_path)
    assert not any(p.exists() for p in stale)
    assert all(p.read_text() == "x" for p in mine)
