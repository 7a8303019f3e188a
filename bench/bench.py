"""Throughput benchmark of dem2d: a melted monodisperse Mie fluid.

Disks of diameter sigma = 1 m (density 1000 kg/m^3, gamma 0.039 J/m^2,
cutoff 6 sigma) start on a hexagonal lattice of spacing 1.05 sigma that fills
a periodic box, with random velocities of zero total momentum and 0.1 J of
kinetic energy per disk, written into the particle file. That is more than
the bond energy g sigma = 0.039 J: the lattice melts (after 2000 s the disks
have moved 2.8 sigma rms). For each size a short calibration run picks the
step count that makes a run last at least --min-seconds; then the run is
repeated --repeats times and the rate (particle-steps/s, from dem2d's final
stderr line) is reported as min and median in a markdown table, with the
machine and the date.

Usage: python bench/bench.py [--sizes 1000 10000 100000] [--repeats 3]
                             [--min-seconds 5] [--binary build/dem2d] [--output FILE]
"""
import argparse
import datetime
import math
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from dem2d_analysis import io  # the package: pip install -e ./analysis (make deps)

REPO = Path(__file__).resolve().parent.parent

SIGMA = 1.0           # m, disk diameter
SPACING = 1.05        # lattice spacing / sigma
KINETIC = 0.1         # J per disk
DENSITY = 1000.0      # kg/m^3
DT = 0.5              # s; sqrt(m / k_rep) = 10.9 s for these disks
HEADLINE = re.compile(r"dem2d: (\d+) steps of (\d+) particles in (\S+) s "
                      r"\((\S+) particle-steps/s\); "
                      r"the final log row, snapshot and checkpoint took (\S+) s")


def lattice(n_target):
    """Hex lattice of about n_target sites filling a periodic box.

    Returns (x, y, lx, ly): site coordinates and box sides [m]. The row count
    is even so the lattice is periodic in y.
    """
    a = SPACING * SIGMA
    h = a * math.sqrt(3) / 2
    ny = max(2, 2 * round(math.sqrt(n_target / (math.sqrt(3) / 2)) / 2))
    nx = max(1, round(n_target / ny))
    x = [(i + 0.5 * (j % 2)) * a for j in range(ny) for i in range(nx)]
    y = [j * h for j in range(ny) for i in range(nx)]
    return x, y, nx * a, ny * h


def velocities(n, mass, seed=1):
    """Random velocities [m/s] with zero total momentum and mean kinetic energy KINETIC."""
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(2, n))
    v -= v.mean(axis=1, keepdims=True)
    v *= math.sqrt(KINETIC * n / (0.5 * mass * np.sum(v**2)))
    return v


def write_case(folder, n_target):
    """Write particles.csv and bench.ini for one size; return the config path and N."""
    x, y, lx, ly = lattice(n_target)
    n = len(x)
    if 6 * SIGMA >= min(lx, ly) / 2:
        raise ValueError(f"box {lx:.3g} x {ly:.3g} m too small for the cutoff")
    vx, vy = velocities(n, DENSITY * math.pi * (SIGMA / 2)**2)
    io.write_particles_csv(folder / "particles.csv", x, y, [SIGMA / 2] * n,
                           ["fluid"] * n, vx=vx, vy=vy)
    config = folder / "bench.ini"
    io.write_config(config, {
        "run": dict(steps=1, dt=DT, seed=1),
        "domain": dict(xmin=0.0, xmax=lx, ymin=0.0, ymax=ly,
                       periodic_x=True, periodic_y=True),
        "output": dict(dir="out", snapshot_every=0, log_every=1000000),
        "material.fluid": dict(density=DENSITY, gamma=0.039, cutoff_factor=6.0),
        "particles": dict(file="particles.csv"),
    })
    return config, n


def list_entries(x, box, radius, material, attract, cutoff, skin, fixed=None):
    """Mean neighbour-list entries per disk, each pair counted for both its
    disks, as dem2d's lists hold them: pairs closer than their reach plus
    the skin (two attracting materials: the larger cutoff_factor times
    r_i + r_j; other pairs: r_i + r_j), without pairs of two fixed disks
    (`fixed`, a mask). x: positions wrapped into the periodic box [0, box);
    material: each disk's material index, attract and cutoff per material.
    One k-d tree per material, and per material pair only the reach it needs
    (a hydrate cutoff times a grain diameter would be far too many pairs)."""
    from scipy.spatial import cKDTree
    groups = [np.flatnonzero(material == m) for m in range(len(attract))]
    trees = [cKDTree(x[g], boxsize=box) if len(g) else None for g in groups]
    count = 0
    for a in range(len(attract)):
        for b in range(a, len(attract)):
            if trees[a] is None or trees[b] is None:
                continue
            c = max(cutoff[a], cutoff[b]) if attract[a] and attract[b] else 1.0
            reach = c * (radius[groups[a]].max() + radius[groups[b]].max()) + skin
            if a == b:
                pr = trees[a].query_pairs(reach, output_type="ndarray")
                i, j = groups[a][pr[:, 0]], groups[a][pr[:, 1]]
            else:
                pr = trees[a].sparse_distance_matrix(trees[b], reach, output_type="ndarray")
                i, j = groups[a][pr["i"]], groups[b][pr["j"]]
            d = x[i] - x[j]
            d -= np.round(d / box) * box
            near = np.hypot(d[:, 0], d[:, 1]) < c * (radius[i] + radius[j]) + skin
            if fixed is not None:
                near &= ~(fixed[i] & fixed[j])
            count += int(np.count_nonzero(near))
    return 2.0 * count / len(radius)


