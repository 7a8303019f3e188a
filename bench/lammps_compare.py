"""dem2d against LAMMPS: the same melted Mie fluid, validated, then timed.

Both codes integrate the same system with the same pair law (docs/model.md §2,
with the energy shift at the cutoff): disks of diameter sigma = 1 m,
density 1000 kg/m^3, gamma 0.039 J/m^2, correction 1/1.25 (g = 0.0312 J/m^2),
overlap spring k = 4 * 42 g / sigma, on a hexagonal lattice of spacing
1.05 sigma (even row count) filling a periodic box, with seeded Gaussian
velocities of zero total momentum and a mean kinetic energy of 2.5 g sigma
per disk (the lattice melts). dt = sqrt(m/k)/20, neighbour skin 0.3 sigma.
dem2d computes the law analytically; LAMMPS gets it as `pair_style table
linear N` with N points evenly spaced in r^2 from 0.2 sigma to the cutoff
(keyword RSQ, N equal to the file's N, so LAMMPS uses the file's values
unsplined and interpolates linearly in r^2 between them).

For every size and cutoff both codes first run 100 steps logging every 10
and their kinetic and potential energies must agree to --tolerance (1e-6,
relative to |potential|), else the script stops. Then, for every thread
count T (dem2d: --set run.threads=T; LAMMPS: mpirun -np T), a calibration
fixes one step count for both codes such that each run's loop takes at least
--min-seconds, and the two codes are run alternately, dem2d then LAMMPS, for
--pairs pairs. Rates are atom-steps/s of the step loop (dem2d's last stderr
line, which times the end-of-run snapshot and checkpoint apart; LAMMPS's
"Loop time of T on P procs for S steps with N atoms"); peak
resident memory is ru_maxrss from wait4() in GNU time, which starts each
process (for LAMMPS the sum over its MPI ranks). The markdown table goes to
stdout (and --output), progress to stderr.

--mix times a second, dem2d-only workload: sediment grains with hydrate disks
30 times smaller in their pores, compared per particle-step with the
monodisperse fluid at the same mean neighbour count.

Usage: python bench/lammps_compare.py [--quick] [--sizes N ...] [--cutoffs C ...]
       [--threads T ...] [--pairs P] [--min-seconds S] [--output FILE] [--mix]
"""
import argparse
import datetime
import hashlib
import math
import os
import re
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))
from bench import HEADLINE, cpu_flags, kernels_line, lattice, list_entries, machine  # noqa: E402
from bench import SPACING as _BENCH_SPACING  # noqa: E402

# ---------------------------------------------------------------- the system
SIGMA = 1.0                      # m, disk diameter (radius 0.5 m)
RADIUS = SIGMA / 2
SPACING = 1.05                   # lattice spacing / sigma (bench.lattice uses it)
DENSITY = 1000.0                 # kg/m^3
GAMMA = 0.039                    # J/m^2
CORRECTION = 0.8                 # 1/1.25, the free-moving fluid (paper 3.3)
STIFFNESS_FACTOR = 4.0
G = GAMMA * CORRECTION           # J/m^2, as dem2d computes it
K_REP = STIFFNESS_FACTOR * 42.0 * G / SIGMA        # N/m
MASS = DENSITY * math.pi * RADIUS * RADIUS         # kg (unit thickness)
DT = math.sqrt(MASS / K_REP) / 20.0                # s
KINETIC = 2.5 * G * SIGMA        # J, mean kinetic energy per disk at the start
SKIN = 0.3 * SIGMA               # m
TABLE_POINTS = 100000            # LAMMPS table length (file N = pair_style N)
TABLE_RLO = 0.2 * SIGMA          # m; overlaps that deep cost > 50 g sigma
SEED = 1
VALIDATE_STEPS = 100
VALIDATE_EVERY = 10
MIN_STEPS = 100                  # shortest timed run (about 10 neighbour-list builds)
assert SPACING == _BENCH_SPACING

LOOP_TIME = re.compile(r"Loop time of (\S+) on (\d+) procs for (\d+) steps "
                       r"with (\d+) atoms")


def log(msg):
    print(msg, file=sys.stderr, flush=True)


# ------------------------------------------------------------- the pair law
def mie_w(r, cutoff):
    """Pair energy [J] of two disks at centre distance r [m] (numpy), shifted
    to zero at r_cut = cutoff * sigma, zero beyond."""
    r = np.asarray(r, dtype=float)
    s = SIGMA / np.maximum(r, SIGMA)
    w = np.where(r < SIGMA,
                 -G * SIGMA + 0.5 * K_REP * (SIGMA - r)**2,
                 G * SIGMA * (-7.0 * s**6 + 6.0 * s**7))
    sc = 1.0 / cutoff
    w = w - G * SIGMA * (-7.0 * sc**6 + 6.0 * sc**7)
    return np.where(r < cutoff * SIGMA, w, 0.0)


def mie_f(r, cutoff):
    """Pair force -dw/dr [N], repulsive positive.

    r < sigma: k (sigma - r). r >= sigma: with s = sigma / r,
    w = g sigma (-7 s^6 + 6 s^7), ds/dr = -s^2 / sigma, so
    dw/dr = g sigma (-42 s^5 + 42 s^6)(-s^2 / sigma) = 42 g (s^7 - s^8) and
    F = -dw/dr = 42 g s^7 (s - 1) (< 0: attraction). Zero from the cutoff on.
    """
    r = np.asarray(r, dtype=float)
    s = SIGMA / np.maximum(r, SIGMA)
    f = np.where(r < SIGMA, K_REP * (SIGMA - r), 42.0 * G * s**7 * (s - 1.0))
    return np.where(r < cutoff * SIGMA, f, 0.0)


