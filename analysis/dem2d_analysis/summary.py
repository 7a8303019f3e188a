"""A few numbers that describe a dem2d run, from its energy.csv.

Command line: ``python -m dem2d_analysis.summary DIR`` prints them in a few
lines.
"""
import sys

import numpy as np

from . import io


#: What a growth run's balance drift is. Growth's energy is booked
#: (work_growth) to rounding, but the half-kick after a radius change uses
#: the forces of the old radii: an error first order in dt, about 1 % of
#: the booked work on the shipped silt pore (docs/model.md, "Growth's energy").
GROWTH_DRIFT = ("growth ran: work_growth books its energy; the drift left is the integrator's error of radius "
                "changes, first order in dt (about 1 % of |work_growth| on the silt pore at dt_safety 0.8; "
                "halve dt_safety to halve it)")
#: a growth run whose drift exceeds this share of its |work_growth| is not
#: explained by that error, and its note says so
GROWTH_DRIFT_EXPECTED = 0.05


def summarize(run_dir):
    """Summary of the energy log of ``run_dir`` as a dict.

    Keys:
        n_particles     particles at the last logged step
        steps           last logged step
        time            simulated time at the last logged step [s]
        log_rows        number of logged steps
        balance_error   max |balance - balance[0]| over the log [J]: the
                        energy the integrator lost or made, the rest being
                        booked (dissipated, removed, work of walls and probes)
        exchanged       the most energy booked by the accounts at a logged
                        step: the sum of the accounts that left the system
                        (role out) and of the magnitudes of those put in
                        (role in) [J], from energy_columns.csv
        balance_drift   balance_error relative to ``exchanged`` when energy
                        was exchanged, else to |potential[0]| (a conservative
                        run; to |total[0]| where potential[0] is zero), nan
                        when the scale is zero and the error is not
        drift_scale     "exchanged" or "potential" or "total": what
                        balance_drift is relative to
        momentum        (px, py) at the last logged step [kg m/s]
        mean_kinetic_per_particle
                        mean over the log of kinetic / n_particles [J]
        kernels         the instruction set of the pair kernels (portable,
                        avx2, avx512) from the last snapshot, None without one
        drift_note      why the balance drifts where a run's own physics
                        makes it (growth: see GROWTH_DRIFT), else None
    Raises ValueError when energy.csv or energy_columns.csv is missing or
    empty.
    """
    e = io.read_energy(run_dir)
    roles = {c["name"]: c["role"] for c in io.read_energy_columns(run_dir)}
    err = float(np.max(np.abs(e["balance"] - e["balance"][0])))
    booked = np.zeros(len(e))
    for name, role in roles.items():
        if role == "out":
            booked = booked + e[name]
        elif role == "in":
            booked = booked + np.abs(e[name])
    exchanged = float(np.max(booked))
    if exchanged > 0:
        scale, what = exchanged, "exchanged"
    elif float(e["potential"][0]) != 0:
        scale, what = abs(float(e["potential"][0])), "potential"
    else:
        scale, what = abs(float(e["total"][0])), "total"
    drift = err / scale if scale > 0 else (0.0 if err == 0 else float("nan"))
    n = e["n_particles"].astype(float)
    per = np.divide(e["kinetic"], n, out=np.zeros(len(e)), where=n > 0)
    return {"n_particles": int(e["n_particles"][-1]),
            "steps": int(e["step"][-1]),
            "time": float(e["time"][-1]),
            "log_rows": int(len(e)),
            "balance_error": err,
            "exchanged": exchanged,
            "balance_drift": drift,
            "drift_scale": what,
            "momentum": (float(e["px"][-1]), float(e["py"][-1])),
            "mean_kinetic_per_particle": float(np.mean(per)),
            "kernels": _kernels(run_dir),
            "drift_note": _growth_note(e, err)}


def _growth_note(e, err):
    """The note on a growth run's drift (None without growth): the expected
    integrator error, or a warning where the drift is larger than that."""
    if "work_growth" not in e.dtype.names or not np.any(e["work_growth"] != 0):
        return None
    work = float(np.max(np.abs(e["work_growth"])))
    share = err / work
    if share <= GROWTH_DRIFT_EXPECTED:
        return f"{GROWTH_DRIFT}; here {share:.2g} of |work_growth|"
    return (f"growth ran, and the drift is {share:.2g} of |work_growth|, more than the integrator's error of "
            f"radius changes explains (below {GROWTH_DRIFT_EXPECTED:g}): look for another cause (a blow-up, a "
            f"time step far above dt = auto's)")


def _kernels(run_dir):
    """The pair kernels' instruction set the last snapshot records (its
    ``kernels`` attribute: portable, avx2 or avx512), None without one."""
    snaps = io.list_snapshots(run_dir)
    return io.read_snapshot(snaps[-1]).kernels if snaps else None


def format_summary(s):
    """The summary dict as a few readable lines (str)."""
    px, py = s["momentum"]
    scale = {"exchanged": f"of the {s['exchanged']:.6g} J dissipated and worked",
             "potential": "of |U0| (nothing dissipated or worked)",
             "total": "of |E0| (nothing dissipated or worked)"}[s["drift_scale"]]
    return "\n".join([
        f"particles: {s['n_particles']}, steps: {s['steps']}, "
        f"simulated time: {s['time']:.6g} s ({s['log_rows']} log rows)",
        f"energy balance: max|B - B0| = {s['balance_error']:.3e} J, "
        f"{s['balance_drift']:.3e} {scale}" + (f"\n  ({s['drift_note']})" if s.get("drift_note") else ""),
        f"final momentum: px = {px:.3e}, py = {py:.3e} kg m/s",
        f"mean kinetic energy per particle: "
        f"{s['mean_kinetic_per_particle']:.6g} J",
        f"pair kernels: {s['kernels'] or 'not recorded (no snapshot)'}",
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
