"""Growth benchmark of dem2d: a hydrate cluster growing in a silt pore, against the melted fluid at the same N.

The system. Silt grains of radius 20 um (density 2650 kg/m^3, no attraction;
fixed, or free with --grains free) sit on a hexagonal lattice of spacing
2.002 grain radii in a periodic box; the sites within --pore-rings lattice
spacings of the box's centre are left empty: one pore (2 rings: 19 sites,
61 grains left). --seeds tiny hydrate disks (density 920 kg/m^3, gamma
0.078 J/m^2, cutoff --cutoff sigma, radii 0.25-0.5 of the split radius,
seeded) start in the pore at rest and grow under [growth] (docs/model.md §13): each
splits into three when it passes 1/30 of the grain radius (the paper's
radius-ratio-30 mix), until the hydrate covers --fill of the pore's area.
Viscous damping of --damping over the mass-spring time of a disk at the
split radius takes out the energy the expansions put in, so the cluster
grows compact and never reaches the grains (the hydrate-grain pair is the
soft repulsive spring, which a squeezed cluster overruns). dt = auto,
skin = auto (or --skin-factor times 0.3 times the smallest child's
diameter: dem2d's automatic skin with growth is 0.9 times it, factor 3).

How it is timed. dem2d prints one rate for a whole run, with the disk count
at its end, and the count changes as disks split. So the run is cut into
segments at the steps where the count has grown by --segment-factor since
the segment's start, plus one segment of --after steps after growth has
stopped (the grown cluster at its final count). An untimed layout run with
a log row at every step gives the count and the neighbour-list builds at
every step. Each segment is then run as `dem2d --resume` from a copy of the
run's state at its first step, --repeats times; a resumed run times only its
own steps, and with the same thread count it gives the same bits as the
layout run (checked at every segment's end: step, count, builds, splits,
area). Its rate is dem2d's: the particle-steps the segment did (each step's
count, summed) per second of its step loop. Right after each
growth run, bench.py's melted Mie fluid at the segment's mean count runs for
about as long, and the ratio is taken pair by pair: the machine is shared
and noisy, ratios measured back to back are the figure. The report is a
markdown table with the CPU model, core count, its avx2 / avx512f flags, the
build and the date; progress goes to stderr.

Usage: python bench/bench_growth.py [--pore-rings 2] [--fill 0.3] [--seeds 3]
           [--damping 0.3] [--grains fixed] [--repeats 3] [--threads 1]
           [--binary build/dem2d] [--workdir DIR] [--output FILE] [--json]
"""
import argparse
import datetime
import json
import math
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench import REPO, list_entries as count_entries, machine, run_dem2d, write_case as write_fluid  # noqa: E402
from dem2d_analysis import io  # noqa: E402

GRAIN_RADIUS = 20e-6          # m: coarse silt, 40 um across
GRAIN_DENSITY = 2650.0        # kg/m^3 (quartz)
GRAIN_GAP = 1e-3              # lattice spacing = 2 (1 + GAP) grain radii: no two grains touch
RADIUS_RATIO = 30.0           # grain radius / split radius ([growth] max_radius_fraction = 1/30)
HYDRATE_DENSITY = 920.0       # kg/m^3
HYDRATE_GAMMA = 0.078         # J/m^2, the 2D value (docs/model.md §13)
STIFFNESS = 4 * 42            # k_rep = stiffness_factor 42 g / sigma (default stiffness_factor 4)
SEED_RADII = (0.25, 0.5)      # seed radius / split radius
CHILD = 1 / (1 + 2 / math.sqrt(3))  # child radius / parent radius at a split
QUIET_LOG = 1000000000        # log_every of the timed runs: rows at their first and last step only
CHECKED = ("step", "n_particles", "neighbour_builds", "n_splits", "growth_area")


def log(*args):
    print(*args, file=sys.stderr, flush=True)


