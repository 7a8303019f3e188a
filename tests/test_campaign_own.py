"""Campaigns of one's own (issue 29): ``texture-map`` and ``campaign`` on
any folder of runs, not only the campaign Makefile's.

- texture_map takes every run whose summary.json says "complete" (no .done
  stamp), leaves out the others naming why, and keeps apart the runs that
  differ in anything but their seed or packing: two gammas are two points,
  each the mean and standard error of its seeds, never one mean.
- ``campaign --derive`` adds pore.texture, the slab's tension, the Du Nouy
  surface energy and the extraction energy per run, equal to the functions
  called directly; a run a derivation does not apply to gets empty cells
  and a note, the table is still made.
- plot_texture_map draws a readable axis around a single stress or size.
- a relative OUT given to make is relative to where make was started.

The texture-map grouping is checked on fake runs (config.ini, energy.csv,
summary.json, and the texture each would measure, put in place of
pore.texture), so that the means and errors are known numbers; the
derivations on real runs of a few hundred steps.
"""
import csv
import io as _io
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
from pathlib import Path

import pytest

from dem2d_analysis import campaign, cli, extraction, figures, io, pore, surface, tension
from dem2d_analysis.run import Run

REPO = Path(__file__).resolve().parent.parent
PAPER = REPO / "configs" / "paper"
CAMPAIGNS = REPO / "configs" / "campaigns"
ANALYSIS = [sys.executable, "-m", "dem2d_analysis"]

# ---------------------------------------------------------------- fake runs

#: what pore.texture gives, less what each fake run sets
TEXTURE = {"texture": "pore-filling", "target_area": 5e-9, "reached_target": True, "opening": 0.0,
           "opening_max": 0.0, "opening_min": 0.0, "pore_area_initial": 6.5e-9, "pore_area": 6.5e-9,
           "pore_area_change": 0.0, "hydrate_area": 5.2e-9, "saturation_initial": 0.8, "saturation": 0.8,
           "circularity": 0.8, "solidity": 0.9, "n_hydrate": 1000, "n_pore_grains": 3,
           "grain_diameter": 9.17e-5, "step": 30000, "time": 1e-4}


def fake_run(path, *, gamma=0.078, seed=1, stress=1e5, status="complete", particles="/p/sand.csv",
             target_area=5e-9, top=9.2e-4, growth=True, **texture):
    """A run directory as dem2d leaves it (as far as texture_map reads it),
    and fake_texture.json: what pore.texture is to give for it."""
    path.mkdir(parents=True)
    sections = {"run": {"steps": 30000, "seed": seed},
                "domain": {"xmin": 0.0, "xmax": 9.2e-4, "ymin": 0.0, "ymax": 1.84e-3},
                "material.quartz": {"density": 2650}, "material.hydrate": {"density": 920, "gamma": gamma},
                "wall.lid": {"x1": 9.2e-4, "y1": top, "x2": 0.0, "y2": top, "motion": "servo",
                             "target_stress": stress},
                "particles": {"file": particles}, "output": {"dir": str(path)}}
    if growth:
        sections["growth"] = {"material": "hydrate", "target_area": target_area, "start_step": 10000}
    io.write_config(path / "config.ini", sections)
    (path / "energy.csv").write_text("step,time,total\n0,0,0\n30000,0.0001,-1e-3\n")
    if status is not None:
        (path / "summary.json").write_text(json.dumps({"status": status, "steps": 30000}))
    (path / "fake_texture.json").write_text(json.dumps({**TEXTURE, **texture}))
    return path


@pytest.fixture
def fake_texture(monkeypatch):
    """pore.texture reads fake_texture.json of the run instead of its snapshots."""
    def texture(run, hydrate="hydrate", **kw):
        return json.loads((Path(run.path if isinstance(run, Run) else run) / "fake_texture.json").read_text())
    monkeypatch.setattr(pore, "texture", texture)


def mean_se(values):
    sd = statistics.stdev(values)
    return statistics.fmean(values), sd, sd / math.sqrt(len(values))


OPENINGS = {0.039: [0.004, 0.006, 0.011], 0.078: [0.012, 0.020, 0.016]}
CIRCULARITY = {0.039: [0.70, 0.74, 0.72], 0.078: [0.85, 0.90, 0.86]}