def check_pair_law(cutoff):
    """Check F = -dw/dr by central differences, w(sigma) = -g sigma (+ shift),
    w(r_cut-) = 0, continuity of w and F at sigma, and the project's own
    reference (analysis/dem2d_analysis/mie.py) where it is importable."""
    r = np.concatenate([np.linspace(0.3, 0.999, 500), np.linspace(1.001, cutoff - 1e-3, 2000)]) * SIGMA
    h = 1e-6 * SIGMA
    fd = -(mie_w(r + h, cutoff) - mie_w(r - h, cutoff)) / (2 * h)
    scale = max(K_REP * SIGMA, 42 * G)
    err = np.max(np.abs(fd - mie_f(r, cutoff))) / scale
    assert err < 1e-7, f"pair law: -dw/dr differs from F by {err:.2g} (relative)"
    sc = 1.0 / cutoff
    shift = G * SIGMA * (-7.0 * sc**6 + 6.0 * sc**7)
    assert abs(mie_w(SIGMA, cutoff) - (-G * SIGMA - shift)) < 1e-15
    assert abs(mie_w(SIGMA * (1 - 1e-12), cutoff) - mie_w(SIGMA, cutoff)) < 1e-12 * G
    assert abs(mie_f(SIGMA * (1 - 1e-12), cutoff)) < 1e-9 * G and abs(mie_f(SIGMA, cutoff)) == 0
    assert abs(mie_w(cutoff * SIGMA * (1 - 1e-12), cutoff)) < 1e-12 * G * SIGMA
    try:
        from dem2d_analysis import mie as ref
    except ImportError:
        return
    rw = ref.energy(r, SIGMA, G, STIFFNESS_FACTOR, cutoff, shift=True)
    rf = ref.force(r, SIGMA, G, STIFFNESS_FACTOR, cutoff)
    assert np.max(np.abs(rw - mie_w(r, cutoff))) < 1e-13 * G * SIGMA * 10, "pair law differs from mie.py"
    assert np.max(np.abs(rf - mie_f(r, cutoff))) < 1e-13 * scale * 10, "pair force differs from mie.py"


def table_points(cutoff, n=None, rlo=TABLE_RLO):
    """The r of LAMMPS's linear table: n points evenly spaced in r^2 from rlo
    to rhi = cutoff * sigma, computed as LAMMPS computes them."""
    n = n or TABLE_POINTS
    rhi = cutoff * SIGMA
    innersq = rlo * rlo
    delta = (rhi * rhi - innersq) / (n - 1)
    return np.sqrt(innersq + np.arange(n) * delta), rlo, rhi


def write_table(path, cutoff, n=TABLE_POINTS, rlo=TABLE_RLO):
    """Write the pair_style table file (section MIE); return (rlo, rhi)."""
    n = n or TABLE_POINTS
    r, rlo, rhi = table_points(cutoff, n, rlo)
    r = [float(v) for v in r]
    w = [float(v) for v in mie_w(r, cutoff)]
    f = [float(v) for v in mie_f(r, cutoff)]
    # the last point is r_cut itself, where dem2d has nothing: put the inner
    # limits there (LAMMPS interpolates in [r_{n-2}, r_cut) towards it)
    w[-1] = 0.0
    f[-1] = 42.0 * G * (1 / cutoff)**7 * (1 / cutoff - 1.0)
    with open(path, "w") as out:
        out.write(f"# dem2d Mie 6/7 + overlap spring, g = {G!r} J/m^2, sigma = {SIGMA!r} m, "
                  f"k = {K_REP!r} N/m, cutoff {cutoff!r} sigma, energy shifted to 0 at the cutoff\n\n")
        out.write(f"MIE\nN {n} RSQ {rlo!r} {rhi!r}\n\n")
        for i in range(n):
            out.write(f"{i + 1} {r[i]!r} {w[i]!r} {f[i]!r}\n")
    return rlo, rhi


def table_error(cutoff, n=None, rlo=TABLE_RLO):
    """Largest error of LAMMPS's linear-in-r^2 interpolation of the energy,
    in units of g sigma, over r in [0.8 sigma, r_cut) (for the report)."""
    r_tab, _, rhi = table_points(cutoff, n, rlo)
    rsq_tab, e_tab = r_tab**2, mie_w(r_tab, cutoff)
    e_tab[-1] = 0.0
    r = np.linspace(0.8 * SIGMA, rhi * (1 - 1e-9), 400001)
    e_lin = np.interp(r * r, rsq_tab, e_tab)
    return float(np.max(np.abs(e_lin - mie_w(r, cutoff))) / (G * SIGMA))


# ------------------------------------------------------------------ a case
def velocities(n, seed=SEED):
    """Seeded Gaussian velocities [m/s], zero total momentum, mean kinetic
    energy KINETIC per disk; shape (2, n)."""
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(2, n))
    v -= v.mean(axis=1, keepdims=True)
    v *= math.sqrt(KINETIC * n / (0.5 * MASS * np.sum(v**2)))
    return v


