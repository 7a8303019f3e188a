"""Pictures you can see the hydrate in (issue 29): the view of ``render`` and
``movie`` (``--zoom MATERIAL|GROUP|x0,x1,y0,y1``, the automatic crop,
``--full``), figure 6 from the model, figure 11's ``--step``, figure 12's
shaded pull-out and figure 16's start outlines. Every number is checked
against one computed here independently, from the snapshots read with h5py
or from the closed form of the pair law, on short runs of the shipped
configurations (the silt pore's growth from step 200, a Du Noüy pull of 600
steps, the 4-shell block of configs/paper/shells.ini for one step).
"""
import json
import math
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from matplotlib import colormaps
from matplotlib.figure import Figure
from PIL import Image

from dem2d_analysis import cli, figures, io, pore, render, shells
from dem2d_analysis.run import Run

REPO = Path(__file__).resolve().parent.parent
PAPER = REPO / "configs" / "paper"


def _run(dem2d, cwd, ini, name, *sets):
    args = [str(dem2d), str(ini), "-o", name, "--force", "--quiet"]
    for s in sets:
        args += ["--set", s]
    res = subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    return cwd / name


@pytest.fixture(scope="module")
def runs(tmp_path_factory, dem2d):
    """The three short runs: silt (growth from step 200 to 800, a snapshot
    every 200), du_nouy (pulled from 300 to 900, snapshots 0, 500, 1000,
    1500) and shells (one step)."""
    tmp = tmp_path_factory.mktemp("pictures")
    return {
        "silt": _run(dem2d, tmp, PAPER / "hydrate_silt.ini", "silt", "run.steps=800", "growth.start_step=200",
                     "output.snapshot_every=200", "output.log_every=20"),
        "du_nouy": _run(dem2d, tmp, PAPER / "du_nouy.ini", "du_nouy", "run.steps=1500",
                        "group.probe.start_step=300", "group.probe.stop_step=900", "output.log_every=1",
                        "output.snapshot_every=500"),
        "shells": _run(dem2d, tmp, PAPER / "shells.ini", "shells", "run.steps=1"),
        "silt_control": _run(dem2d, tmp, PAPER / "hydrate_silt.ini", "silt_control", "run.steps=1600",
                             "growth.start_step=200", "growth.control=true", "output.snapshot_every=100",
                             "output.log_every=20"),
    }


def h5(path):
    """A snapshot's particles, material and group names, read with h5py."""
    with h5py.File(path, "r") as h:
        p = {k: h["particles"][k][()] for k in ("x", "y", "radius", "material", "group", "motion")}
        names = [n.decode() if isinstance(n, bytes) else str(n) for n in h["materials/name"][()]]
        groups = [n.decode() if isinstance(n, bytes) else str(n) for n in h["groups/name"][()]] \
            if "groups" in h and "name" in h["groups"] else []
    return p, names, groups


def expected_zoom(boxes, diameter):
    """The zoom rule written out: the disks' box, grown on every side by
    max(15 % of its larger side, 3 largest diameters), widened about its
    centre to an aspect ratio within [1/2, 2]."""
    x0, x1 = min(b[0] for b in boxes), max(b[1] for b in boxes)
    y0, y1 = min(b[2] for b in boxes), max(b[3] for b in boxes)
    m = max(0.15 * max(x1 - x0, y1 - y0), 3.0 * diameter)
    x0, x1, y0, y1 = x0 - m, x1 + m, y0 - m, y1 + m
    if (y1 - y0) > 2 * (x1 - x0):
        c, w = (x0 + x1) / 2, (y1 - y0) / 2
        x0, x1 = c - w / 2, c + w / 2
    elif (x1 - x0) > 2 * (y1 - y0):
        c, h = (y0 + y1) / 2, (x1 - x0) / 2
        y0, y1 = c - h / 2, c + h / 2
    return [x0, x1, y0, y1]


def box_of(p, mask):
    return (float(np.min(p["x"][mask] - p["radius"][mask])), float(np.max(p["x"][mask] + p["radius"][mask])),
            float(np.min(p["y"][mask] - p["radius"][mask])), float(np.max(p["y"][mask] + p["radius"][mask])))


