"""The staged example of docs/model.md §18 ("Where the paths point") runs
as written, from a directory outside the checkout, and reads and writes
where the page says: the example is the test's script, only the checkout's
path and ~/work replaced."""
import re
import subprocess
from pathlib import Path

import h5py

REPO = Path(__file__).resolve().parent.parent


def example():
    text = (REPO / "docs" / "model.md").read_text(encoding="utf-8")
    part = text.split("**Where the paths point.**", 1)[1]
    return re.search(r"```sh\n(.*?)```", part, flags=re.S).group(1)


def test_staged_example_runs_from_anywhere(dem2d, tmp_path):
    script = example()
    assert "D=/path/to/dem2d" in script and "~/work" in script
    work = tmp_path / "work"
    script = script.replace("D=/path/to/dem2d", f"D={REPO}").replace("~/work", str(work))
    script = script.replace("$D/build/dem2d", str(dem2d))
    r = subprocess.run(["bash", "-euo", "pipefail", "-c", script], cwd=tmp_path, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    # --check's tail: the paths, absolute, where the page says
    assert f"dem2d: --check: input [particles] from = {work / 'packing'}\n" in r.stderr
    assert f"dem2d: --check: output = {work / 'settled'}\n" in r.stderr
    assert (work / "packing" / "summary.json").is_file() and (work / "settled" / "summary.json").is_file()
    assert not (REPO / "configs" / "paper" / "packing").exists()
    # stage 2 started from stage 1's disks: the same count and ids
    first = sorted((work / "packing" / "snapshots").glob("*.h5"))[-1]
    second = sorted((work / "settled" / "snapshots").glob("*.h5"))[0]
    with h5py.File(first) as a, h5py.File(second) as b:
        assert sorted(a["particles/id"][...]) == sorted(b["particles/id"][...])