LAMMPS_INPUT = """\
# dem2d comparison: melted Mie fluid, pair law as a linear table
units           si
dimension       2
boundary        p p p
atom_style      atomic
read_data       data.lmp
mass            1 {mass!r}
pair_style      table linear {points}
pair_coeff      1 1 mie.table MIE
neighbor        {skin!r} bin
neigh_modify    every 1 delay 0 check yes
timestep        {dt!r}
fix             1 all nve
fix             2 all enforce2d
compute         ke all ke
thermo_style    custom step c_ke pe
thermo_modify   norm no format float %.17g
thermo          ${{thermo}}
run             ${{steps}}
"""


def write_case(folder, n_target, cutoff):
    """Write one system for both codes into folder; return (n, lx, ly).

    dem2d: particles.csv + dem2d.ini; LAMMPS: data.lmp + mie.table + in.lmp.
    The same positions and velocities (repr, so both read the same doubles).
    """
    x, y, lx, ly = lattice(n_target)
    n = len(x)
    if cutoff * SIGMA + SKIN >= min(lx, ly) / 2:
        raise SystemExit(f"N = {n}: box {lx:.4g} x {ly:.4g} m is too small for cutoff "
                         f"{cutoff} sigma (+ skin): use more particles or a smaller cutoff")
    vx, vy = velocities(n)
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "particles.csv", "w") as f:
        f.write("x,y,radius,material,vx,vy\n")
        for i in range(n):
            f.write(f"{x[i]!r},{y[i]!r},{RADIUS!r},fluid,{float(vx[i])!r},{float(vy[i])!r}\n")
    with open(folder / "dem2d.ini", "w") as f:
        f.write(f"""\
[run]
steps = 1
dt = {DT!r}
seed = {SEED}
skin = {SKIN!r}
threads = 1

[domain]
xmin = 0.0
xmax = {lx!r}
ymin = 0.0
ymax = {ly!r}
periodic_x = true
periodic_y = true

[material.fluid]
density = {DENSITY!r}
gamma = {GAMMA!r}
correction = {CORRECTION!r}
cutoff_factor = {float(cutoff)!r}
stiffness_factor = {STIFFNESS_FACTOR!r}
energy_shift = true

[particles]
file = particles.csv

[output]
dir = out
snapshot_every = 0
log_every = 1000000000
""")
    with open(folder / "data.lmp", "w") as f:
        f.write(f"dem2d comparison: {n} disks, hex lattice {SPACING} sigma\n\n"
                f"{n} atoms\n1 atom types\n\n"
                f"0.0 {lx!r} xlo xhi\n0.0 {ly!r} ylo yhi\n-0.5 0.5 zlo zhi\n\n"
                "Atoms # atomic\n\n")
        for i in range(n):
            f.write(f"{i + 1} 1 {x[i]!r} {y[i]!r} 0.0\n")
        f.write("\nVelocities\n\n")
        for i in range(n):
            f.write(f"{i + 1} {float(vx[i])!r} {float(vy[i])!r} 0.0\n")
    write_table(folder / "mie.table", cutoff)
    (folder / "in.lmp").write_text(LAMMPS_INPUT.format(
        mass=MASS, points=TABLE_POINTS, skin=SKIN, dt=DT))
    return n, lx, ly


# ----------------------------------------------------------------- running
# Peak RSS. On Linux a process's ru_maxrss keeps the high-water mark of the
# memory it had before execve(): a child forked (or vforked) from this Python
# process starts with Python's ~60 MiB and wait4() on it reports at least
# that. So every measured program is started by GNU time, a small C program:
# its own child, forked from it, begins with ~1 MiB, and time writes that
# child's ru_maxrss (from wait4, KiB) to a file. MPI ranks go through
# `sh -c 'exec time -o rss.$RANK ...'` so each rank writes its own file.
TIME = "/usr/bin/time"
RANK_WRAP = 'exec "$0" -f %M -o "rss.$OMPI_COMM_WORLD_RANK" "$@"'


def read_rss(path):
    """Peak RSS in bytes from a GNU time -f %M output file (last line, KiB)."""
    lines = Path(path).read_text().split()
    return int(lines[-1]) * 1024


def spawn(cmd, cwd, env=None):
    """Run cmd in cwd with stdout/stderr to files; return (rc, stdout, stderr)."""
    out_path, err_path = Path(cwd) / "stdout.txt", Path(cwd) / "stderr.txt"
    with open(out_path, "w") as out, open(err_path, "w") as err:
        rc = subprocess.run(cmd, cwd=cwd, stdout=out, stderr=err, env=env).returncode
    return rc, out_path.read_text(), err_path.read_text()


def run_dem2d(binary, case, steps, threads, log_every=None):
    """One dem2d run; dict with seconds, rate, rss (bytes) and, when log_every
    is given, the energy rows {step: (kinetic, potential)}."""
    cmd = [str(binary), "dem2d.ini", "--force", "--set", f"run.steps={steps}",
           "--set", f"run.threads={threads}"]
    if log_every:
        cmd += ["--set", f"output.log_every={log_every}"]
    rss_file = Path(case) / "rss.dem2d"
    rc, _, err = spawn([TIME, "-f", "%M", "-o", str(rss_file)] + cmd, case)
    lines = err.strip().splitlines()
    m = HEADLINE.fullmatch(lines[-1]) if lines else None
    if rc != 0 or not m:
        raise SystemExit(f"dem2d failed (exit {rc}) in {case}:\n{err[-3000:]}")
    res = dict(seconds=float(m.group(3)), rate=float(m.group(4)), rss=read_rss(rss_file),
               n=int(m.group(2)), steps=int(m.group(1)), end_writes=float(m.group(5)),
               kernels=kernels_line(err))
    from dem2d_analysis import io
    e = io.read_energy(str(Path(case) / "out"))
    res["builds"] = int(e["neighbour_builds"][-1])
    if log_every:
        res["energy"] = {int(s): (float(k), float(p))
                         for s, k, p in zip(e["step"], e["kinetic"], e["potential"])}
    return res


