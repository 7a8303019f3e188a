"""A few numbers that describe a dem2d run, from its energy.csv.

Command line: ``python -m dem2d_analysis.summary DIR`` prints them in a few
lines (``make run`` shows this after the headline run).
"""
import sys

import numpy as np

from . import io


def summarize(run_dir):
    """Summary of the energy log of ``run_dir`` as a dict.

    Keys:
        n_particles     particles at the last logged step
        steps           last logged step
        time            simulated time at the last logged step [s]
        log_rows        number of logged steps
        energy_drift    max |total - total[0]| / |potential[0]| over the log;
                        relative to |total[0]| where potential[0] is zero,
                        nan where both are zero
        momentum        (px, py) at the last logged step [kg m/s]
        mean_kinetic_per_particle
                        mean over the log of kinetic / n_particles [J]
    Raises ValueError when energy.csv is missing or empty.
    """
    e = io.read_energy(run_dir)
    dev = float(np.max(np.abs(e["total"] - e["total"][0])))
    scale = abs(float(e["potential"][0])) or abs(float(e["total"][0]))
    drift = dev / scale if scale > 0 else (0.0 if dev == 0 else float("nan"))
    n = e["n_particles"].astype(float)
    per = np.divide(e["kinetic"], n, out=np.zeros(len(e)), where=n > 0)
    return {"n_particles": int(e["n_particles"][-1]),
            "steps": int(e["step"][-1]),
            "time": float(e["time"][-1]),
            "log_rows": int(len(e)),
            "energy_drift": drift,
            "momentum": (float(e["px"][-1]), float(e["py"][-1])),
            "mean_kinetic_per_particle": float(np.mean(per))}


def format_summary(s):
    """The summary dict as a few readable lines (str)."""
    px, py = s["momentum"]
    return "\n".join([
        f"particles: {s['n_particles']}, steps: {s['steps']}, "
        f"simulated time: {s['time']:.6g} s ({s['log_rows']} log rows)",
        f"energy drift: max|E - E0| / |U0| = {s['energy_drift']:.3e}",
        f"final momentum: px = {px:.3e}, py = {py:.3e} kg m/s",
        f"mean kinetic energy per particle: "
        f"{s['mean_kinetic_per_particle']:.6g} J",
    ])


def main(argv=None):
    """Command line: print the summary of one run directory."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or argv[0].startswith("-"):
        print("usage: python -m dem2d_analysis.summary RUN_DIR", file=sys.stderr)
        return 2
    try:
        s = summarize(argv[0])
    except ValueError as e:
        print(f"summary: {e}", file=sys.stderr)
        return 1
    print(f"run: {argv[0]}")
    print(format_summary(s))
    return 0


if __name__ == "__main__":
    sys.exit(main())