@pytest.fixture
def gamma_sweep(tmp_path, fake_texture):
    """Two gammas, three seeds each, in folders of any depth and names, no
    .done anywhere; beside them a run still running (an opening that would
    move the mean), one without a summary, and a packing."""
    root = tmp_path / "gsweep"
    for gamma, openings in OPENINGS.items():
        for seed, (o, c) in enumerate(zip(openings, CIRCULARITY[gamma]), start=1):
            fake_run(root / f"gamma_{gamma}" / f"seed{seed}", gamma=gamma, seed=seed, opening=o, circularity=c,
                     texture="grain-displacing" if o > 0.01 else "pore-filling")
    fake_run(root / "late", gamma=0.039, seed=4, status="running", opening=1.0)
    fake_run(root / "killed", gamma=0.039, seed=5, status=None, opening=1.0)
    fake_run(root / "packing", growth=False, opening=1.0)
    return root


def test_two_gammas_are_two_points_of_their_seeds_means_and_errors(gamma_sweep):
    tm = pore.texture_map(gamma_sweep)
    assert tm["point_keys"] == ["material.hydrate.gamma"]
    assert tm["replicate_keys"] == ["run.seed"]
    assert [p["keys"] for p in tm["points"]] == [{"material.hydrate.gamma": 0.039}, {"material.hydrate.gamma": 0.078}]
    for p, gamma in zip(tm["points"], (0.039, 0.078)):
        mean, sd, se = mean_se(OPENINGS[gamma])
        assert p["n"] == 3 and p["gamma"] == gamma and p["stress"] == 1e5
        assert p["opening"] == pytest.approx(mean, rel=1e-12)
        assert p["opening_sd"] == pytest.approx(sd, rel=1e-12)
        assert p["opening_se"] == pytest.approx(se, rel=1e-12)
        c_mean, _, c_se = mean_se(CIRCULARITY[gamma])
        assert p["circularity"] == pytest.approx(c_mean, rel=1e-12)
        assert p["circularity_se"] == pytest.approx(c_se, rel=1e-12)
        assert p["displacing_share"] == pytest.approx(sum(o > 0.01 for o in OPENINGS[gamma]) / 3)
        assert sorted(p["runs"]) == [f"gamma_{gamma}/seed{s}" for s in (1, 2, 3)]
    # 0.039: 0.7 % mean, filling; 0.078: 1.6 %, displacing
    assert [p["texture"] for p in tm["points"]] == ["pore-filling", "grain-displacing"]
    # the three others left out, each with its reason; their opening of 1.0 is in no mean
    assert tm["n_skipped"] == 3
    why = {s["run"]: s["reason"] for s in tm["skipped"]}
    assert "running" in why["late"] and "no summary.json" in why["killed"] and "no [growth]" in why["packing"]
    assert len(tm["runs"]) == 6 and all(r["opening"] < 0.1 for r in tm["runs"])
    # one boundary per gamma (one stress each: no crossing)
    assert [b["keys"] for b in tm["boundary"]] == [{"material.hydrate.gamma": g} for g in (0.039, 0.078)]
    assert all(b["stress"] is None and b["n_confined"] == 1 for b in tm["boundary"])
    assert tm["runs"][0]["pi"] == pytest.approx(0.039 / (1e5 * 9.17e-5), rel=1e-12)