def main_json(capsys, *argv):
    assert cli.main([str(a) for a in argv] + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


# ---------------------------------------------------------------- the view of render and movie

def test_a_zoom_on_a_material_is_its_disks_box_plus_the_margin(runs, tmp_path, capsys):
    snaps = io.list_snapshots(runs["silt"])
    p, names, _ = h5(snaps[-1])
    hyd = p["material"] == names.index("hydrate")
    assert np.count_nonzero(hyd) > 1                 # it has grown and split
    want = expected_zoom([box_of(p, hyd)], 2 * float(np.max(p["radius"][hyd])))
    got = main_json(capsys, "render", runs["silt"], "--zoom", "hydrate", "-o", tmp_path / "z.png")
    assert got["view"] == pytest.approx(want, rel=1e-12, abs=0)
    assert render.view(io.read_snapshot(snaps[-1]), "hydrate") == pytest.approx(want, rel=1e-12)
    # the cluster is what the frame shows, not a few pixels of it
    hx0, hx1, hy0, hy1 = box_of(p, hyd)
    assert max((hx1 - hx0) / (want[1] - want[0]), (hy1 - hy0) / (want[3] - want[2])) > 0.35
    assert Image.open(tmp_path / "z.png").size[0] > 500
    # a movie's zoom is one box over its frames: the union of the hydrate's boxes, then the margin
    boxes, diameter = [], 0.0
    for s in snaps[::2]:
        q, n, _ = h5(s)
        m = q["material"] == n.index("hydrate")
        boxes.append(box_of(q, m))
        diameter = max(diameter, 2 * float(np.max(q["radius"][m])))
    mv = main_json(capsys, "movie", runs["silt"], "--zoom", "hydrate", "-o", tmp_path / "m.gif", "--every", 2)
    assert mv["view"] == pytest.approx(expected_zoom(boxes, diameter), rel=1e-12)
    assert mv["steps"] == [0, 400, 800] and Image.open(tmp_path / "m.gif").n_frames == 3


def test_a_zoom_on_a_group_is_its_disks_box_plus_the_margin(runs):
    path = io.list_snapshots(runs["du_nouy"])[-1]
    p, _, groups = h5(path)
    probe = p["group"] == groups.index("probe")
    want = expected_zoom([box_of(p, probe)], 2 * float(np.max(p["radius"][probe])))
    v = render.view(io.read_snapshot(path), "probe")
    assert v == pytest.approx(want, rel=1e-12)
    b = box_of(p, probe)                               # about 8 x 20 m: 15 % of 20 m on every side
    m = 0.15 * (b[3] - b[2])
    assert v == pytest.approx([b[0] - m, b[1] + m, b[2] - m, b[3] + m], rel=1e-12)
    # a box of other shape is widened about its centre to 1:2, a single small disk gets 3 diameters around it
    assert render.zoom_bounds((0, 1, 0, 10), 0.01) == pytest.approx((-2.75, 3.75, -1.5, 11.5), rel=1e-12)
    assert render.zoom_bounds((0, 10, 0, 1), 0.01) == pytest.approx((-1.5, 11.5, -2.75, 3.75), rel=1e-12)
    assert render.zoom_bounds((0, 0.2, 0, 0.2), 0.2) == pytest.approx((-0.6, 0.8, -0.6, 0.8), rel=1e-12)


def test_explicit_bounds_are_honoured_and_drawn_to_scale(runs, tmp_path, capsys):
    got = main_json(capsys, "render", runs["silt"], "--zoom", "1e-5,3e-5,2e-5,5e-5", "-o", tmp_path / "b.png")
    assert got["view"] == [1e-5, 3e-5, 2e-5, 5e-5]
    # on pixels: a 4 x 4 box view of a 10 x 10 periodic-x domain over a canvas-filling axes
    cfg = "[domain]\nxmin = 0\nxmax = 10\nymin = 0\nymax = 10\nperiodic_x = true\nperiodic_y = false\n"
    part = {"x": np.array([5.0, 0.5]), "y": np.array([5.0, 3.0]), "radius": np.array([1.0, 0.4]),
            "material": np.array([0, 1]), "group": np.array([-1, -1]), "motion": np.array([0, 0])}
    for k in ("vx", "vy", "pe", "omega", "fx", "fy"):
        part[k] = np.zeros(2)
    snap = io.Snapshot(path="synthetic", step=1, time=0.0, config=cfg, version="", seed=1, attrs={},
                       particles=part, materials={"name": ["sand", "ice"]}, units={}, groups=[])
    fig = Figure(figsize=(4, 4), dpi=100)
    ax = fig.add_axes([0, 0, 1, 1])
    info = render.draw(ax, snap, view=(8.0, 12.0, 1.0, 5.0))
    ax.set_axis_off()
    ax.get_legend().remove()
    assert ax.get_xlim() == (8.0, 12.0) and ax.get_ylim() == (1.0, 5.0)
    fig.savefig(tmp_path / "p.png", dpi=100)
    img = np.asarray(Image.open(tmp_path / "p.png").convert("RGB"), dtype=float) / 255

    def at(x, y):                       # 400 x 400 pixels over [8, 12] x [1, 5]
        return img[int(round((5 - y) * 100)), int(round((x - 8) * 100))]
    ice = colormaps["tab10"](1)[:3]
    assert at(10.5, 3.0) == pytest.approx(ice, abs=0.02)        # the image of the disk at x = 0.5
    assert at(10.5, 3.6) == pytest.approx((1, 1, 1), abs=0.02)  # outside its radius
    assert info["images"] == 1 and info["view"] == [8.0, 12.0, 1.0, 5.0]


def test_a_zoom_across_a_periodic_edge_takes_its_disks_together(tmp_path):
    cfg = "[domain]\nxmin = 0\nxmax = 10\nymin = 0\nymax = 10\nperiodic_x = true\nperiodic_y = false\n"
    part = {"x": np.array([9.7, 0.3, 5.0]), "y": np.array([5.0, 5.5, 5.0]), "radius": np.array([0.5, 0.5, 1.0]),
            "material": np.array([1, 1, 0]), "group": np.array([-1, -1, -1]), "motion": np.array([0, 0, 0])}
    for k in ("vx", "vy", "pe", "omega", "fx", "fy"):
        part[k] = np.zeros(3)
    snap = io.Snapshot(path="synthetic", step=1, time=0.0, config=cfg, version="", seed=1, attrs={},
                       particles=part, materials={"name": ["sand", "ice"]}, units={}, groups=[])
    # the two ice disks are 0.6 apart across x = 10, not 9.4 apart inside the box
    v = render.view(snap, "ice")
    assert v == pytest.approx(expected_zoom([(9.2, 10.8, 4.5, 6.0)], 1.0), rel=1e-12)
    fig = Figure(figsize=(4, 4), dpi=100)
    info = render.draw(fig.add_axes([0, 0, 1, 1]), snap, view=v)
    assert info["images"] == 1                     # the disk at x = 0.3 again at 10.3


def test_the_automatic_crop_leaves_out_the_box_above_the_lid(runs, tmp_path, capsys):
    path = io.list_snapshots(runs["silt"])[-1]
    p, _, _ = h5(path)
    cfg = io.config_dict(io.read_snapshot(path).config)
    e = io.read_energy(runs["silt"])
    with h5py.File(path, "r") as h:
        step = int(h.attrs["step"])
    lid_y = float(cfg["wall.lid"]["y1"]) + float(np.interp(step, e["step"], e["wall_lid_dy"]))
    x0, x1, y0, y1 = box_of(p, np.ones(len(p["x"]), bool))
    top = max(y1, lid_y)
    m = 0.03 * max(x1 - x0, top - y0)
    got = main_json(capsys, "render", runs["silt"], "-o", tmp_path / "c.png")
    # x periodic: the domain's width exactly; y: the grains' bottom to the lid, with the margin
    assert got["view"] == pytest.approx([0.0, 9.2e-5, max(y0 - m, -m), top + m], rel=1e-12, abs=1e-20)
    assert got["view"][3] < 0.55 * 1.84e-4          # the empty half of the box above the lid is gone
    assert "lid" in got["walls"]
    full = main_json(capsys, "render", runs["silt"], "--full", "-o", tmp_path / "f.png")
    assert full["view"] == [0.0, 9.2e-5, 0.0, 1.84e-4]
    a, b = Image.open(tmp_path / "c.png").size, Image.open(tmp_path / "f.png").size
    assert a[0] == b[0] and a[1] < 0.75 * b[1]        # the figure follows the view's shape
    # a movie's crop is the union of its frames' crops
    mv = render.movie(runs["silt"], tmp_path / "c.gif", every=4, dpi=30)
    crops = np.array([render.crop_bounds(io.read_snapshot(s)) for s in io.list_snapshots(runs["silt"])[::4]])
    assert mv["view"] == pytest.approx([crops[:, 0].min(), crops[:, 1].max(), crops[:, 2].min(),
                                        crops[:, 3].max()], rel=1e-12, abs=1e-20)


@pytest.mark.parametrize("zoom, says", [
    ("hydrat", "'hydrat' is neither a material (quartz, hydrate) nor a group (none)"),
    ("3e-5,1e-5,0,1e-5", "need x0 < x1 and y0 < y1"),
    ("0,1e-5,2e-5,2e-5", "need x0 < x1 and y0 < y1"),
    ("a,b,c,d", "must be numbers"),
    ("0,1,nan,2", "must be finite numbers"),
    ("1,2,3", "four numbers x0,x1,y0,y1"),
    ("1,2,3,4", "lie outside the domain"),
])
@pytest.mark.parametrize("command", ["render", "movie"])
def test_a_bad_zoom_is_a_usage_error(runs, tmp_path, capsys, command, zoom, says):
    argv = [command, str(runs["silt"]), "--zoom", zoom, "-o", str(tmp_path / ("x.png" if command == "render"
                                                                             else "x.gif"))]
    try:
        rc = cli.main(argv)
    except SystemExit as e:            # argparse refuses the value itself
        rc = e.code
    assert rc == 2
    err = capsys.readouterr().err
    assert f"dem2d-analysis {command}: error: argument --zoom: " in err and says in err, err
    assert not (tmp_path / "x.png").exists() and not (tmp_path / "x.gif").exists()


def test_a_bad_zoom_exits_2_from_the_command_line(runs, tmp_path):
    for zoom in ("sand", "2,1,0,1"):
        res = subprocess.run([sys.executable, "-m", "dem2d_analysis", "render", str(runs["silt"]), "--zoom", zoom,
                              "-o", str(tmp_path / "x.png")], capture_output=True, text=True)
        assert res.returncode == 2 and "argument --zoom" in res.stderr and "Traceback" not in res.stderr
    res = subprocess.run([sys.executable, "-m", "dem2d_analysis", "render", str(runs["silt"]), "--zoom", "hydrate",
                          "--full"], capture_output=True, text=True)
    assert res.returncode == 2 and "not allowed with argument" in res.stderr


# ---------------------------------------------------------------- figure 6

def test_figure_6_draws_the_model(runs, tmp_path):
    K, d, g = 4, 0.5, 1.0
    out = figures.figure("6", tmp_path / "f6.png")
    assert out["shells"] == K and out["n_disks"] == K * (3 * K + 1) // 2 == shells.ShellSums(K).compute().n_disks[-1]
    # the sites: columns along y on the -x side of the probe's site, hex distance <= K
    h = d * math.sqrt(3) / 2
    sites = {}
    for q in range(-K, 0):
        for t in range(-K, K + 1):
            k = (abs(q) + abs(t) + abs(q + t)) // 2
            if k <= K:
                sites[(round(q * h, 9), round(q * d / 2 + t * d, 9))] = k
    drawn = {(round(c["x"], 9), round(c["y"], 9)): c["shell"] for c in out["disks"]}
    assert drawn == sites
    # and they are where dem2d's shells generator puts them
    p, _, _ = h5(io.list_snapshots(runs["shells"])[0])
    fixed = p["motion"] == 1
    assert {(round(a, 9), round(b, 9)) for a, b in zip(p["x"][fixed], p["y"][fixed])} == set(sites)
    # the forces: every other disk's Mie pull, 42 g s^7 (s - 1) along the line of centres (s = sigma / r)
    px = out["probe"]["x"]
    assert px == pytest.approx(1.0 * d)
    xs = np.array([c["x"] for c in out["disks"]] + [px])
    ys = np.array([c["y"] for c in out["disks"]] + [0.0])
    fx, fy = np.zeros(len(xs)), np.zeros(len(xs))
    for i in range(len(xs)):
        for j in range(len(xs)):
            if i != j:
                r = math.hypot(xs[i] - xs[j], ys[i] - ys[j])
                s = min(d / r, 1.0)
                f = 42 * g * s**7 * (s - 1)              # positive: repulsive; none overlap here
                fx[i] += f * (xs[i] - xs[j]) / r
                fy[i] += f * (ys[i] - ys[j]) / r
    got_fx = np.array([c["fx"] for c in out["disks"]] + [out["probe"]["fx"]])
    got_fy = np.array([c["fy"] for c in out["disks"]] + [out["probe"]["fy"]])
    scale = np.max(np.abs(fx))
    assert np.max(np.abs(got_fx - fx)) < 1e-12 * scale and np.max(np.abs(got_fy - fy)) < 1e-12 * scale
    # the probe's pull is minus the slope of the lattice energy (shells.pair_energy) along its path
    def energy(x):
        n = ((xs[:-1] - x) ** 2 + ys[:-1] ** 2) / d**2
        return float(np.sum(shells.pair_energy(n, g, d)))
    eps = 1e-6
    assert out["probe"]["fx"] == pytest.approx(-(energy(px + eps) - energy(px - eps)) / (2 * eps), rel=1e-6)
    # at the start (touching its two neighbours) the pull is dem2d's own on the probe at step 0
    start = figures.figure_6(tmp_path / "s.png", shift=0.0)
    probe = p["motion"] == 2
    with h5py.File(io.list_snapshots(runs["shells"])[0], "r") as f5:
        dem2d_fx = float(f5["particles/fx"][()][probe][0])
    assert start["probe"]["fx"] == pytest.approx(dem2d_fx, rel=1e-9)
    with pytest.raises(ValueError, match="analytic"):
        figures.figure("6", tmp_path / "x.png", [runs["shells"]])


# ---------------------------------------------------------------- figures 11, 12, 16

def test_figure_11_draws_the_snapshot_of_its_step(runs, tmp_path, capsys):
    d = runs["du_nouy"]
    snaps = io.list_snapshots(d)
    p0, _, groups = h5(snaps[0])
    probe0 = p0["group"] == groups.index("probe")
    by_default = figures.figure("11", tmp_path / "a.png", [d])
    assert by_default["step"] == 1500                        # the last snapshot: the film held out of the fluid
    out = main_json(capsys, "figure", "11", d, "--step", 1000, "-o", tmp_path / "b.png")
    assert out["step"] == 1000
    p, _, _ = h5(snaps[2])
    probe = p["group"] == groups.index("probe")
    shift = float(np.mean(p["y"][probe]) - np.mean(p0["y"][probe0]))
    assert shift == pytest.approx(600 * 0.4 * 0.0015, rel=1e-9)     # pulled 600 steps of 0.4 s at 1.5 mm/s
    assert out["probe_shift"] == pytest.approx(shift, rel=1e-12)
    # the layers moved with the probe: each holds the disks it held at the start
    with h5py.File(d / "probes.h5", "r") as f5:
        edges = f5["probe/y_edges"][()]
    start = np.bincount(np.clip(np.searchsorted(edges, p0["y"][probe0], side="right") - 1, 0, len(edges) - 2),
                        minlength=len(edges) - 1)
    assert out["layer_disks"] == start.tolist() and sum(start) == np.count_nonzero(probe)
    assert figures.figure("11", tmp_path / "c.png", [d], step=0)["probe_shift"] == 0.0
    with pytest.raises(ValueError, match="figure 11 --step 7: no snapshot at step 7"):
        figures.figure("11", tmp_path / "x.png", [d], step=7)
    assert cli.main(["figure", "11", str(d), "--step", "7", "-o", str(tmp_path / "x.png")]) == 1
    assert "no snapshot at step 7" in capsys.readouterr().err
    assert cli.main(["figure", "3", "--step", "7", "-o", str(tmp_path / "x.png")]) == 2
    assert "figure 3 takes no step" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


def test_figure_12_shades_the_pull_out(runs, tmp_path):
    out = figures.figure("12", tmp_path / "f12.png", [runs["du_nouy"]])
    cfg = Run(runs["du_nouy"]).config["group.probe"]
    assert out["pull_out"] == [cfg["start_step"], cfg["stop_step"]] == [300, 900]
    assert out["from_step"] == 900 and out["layers"] == [3, 20]


def test_figure_16_outlines_the_grains_where_the_hydrate_began(runs, tmp_path):
    d = runs["silt"]
    out = figures.figure("16", tmp_path / "f16.png", [d, d])
    p, names, _ = h5(io.list_snapshots(d)[1])             # step 200, the growth's start
    with h5py.File(io.list_snapshots(d)[1], "r") as f5:
        assert int(f5.attrs["step"]) == 200
    grains = int(np.count_nonzero(p["material"] != names.index("hydrate")))
    for name in ("sand", "silt"):
        assert out[name]["start_step"] == 200 and out[name]["outlines"] == grains == 102
    assert Image.open(tmp_path / "f16.png").size == (1200, 1200)
    # with the controls: their grains at the growth run's end time, and the opening less theirs
    c = runs["silt_control"]
    both = figures.figure("16", tmp_path / "f16c.png", [d, d, c, c])
    step = pore.snapshot_at_time(Run(c), both["silt"]["time"])
    assert both["silt"]["control_step"] == step
    assert both["silt"]["opening_rel"] == both["silt"]["opening"] - pore.texture(c, step=step)["opening"]
    with pytest.raises(ValueError, match="not a control"):
        figures.figure("16", tmp_path / "x.png", [d, d, d, d])