def run_lammps(lmp, mpirun, case, steps, procs, thermo):
    """One LAMMPS run under mpirun -np procs; dict like run_dem2d's (rss = sum
    over ranks), with the thermo rows {step: (kinetic, potential)}."""
    case = Path(case)
    for old in case.glob("rss.[0-9]*"):
        old.unlink()
    log_path = case / "log.lammps"
    cmd = mpirun + ["-np", str(procs), "sh", "-c", RANK_WRAP, TIME,
                    lmp, "-in", "in.lmp", "-log", str(log_path), "-screen", "none", "-nocite",
                    "-var", "steps", str(steps), "-var", "thermo", str(thermo)]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    rc, out, err = spawn(cmd, case, env=env)
    text = log_path.read_text() if log_path.exists() else ""
    m = LOOP_TIME.search(text)
    if rc != 0 or not m:
        raise SystemExit(f"LAMMPS failed (exit {rc}) in {case}:\n{(text + out + err)[-3000:]}")
    seconds, nprocs, nsteps, natoms = float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))
    rss = [read_rss(p) for p in case.glob("rss.[0-9]*")]
    if len(rss) != nprocs:
        raise SystemExit(f"LAMMPS: peak RSS of {len(rss)} ranks found, expected {nprocs}")
    energy, on = {}, False
    for line in text.splitlines():
        words = line.split()
        if words[:1] == ["Step"]:
            on = True
            continue
        if on and line.startswith("Loop time"):
            break
        if on and len(words) == 3:
            energy[int(words[0])] = (float(words[1]), float(words[2]))
    b = re.search(r"Neighbor list builds = (\d+)", text)
    return dict(seconds=seconds, rate=natoms * nsteps / seconds, rss=sum(rss),
                n=natoms, steps=nsteps, energy=energy, builds=int(b.group(1)) if b else -1)


def lammps_version(lmp):
    out = subprocess.run([lmp, "-h"], capture_output=True, text=True).stdout
    m = re.search(r"Simulator - (.+)", out)
    return m.group(1).strip() if m else "unknown"


def dem2d_version(binary):
    p = subprocess.run([str(binary), "--version"], capture_output=True, text=True)
    return (p.stdout or p.stderr).strip().splitlines()[0] if (p.stdout or p.stderr) else "unknown"


def git_state():
    try:
        head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--", "src", "include"],
                               capture_output=True, text=True).stdout.strip()
        return head + (" with uncommitted changes in src/ include/" if dirty else "")
    except OSError:
        return "unknown"


# -------------------------------------------------------------- validation
def validate(binary, lmp, mpirun, case, threads, tol):
    """100 steps of both, energies every 10 steps; return (worst relative
    difference, step-0 difference, the two run results). Exits on failure."""
    d = run_dem2d(binary, case, VALIDATE_STEPS, threads, log_every=VALIDATE_EVERY)
    lm = run_lammps(lmp, mpirun, case, VALIDATE_STEPS, threads, VALIDATE_EVERY)
    steps = list(range(0, VALIDATE_STEPS + 1, VALIDATE_EVERY))
    worst, rows = 0.0, []
    for s in steps:
        if s not in d["energy"] or s not in lm["energy"]:
            raise SystemExit(f"validation: step {s} missing (dem2d {sorted(d['energy'])}, "
                             f"LAMMPS {sorted(lm['energy'])})")
        (kd, pd), (kl, pl) = d["energy"][s], lm["energy"][s]
        dk, dp = abs(kd - kl) / abs(pd), abs(pd - pl) / abs(pd)
        rows.append((s, kd, kl, pd, pl, dk, dp))
        worst = max(worst, dk, dp)
    if not worst <= tol:
        lines = "\n".join(f"  step {s:4d}: kinetic {kd:.12g} vs {kl:.12g} ({dk:.2e}), "
                          f"potential {pd:.12g} vs {pl:.12g} ({dp:.2e})"
                          for s, kd, kl, pd, pl, dk, dp in rows)
        raise SystemExit(f"VALIDATION FAILED in {case}: dem2d and LAMMPS energies differ by "
                         f"{worst:.3g} relative to |potential| (tolerance {tol:g}):\n{lines}")
    step0 = max(rows[0][5], rows[0][6])
    return worst, step0, d, lm


