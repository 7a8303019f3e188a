"""Sample-scale growth benchmark of dem2d: hydrate grown in many pores of a silt sample past 10^5 disks.

The system. bench_growth.py's silt pore (61 fixed grains of radius 20 um
around one pore, three hydrate seeds in it, growth to 0.3 of the pore's
area) tiled --tile x --tile times side by side in one periodic box: a
sample with that many pores, each with three seeds of radii of their own,
the target area that many times one pore's. With --tile 4 (16 pores) the
hydrate ends at about 16 x 6561 disks, above 10^5.

How it is timed. One whole run from step 0 for --steps steps (growth
included, to past the step at which it stops), on each thread count of
--threads, the counts alternating for --repeats rounds: dem2d's own rate of
its step loop (the particle count of each step, summed, per second) and
its wall time. The memory is the run's peak resident memory
(summary.json's peak_memory_bytes) over its final disk count, beside
bench.py's melted fluid at the same count, run for a few steps on one
thread. The report gives the CPU, its flags, the build and the date;
progress goes to stderr.

Usage: python bench/bench_sample.py [--tile 4] [--steps 2600] [--threads 1 2]
           [--repeats 3] [--binary build/dem2d] [--workdir DIR] [--json]
"""
import argparse
import datetime
import json
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench import REPO, machine, run_dem2d, write_case as write_fluid  # noqa: E402
from bench_growth import build_line, cpu_flags, log, pore_case  # noqa: E402
from dem2d_analysis import io  # noqa: E402


def summary(run):
    with open(run / "summary.json", encoding="utf-8") as f:
        return json.load(f)


def grow(binary, case, steps, threads):
    """One timed run of the sample: (particle-steps/s, wall seconds of the
    step loop, final count, the step growth stopped at, peak bytes, kernels)."""
    m = run_dem2d(binary, case["config"].parent,
                  [case["config"].name, "-o", "out", "--force", "--set", f"run.steps={steps}",
                   "--set", f"run.threads={threads}", "--set", "output.log_every=10"])
    run = case["config"].parent / "out"
    e = io.read_energy(run)
    reached = [int(s) for s, a in zip(e["step"], e["growth_area"]) if a >= case["target"]]
    s = summary(run)
    return dict(rate=float(m.group(4)), seconds=float(m.group(3)), n=int(e["n_particles"][-1]),
                stop=reached[0] if reached else None, peak=float(s["peak_memory_bytes"]), kernels=s["kernels"])


def fluid_memory(binary, folder, n):
    """bench.py's fluid of about n disks, 20 steps on one thread: (its count, peak bytes)."""
    folder.mkdir(parents=True, exist_ok=True)
    config, count = write_fluid(folder, n)
    run_dem2d(binary, folder, [config.name, "--force", "--set", "run.steps=20", "--set", "run.threads=1"])
    return count, float(summary(folder / "out")["peak_memory_bytes"])


def bench_sample(binary, workdir, args):
    case = pore_case(workdir / "case", tile=args.tile)
    log(f"silt sample: {args.tile}x{args.tile} pores, {case['n_grains']} fixed grains, "
        f"{len(case['seed_radii'])} seeds; target {case['target']:.4g} m^2")
    runs = {t: [] for t in args.threads}
    for r in range(args.repeats):
        for t in args.threads:
            g = grow(binary, case, args.steps, t)
            runs[t].append(g)
            log(f"  round {r + 1}, {t} thread(s): {g['rate']:.4g} particle-steps/s, {g['seconds']:.3g} s, "
                f"N {g['n']}, growth stopped at step {g['stop']}")
    first = runs[args.threads[0]][0]
    if any(g["n"] != first["n"] or g["stop"] != first["stop"] for gs in runs.values() for g in gs):
        raise RuntimeError("the runs did not end alike: " + repr({t: [(g["n"], g["stop"]) for g in gs]
                                                                   for t, gs in runs.items()}))
    fn, fpeak = fluid_memory(binary, workdir / "fluid", first["n"])
    rows = []
    for t, gs in runs.items():
        rows.append(dict(threads=t, rate=statistics.median(g["rate"] for g in gs),
                         seconds=statistics.median(g["seconds"] for g in gs),
                         seconds_all=[g["seconds"] for g in gs],
                         bytes_per_disk=statistics.median(g["peak"] for g in gs) / first["n"]))
    base = rows[0]["seconds"]
    for row in rows:
        row["speedup"] = base / row["seconds"]
    return dict(case=case, n=first["n"], stop=first["stop"], kernels=first["kernels"], rows=rows,
                fluid_n=fn, fluid_bytes_per_disk=fpeak / fn)


def report(res, binary, args):
    cpu, cores = machine()
    c = res["case"]
    lines = [f"dem2d sample-scale growth benchmark, {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC",
             f"machine: {cpu}, {cores} logical cores, {cpu_flags()}; {build_line(binary)}; kernels {res['kernels']}",
             f"silt sample: {args.tile} x {args.tile} pores of bench_growth.py, {c['n_grains']} fixed grains, "
             f"{len(c['seed_radii'])} hydrate seeds, growth to {c['target']:.4g} m^2 (0.3 of each pore): it stops "
             f"at step {res['stop']} with {res['n']} disks; {args.steps} steps from step 0, medians of "
             f"{args.repeats} alternating rounds.", "",
             "| threads | particle-steps/s | step loop s | all tries s | speed-up | bytes per disk |",
             "|---:|---:|---:|---|---:|---:|"]
    for r in res["rows"]:
        lines.append(f"| {r['threads']} | {r['rate']:.4g} | {r['seconds']:.3g} | "
                     f"{', '.join(f'{s:.3g}' for s in r['seconds_all'])} | {r['speedup']:.2f} | "
                     f"{r['bytes_per_disk']:.0f} |")
    lines += ["", f"bench.py's fluid of {res['fluid_n']} disks (20 steps, one thread): "
              f"{res['fluid_bytes_per_disk']:.0f} bytes per disk (peak resident memory over the count)."]
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--binary", type=Path, default=REPO / "build" / "dem2d")
    ap.add_argument("--tile", type=int, default=4, help="pores along each side (default 4: 16 pores)")
    ap.add_argument("--steps", type=int, default=2600, help="steps from step 0 (default 2600)")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--workdir", type=Path, help="keep the runs here (default: a temporary folder)")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON on stdout")
    args = ap.parse_args(argv)
    if args.tile < 1 or args.steps < 1 or args.repeats < 1 or min(args.threads) < 1:
        ap.error("--tile, --steps, --repeats and --threads must be >= 1")
    with tempfile.TemporaryDirectory() as tmp:
        workdir = args.workdir or Path(tmp)
        res = bench_sample(args.binary.resolve(), workdir, args)
        text = report(res, args.binary, args)
    if args.json:
        sys.stderr.write(text)
        out = {k: res[k] for k in ("n", "stop", "kernels", "rows", "fluid_n", "fluid_bytes_per_disk")}
        print(json.dumps(out, indent=1))
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
