"""The benchmarks' cases (bench/): the sample of bench_sample.py is
bench_growth.py's silt pore tiled, each copy the single pore's grains
shifted by whole cells, with seeds of its own, and the target area that
many pores'."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "bench"))
import bench_growth  # noqa: E402
from dem2d_analysis import io  # noqa: E402


def grains_and_seeds(case):
    rows = np.genfromtxt(case["config"].parent / "p.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    grain = rows["material"] == "silt"
    return rows[grain], rows[~grain]


def test_a_tiled_sample_is_the_pore_shifted_by_whole_cells(tmp_path):
    one = bench_growth.pore_case(tmp_path / "one")
    four = bench_growth.pore_case(tmp_path / "four", tile=2)
    g1, s1 = grains_and_seeds(one)
    g4, s4 = grains_and_seeds(four)
    assert len(g4) == 4 * len(g1) == 4 * 61 and len(s4) == 4 * len(s1) == 12
    assert four["lx"] == 2 * one["lx"] and four["ly"] == 2 * one["ly"]
    assert four["target"] == pytest.approx(4 * one["target"], rel=1e-15)
    for t in range(4):
        ox, oy = (t % 2) * one["lx"], (t // 2) * one["ly"]
        got = g4[t * 61:(t + 1) * 61]
        np.testing.assert_allclose(got["x"], g1["x"] + ox, rtol=0, atol=1e-18)
        np.testing.assert_allclose(got["y"], g1["y"] + oy, rtol=0, atol=1e-18)
        np.testing.assert_allclose(s4["x"][3 * t:3 * t + 3], s1["x"] + ox, rtol=0, atol=1e-18)
    # the first copy is the single pore bit for bit; the others have radii of their own
    assert list(s4["radius"][:3]) == list(s1["radius"])
    assert len(set(s4["radius"])) == 12
    cfg = io.config_dict(four["config"].read_text())
    assert cfg["domain"]["xmax"] == four["lx"] and cfg["growth"]["target_area"] == four["target"]
