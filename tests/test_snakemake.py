"""The campaigns as a Snakemake workflow (configs/campaigns/Snakefile), run
with Snakemake's own local executor.

- The Snakefile and the Makefile define the same campaigns: every dem2d
  command (and every pore-sample) of ``make -n`` is one of ``snakemake -n``,
  argument for argument, and no other.
- A small campaign (four shells runs) runs to the end; each run's log is,
  byte for byte, that of the same dem2d command run by hand, and the
  campaign table has its four rows.
- A run whose job was stopped (SIGTERM, as a scheduler's time limit sends
  it) goes on from its checkpoint when Snakemake is started again, and ends
  with the log and snapshot of a run that never stopped.
"""
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from dem2d_analysis import campaign

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_resume import assert_same_run  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
CAMPAIGNS = REPO / "configs" / "campaigns"
SNAKEFILE = CAMPAIGNS / "Snakefile"
SNAKEMAKE = Path(sys.executable).parent / "snakemake"

pytestmark = pytest.mark.skipif(not SNAKEMAKE.exists(), reason="snakemake is not installed (make test installs it)")


def snakemake(out, *args, cwd, config=(), check=True, **kw):
    """Snakemake on the Snakefile, writing under out (--config: one list, or
    a later --config would replace the first)."""
    cmd = [str(SNAKEMAKE), "-s", str(SNAKEFILE), "--cores", "2", *args, "--config", f"out={out}",
           f"dem2d={os.environ.get('DEM2D') or REPO / 'build' / 'dem2d'}",
           f"analysis={Path(sys.executable).parent / 'dem2d-analysis'}", *config]
    res = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=600, **kw)
    if check:
        assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return res


def expand(command):
    """The argument vector a shell gives a command line ($(awk ...) run)."""
    out = subprocess.run(["sh", "-c", f'set -- {command}; printf "%s\\0" "$@"'], capture_output=True, check=True)
    return tuple(out.stdout.decode().split("\0")[:-1])


def dem2d_commands(text, marker):
    """The dem2d-run and pore-sample commands in a dry run's text, expanded."""
    lines = [line.split(marker, 1)[-1] if marker else line for line in text.splitlines()]
    # the command itself: what it redirects to and runs after it aside
    return {expand(line.split(" && ")[0].split(" > ")[0].strip()) for line in lines
            if "dem2d-run " in line or " pore-sample " in line}


def test_snakefile_and_makefile_run_the_same_commands(tmp_path):
    out = tmp_path / "runs"
    make = subprocess.run(["make", "-C", str(CAMPAIGNS), "-n", "-B", f"OUT={out}",
                           f"ANALYSIS={Path(sys.executable).parent / 'dem2d-analysis'}", "all"],
                          capture_output=True, text=True, timeout=120)
    assert make.returncode == 0, make.stderr
    smk = snakemake(out, "-n", "-p", "--forceall", "all", cwd=tmp_path)
    assert str(out) in smk.stdout
    from_make = dem2d_commands(make.stdout, None)
    # a pore-sample's --config writes FILE.tmp then renames it: the same in both
    from_snake = dem2d_commands(smk.stdout + smk.stderr, "Shell command: ")
    assert len(from_make) == 384   # 375 runs (47 of them no-growth controls) and 9 texture samples
    assert from_snake == from_make, (sorted(from_make - from_snake)[:3], sorted(from_snake - from_make)[:3])


def test_a_small_campaign_runs_to_its_end(tmp_path, dem2d):
    out = tmp_path / "runs"
    grid = ["shells_k=1 2", "shells_s=20 200"]
    snakemake(out, "shells", config=grid, cwd=tmp_path)
    runs = sorted(p.parent.name for p in out.glob("shells/*/.done"))
    assert runs == ["k1_s20", "k1_s200", "k2_s20", "k2_s200"]
    # each as the same dem2d command by hand
    for k, s in ((1, 20), (2, 200)):
        by_hand = tmp_path / f"hand_k{k}_s{s}"
        res = subprocess.run([str(dem2d), str(REPO / "configs" / "paper" / "shells.ini"), "-o", str(by_hand),
                              "--quiet", "--set", f"particles.block.shells={k}", "--set", f"run.steps={s}",
                              "--set", f"group.probe.vx={5.0 / (s * 1e-3):.10g}",
                              "--set", f"output.log_every={max(1, s // 100)}", "--set", "output.snapshot_every=0"],
                             capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
        assert (out / "shells" / f"k{k}_s{s}" / "energy.csv").read_bytes() == (by_hand / "energy.csv").read_bytes()
    rows = campaign.table(out, columns=["probe_work_attractive"])
    assert [r["status"] for r in rows] == ["complete"] * 4
    assert {r["particle_steps_per_s"] > 0 for r in rows} == {True}
    # a second call has nothing to do
    again = snakemake(out, "shells", config=grid, cwd=tmp_path)
    assert "Nothing to be done" in again.stdout + again.stderr


def test_a_stopped_job_goes_on_from_its_checkpoint(tmp_path, dem2d):
    """The silt pore (30 000 steps, a checkpoint every 10 000): its dem2d is
    stopped by SIGTERM after the first checkpoint; Snakemake fails the job;
    started again, the job resumes and the run ends as one that never
    stopped."""
    out = tmp_path / "runs"
    target = str(out / "hydrate" / "silt" / ".done")
    run = out / "hydrate" / "silt"
    cmd = [str(SNAKEMAKE), "-s", str(SNAKEFILE), "--cores", "1", target, "--config", f"out={out}",
           f"dem2d={os.environ.get('DEM2D') or REPO / 'build' / 'dem2d'}"]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    end = time.monotonic() + 300
    while time.monotonic() < end and not (run / "checkpoints" / "ckpt_0000010000.h5").exists():
        assert proc.poll() is None, proc.stdout.read()
        time.sleep(0.05)
    pid = int(re.match(r"pid (\d+) ", (run / ".dem2d.lock").read_text())[1])
    os.kill(pid, signal.SIGTERM)
    log, _ = proc.communicate(timeout=300)
    assert proc.returncode != 0, log
    assert not Path(target).exists()
    assert campaign.read_summary(campaign.Run(run))["status"] == "stopped"
    stopped_at = campaign.read_summary(campaign.Run(run))["last_step"]
    assert 10000 <= stopped_at < 30000
    again = snakemake(out, "--rerun-incomplete", target, cwd=tmp_path)
    assert "going on from its newest checkpoint" in again.stdout + again.stderr
    s = campaign.read_summary(campaign.Run(run))
    assert s["status"] == "complete" and s["resumed_from_step"] == stopped_at and s["last_step"] == 30000
    # the same run, never stopped
    ref = tmp_path / "ref"
    res = subprocess.run([str(dem2d), str(REPO / "configs" / "paper" / "hydrate_silt.ini"), "-o", str(ref),
                          "--quiet"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert_same_run(ref, run, stop=stopped_at)