def run_dem2d(binary, cwd, args):
    """Run dem2d with `args` in `cwd`; return the match of its final stderr
    line (groups: steps, particles, seconds, particle-steps/s, end writes)."""
    proc = subprocess.run([str(binary), *args], cwd=cwd,
                          capture_output=True, text=True)
    lines = proc.stderr.strip().splitlines()
    m = HEADLINE.fullmatch(lines[-1]) if lines else None
    if proc.returncode != 0 or not m:
        raise RuntimeError(f"dem2d failed ({proc.returncode}):\n{proc.stderr}")
    return m


def run_once(binary, config, steps):
    """Run dem2d for `steps` steps; return (seconds, particle-steps/s)."""
    m = run_dem2d(binary, config.parent,
                  [config.name, "--force", "--set", f"run.steps={steps}"])
    return float(m.group(3)), float(m.group(4))


def machine():
    """CPU model and logical core count from /proc/cpuinfo (platform as fallback)."""
    model, cores = platform.processor() or platform.machine(), os.cpu_count()
    try:
        with open("/proc/cpuinfo") as f:
            text = f.read()
        names = re.findall(r"^model name\s*:\s*(.+)$", text, re.M)
        model = names[0].strip() if names else model
        cores = len(re.findall(r"^processor\s*:", text, re.M)) or cores
    except OSError:
        pass
    return model, cores


def cpu_flags():
    """The vector instruction sets /proc/cpuinfo lists that dem2d's kernels
    care about (avx512f, avx2, fma; neon/asimd on ARM), as one string."""
    try:
        with open("/proc/cpuinfo") as f:
            text = f.read()
    except OSError:
        return "unknown"
    m = re.search(r"^(?:flags|Features)\s*:\s*(.+)$", text, re.M)
    have = set(m.group(1).split()) if m else set()
    wanted = ["avx512f", "avx512vl", "avx2", "fma", "asimd", "sve"]
    return " ".join(f for f in wanted if f in have) or "none of avx512f, avx2, fma, asimd, sve"


def kernels_line(stderr):
    """dem2d's 'dem2d: kernels NAME (...): why' line, as 'NAME (why)'."""
    m = re.search(r"^dem2d: kernels (\S+) \((.*)\): (.*)$", stderr, re.M)
    return f"{m.group(1)} ({m.group(2)}; {m.group(3)})" if m else "not reported"


def bench(binary, sizes, repeats, min_seconds):
    """Rows (n, steps, [rates]) for each size."""
    rows = []
    for n_target in sizes:
        with tempfile.TemporaryDirectory(prefix="dem2d-bench-") as tmp:
            config, n = write_case(Path(tmp), n_target)
            calib_steps = max(2, int(2e6 // n))
            _, rate = run_once(binary, config, calib_steps)
            steps = max(calib_steps, math.ceil(1.2 * min_seconds * rate / n))
            rates = [run_once(binary, config, steps)[1] for _ in range(repeats)]
        rows.append((n, steps, rates))
        print(f"N = {n}: {steps} steps, rates {rates}", file=sys.stderr)
    return rows


def table(rows, binary):
    model, cores = machine()
    when = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    lines = [f"dem2d benchmark, {when}",
             f"machine: {model}, {cores} logical cores; binary {binary}",
             f"melted Mie fluid, cutoff 6 sigma, lattice spacing {SPACING} sigma, "
             f"periodic box, dt = {DT} s", "",
             "| N | steps | runs | min particle-steps/s | median particle-steps/s |",
             "|---:|---:|---:|---:|---:|"]
    for n, steps, rates in rows:
        lines.append(f"| {n} | {steps} | {len(rates)} | {min(rates):.4g} | "
                     f"{statistics.median(rates):.4g} |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--binary", type=Path, default=REPO / "build" / "dem2d")
    ap.add_argument("--sizes", type=int, nargs="+",
                    default=[1000, 10000, 100000])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--min-seconds", type=float, default=5.0)
    ap.add_argument("--output", type=Path, help="also write the table here")
    args = ap.parse_args(argv)
    if not args.binary.is_file():
        ap.error(f"{args.binary} not found: build dem2d first (make)")
    if args.repeats < 1 or args.min_seconds <= 0:
        ap.error("--repeats must be >= 1 and --min-seconds > 0")
    text = table(bench(args.binary.resolve(), args.sizes, args.repeats,
                       args.min_seconds), args.binary)
    print(text, end="")
    if args.output:
        args.output.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