# ------------------------------------------------------------------ timing
def time_pairs(binary, lmp, mpirun, case, n, threads, pairs, min_seconds, val_d, val_l):
    """Calibrate one step count for both codes, then run A B A B ...;
    return (steps, [dem2d results], [LAMMPS results])."""
    # calibration: the 100-step validation runs when they lasted long enough
    # (large N), else one run of each of about min(1 s, min_seconds / 3)
    if min(val_d["seconds"], val_l["seconds"]) >= min(1.0, min_seconds / 3):
        calib, cd, cl = VALIDATE_STEPS, val_d, val_l
    else:
        calib = max(20, math.ceil(min(1.0, min_seconds / 3) * min(val_d["rate"], val_l["rate"]) / n))
        cd = run_dem2d(binary, case, calib, threads)
        cl = run_lammps(lmp, mpirun, case, calib, threads, calib)
    # one step count for both (the same stretch of the trajectory), at least
    # MIN_STEPS so that a run holds several neighbour-list builds
    steps = max(MIN_STEPS, math.ceil(1.25 * min_seconds * max(cd["rate"], cl["rate"]) / n))
    log(f"    calibration: {calib} steps: dem2d {cd['rate']:.4g}, LAMMPS {cl['rate']:.4g} "
        f"atom-steps/s -> {steps} steps per run")
    res_d, res_l, tries = [], [], 0
    while len(res_d) < pairs:
        d = run_dem2d(binary, case, steps, threads)
        lm = run_lammps(lmp, mpirun, case, steps, threads, steps)
        short = min(d["seconds"], lm["seconds"])
        if short < min_seconds and tries < 5:
            tries += 1
            old, steps = steps, math.ceil(steps * 1.25 * min_seconds / short)
            log(f"    a run took {short:.2f} s < {min_seconds} s: {old} -> {steps} steps, pair redone")
            continue
        res_d.append(d)
        res_l.append(lm)
        log(f"    pair {len(res_d)}/{pairs}: dem2d {d['rate']:.4g} atom-steps/s ({d['seconds']:.2f} s, "
            f"{d['rss'] / 2**20:.1f} MiB, {d['builds']} list builds), LAMMPS {lm['rate']:.4g} "
            f"({lm['seconds']:.2f} s, {lm['rss'] / 2**20:.1f} MiB, {lm['builds']} builds), "
            f"ratio {d['rate'] / lm['rate']:.3f}")
    return steps, res_d, res_l


def neighbours_fluid(cutoff):
    """Mean number of neighbour-list entries per disk (pairs with
    r < cutoff sigma + skin, both sides) in a uniform fluid of the lattice's
    number density."""
    rho = 1.0 / (SPACING**2 * math.sqrt(3) / 2 * SIGMA**2)
    return math.pi * (cutoff * SIGMA + SKIN)**2 * rho - 1


def benchmark(args, binary, workdir):
    rows, checks = [], []
    for n_target in args.sizes:
        for cutoff in args.cutoffs:
            check_pair_law(cutoff)
            case = workdir / f"n{n_target}_c{cutoff:g}"
            n, lx, ly = write_case(case, n_target, cutoff)
            log(f"N = {n}, cutoff {cutoff:g} sigma: box {lx:.4g} x {ly:.4g} m, dt {DT:.6g} s, "
                f"table interpolation error <= {table_error(cutoff):.2g} g sigma per pair")
            for threads in args.threads:
                worst, step0, vd, vl = validate(binary, args.lmp, args.mpirun, case, threads, args.tolerance)
                log(f"  threads {threads}: validation passed: energies agree to {worst:.2e} of |potential| "
                    f"over {VALIDATE_STEPS} steps ({step0:.2e} at step 0)")
                checks.append((n, cutoff, threads, worst, step0))
                steps, rd, rl = time_pairs(binary, args.lmp, args.mpirun, case, n, threads,
                                           args.pairs, args.min_seconds, vd, vl)
                rows.append(dict(n=n, cutoff=cutoff, threads=threads, steps=steps, kernels=rd[0]["kernels"],
                                 dem2d=[r["rate"] for r in rd], lammps=[r["rate"] for r in rl],
                                 ratio=[a["rate"] / b["rate"] for a, b in zip(rd, rl)],
                                 rss_d=max(r["rss"] for r in rd), rss_l=max(r["rss"] for r in rl),
                                 end_writes=statistics.median(r["end_writes"] for r in rd)))
            if not args.keep:
                shutil.rmtree(case, ignore_errors=True)
    return rows, checks


def fmt_table(rows):
    lines = ["| N | cutoff (sigma) | threads | steps | dem2d min | dem2d median | LAMMPS min | "
             "LAMMPS median | ratio min | ratio median | dem2d B/particle | LAMMPS B/particle | "
             "dem2d MiB | LAMMPS MiB | dem2d end writes (s) |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(
            f"| {r['n']} | {r['cutoff']:g} | {r['threads']} | {r['steps']} | "
            f"{min(r['dem2d']):.4g} | {statistics.median(r['dem2d']):.4g} | "
            f"{min(r['lammps']):.4g} | {statistics.median(r['lammps']):.4g} | "
            f"{min(r['ratio']):.3f} | {statistics.median(r['ratio']):.3f} | "
            f"{r['rss_d'] / r['n']:.0f} | {r['rss_l'] / r['n']:.0f} | "
            f"{r['rss_d'] / 2**20:.1f} | {r['rss_l'] / 2**20:.1f} | {r['end_writes']:.3f} |")
    return lines


def loadavg():
    try:
        with open("/proc/loadavg") as f:
            return " ".join(f.read().split()[:3])
    except OSError:
        return "unknown"


