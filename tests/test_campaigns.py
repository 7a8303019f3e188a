"""The make-style campaigns of configs/campaigns/Makefile: one run per point
in its own directory, a .done stamp only after dem2d exits 0, nothing run
again that is up to date, a failed point run again, any -j safe."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from dem2d_analysis import io

from conftest import dem2d_path

CAMPAIGNS = Path(__file__).resolve().parent.parent / "configs" / "campaigns"


def make(tmp_path, *args):
    return subprocess.run(["make", "-C", str(CAMPAIGNS), f"OUT={tmp_path}", f"DEM2D={dem2d_path()}",
                           "SHELLS_K=1 2", "SHELLS_S=20 200", *args], capture_output=True, text=True, timeout=300)


def test_a_campaign_runs_each_point_once_and_again_only_when_out_of_date(tmp_path):
    res = make(tmp_path, "-j4", "shells")
    assert res.returncode == 0, res.stderr
    done = sorted(p.parent.name for p in tmp_path.glob("shells/*/.done"))
    assert done == ["k1_s20", "k1_s200", "k2_s20", "k2_s200"]
    # each point is its own run: the shell count and step count it was given
    e = io.read_energy(tmp_path / "shells" / "k1_s200")
    assert e["step"][-1] == 200 and e["n_particles"][-1] == 3
    assert 0.99 < e["probe_work_attractive"][-1] < 1.0
    # up to date: nothing runs
    res = make(tmp_path, "shells")
    assert res.returncode == 0 and "--set particles.block.shells=" not in res.stdout, res.stdout
    # a point whose run failed (no stamp) runs again, and only it
    stamp = tmp_path / "shells" / "k2_s20" / ".done"
    stamp.unlink()
    res = make(tmp_path, "shells")
    assert res.returncode == 0 and res.stdout.count("--set particles.block.shells=") == 1, res.stdout
    assert stamp.exists()


def test_a_failing_run_leaves_no_stamp(tmp_path):
    res = subprocess.run(["make", "-C", str(CAMPAIGNS), f"OUT={tmp_path}", "DEM2D=/bin/false", "SHELLS_K=1",
                          "SHELLS_S=20", "shells"], capture_output=True, text=True, timeout=60)
    assert res.returncode != 0
    assert not list(tmp_path.glob("shells/*/.done"))


def test_figure_7_draws_the_campaign_against_the_lattice_sums(tmp_path):
    import json
    import sys
    res = make(tmp_path, "-j2", "shells")
    assert res.returncode == 0, res.stderr
    png = tmp_path / "fig7.png"
    res = subprocess.run([sys.executable, "-m", "dem2d_analysis", "figure", "7",
                          *map(str, sorted((tmp_path / "shells").iterdir())), "-o", str(png), "--json"],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    sim = {n: {p["K"]: p["work"] for p in v} for n, v in out["simulated"].items()}
    uncut = {row["K"]: row["work"] for row in out["uncut"]["shells"]}
    assert sorted(sim) == ["20", "200"] and sorted(sim["200"]) == [1, 2]
    # 200 steps: within 1 % of the lattice sums; 20 steps: far short (the time-step error)
    for k in (1, 2):
        assert abs(sim["200"][k] / uncut[k] - 1) < 0.01
        assert sim["20"][k] < 0.7 * uncut[k]
    assert png.stat().st_size > 10000


def test_the_texture_campaign_makes_its_samples_and_maps_them(tmp_path):
    # one size, two stresses, one packing, 5000 steps of growth: the chain
    # packing -> pore-sample (sample and configuration) -> runs -> texture-map
    res = make(tmp_path, "-j2", "texture", "TEX_SCALE=0.1", "TEX_STRESS=0 1e5", "TEX_SEEDS=1", "TEX_STEPS=15000",
               f"ANALYSIS={sys.executable} -m dem2d_analysis")
    assert res.returncode == 0, res.stderr
    sample = json.loads((tmp_path / "texture" / "sample_d0.1_s1" / "sample.json").read_text())
    assert sample["target_area"] == pytest.approx(0.8 * sample["pore_area"], rel=1e-12)
    from dem2d_analysis import pore

    tm = pore.texture_map(tmp_path / "texture")
    assert sorted(r["stress"] for r in tm["runs"]) == [0.0, 1e5]
    # each run has its no-growth control, and the map reads the openings against them
    assert tm["opening_basis"] == "control" and sorted(c["run"] for c in tm["controls"]) == [
        "d0.1_p0_s1_control", "d0.1_p1e5_s1_control"]
    assert all(r["control"] == r["run"] + "_control" for r in tm["runs"])
    assert all(r["saturation_initial"] == pytest.approx(0.8, abs=0.02) for r in tm["runs"])
    assert all(abs(r["grain_diameter"] - 9.165e-6) < 1e-8 for r in tm["runs"])
    held = [r for r in tm["runs"] if r["stress"] == 1e5][0]
    assert held["pi"] == pytest.approx(0.078 / (1e5 * held["grain_diameter"]), rel=1e-12)
    # make paper's last step on this one campaign: its table is texture_map's, and every campaign it
    # lacks is named, with exit status 1
    from dem2d_analysis import paper

    docs = tmp_path / "docs"
    assert paper.main([str(tmp_path), str(docs)]) == 1
    page = (docs / "paper_results.md").read_text()
    for p in tm["points"]:
        assert f"| {1e6 * p['grain_diameter']:.3g} | {p['stress']:g} | {100 * p['opening_rel']:.2f} |" in page
    for absent in ("du_nouy", "slab", "capillary", "texture_p1e6", "figure 16"):
        assert absent in page.split("## Missing")[1], absent
    assert (docs / "figures" / "texture_map.png").stat().st_size > 10000
    assert (docs / "figures" / "figure_1.png").is_file()                  # the analytic ones need no runs
    # nothing is run twice
    stamps = {p: p.stat().st_mtime_ns for p in (tmp_path / "texture").rglob(".done")}
    assert len(stamps) == 5                       # the packing, two runs and their controls
    again = make(tmp_path, "texture", "TEX_SCALE=0.1", "TEX_STRESS=0 1e5", "TEX_SEEDS=1", "TEX_STEPS=15000",
                 f"ANALYSIS={sys.executable} -m dem2d_analysis")
    assert again.returncode == 0, again.stderr
    assert {p: p.stat().st_mtime_ns for p in (tmp_path / "texture").rglob(".done")} == stamps
