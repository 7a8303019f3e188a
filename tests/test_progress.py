"""The progress records on stderr (src/sim.c): elsewhere than a terminal a
line at each log row (every [output] log_every steps), with the step, its percent, the rates, the
particles, the time elapsed and left; on a terminal one line rewritten in
place and closed before the run's last line; nothing with --quiet."""
import os
import pty
import re
import subprocess
from pathlib import Path

import pytest

from conftest import needs_plain_build

MELT = Path(__file__).resolve().parent.parent / "configs" / "melt.ini"
RECORD = re.compile(r"dem2d: step (\d+)/(\d+) +([\d.]+) %  (\S+) steps/s  (\S+) particle-steps/s  (\d+) particles  "
                    r"elapsed (\d+):(\d\d):(\d\d)  left (\d+):(\d\d):(\d\d)  total energy (\S+) J \(step (\d+)\)")
ARGS = ["-o", "run", "--force", "--set", "run.steps=1000", "--set", "output.log_every=100"]


def test_records_elsewhere_than_a_terminal(run_dem2d, tmp_path):
    res = run_dem2d([MELT, *ARGS], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    recs = [RECORD.fullmatch(line) for line in res.stderr.splitlines() if line.startswith("dem2d: step ")]
    assert len(recs) == 10 and all(recs), res.stderr
    for k, m in enumerate(recs, 1):
        step, last, pct = int(m.group(1)), int(m.group(2)), float(m.group(3))
        assert (step, last) == (100 * k, 1000) and pct == pytest.approx(100 * step / last, abs=0.05)
        assert int(m.group(6)) == 1040 and int(m.group(14)) == step      # the row of that step was logged
        assert float(m.group(5)) == pytest.approx(1040 * float(m.group(4)), rel=1e-3)
    last = recs[-1]
    assert last.group(10, 11, 12) == ("0", "00", "00")                  # nothing left at the end
    assert res.stderr.splitlines()[-1].startswith("dem2d: 1000 steps of 1040 particles in ")
    quiet = run_dem2d([MELT, *ARGS, "--quiet"], cwd=tmp_path)
    assert quiet.returncode == 0 and quiet.stderr == ""


@pytest.mark.parametrize("steps,log_every", [(1000, 25), (1001, 300), (50, 1000)])
def test_one_record_per_log_interval(run_dem2d, tmp_path, steps, log_every):
    """A record at each row of energy.csv after step 0: every log_every-th
    step and the last, however fast the rows come."""
    res = run_dem2d([MELT, "-o", "run", "--force", "--set", f"run.steps={steps}",
                     "--set", f"output.log_every={log_every}"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    recs = [RECORD.fullmatch(line) for line in res.stderr.splitlines() if line.startswith("dem2d: step ")]
    assert all(recs), res.stderr
    from dem2d_analysis import io
    rows = [int(s) for s in io.read_energy(tmp_path / "run")["step"][1:]]
    assert [int(m.group(1)) for m in recs] == rows == sorted(set(range(log_every, steps + 1, log_every)) | {steps})


@needs_plain_build
def test_one_line_rewritten_on_a_terminal(dem2d, tmp_path):
    try:
        master, slave = pty.openpty()
    except OSError as e:                    # a chroot or container without /dev/pts
        pytest.skip(f"no pseudo-terminal here ({e})")
    proc = subprocess.Popen([str(dem2d), str(MELT), *ARGS], cwd=tmp_path, stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    out = b""
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:
            break
        if not chunk:
            break
        out += chunk
    os.close(master)
    assert proc.wait(timeout=120) == 0
    text = out.decode()
    bar = [r for r in text.split("\r") if r.startswith("dem2d: step ")]
    assert bar, text
    assert all("\n" not in r.split("\033[K")[0] for r in bar)         # each rewrite stays on its line
    assert bar[-1].startswith("dem2d: step 1000/1000 100.0 %")
    # the bar is closed by a newline (the terminal adds its carriage return) before the run summary
    assert re.search(r"dem2d: step 1000/1000 100\.0 %[^\r\n]*\033\[K\r?\n\r?dem2d: where the time went: ",
                     text), text[-400:]
    assert text.rstrip().splitlines()[-1].startswith("dem2d: 1000 steps of 1040 particles in ")