def report(args, binary, rows, checks, mix_rows, command, load0):
    model, cores = machine()
    when = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    out = [f"## dem2d against LAMMPS{' (smoke run: --quick)' if args.quick else ''}", "",
           f"- date: {when}",
           f"- machine: {model}, {cores} logical cores, flags {cpu_flags()}; load average (1, 5, 15 min) "
           f"{load0} at the start, {loadavg()} at the end",
           f"- dem2d kernels: {', '.join(sorted({r['kernels'] for r in rows + mix_rows if 'kernels' in r})) or 'none run'}",
           f"- dem2d: {dem2d_version(binary)}, git {git_state()}, binary sha256 {sha256(binary)[:12]}",
           f"- LAMMPS: {lammps_version(args.lmp)} ({args.lmp}, `{' '.join(args.mpirun)} -np T`), "
           f"`pair_style table linear {TABLE_POINTS}` (RSQ, {TABLE_RLO:g} to cutoff x sigma)",
           f"- command: `{command}`", ""]
    if rows:
        out += [f"Melted Mie fluid: sigma = {SIGMA:g} m, density {DENSITY:g} kg/m^3, g = gamma x correction = "
                f"{GAMMA:g} x {CORRECTION:g} J/m^2, k = {K_REP:.5g} N/m, energy shift on; hex lattice "
                f"{SPACING} sigma, periodic box; start kinetic energy {KINETIC / (G * SIGMA):g} g sigma per disk; "
                f"dt = sqrt(m/k)/20 = {DT:.5g} s; skin {SKIN:g} sigma. Rates in atom-steps/s of the step loop "
                f"(dem2d's from its first step to the end of its last: its end-of-run log row, snapshot and "
                f"checkpoint are timed apart, in the last column, as LAMMPS's loop time leaves out what "
                f"follows `run`), "
                f"min and median over {args.pairs} alternating pair(s) (dem2d, then LAMMPS) of runs >= "
                f"{args.min_seconds:g} s; ratio = dem2d / LAMMPS per pair; memory = peak RSS "
                f"(LAMMPS: sum over ranks), nothing subtracted.", ""]
        out += fmt_table(rows)
        out += ["", "Validation (100 steps, energies every 10; largest |difference| / |potential| "
                "of kinetic and potential; step 0 alone is the table interpolation error):", ""]
        out += ["| N | cutoff | threads | max over steps 0-100 | step 0 |", "|---:|---:|---:|---:|---:|"]
        out += [f"| {n} | {c:g} | {t} | {w:.2e} | {s0:.2e} |" for n, c, t, w, s0 in checks]
    if mix_rows:
        out += ["", *mix_table(mix_rows)]
    return "\n".join(out) + "\n"


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        h.update(f.read())
    return h.hexdigest()


# ------------------------------------------------------------ --mix workload
GRAIN_DENSITY = 2650.0           # kg/m^3 (quartz)
GRAIN_RADIUS = (0.4, 0.6)        # m
GRAIN_FRACTION = 0.50            # area fraction of grains (random fill)
GRAIN_KN = 1.0e5                 # N/m per disk (softer than quartz so dt stays that of the hydrate)
GRAIN_KS = 0.5e5                 # N/m per disk
GRAIN_FRICTION = 0.3
HYDRATE_RATIO = 30.0             # grain radius / hydrate radius
HYDRATE_DENSITY = 920.0          # kg/m^3
HYDRATE_GAMMA = 0.078            # J/m^2 (2D value, docs/model.md §13)
HYDRATE_CUTOFF = 3.0
HYDRATE_PORE_FRACTION = 0.30     # area fraction of the pore space given to hydrate


def write_mix(folder, n_target):
    """Grains + hydrate config built by dem2d's random generators; return
    (expected N, n_grains, n_hydrate, lx, dt)."""
    rg = sum(GRAIN_RADIUS) / 2
    rh = rg / HYDRATE_RATIO
    a_g = math.pi * (GRAIN_RADIUS[0]**2 + GRAIN_RADIUS[0] * GRAIN_RADIUS[1] + GRAIN_RADIUS[1]**2) / 3
    a_h = math.pi * rh * rh
    # per unit area: grains GRAIN_FRACTION / a_g, hydrate (1 - f) * pore / a_h
    ng_per_area = GRAIN_FRACTION / a_g
    nh_per_area = (1 - GRAIN_FRACTION) * HYDRATE_PORE_FRACTION / a_h
    area = n_target / (ng_per_area + nh_per_area)
    lx = math.sqrt(area)
    n_g = max(2, round(ng_per_area * area))
    n_h = max(2, round(nh_per_area * area))
    g_h = HYDRATE_GAMMA * CORRECTION
    k_h = STIFFNESS_FACTOR * 42 * g_h / (2 * rh)
    m_h = HYDRATE_DENSITY * math.pi * rh * rh
    m_g = GRAIN_DENSITY * math.pi * GRAIN_RADIUS[0]**2
    dt = min(math.sqrt(m_h / k_h), math.sqrt(m_g / (GRAIN_KN / 2))) / 20
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "dem2d.ini").write_text(f"""\
[run]
steps = 1
dt = {dt!r}
seed = {SEED}
threads = 1
; a hydrate disk squeezed between grains sinks deeper than its radius into
; them: the grain-hydrate law is the soft repulsive spring of the hydrate's
; own stiffness. This run measures speed, so the blow-up check is off.
max_overlap = 0

[domain]
xmin = 0.0
xmax = {lx!r}
ymin = 0.0
ymax = {lx!r}
periodic_x = true
periodic_y = true

[material.grain]
density = {GRAIN_DENSITY!r}
attraction = false
kn = {GRAIN_KN!r}
ks = {GRAIN_KS!r}
friction = {GRAIN_FRICTION!r}

[material.hydrate]
density = {HYDRATE_DENSITY!r}
gamma = {HYDRATE_GAMMA!r}
correction = {CORRECTION!r}
cutoff_factor = {HYDRATE_CUTOFF!r}
energy_shift = true

[particles.grains]
generator = random
material = grain
radius_min = {GRAIN_RADIUS[0]!r}
radius_max = {GRAIN_RADIUS[1]!r}
count = {n_g}
; an area fraction of 0.5 is near the jamming of a random fill: many tries
max_attempts = 1000000
kinetic_energy = {0.1 * KINETIC!r}

[particles.hydrate]
generator = random
material = hydrate
radius_min = {0.95 * rh!r}
radius_max = {1.05 * rh!r}
count = {n_h}
kinetic_energy = {2.5 * g_h * 2 * rh!r}

[output]
dir = out
snapshot_every = 0
log_every = 1000000000
""")
    return n_g + n_h, n_g, n_h, lx, dt


