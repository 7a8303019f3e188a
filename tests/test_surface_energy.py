"""The Du Noüy probe's reading (dem2d_analysis.surface, ``dem2d-analysis
surface-energy``, configs/paper/du_nouy.ini), on a short run of the shipped
configuration (the probe pulled from step 300 to 900, held to 1500):

- the layers add up to the whole probe: at every logged step the sum of
  probes.h5's layer forces is energy.csv's probe_fy and probe_fy_attractive
  (to rounding: the same forces summed in another order);
- the reading is -1/2 the vertical force on the middle section, from the
  probe's stop_step on, and the statistics are those of that series
  (its mean, the blocked error, which exceeds the naive one);
- the over-seeds summary is the mean and spread of the runs' means;
- bad requests are refused with a reason.
"""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dem2d_analysis import stats, surface
from dem2d_analysis.run import Run

DU_NOUY = Path(__file__).resolve().parent.parent / "configs" / "paper" / "du_nouy.ini"
SHORT = ("run.steps=1500", "group.probe.start_step=300", "group.probe.stop_step=900",
         "output.log_every=1", "output.snapshot_every=500")


def short_run(run_dem2d, tmp_path, name, *sets):
    args = [DU_NOUY, "-o", name, "--force", "--quiet"]
    for s in SHORT + sets:
        args += ["--set", s]
    res = run_dem2d(args, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return Run(tmp_path / name)


@pytest.fixture(scope="module")
def runs(tmp_path_factory, dem2d):
    tmp = tmp_path_factory.mktemp("du_nouy")

    def run(args, cwd):
        return subprocess.run([str(dem2d), *map(str, args)], cwd=cwd, capture_output=True, text=True,
                              timeout=600)
    return [short_run(run, tmp, f"seed{s}", f"run.seed={s}") for s in (1, 2)]


def test_the_layers_add_up_to_the_probe(runs):
    run = runs[0]
    pr = run.probes["probe"]
    e = run.energy
    assert pr["fy"].shape == (1501, 24) and np.array_equal(pr["step"], np.arange(1501))
    at = np.searchsorted(pr["step"], e["step"])
    for layered, whole in (("fy", "probe_fy"), ("fy_attractive", "probe_fy_attractive"),
                           ("fx", "probe_fx")):
        total = pr[layered][at].sum(axis=1)
        scale = np.abs(pr[layered][at]).sum(axis=1) + 1e-300
        assert np.all(np.abs(total - e[whole]) <= 1e-12 * scale), layered
    # the probe's 24 layers span it from its lowest centre to its highest
    edges = pr["y_edges"]
    assert len(edges) == 25 and np.all(np.diff(edges) > 0)


def test_the_reading_is_half_the_pull_on_the_middle_section(runs):
    run = runs[0]
    r = surface.SurfaceEnergy().compute(run)
    pr = run.probes["probe"]
    keep = pr["step"] >= 900
    g = -pr["fy"][keep][:, 3:21].sum(axis=1) / 2
    assert r.layers == (3, 20) and r.n_layers == 24 and r.from_step == 900 and r.n_samples == 601
    assert np.array_equal(r.gamma, g)
    assert r.gamma_mean == pytest.approx(np.mean(g), rel=1e-12)
    assert r.attractive_mean == pytest.approx(-pr["fy_attractive"][keep][:, 3:21].sum(axis=1).mean() / 2,
                                              rel=1e-12)
    assert r.gamma_se == stats.block_error(g, 16)["se"] and r.gamma_se > r.gamma_se_naive
    assert (r.gamma_input, r.correction, r.dt) == (0.039, 0.8, 0.4)
    assert r.half_life_time == pytest.approx(r.half_life_steps * 0.4, rel=1e-12)
    # another section and another start
    r2 = surface.SurfaceEnergy(layers=(5, 10), from_step=1000).compute(run)
    k2 = pr["step"] >= 1000
    assert r2.gamma_mean == pytest.approx(-pr["fy"][k2][:, 5:11].sum(axis=1).mean() / 2, rel=1e-12)


def test_over_seeds_is_the_spread_of_the_runs_means(runs):
    rs = [surface.SurfaceEnergy().compute(r) for r in runs]
    o = surface.over_seeds(rs)
    m = [r.gamma_mean for r in rs]
    assert o["n_runs"] == 2 and o["gamma_mean"] == pytest.approx(np.mean(m), rel=1e-12)
    assert o["gamma_se"] == pytest.approx(np.std(m, ddof=1) / math.sqrt(2), rel=1e-12)
    assert rs[0].gamma_mean != rs[1].gamma_mean         # the seeds differ
    out = subprocess.run([sys.executable, "-m", "dem2d_analysis", "surface-energy", *(str(r.path) for r in runs),
                          "--json"], capture_output=True, text=True, check=True)
    d = json.loads(out.stdout)
    assert d["gamma_mean"] == pytest.approx(o["gamma_mean"], rel=1e-12) and len(d["runs"]) == 2
    one = json.loads(subprocess.run([sys.executable, "-m", "dem2d_analysis", "surface-energy", str(runs[0].path),
                                     "--json"], capture_output=True, text=True, check=True).stdout)
    assert {"gamma_mean", "gamma_std", "gamma_se", "gamma_input", "correction", "half_life_steps",
            "n_samples"} <= one.keys()


def test_bad_requests_are_refused(runs, run_dem2d, tmp_path):
    with pytest.raises(ValueError, match="not within the probe's 24 layers"):
        surface.SurfaceEnergy(layers=(20, 30)).compute(runs[0])
    with pytest.raises(ValueError, match="at least 64 are needed"):
        surface.SurfaceEnergy(from_step=1490).compute(runs[0])
    with pytest.raises(ValueError, match="whole number"):
        surface.SurfaceEnergy(skip=-1)
    with pytest.raises(ValueError, match="at least two runs"):
        surface.over_seeds([surface.SurfaceEnergy().compute(runs[0])])
    # a run whose probe has no layers
    res = run_dem2d([DU_NOUY, "-o", "flat", "--force", "--quiet", "--set", "run.steps=100",
                     "--set", "group.probe.layers=0"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    with pytest.raises(ValueError, match="no probes.h5"):
        surface.SurfaceEnergy().compute(tmp_path / "flat")