def pore_case(folder, rings=2, fill=0.3, seeds=3, cutoff=6.0, damping=0.3, seed=1, grains="fixed",
              skin_factor=None, tile=1):
    """Write p.csv and growth.ini for the silt pore; return a dict of its numbers.

    tile: a sample of tile x tile copies of the pore's cell side by side
    (bench_sample.py), each with seeds of its own radii, the target area
    that many times the pore's.

    The split radius is GRAIN_RADIUS / RADIUS_RATIO through [growth]
    max_radius_fraction, the grains found by grain_search = 1.05 times the
    distance from the pore's centre to the nearest grain surface (so every
    point of the pore has one within it). damping is c t_h, c the viscous
    damping [1/s], t_h = sqrt(m / k_rep) of a hydrate disk at the split
    radius. grains: their motion, "fixed" or "free" (free grains stay at
    rest: none touches another and the cluster stays clear of them).
    skin_factor: [run] skin as a multiple of 0.3 times the diameter of the
    smallest child (dem2d's automatic skin with growth until 2026-12-25; it
    is 0.9 times that diameter since, factor 3; None: auto).
    """
    if rings < 1 or seeds < 1 or not 0 < fill < 1 or grains not in ("fixed", "free") or tile < 1:
        raise ValueError("need rings >= 1, seeds >= 1, 0 < fill < 1, grains fixed or free and tile >= 1")
    rg = GRAIN_RADIUS
    r_split = rg / RADIUS_RATIO
    a = 2 * rg * (1 + GRAIN_GAP)
    h = a * math.sqrt(3) / 2
    nx = 2 * rings + 4
    ny = 2 * math.ceil(nx / math.sqrt(3))          # even: periodic in y
    lx, ly = nx * a, ny * h
    jc = ny // 2
    cx, cy = (nx // 2 + 0.5 * (jc % 2)) * a, jc * h  # a lattice site: the pore's centre
    sites = [((i + 0.5 * (j % 2)) * a, j * h) for j in range(ny) for i in range(nx)]
    kept = [(x, y) for x, y in sites if math.hypot(x - cx, y - cy) >= (rings + 0.01) * a]
    removed = len(sites) - len(kept)
    pore = removed * a * h                           # the empty sites' lattice cells
    inradius = min(math.hypot(x - cx, y - cy) for x, y in kept) - rg
    rng = np.random.default_rng(seed)
    hydrate = []
    for t in range(tile * tile):
        ox, oy = (t % tile) * lx, (t // tile) * ly
        for k in range(seeds):
            d, ang = (0.0 if seeds == 1 else 0.8 * rg), 2 * math.pi * k / seeds
            hydrate.append((ox + cx + d * math.cos(ang), oy + cy + d * math.sin(ang),
                            float(rng.uniform(*SEED_RADII)) * r_split))
    kept = [(x + (t % tile) * lx, y + (t // tile) * ly) for t in range(tile * tile) for x, y in kept]
    lx, ly = tile * lx, tile * ly
    k_rep = STIFFNESS * HYDRATE_GAMMA / (2 * r_split)
    t_h = math.sqrt(HYDRATE_DENSITY * math.pi * r_split**2 / k_rep)
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "p.csv", "w") as f:
        f.write("x,y,radius,material,motion\n")
        for x, y in kept:
            f.write(f"{x!r},{y!r},{rg!r},silt,{grains}\n")
        for x, y, r in hydrate:
            f.write(f"{x!r},{y!r},{r!r},hydrate,free\n")
    target = fill * pore * tile * tile
    skin = "auto" if skin_factor is None else skin_factor * 0.3 * 2 * CHILD * r_split
    config = folder / "growth.ini"
    io.write_config(config, {
        "run": dict(steps=1, dt="auto", seed=seed, skin=skin),
        "domain": dict(xmin=0.0, xmax=lx, ymin=0.0, ymax=ly, periodic_x=True, periodic_y=True),
        "output": dict(dir="out", snapshot_every=0, log_every=QUIET_LOG, checkpoint_every=0),
        # kn, ks and friction act between grains only, and no two touch; the
        # hydrate-grain pair is the repulsive spring of the hydrate's own
        # stiffness (the default law of a pair of which one material attracts)
        "material.silt": dict(density=GRAIN_DENSITY, attraction=False, kn=1e5, ks=5e4, friction=0.5),
        "material.hydrate": dict(density=HYDRATE_DENSITY, gamma=HYDRATE_GAMMA, cutoff_factor=cutoff,
                                 viscous_damping=damping / t_h),
        "particles": dict(file="p.csv"),
        "growth": dict(material="hydrate", max_radius_fraction=1 / RADIUS_RATIO,
                       grain_search=1.05 * inradius, target_area=target),
    })
    return dict(config=config, n_grains=len(kept), grains=grains, removed=removed, seeds=seeds, tile=tile,
                lx=lx, ly=ly, pore=pore, inradius=inradius, target=target, fill=fill, r_split=r_split,
                cutoff=cutoff, damping=damping, c=damping / t_h, skin=skin,
                seed_radii=[r for _, _, r in hydrate])


def layout(binary, config, threads, chunk=2000, max_steps=200000):
    """Run the case from step 0 with a log row at every step, in resumed
    stages of doubling length, until the hydrate area reaches the target;
    return (run directory, first step whose area is at least the target)."""
    run = config.parent / "layout"
    common = ["--quiet", "--set", f"run.threads={threads}"]
    subprocess.run([str(binary), config.name, "-o", run.name, "--force", "--set", f"run.steps={chunk}",
                    "--set", "output.log_every=1", *common], cwd=config.parent, check=True)
    target = float(io.read_config(run)["growth"]["target_area"])
    steps = chunk
    while True:
        area = io.read_energy(run)["growth_area"]
        reached = np.flatnonzero(area >= target)
        if len(reached):
            return run, int(reached[0])
        if steps >= max_steps:
            raise RuntimeError(f"the hydrate area is {area[-1]:.4g} m^2 after {steps} steps, "
                               f"short of the target {target:.4g} m^2")
        steps = min(2 * steps, max_steps)
        subprocess.run([str(binary), "--resume", run.name, "--set", f"run.steps={steps}", *common],
                       cwd=config.parent, check=True)


def extend(binary, run, steps, threads):
    """Resume the layout run to `steps` if it is shorter; return its log, one row per step."""
    if len(io.read_energy(run)) - 1 < steps:
        subprocess.run([str(binary), "--resume", run.name, "--set", f"run.steps={steps}", "--quiet",
                        "--set", f"run.threads={threads}"], cwd=run.parent, check=True)
    e = io.read_energy(run)
    if not np.array_equal(e["step"], np.arange(len(e))):
        raise RuntimeError(f"{run}: the layout log must have a row at every step")
    return e


def segments(n, stop, factor, after=None, shortest=20):
    """Cut steps 0..stop into segments (b0, b1]: a segment ends at the first
    step after which the count is at least factor times the count at its
    start; one shorter than `shortest` steps joins the one before. Then one
    of `after` steps (default: as long as the last growth segment) past the
    stop. n[s] is the count after step s, so step s runs on n[s - 1]."""
    cuts, start = [0], n[0]
    for s in range(1, stop):
        if n[s] >= factor * start:
            cuts.append(s)
            start = n[s]
    cuts.append(stop)
    merged = []
    for b0, b1 in zip(cuts, cuts[1:]):
        if merged and b1 - b0 < shortest:
            merged[-1] = (merged[-1][0], b1)
        elif b1 > b0:
            merged.append((b0, b1))
    after = after or merged[-1][1] - merged[-1][0]
    return merged, (stop, stop + after)


def describe(e, b0, b1, growing):
    """Counts, splits and list builds of the segment (b0, b1] from the layout log."""
    return dict(b0=b0, b1=b1, steps=b1 - b0, growing=growing,
                n0=int(e["n_particles"][b0]), n1=int(e["n_particles"][b1]),
                mean_n=float(e["n_particles"][b0:b1].astype(float).mean()),
                builds=int(e["neighbour_builds"][b1] - e["neighbour_builds"][b0]),
                splits=int(e["n_splits"][b1] - e["n_splits"][b0]))


def list_entries(run):
    """Mean neighbour-list entries per disk in the run's last snapshot, each
    pair counted for both its disks: pairs closer than their reach plus the
    skin of the run's newest checkpoint (Mie pairs: the larger cutoff_factor
    times r_i + r_j; other laws: r_i + r_j), pairs of two fixed disks left
    out, as dem2d lists them ([pair] overrides are not read)."""
    cfg = io.read_config(run)
    p = io.read_snapshot(io.list_snapshots(run)[-1]).particles
    with h5py.File(sorted((Path(run) / "checkpoints").glob("ckpt_*.h5"))[-1], "r") as f:
        skin = float(np.ravel(f["neighbours/skin"][()])[0])
    lo = np.array([float(cfg["domain"]["xmin"]), float(cfg["domain"]["ymin"])])
    box = np.array([float(cfg["domain"]["xmax"]), float(cfg["domain"]["ymax"])]) - lo
    x = np.mod(np.c_[p["x"], p["y"]] - lo, box)
    x = np.where(x >= box, 0.0, x)                   # mod can round up to the box side
    names = io.read_snapshot(io.list_snapshots(run)[-1]).materials["name"]
    attract = [cfg[f"material.{m}"].get("attraction", "true").strip() == "true" for m in names]
    cut = [float(cfg[f"material.{m}"].get("cutoff_factor", "6")) for m in names]
    radius, mat, fixed = p["radius"], p["material"].astype(int), p["motion"] == 1
    return count_entries(x, box, radius, mat, attract, cut, skin, fixed)


def advance(binary, workdir, state, step, threads):
    """Carry the untimed state run on to `step` (from the case's step 0 when there is none)."""
    if not state.exists():
        subprocess.run([str(binary), "growth.ini", "-o", str(state), "--force", "--quiet",
                        "--set", f"run.steps={step}", "--set", f"run.threads={threads}"],
                       cwd=workdir / "case", check=True)
    elif step > int(io.read_energy(state)[-1]["step"]):
        subprocess.run([str(binary), "--resume", state.name, "--quiet", "--set", f"run.steps={step}",
                        "--set", f"run.threads={threads}"], cwd=workdir, check=True)


def timed_growth(binary, state, seg, e, threads):
    """Resume a copy of `state` (at step b0) to b1; return (rate, seconds, the copy).

    The rate is dem2d's (the particle count of each step, summed, per
    second of the step loop); the seconds are steps x mean N / that rate
    (4 digits). The copy's last log row must be the layout's row of b1."""
    trial = state.parent / "trial"
    shutil.rmtree(trial, ignore_errors=True)
    shutil.copytree(state, trial)
    m = run_dem2d(binary, state.parent, ["--resume", trial.name, "--set", f"run.steps={seg['b1']}",
                                         "--set", f"run.threads={threads}"])
    steps, n, rate = int(m.group(1)), int(m.group(2)), float(m.group(4))
    last, want = io.read_energy(trial)[-1], e[seg["b1"]]
    if (steps, n) != (seg["steps"], seg["n1"]) or any(last[k] != want[k] for k in CHECKED):
        raise RuntimeError(f"steps {seg['b0']}-{seg['b1']} did not repeat the layout run: "
                           + ", ".join(f"{k} {last[k]} against {want[k]}" for k in CHECKED))
    return rate, steps * seg["mean_n"] / rate, trial


class Fluid:
    """bench.py's melted fluid at about n disks: calibrated once (bench.py's
    2e6 particle-steps), then run for about a given time."""

    def __init__(self, binary, folder, n, threads):
        folder.mkdir(parents=True, exist_ok=True)
        self.binary, self.threads, self.folder = binary, threads, folder
        self.config, self.n = write_fluid(folder, n)
        self.calib = max(2, int(2e6 // self.n))
        self.rate = self.run(self.calib)[0]

    def run(self, steps):
        """(particle-steps/s, neighbour-list builds per step) of one run of `steps` steps."""
        m = run_dem2d(self.binary, self.folder, [self.config.name, "--force", "--set", f"run.steps={steps}",
                                                 "--set", f"run.threads={self.threads}"])
        builds = io.read_energy(self.folder / "out")[-1]["neighbour_builds"]
        return float(m.group(4)), (builds - 1) / steps

    def steps_for(self, seconds):
        return max(self.calib, math.ceil(seconds * self.rate / self.n))


def bench_growth(binary, workdir, args):
    """Time every segment --repeats times, each back to back with the fluid; return (case, rows)."""
    case = pore_case(workdir / "case", args.pore_rings, args.fill, args.seeds, args.cutoff, args.damping,
                     args.seed, args.grains, args.skin_factor)
    log(f"silt pore: {case['n_grains']} {args.grains} grains, pore of {case['removed']} sites, "
        f"{args.seeds} seeds; target {case['target']:.4g} m^2 ({args.fill:g} of the pore)")
    run, stop = layout(binary, case["config"], args.threads)
    grown, (a0, a1) = segments(io.read_energy(run)["n_particles"], stop, args.segment_factor, args.after)
    e = extend(binary, run, a1, args.threads)
    area = e["growth_area"]
    # the area is a sum in memory order, which each list build re-sorts: it moves in the last bits
    if np.any(np.abs(area[stop:] - area[stop]) > 1e-12 * area[stop]):
        raise RuntimeError(f"the hydrate area changed after step {stop}, where it reached the target")
    with open(run / "summary.json", encoding="utf-8") as f:
        case["kernels"] = json.load(f)["kernels"]
    case.update(stop=stop, n_final=int(e["n_particles"][stop]))
    log(f"growth stops at step {stop} with {case['n_final']} disks; segments {grown}, after ({a0}, {a1}]")
    todo = [describe(e, b0, b1, True) for b0, b1 in grown] + [describe(e, a0, a1, False)]
    state = workdir / "state"
    rows = []
    for seg in todo:
        fluid = None
        if seg["mean_n"] >= args.min_n:
            try:
                fluid = Fluid(binary, workdir / "fluid", round(seg["mean_n"]), args.threads)
            except ValueError as err:  # bench.py's box must hold twice its 6 sigma cutoff
                log(f"  steps {seg['b0']}-{seg['b1']} not timed: no fluid of {seg['mean_n']:.0f} disks ({err})")
        if fluid is None:  # too few disks to time against a fluid: only carry the state on
            advance(binary, workdir, state, seg["b1"], args.threads)
            continue
        advance(binary, workdir, state, seg["b0"], args.threads)
        pairs, fluid_steps = [], None
        for r in range(args.repeats):
            rate, seconds, trial = timed_growth(binary, state, seg, e, args.threads)
            fluid_steps = fluid_steps or fluid.steps_for(seconds)
            frate, fbuilds = fluid.run(fluid_steps)
            pairs.append((rate, seconds, frate))
            log(f"  steps {seg['b0']}-{seg['b1']} (N {seg['n0']} -> {seg['n1']}), try {r + 1}: "
                f"{rate:.4g} particle-steps/s in {seconds:.3g} s; fluid N = {fluid.n}: {frate:.4g}")
        rows.append(dict(seg, pairs=pairs, entries=list_entries(trial), fluid_n=fluid.n,
                         fluid_steps=fluid_steps, fluid_builds=fbuilds,
                         fluid_entries=list_entries(fluid.folder / "out")))
        shutil.rmtree(state)
        trial.rename(state)
        shutil.rmtree(fluid.folder)
    return case, rows


def cpu_flags(names=("avx2", "avx512f")):
    """'avx2 yes, avx512f no' from the first flags line of /proc/cpuinfo."""
    try:
        with open("/proc/cpuinfo") as f:
            flags = next((line.split(":", 1)[1].split() for line in f if line.startswith("flags")), [])
    except OSError:
        return "flags unknown"
    return ", ".join(f"{name} {'yes' if name in flags else 'no'}" for name in names)


def build_line(binary):
    """The sources' git commit and the meson options of the binary's build folder, as far as known."""
    parts = []
    try:
        rev = subprocess.run(["git", "-C", str(REPO), "describe", "--always", "--dirty"],
                             capture_output=True, text=True, check=True).stdout.strip()
        parts.append(f"git {rev}")
    except (OSError, subprocess.CalledProcessError):
        pass
    try:
        got = {o["name"]: o["value"] for o in
               json.loads((binary.parent / "meson-info" / "intro-buildoptions.json").read_text())}
        parts.append(f"buildtype {got.get('buildtype')}, native {str(got.get('native')).lower()}")
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return "; ".join(parts) or "build unknown"


def table(case, rows, binary, args):
    model, cores = machine()
    when = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    um = 1e6
    skin = "auto" if case["skin"] == "auto" else f"{case['skin'] * um:.4g} um ({args.skin_factor:g} x 0.3 child diameters)"
    lines = [
        f"dem2d growth benchmark, {when}",
        f"machine: {model}, {cores} logical cores, {cpu_flags()}; binary {binary.resolve()} "
        f"({build_line(binary.resolve())}); threads {args.threads}",
        f"silt pore: {case['n_grains']} {case['grains']} grains of radius {GRAIN_RADIUS * um:g} um on a "
        f"hexagonal lattice (spacing {2 * (1 + GRAIN_GAP):g} radii) in a periodic box of "
        f"{case['lx'] * um:.1f} x {case['ly'] * um:.1f} um, {case['removed']} sites left empty: a pore of "
        f"{case['pore'] * um * um:.0f} um^2, {case['inradius'] / GRAIN_RADIUS:.2f} grain radii from its centre "
        f"to the nearest grain. {case['seeds']} hydrate seed(s) of radius "
        f"{', '.join(f'{r * um:.3g}' for r in case['seed_radii'])} um (density {HYDRATE_DENSITY:g} kg/m^3, "
        f"gamma {HYDRATE_GAMMA:g} J/m^2, cutoff {case['cutoff']:g} sigma, viscous damping {case['c']:.4g} 1/s "
        f"= {case['damping']:g} / t_h), split radius {case['r_split'] * um:.4g} um (1/{RADIUS_RATIO:g} of the "
        f"grains'), target area {case['target'] * um * um:.0f} um^2 ({case['fill']:g} of the pore): growth "
        f"stops at step {case['stop']} with {case['n_final']} disks. dt = auto, skin = {skin}.",
        f"Each segment resumed {args.repeats} times from its first step, each time followed by bench.py's "
        "melted Mie fluid (cutoff 6 sigma, dt 0.5 s) at the segment's mean N for about as long. Rates in "
        "particle-steps/s of the step loop (growth: the particle-steps done), medians; ratio growth / fluid "
        "pair by pair; list entries per disk at the segment's last step.",
        "",
        "| steps | N start -> end | mean N | splits | builds per step | list entries per disk | growth s | "
        "growth rate | fluid N | fluid builds per step | fluid list entries | fluid rate | growth / fluid | "
        "min-max |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        ratios = [g / f for g, _, f in r["pairs"]]
        label = f"{r['b0']}-{r['b1']}" + ("" if r["growing"] else " (grown)")
        lines.append(
            f"| {label} | {r['n0']} -> {r['n1']} | {r['mean_n']:.0f} | {r['splits']} | "
            f"{r['builds'] / r['steps']:.3f} | {r['entries']:.1f} | "
            f"{statistics.median(s for _, s, _ in r['pairs']):.3g} | "
            f"{statistics.median(g for g, _, _ in r['pairs']):.4g} | {r['fluid_n']} | {r['fluid_builds']:.3f} | "
            f"{r['fluid_entries']:.1f} | {statistics.median(f for _, _, f in r['pairs']):.4g} | "
            f"{statistics.median(ratios):.3f} | {min(ratios):.3f}-{max(ratios):.3f} |")
    return "\n".join(lines) + "\n"


def summary_json(case, rows, args):
    """The figures as one JSON object: the kernel set and thread count, and
    per timed segment its step count (and its first and last step), mean N and the median of its growth /
    fluid ratios (the same kernel set, measured pair by pair)."""
    return {"kernels": case["kernels"], "threads": args.threads,
            "segments": [{"steps": r["steps"], "first_step": r["b0"], "last_step": r["b1"], "growing": r["growing"],
                          "mean_n": r["mean_n"],
                          "ratio": statistics.median(g / f for g, _, f in r["pairs"]),
                          "ratio_min": min(g / f for g, _, f in r["pairs"]),
                          "ratio_max": max(g / f for g, _, f in r["pairs"])} for r in rows]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--binary", type=Path, default=REPO / "build" / "dem2d")
    ap.add_argument("--pore-rings", type=int, default=2,
                    help="lattice rings left empty around the pore's centre (2: 19 sites)")
    ap.add_argument("--fill", type=float, default=0.3,
                    help="target area of the hydrate, as a fraction of the pore's area")
    ap.add_argument("--seeds", type=int, default=3, help="hydrate seeds in the pore")
    ap.add_argument("--cutoff", type=float, default=6.0, help="hydrate cutoff_factor")
    ap.add_argument("--damping", type=float, default=0.3,
                    help="viscous damping times the mass-spring time of a disk at the split radius")
    ap.add_argument("--grains", choices=("fixed", "free"), default="fixed", help="the grains' motion")
    ap.add_argument("--skin-factor", type=float, default=None,
                    help="[run] skin as a multiple of 0.3 times the smallest child's diameter (dem2d's "
                         "automatic skin with growth is factor 3; default: auto)")
    ap.add_argument("--seed", type=int, default=1, help="run seed, and the seeds' radii")
    ap.add_argument("--segment-factor", type=float, default=2.0,
                    help="a segment ends where the disk count has grown by this factor")
    ap.add_argument("--after", type=int, default=None,
                    help="steps timed after growth stops (default: as many as the last growth segment)")
    ap.add_argument("--min-n", type=int, default=500,
                    help="segments of fewer disks on average are run but not timed (their runs last "
                    "well under 0.1 s at 300 disks: noise)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--workdir", type=Path, help="keep the runs here (default: a temporary folder)")
    ap.add_argument("--output", type=Path, help="also write the table here")
    ap.add_argument("--json", action="store_true",
                    help="print the figures as JSON on stdout (kernels, threads, segments: steps, mean_n, "
                    "ratio); the table then goes to stderr")
    args = ap.parse_args(argv)
    if not args.binary.is_file():
        ap.error(f"{args.binary} not found: build dem2d first (meson compile -C build)")
    if args.repeats < 1 or args.threads < 1 or args.segment_factor <= 1 or (args.skin_factor or 1) <= 0:
        ap.error("--repeats and --threads must be >= 1, --segment-factor > 1 and --skin-factor > 0")
    binary = args.binary.resolve()
    if args.workdir:
        args.workdir.mkdir(parents=True, exist_ok=True)
        case, rows = bench_growth(binary, args.workdir.resolve(), args)
    else:
        with tempfile.TemporaryDirectory(prefix="dem2d-growth-") as tmp:
            case, rows = bench_growth(binary, Path(tmp), args)
    text = table(case, rows, args.binary, args)
    if args.json:
        print(text, end="", file=sys.stderr)
        print(json.dumps(summary_json(case, rows, args), indent=1))
    else:
        print(text, end="")
    if args.output:
        args.output.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