def mix_neighbours(case):
    """Mean neighbour-list entries per particle (both sides) in the step-0
    snapshot of a mix (or fluid) run: pairs closer than their law's range
    (Mie: cutoff x sigma_ij; repulsive/contact: sigma_ij) plus the skin."""
    from dem2d_analysis import io
    snaps = io.list_snapshots(str(Path(case) / "out"))
    snap = io.read_snapshot(snaps[0])
    cfg = io.read_config(str(Path(case) / "out"))
    p = snap.particles
    lx = float(cfg["domain"]["xmax"]) - float(cfg["domain"]["xmin"])
    ly = float(cfg["domain"]["ymax"]) - float(cfg["domain"]["ymin"])
    x = np.mod(np.stack([p["x"] - float(cfg["domain"]["xmin"]), p["y"] - float(cfg["domain"]["ymin"])], 1),
               [lx, ly])
    x = np.where(x >= [lx, ly], 0.0, x)          # mod can round up to the box side
    names = snap.materials["name"]
    attract = np.array([cfg[f"material.{nm}"].get("attraction", "true").strip() == "true" for nm in names])
    cut = np.array([float(cfg[f"material.{nm}"].get("cutoff_factor", "6")) if a else 1.0
                    for nm, a in zip(names, attract)])
    skin_s = cfg["run"].get("skin", "auto").strip()
    radius, mat = p["radius"], p["material"].astype(int)
    skin = 0.3 * 2 * radius.min() if skin_s == "auto" else float(skin_s)
    return list_entries(x, np.array([lx, ly]), radius, mat, attract, cut, skin)


def mix(args, binary, workdir):
    """dem2d only: grains + hydrate, then the fluid at the same mean neighbour count."""
    rows = []
    for n_target in args.mix_sizes:
        case = workdir / f"mix{n_target}"
        n_exp, n_g, n_h, lx, dt = write_mix(case, n_target)
        log(f"mix N ~ {n_exp} ({n_g} grains, {n_h} hydrate disks of 1/{HYDRATE_RATIO:g} the radius), "
            f"box {lx:.4g} m, dt {dt:.4g} s")
        for threads in args.threads:
            first = run_dem2d(binary, case, 20, threads)
            nb = mix_neighbours(case)
            steps = max(MIN_STEPS, math.ceil(1.25 * args.min_seconds * first["rate"] / first["n"]))
            runs = [run_dem2d(binary, case, steps, threads) for _ in range(args.pairs)]
            rates = [r["rate"] for r in runs]
            # the monodisperse fluid with the same neighbour count
            c_eq = max(1.05, (math.sqrt((nb + 1) / (math.pi / (SPACING**2 * math.sqrt(3) / 2))) - SKIN) / SIGMA)
            fcase = workdir / f"mixfluid{n_target}"
            try:
                n_f, _, _ = write_case(fcase, first["n"], c_eq)
            except SystemExit as e:
                log(f"  fluid at cutoff {c_eq:.3g}: {e}")
                continue
            ffirst = run_dem2d(binary, fcase, 20, threads)
            nb_f = mix_neighbours(fcase)
            fsteps = max(MIN_STEPS, math.ceil(1.25 * args.min_seconds * ffirst["rate"] / n_f))
            fruns = [run_dem2d(binary, fcase, fsteps, threads) for _ in range(args.pairs)]
            frates = [r["rate"] for r in fruns]
            rows.append(dict(n=first["n"], threads=threads, kernels=runs[0]["kernels"], nb=nb, rates=rates,
                             steps=steps,
                             n_f=n_f, c_eq=c_eq, nb_f=nb_f, frates=frates,
                             per_build=steps / max(1, runs[0]["builds"] - 1),
                             fper_build=fsteps / max(1, fruns[0]["builds"] - 1)))
            log(f"  threads {threads}: mix {statistics.median(rates):.4g} particle-steps/s, "
                f"{nb:.1f} neighbours; fluid cutoff {c_eq:.3g} ({nb_f:.1f} neighbours) "
                f"{statistics.median(frates):.4g}")
            if not args.keep:
                shutil.rmtree(fcase, ignore_errors=True)
        if not args.keep:
            shutil.rmtree(case, ignore_errors=True)
    return rows


