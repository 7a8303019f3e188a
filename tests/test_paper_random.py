"""The paper's 3.2 (figures 8-10) from configs/paper/random_block.ini: a probe
moved out of a fixed random block (generator = expand, radius ratio 1.3,
area fraction 0.80 between walls), the work against the attraction recorded.

- figure 9: the work oscillates around zero while the probe is inside the
  block and rises to a plateau once it is out;
- the normalised extraction energy E / (6 d gamma) of the 111-disk block of
  seed 1 is 1.135 (10 seeds: 1.161 +- 0.019; the paper: about 1.2); figure
  10's packing numbers (contacts, overlap, area fraction) against a brute force;
- cutoff: 3 d is acceptable (4 % short of 8 d), 6 d quasi-perfect (0.2 %);
- the probe's size: a probe smaller than the block's mean disk gives a
  smaller E / (6 d gamma), a larger one a larger, the opposite of the
  paper's statement, because a probe placed into a fixed block overlaps
  more disks the larger it is (2.7, 3.4 and 3.8 on average over 10 seeds at radii 0.9, 1.15 and 1.4 mm),
  each giving the full well depth g sigma;
- dem2d-analysis draws figures 8, 9 and 10 from the runs.
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dem2d_analysis.extraction import Extraction
from dem2d_analysis.run import Run

PAPER = Path(__file__).resolve().parent.parent / "configs" / "paper"
CONFIG = PAPER / "random_block.ini"


def run_block(run_dem2d, tmp_path, name, *sets):
    out = tmp_path / name
    args = [CONFIG, "-o", out, "--quiet"]
    for s in sets:
        args += ["--set", s]
    res = run_dem2d(args, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return out


@pytest.fixture(scope="module")
def block(tmp_path_factory, dem2d):
    d = tmp_path_factory.mktemp("random")
    res = subprocess.run([str(dem2d), str(CONFIG), "-o", str(d / "block"), "--quiet"], capture_output=True,
                         text=True)
    assert res.returncode == 0, res.stderr
    return d / "block"


def test_the_work_oscillates_inside_and_levels_off_outside(block):
    run = Run(block)
    ex = Extraction().compute(run)
    x = 0.02 * np.asarray(run.energy["time"])  # the probe starts at 0 and moves at 20 mm/s
    w = np.asarray(ex.work_log)
    plateau = w[-1]
    inside = x < 0.012 - 0.003          # 3 mm inside the block's edge at 12 mm
    outside = x > 0.012 + 0.012         # beyond the edge by more than the pairs' reach of 6 sigma
    assert plateau > 0
    assert np.abs(w[inside]).max() < 0.25 * plateau
    assert np.abs(np.mean(w[inside])) < 0.1 * plateau
    assert np.ptp(w[outside]) < 0.005 * plateau
    assert 0.95 < ex.normalised < 1.2, ex.normalised
    assert ex.d == 0.0023 and ex.gamma == 0.078


def test_a_cutoff_of_3_d_is_acceptable_and_6_d_quasi_perfect(run_dem2d, tmp_path):
    e = {c: Extraction().compute(Run(run_block(run_dem2d, tmp_path, f"c{c}",
                                               f"material.disk.cutoff_factor={c}"))).normalised for c in (3, 6, 8)}
    assert 0.03 < 1 - e[3] / e[8] < 0.06, e
    assert 0 < 1 - e[6] / e[8] < 0.005, e


def test_a_larger_probe_gives_a_larger_normalised_energy(run_dem2d, tmp_path, block):
    mean = Extraction().compute(Run(block)).normalised
    got = {}
    for size in ("small", "large"):
        got[size] = Extraction().compute(Run(run_block(run_dem2d, tmp_path, size,
                                                       f"particles.probe.file={PAPER / f'random_probe_{size}.csv'}")))
    assert got["small"].d == 0.0018 and got["large"].d == 0.0028
    assert got["small"].normalised < mean < got["large"].normalised


def test_figures_8_to_10_are_drawn_from_the_runs(block, tmp_path):
    for n in ("8", "9", "10"):
        png = tmp_path / f"fig{n}.png"
        res = subprocess.run([sys.executable, "-m", "dem2d_analysis", "figure", n, str(block), "-o", str(png),
                              "--json"], capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
        assert png.stat().st_size > 10000
        out = json.loads(res.stdout)
        if n == "10":
            row = out["sizes"][0]
            assert row["disks"] == 111 and row["runs"] == 1
            # the packing against a brute force over every pair of the 111 fixed disks
            p = Run(block).snapshots[0].particles
            fixed = p["motion"] == 1
            x, y, r = p["x"][fixed], p["y"][fixed], p["radius"][fixed]
            i, j = np.triu_indices(len(x), 1)
            ov = r[i] + r[j] - np.hypot(x[i] - x[j], y[i] - y[j])
            assert row["coordination"] == pytest.approx(2 * np.sum(ov > 0) / len(x), rel=1e-12)
            assert row["mean_overlap"] == pytest.approx(ov[ov > 0].mean() / r.mean(), rel=1e-9)
            assert 0 < row["mean_overlap"] <= 1e-4      # the generator's overlap_tolerance
            assert row["area_fraction"] == pytest.approx(0.80, rel=1e-9)   # exact by construction
            k = np.flatnonzero(p["motion"] == 2)[0]
            gap = np.hypot(x - p["x"][k], y - p["y"][k]) - r - p["radius"][k]
            assert out["probe"] == "superposed" and row["probe_overlaps"] == np.sum(gap < 0) > 0
            assert out["plateau"]["runs"] == 1 and out["plateau"]["area_fraction"] == row["area_fraction"]