def test_the_command_prints_the_points_and_the_skipped(gamma_sweep, capsys):
    assert cli.main(["texture-map", str(gamma_sweep)]) == 0
    out = capsys.readouterr().out
    assert "6 runs in 2 points" in out
    assert "skipped 1: status 'running', not 'complete' (late)" in out
    assert "skipped 1: not a growth run (no [growth]) (packing)" in out
    rows = [line.split() for line in out.splitlines() if line.strip().startswith("91.7")]
    assert len(rows) == 2
    for row, gamma in zip(rows, (0.039, 0.078)):
        mean, sd, se = mean_se(OPENINGS[gamma])
        assert row[2] == "3" and row[3] == f"{100 * mean:.2f}" and row[-1] == str(gamma)
        assert row[4] == f"({100 * se:.2f})" and row[5] == f"({100 * sd:.2f})"
    assert cli.main(["texture-map", str(gamma_sweep), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["n_skipped"] == 3 and len(data["points"]) == 2


def test_one_seed_a_point_has_no_error_and_nothing_complete_is_named(tmp_path, fake_texture):
    fake_run(tmp_path / "a", gamma=0.05, opening=0.002)
    fake_run(tmp_path / "b", gamma=0.1, opening=0.003)
    tm = pore.texture_map(tmp_path)
    assert [p["opening"] for p in tm["points"]] == [0.002, 0.003]
    assert all(p["n"] == 1 and math.isnan(p["opening_se"]) and math.isnan(p["opening_sd"]) for p in tm["points"])
    empty = tmp_path / "none"
    fake_run(empty / "r", status="running")
    with pytest.raises(ValueError, match=r"no complete growth run .*1 skipped: status 'running'"):
        pore.texture_map(empty)


def test_the_paper_campaign_still_averages_its_packings(tmp_path, fake_texture):
    # the texture campaign's layout: a sample per seed (its particle file,
    # target area and lid height, from pore-sample), three stresses on each
    openings = {0: [0.03, 0.02], 1e4: [0.015, 0.013], 1e5: [0.004, 0.002]}
    for seed, (area, top) in enumerate(((5.2e-9, 9.2e-4), (4.8e-9, 9.0e-4)), start=1):
        for stress, o in openings.items():
            fake_run(tmp_path / "texture" / f"d1_p{stress:g}_s{seed}", seed=seed, stress=stress,
                     particles=f"/t/sample_d1_s{seed}/sample.csv", target_area=area, top=top,
                     opening=o[seed - 1], grain_diameter=9.17e-5 * (1 + 0.01 * seed))
    tm = pore.texture_map(tmp_path / "texture")
    assert tm["point_keys"] == ["wall.lid.target_stress"]
    assert tm["replicate_keys"] == ["growth.target_area", "particles.file", "run.seed", "wall.lid.y1",
                                    "wall.lid.y2"]
    assert [(p["stress"], p["n"]) for p in tm["points"]] == [(0.0, 2), (1e4, 2), (1e5, 2)]
    for p in tm["points"]:
        assert p["opening"] == pytest.approx(statistics.fmean(openings[p["stress"]]), rel=1e-12)
    (b,) = tm["boundary"]
    assert b["stress"] == pytest.approx(pore.crossing_stress([1e4, 1e5], [0.014, 0.003]), rel=1e-12)
    # the same keys swept on one packing set points apart: here the target area
    for k, (area, o) in enumerate(((5e-9, 0.004), (2.5e-9, 0.001))):
        fake_run(tmp_path / "saturation" / f"a{k}", target_area=area, opening=o)
    tm = pore.texture_map(tmp_path / "saturation")
    assert tm["point_keys"] == ["growth.target_area"]
    assert [(p["keys"]["growth.target_area"], p["opening"]) for p in tm["points"]] == [(2.5e-9, 0.001),
                                                                                       (5e-9, 0.004)]
    # and a grain size of its own (the scale's decade) is a point of its own
    fake_run(tmp_path / "sizes" / "silt", opening=0.02, grain_diameter=9.17e-6)
    fake_run(tmp_path / "sizes" / "sand", opening=0.004)
    tm = pore.texture_map(tmp_path / "sizes")
    assert [(p["grain_diameter"], p["opening"]) for p in tm["points"]] == [(9.17e-6, 0.02), (9.17e-5, 0.004)]


# ---------------------------------------------------------------- the figure

def _axes_of(monkeypatch, tm, tmp_path):
    got = {}
    monkeypatch.setattr(figures, "_save", lambda fig, path: got.setdefault("fig", fig) and str(path))
    figures.plot_texture_map(tmp_path / "map.png", tm)
    return got["fig"].axes[0]


def test_the_map_of_one_stress_and_one_size_has_readable_axes(gamma_sweep, monkeypatch, tmp_path):
    ax = _axes_of(monkeypatch, pore.texture_map(gamma_sweep), tmp_path)
    # the one stress, ticked and labelled alone (no unconfined row that is not there), a decade each side
    assert list(ax.get_yticks()) == [1e5]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["100000"]
    lo, hi = ax.get_ylim()
    assert lo <= 1e4 and hi >= 1e6 and hi / lo < 1e3
    assert [t.get_text() for t in ax.get_yticklabels(minor=True)] == ["10000", "1e+06"]
    # the one size likewise, and the two gammas' points side by side around it
    assert list(ax.get_xticks()) == [91.7]
    lo, hi = ax.get_xlim()
    assert lo < 91.7 / 2 and hi > 91.7 * 2 and hi / lo < 100
    xs = sorted(float(x) for x, _ in ax.collections[0].get_offsets())
    assert len(xs) == 2 and xs[0] < 91.7 < xs[1]
    labels = [t.get_text() for t in ax.texts]
    assert any("gamma=0.039" in s for s in labels) and any("gamma=0.078" in s for s in labels)


def test_the_map_with_an_unconfined_row_labels_it(tmp_path, fake_texture, monkeypatch):
    for stress in (0, 1e3, 1e5):
        fake_run(tmp_path / "t" / f"p{stress:g}", stress=stress, opening=0.01)
    ax = _axes_of(monkeypatch, pore.texture_map(tmp_path / "t"), tmp_path)
    assert [t.get_text() for t in ax.get_yticklabels()] == ["0 (unconfined)", "1000", "100000"]
    assert list(ax.get_yticks()) == [100.0, 1e3, 1e5]


# ---------------------------------------------------------------- --derive on real runs

TINY = {
    # a few hundred steps each: the growth from step 200, the slab logged 64 times, the
    # Du Nouy probe held from step 100
    "hyd_g0.039": (PAPER / "hydrate_sand.ini", ["material.hydrate.gamma=0.039", "run.steps=600",
                                                 "growth.start_step=200", "output.snapshot_every=200"]),
    "hyd_g0.078": (PAPER / "hydrate_sand.ini", ["material.hydrate.gamma=0.078", "run.steps=600",
                                                 "growth.start_step=200", "output.snapshot_every=200"]),
    "slab": (PAPER / "slab.ini", ["run.steps=640", "output.log_every=10", "output.snapshot_every=0"]),
    "dn": (PAPER / "du_nouy.ini", ["run.steps=300", "group.probe.start_step=0", "group.probe.stop_step=100",
                                   "output.snapshot_every=0"]),
    "pull": (REPO / "configs" / "probe_pull.ini", ["run.steps=500"]),
}


@pytest.fixture(scope="module")
def mixed(tmp_path_factory, dem2d):
    root = tmp_path_factory.mktemp("mixed")
    for name, (ini, sets) in TINY.items():
        args = [str(dem2d), str(ini), "-o", str(root / name), "--quiet"]
        for s in sets:
            args += ["--set", s]
        res = subprocess.run(args, capture_output=True, text=True, timeout=120)
        assert res.returncode == 0, (name, res.stderr)
    # a growth run still running (as its summary says): listed, not derived
    shutil.copytree(root / "hyd_g0.039", root / "later" / "hyd_running")
    s = root / "later" / "hyd_running" / "summary.json"
    s.write_text(s.read_text().replace('"complete"', '"running"'))
    return root


def test_derived_columns_are_the_functions_results(mixed, tmp_path):
    res = subprocess.run([*ANALYSIS, "campaign", str(mixed), "--derive", "texture,tension", "--derive", "surface",
                          "--derive", "extraction", "-o", str(tmp_path / "t.json")],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    rows = {r["run"]: r for r in json.loads((tmp_path / "t.json").read_text())}
    assert sorted(rows) == ["dn", "hyd_g0.039", "hyd_g0.078", "later/hyd_running", "pull", "slab"]
    for name in ("hyd_g0.039", "hyd_g0.078"):
        t = pore.texture(Run(mixed / name))
        assert set(t) == set(campaign.DERIVATIONS["texture"][1])
        for k, v in t.items():
            assert rows[name][f"texture:{k}"] == v, (name, k)
        assert rows[name]["texture:note"] == ""
        assert rows[name]["material.hydrate.gamma"] == float(name.split("_g")[1])
    t = tension.SlabTension().compute(Run(mixed / "slab")).to_dict()
    assert set(t) == set(campaign.DERIVATIONS["tension"][1])
    assert rows["slab"]["tension:gamma"] == t["gamma"] and rows["slab"]["tension:gamma_se"] == t["gamma_se"]
    assert rows["slab"]["tension:n_samples"] == t["n_samples"] == 33       # the second half of 65 rows
    se = surface.SurfaceEnergy().compute(Run(mixed / "dn")).to_dict()
    assert set(se) - {"run"} == set(campaign.DERIVATIONS["surface"][1])
    assert rows["dn"]["surface:gamma_mean"] == se["gamma_mean"] and rows["dn"]["surface:gamma_se"] == se["gamma_se"]
    assert rows["dn"]["surface:layers"] == f"{se['layers'][0]}..{se['layers'][1]}"
    for name in ("pull", "dn"):
        ex = extraction.Extraction().compute(Run(mixed / name)).to_dict()
        assert set(ex) == set(campaign.DERIVATIONS["extraction"][1])
        assert rows[name]["extraction:normalised"] == ex["normalised"]
        assert rows[name]["extraction:work_attractive"] == ex["work_attractive"]
    # what does not apply: empty cells and the reason
    assert rows["slab"]["texture:opening"] is None and "no [growth]" in rows["slab"]["texture:note"]
    assert rows["pull"]["tension:gamma"] is None and "periodic" in rows["pull"]["tension:note"]
    assert rows["slab"]["surface:gamma_mean"] is None and "no probes.h5" in rows["slab"]["surface:note"]
    assert rows["slab"]["extraction:normalised"] is None and "no prescribed group" in rows["slab"]["extraction:note"]
    late = rows["later/hyd_running"]
    assert late["status"] == "running" and late["texture:opening"] is None
    assert late["texture:note"] == "status 'running', not derived"


def test_derive_texture_in_csv_one_row_per_run(mixed):
    res = subprocess.run([*ANALYSIS, "campaign", str(mixed), "--derive", "texture"], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    table = {r["run"]: r for r in csv.DictReader(_io.StringIO(res.stdout))}
    assert len(table) == 6
    t = pore.texture(Run(mixed / "hyd_g0.078"))
    assert float(table["hyd_g0.078"]["texture:opening"]) == t["opening"]          # every digit
    assert table["hyd_g0.078"]["texture:texture"] == t["texture"]
    assert table["slab"]["texture:opening"] == "" and table["slab"]["texture:note"]
    res = subprocess.run([*ANALYSIS, "campaign", str(mixed), "--derive", "textures"], capture_output=True,
                         text=True)
    assert res.returncode == 1 and "one of texture, tension, surface, extraction" in res.stderr


def test_texture_map_of_the_real_runs(mixed):
    tm = pore.texture_map(mixed)
    assert [p["keys"] for p in tm["points"]] == [{"material.hydrate.gamma": 0.039}, {"material.hydrate.gamma": 0.078}]
    for p in tm["points"]:
        t = pore.texture(Run(mixed / f"hyd_g{p['gamma']}"))
        assert p["n"] == 1 and p["opening"] == t["opening"] and p["circularity"] == t["circularity"]
    why = {s["run"]: s["reason"] for s in tm["skipped"]}
    assert sorted(why) == ["dn", "later/hyd_running", "pull", "slab"]
    assert "running" in why["later/hyd_running"] and "no [growth]" in why["slab"]


# ---------------------------------------------------------------- make: where a relative OUT goes

def _make_lines(args, cwd, pwd):
    """make's dry run as a user's shell in ``pwd`` starts it (no make above it)."""
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    env["PWD"] = str(pwd)
    res = subprocess.run(["make", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    return res.stdout


def test_a_relative_out_is_where_make_was_started(tmp_path):
    grid = ["-n", "gamma", "GAMMAS=0.05", "OUT=runs/x"]
    # make -C from a folder: under that folder (its shell's PWD), with or without make's
    # own directory messages (-s and --no-print-directory take the w out of MAKEFLAGS)
    for quiet in ([], ["-s"], ["--no-print-directory"]):
        out = _make_lines(["-C", str(CAMPAIGNS), *quiet, *grid], tmp_path, tmp_path)
        assert f" {tmp_path}/runs/x/gamma/g0.05_s1 " in out, quiet
    # make in the campaigns' folder: under it
    out = _make_lines(grid, CAMPAIGNS, CAMPAIGNS)
    assert f" {CAMPAIGNS}/runs/x/gamma/g0.05_s1 " in out
    # an absolute OUT as it is
    out = _make_lines(["-C", str(CAMPAIGNS), *grid[:-1], f"OUT={tmp_path}/abs"], tmp_path, tmp_path)
    assert f" {tmp_path}/abs/gamma/g0.05_s1 " in out
    # the top-level make paper passes its OUT on, absolute, to the campaigns and the tables
    out = _make_lines(["-C", str(REPO), "-n", "paper", "OUT=mine"], tmp_path, tmp_path)
    assert f"OUT={tmp_path}/mine shells" in out and f"dem2d_analysis.paper {tmp_path}/mine docs" in out
    assert f" {tmp_path}/mine/slab/kt0.03_s1 " in out


def test_the_example_sweep_is_the_same_in_make_and_snakemake(tmp_path):
    snakemake = Path(sys.executable).parent / "snakemake"
    if not snakemake.exists():
        pytest.skip("snakemake is not installed (make test installs it)")
    from test_snakemake import dem2d_commands

    out = tmp_path / "runs"
    made = _make_lines(["-C", str(CAMPAIGNS), "-n", "-B", f"OUT={out}", "GAMMAS=0.039 0.078", "GAMMA_SEEDS=1 2",
                        "GAMMA_STEPS=2000", "gamma"], tmp_path, tmp_path)
    res = subprocess.run([str(snakemake), "-s", str(CAMPAIGNS / "Snakefile"), "--cores", "1", "-n", "-p",
                          "--forceall", "gamma", "--config", f"out={out}", "gammas=0.039 0.078",
                          "gamma_seeds=1 2", "gamma_steps=2000",
                          f"dem2d={os.environ.get('DEM2D') or REPO / 'build' / 'dem2d'}"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    from_make = dem2d_commands(made, None)
    assert len(from_make) == 4
    assert dem2d_commands(res.stdout + res.stderr, "Shell command: ") == from_make