def mix_table(rows):
    lines = [f"Mixed workload (dem2d only): grains (radius {GRAIN_RADIUS[0]:g}-{GRAIN_RADIUS[1]:g} m, "
             f"area fraction {GRAIN_FRACTION:g}, kn {GRAIN_KN:g} N/m, ks {GRAIN_KS:g} N/m, friction "
             f"{GRAIN_FRICTION:g}, no attraction) with hydrate disks {HYDRATE_RATIO:g} times smaller "
             f"filling {HYDRATE_PORE_FRACTION:g} of the pore area (Mie, cutoff {HYDRATE_CUTOFF:g}); "
             "compared with the monodisperse fluid whose cutoff gives the same mean neighbour count "
             "(neighbour-list entries per particle: pairs within range + skin). ns per particle-step "
             "from the median rate.", "",
             "| N | threads | neighbours | steps per list build | particle-steps/s min | median | "
             "ns/particle-step | fluid cutoff | fluid neighbours | fluid steps per build | fluid median | "
             "fluid ns/particle-step | mix / fluid cost |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        med, fmed = statistics.median(r["rates"]), statistics.median(r["frates"])
        lines.append(f"| {r['n']} | {r['threads']} | {r['nb']:.1f} | {r['per_build']:.1f} | "
                     f"{min(r['rates']):.4g} | {med:.4g} | "
                     f"{1e9 / med:.1f} | {r['c_eq']:.3g} | {r['nb_f']:.1f} | {r['fper_build']:.1f} | {fmed:.4g} | "
                     f"{1e9 / fmed:.1f} | {fmed / med:.2f} |")
    return lines


# -------------------------------------------------------------------- main
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--binary", type=Path, default=REPO / "build" / "dem2d")
    ap.add_argument("--lmp", default=shutil.which("lmp") or "/usr/bin/lmp")
    ap.add_argument("--mpirun", default="mpirun --allow-run-as-root --oversubscribe",
                    help="MPI launcher, without -np (default: %(default)s)")
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000, 1000000],
                    help="target particle counts (a hex lattice gets close) (default: %(default)s)")
    ap.add_argument("--cutoffs", type=float, nargs="+", default=[6.0, 3.0],
                    help="cutoff_factor values (sigma) (default: %(default)s)")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2],
                    help="dem2d run.threads = LAMMPS MPI ranks (default: %(default)s)")
    ap.add_argument("--pairs", type=int, default=3,
                    help="alternating dem2d/LAMMPS run pairs (default: %(default)s)")
    ap.add_argument("--min-seconds", type=float, default=3.0,
                    help="shortest loop time of a timed run (default: %(default)s)")
    ap.add_argument("--tolerance", type=float, default=1e-6,
                    help="largest energy difference / |potential| in validation (default 1e-6)")
    ap.add_argument("--table-points", type=int, default=TABLE_POINTS,
                    help="length of LAMMPS's pair table (default %(default)s)")
    ap.add_argument("--output", type=Path, help="also write the markdown here")
    ap.add_argument("--quick", action="store_true",
                    help="smoke run: sizes 1000 10000, 1 pair, 1 s (overrides those options)")
    ap.add_argument("--mix", action="store_true", help="also time the grains + hydrate workload (dem2d only)")
    ap.add_argument("--mix-only", action="store_true", help="only the grains + hydrate workload")
    ap.add_argument("--mix-sizes", type=int, nargs="+", default=None,
                    help="sizes of the mix (default: --sizes)")
    ap.add_argument("--simd", choices=["portable", "avx2", "avx512"],
                    help="force dem2d's kernel set (DEM2D_SIMD) instead of the best this processor runs")
    ap.add_argument("--workdir", type=Path, help="keep the cases here (default: a temporary folder)")
    ap.add_argument("--keep", action="store_true", help="keep the case folders (with --workdir)")
    args = ap.parse_args(argv)
    globals()["TABLE_POINTS"] = args.table_points
    if args.quick:
        args.sizes, args.pairs, args.min_seconds = [1000, 10000], 1, 1.0
    if args.mix_sizes is None:
        args.mix_sizes = args.sizes
    args.mpirun = shlex.split(args.mpirun)
    if args.simd:
        os.environ["DEM2D_SIMD"] = args.simd  # the dem2d runs inherit it (LAMMPS ignores it)
    else:
        os.environ.pop("DEM2D_SIMD", None)
    if not args.binary.is_file():
        ap.error(f"{args.binary} not found: build dem2d first (ninja -C build)")
    if not os.access(TIME, os.X_OK):
        ap.error(f"{TIME} (GNU time, Debian package time) is needed for the peak memory")
    if not shutil.which(args.lmp):
        ap.error(f"LAMMPS {args.lmp} not found (--lmp)")
    if args.pairs < 1 or args.min_seconds <= 0 or min(args.threads) < 1:
        ap.error("--pairs and --threads must be >= 1 and --min-seconds > 0")
    command = " ".join(shlex.quote(a) for a in
                       [os.path.relpath(sys.executable, REPO) if sys.executable.startswith(str(REPO))
                        else sys.executable, os.path.relpath(__file__, REPO)] + sys.argv[1:])

    tmp = None
    if args.workdir:
        workdir = args.workdir.resolve()
        workdir.mkdir(parents=True, exist_ok=True)
    else:
        tmp = tempfile.TemporaryDirectory(prefix="dem2d-lammps-")
        workdir = Path(tmp.name)
    try:
        # a private copy, so that a rebuild during the benchmark changes nothing
        binary = workdir / "dem2d"
        shutil.copy2(args.binary, binary)
        log(f"dem2d {dem2d_version(binary)} (sha256 {sha256(binary)[:12]}), LAMMPS "
            f"{lammps_version(args.lmp)}; work in {workdir}")
        load0 = loadavg()
        if float(load0.split()[0]) > 0.5:
            log(f"WARNING: load average {load0}: the machine is busy, the timings will be disturbed")
        rows, checks = ([], []) if args.mix_only else benchmark(args, binary, workdir)
        if args.output and rows:
            # the comparison is kept even if the mix fails
            args.output.write_text(report(args, binary, rows, checks, [], command, load0))
        mix_rows = mix(args, binary, workdir) if (args.mix or args.mix_only) else []
        text = report(args, binary, rows, checks, mix_rows, command, load0)
    finally:
        if tmp:
            tmp.cleanup()
    print(text, end="")
    if args.output:
        args.output.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
