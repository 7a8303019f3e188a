"""``dem2d-analysis campaign DIR``: one row per run under DIR, from each
run's summary.json, the configuration keys that differ and energy.csv.

Four melts at two gammas and two seeds, one of them a level deeper and one
without its summary: the table must find all four, name exactly the two
keys that vary, and carry the very values of each run's files.
"""
import csv
import io as _io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dem2d_analysis import campaign, io

REPO = Path(__file__).resolve().parent.parent
MELT = REPO / "configs" / "melt.ini"
CLI = [sys.executable, "-m", "dem2d_analysis", "campaign"]


@pytest.fixture(scope="module")
def sweep(tmp_path_factory, dem2d):
    root = tmp_path_factory.mktemp("sweep")
    for gamma in (0.02, 0.039):
        for seed in (1, 2):
            out = root / (f"g{gamma}" if seed == 1 else f"more/g{gamma}_s{seed}")
            res = subprocess.run([str(dem2d), str(MELT), "-o", str(out), "--quiet", "--set", "run.steps=200",
                                  "--set", f"material.fluid.gamma={gamma}", "--set", f"run.seed={seed}"],
                                 capture_output=True, text=True, timeout=300)
            assert res.returncode == 0, res.stderr
    (root / "more" / "g0.039_s2" / "summary.json").unlink()
    (root / "notes").mkdir()
    (root / "notes" / "readme.txt").write_text("not a run")
    return root


def test_the_table_carries_each_runs_files(sweep):
    rows = campaign.table(sweep, columns=["total", "kinetic:mean", "kinetic:max"])
    assert [r["run"] for r in rows] == ["g0.02", "g0.039", "more/g0.02_s2", "more/g0.039_s2"]
    assert len({tuple(r) for r in rows}) == 1                 # the same columns in every row
    assert campaign.varied_keys(campaign.find_runs(sweep)) == ["material.fluid.gamma", "run.seed"]
    for r in rows:
        run = sweep / r["run"]
        e = io.read_energy(run)
        assert r["total:last"] == float(e["total"][-1])
        half = np.asarray(e["kinetic"], float)[len(e) // 2:]
        assert r["kinetic:mean"] == pytest.approx(half.mean(), rel=1e-15)
        assert r["kinetic:max"] == float(np.max(e["kinetic"]))
        assert r["last_step"] == 200 and r["particles_last"] == int(e["n_particles"][-1])
        assert r["material.fluid.gamma"] == float(r["run"].split("g")[1].split("_")[0])
        assert r["run.seed"] == (2 if "_s2" in r["run"] else 1)
        if (run / "summary.json").exists():
            s = json.loads((run / "summary.json").read_text())
            assert r["status"] == "complete"
            for k in ("wall_s", "particle_steps_per_s", "config_sha256", "neighbour_list_builds"):
                assert r[k] == s[k]
            assert r["forces_s"] == s["phases_s"]["forces"]
            assert r["snapshots"] == s["files"]["snapshots"] == 2
        else:
            assert r["status"] == "no summary" and r["wall_s"] is None


def test_csv_and_json_from_the_command(sweep, tmp_path):
    res = subprocess.run([*CLI, str(sweep), "--column", "potential:min"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    table = list(csv.DictReader(_io.StringIO(res.stdout)))
    rows = campaign.table(sweep, columns=["potential:min"])
    assert len(table) == 4
    for got, want in zip(table, rows):
        assert float(got["potential:min"]) == want["potential:min"]        # repr: every digit
        assert got["status"] == want["status"]
    assert table[3]["wall_s"] == ""
    for name in ("t.json", "t.csv"):
        res = subprocess.run([*CLI, str(sweep), "--key", "material.fluid.gamma", "-o", str(tmp_path / name)],
                             capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
    data = json.loads((tmp_path / "t.json").read_text())
    assert [d["material.fluid.gamma"] for d in data] == [0.02, 0.039, 0.02, 0.039]
    assert "run.seed" not in data[0] and data[3]["wall_s"] is None
    assert len(list(csv.DictReader(open(tmp_path / "t.csv")))) == 4


@pytest.mark.parametrize("args,message", [
    (["--column", "kinetc"], "energy.csv has no column 'kinetc'"),
    (["--column", "kinetic:median"], "STAT one of last, first, mean, std, min, max"),
    (["-o", "t.txt"], "write a .csv or a .json file"),
])
def test_bad_requests_say_what_is_wrong(sweep, tmp_path, args, message):
    res = subprocess.run([*CLI, str(sweep), *args], capture_output=True, text=True, cwd=tmp_path)
    assert res.returncode == 1 and message in res.stderr, res.stderr


def test_a_damaged_summary_is_named(sweep, tmp_path):
    import shutil
    shutil.copytree(sweep / "g0.02", tmp_path / "g")
    (tmp_path / "g" / "summary.json").write_text('{"status": "compl')
    res = subprocess.run([*CLI, str(tmp_path)], capture_output=True, text=True)
    assert res.returncode == 1 and "g/summary.json: not a summary dem2d wrote" in res.stderr, res.stderr
    res = subprocess.run([*CLI, str(tmp_path / "nothing")], capture_output=True, text=True)
    assert res.returncode == 1 and "no such directory" in res.stderr
