"""One table of a campaign: a row per run directory under a folder.

Each row holds the run's ``summary.json`` (docs/output.md: status, steps,
particles, wall time, rates, phases, seed, the configuration's hash), the
configuration keys that differ between the runs (found, not listed by
hand), and chosen values of ``energy.csv``::

    from dem2d_analysis import campaign
    rows = campaign.table("runs/sweep", columns=["total", "kinetic:mean"])
    campaign.write(rows, "sweep.csv")        # or .json

A column ``NAME`` is the log's last value of NAME; ``NAME:STAT`` takes
``last``, ``first``, ``mean`` or ``std`` (over the second half of the rows),
``min`` or ``max`` (over all). A run without a summary (running, killed, or
written by an older dem2d) gets status ``"no summary"`` and what its
config.ini and energy.csv give.

``derive`` adds the results of the analysis functions per run, as columns
``NAME:KEY`` and a ``NAME:note`` (empty, or why NAME does not apply to the
run: it is no complete run, or the function refused it, its reason given;
the cells of that run stay empty)::

    rows = campaign.table("runs/gsweep", derive=["texture"])   # pore.texture of each run
    rows[0]["texture:opening"], rows[0]["texture:note"]

``texture`` (:func:`pore.texture`: a growth run), ``tension``
(:class:`tension.SlabTension`: a free periodic slab), ``surface``
(:class:`surface.SurfaceEnergy`: a Du Nouy probe with layers and a
stop_step) and ``extraction`` (:class:`extraction.Extraction`: a run with
one prescribed probe), each with its defaults. Only a run whose
summary.json says ``"status": "complete"`` is derived.
"""
import csv
import json
import math
import os

import numpy as np

from .run import Run

#: the summary keys that go into the table, in its order
SUMMARY_KEYS = ("status", "steps", "first_step", "last_step", "particles_first", "particles_last", "time",
                "wall_s", "loop_s", "steps_per_s", "particle_steps_per_s", "neighbour_list_builds",
                "peak_memory_bytes", "seed", "kernels", "threads", "dem2d_version", "config_sha256",
                "resumed_from_step")
PHASES = ("forces", "neighbour_lists", "integration", "output", "other")
STATS = ("last", "first", "mean", "std", "min", "max")
#: configuration keys that differ between the runs of a campaign but say nothing of it
NOT_VARIED = {"output.dir"}


def find_runs(root):
    """Every run directory (one holding a config.ini) under ``root``, itself
    included, in path order; a run's own folders are not searched."""
    root = os.fspath(root)
    if not os.path.isdir(root):
        raise ValueError(f"{root}: no such directory")
    found = []
    for here, dirs, files in os.walk(root):
        dirs.sort()
        if "config.ini" in files and os.path.isfile(os.path.join(here, "energy.csv")):
            found.append(Run(here))
            dirs[:] = []
    if not found:
        raise ValueError(f"{root}: holds no run directory (a folder with config.ini and energy.csv)")
    return sorted(found, key=lambda r: r.path)


def read_summary(run):
    """``run``'s summary.json as a dict; None when it has none. ValueError
    when it is there but not JSON (a file dem2d did not write whole)."""
    path = os.path.join(run.path, "summary.json")
    if not os.path.isfile(path):
        return None
    try:
        with open(path, encoding="utf-8") as f:
            out = json.load(f)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: not a summary dem2d wrote ({e})") from None
    if not isinstance(out, dict):
        raise ValueError(f"{path}: not a summary dem2d wrote (a JSON {type(out).__name__}, not an object)")
    return out


def varied_keys(runs):
    """The ``section.key`` names whose values differ between the runs (or
    that some runs lack), sorted; output.dir left out."""
    values = {}
    for r in runs:
        for section, keys in r.config.items():
            for key, value in keys.items():
                values.setdefault(f"{section}.{key}", []).append(value)
    n = len(runs)
    return sorted(k for k, v in values.items()
                  if k not in NOT_VARIED and (len(v) < n or any(x != v[0] for x in v)))


def parse_column(spec):
    """``"kinetic:mean"`` -> ``("kinetic", "mean")``; ``"kinetic"`` -> last."""
    name, _, stat = str(spec).partition(":")
    stat = stat or "last"
    if not name or stat not in STATS:
        raise ValueError(f"column {spec!r}: write NAME or NAME:STAT with STAT one of {', '.join(STATS)}")
    return name, stat


def log_value(energy, name, stat):
    """One statistic of an energy.csv column (None for a log without rows)."""
    if name not in energy.dtype.names:
        raise ValueError(f"energy.csv has no column {name!r} (it has {', '.join(energy.dtype.names)})")
    x = np.asarray(energy[name], dtype=float)
    if x.size == 0:
        return None
    half = x[x.size // 2:]
    return float({"last": lambda: x[-1], "first": lambda: x[0], "mean": half.mean, "std": lambda: half.std(ddof=1)
                  if half.size > 1 else math.nan, "min": x.min, "max": x.max}[stat]())


def _texture(run):
    from . import pore

    return pore.texture(run)


def _tension(run):
    from . import tension

    return tension.SlabTension().compute(run).to_dict()


def _surface(run):
    from . import surface

    out = surface.SurfaceEnergy().compute(run).to_dict()
    lo, hi = out["layers"]
    out["layers"] = f"{lo}..{hi}"
    return out


def _extraction(run):
    from . import extraction

    return extraction.Extraction().compute(run).to_dict()


#: ``--derive`` NAME -> (the function of a Run, the result's keys: the columns NAME:KEY, in order)
DERIVATIONS = {
    "texture": (_texture, ("texture", "opening", "opening_max", "opening_min", "pore_area_initial", "pore_area",
                           "pore_area_change", "hydrate_area", "target_area", "reached_target",
                           "saturation_initial", "saturation", "circularity", "solidity", "n_hydrate",
                           "n_pore_grains", "grain_diameter", "step", "time")),
    "tension": (_tension, ("gamma", "gamma_se", "gamma_se_naive", "se_levelled", "normal_axis", "kinetic_energy",
                           "n_blocks", "block_length", "n_samples", "from_step")),
    "surface": (_surface, ("probe", "gamma_mean", "gamma_std", "gamma_se", "se_levelled", "gamma_se_naive",
                           "attractive_mean", "attractive_std", "attractive_se", "gamma_input", "correction",
                           "half_life_steps", "half_life_time", "tau_steps", "reached_floor", "normal_pvalue",
                           "skew", "n_samples", "from_step", "layers", "n_layers", "dt")),
    "extraction": (_extraction, ("probe", "step", "work_attractive", "work_total", "normalised",
                                 "normalised_total", "neighbours", "d", "d_source", "gamma", "gamma_source",
                                 "correction")),
}


def parse_derive(specs):
    """``["texture,tension", "surface"]`` -> ``["texture", "tension",
    "surface"]`` (each once, in the order given)."""
    out = []
    for spec in specs or ():
        for name in str(spec).split(","):
            name = name.strip()
            if not name:
                continue
            if name not in DERIVATIONS:
                raise ValueError(f"--derive {name!r}: one of {', '.join(DERIVATIONS)}")
            if name not in out:
                out.append(name)
    return out


def _plain_value(v):
    if isinstance(v, np.generic):
        return v.item()
    return v


def derived(run, name, summary):
    """The ``NAME:KEY`` cells of one derivation of one run, and ``NAME:note``:
    empty when it applied, else why not (the cells then None)."""
    func, keys = DERIVATIONS[name]
    out = {f"{name}:{k}": None for k in keys}
    status = summary.get("status") if summary else None
    if status != "complete":
        note = (f"status {status!r}, not derived" if summary else
                "no summary.json (running, killed, or an older dem2d), not derived")
    else:
        try:
            got = func(run)
        except (ValueError, OSError) as e:  # a run it does not apply to: its cells empty, the reason noted
            # (anything else is a fault of the analysis, and stops the table)
            msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
            prefix = run.path + ": "
            msg = msg[len(prefix):] if msg.startswith(prefix) else msg
            note = msg if isinstance(e, ValueError) else f"{type(e).__name__}: {msg}"
        else:
            note = ""
            for k in keys:
                out[f"{name}:{k}"] = _plain_value(got.get(k))
    out[f"{name}:note"] = note
    return out


def row(run, root, keys, columns, derive=()):
    """The table's row of one run (``derive``: names of DERIVATIONS)."""
    s = read_summary(run)
    out = {"run": os.path.relpath(run.path, root)}
    for k in SUMMARY_KEYS:
        out[k] = s.get(k) if s else None
    if not s:
        out["status"] = "no summary"
    for p in PHASES:
        out[f"{p}_s"] = s["phases_s"].get(p) if s else None
    for k in ("snapshots", "log_rows", "checkpoints"):
        out[k] = s["files"].get(k) if s else None
    for k in keys:
        out[k] = run.value(k, None)
    energy = run.energy
    for spec in columns:
        name, stat = parse_column(spec)
        out[spec if ":" in str(spec) else f"{name}:last"] = log_value(energy, name, stat)
    if not s and len(energy):
        out["last_step"] = int(energy["step"][-1])
        out["particles_last"] = int(energy["n_particles"][-1]) if "n_particles" in energy.dtype.names else None
    for name in derive:
        out.update(derived(run, name, s))
    return out


def table(root, columns=("total",), keys=None, derive=()):
    """The campaign's rows (one dict per run, the same keys in each):
    summary values, the configuration ``keys`` (default: those that differ
    between the runs), the energy.csv ``columns`` and the ``derive``
    columns (names of DERIVATIONS, or comma lists of them)."""
    derive = parse_derive(derive)
    runs = find_runs(root)
    keys = varied_keys(runs) if keys is None else list(keys)
    return [row(r, os.fspath(root), keys, columns, derive) for r in runs]


def _cell(v):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    if isinstance(v, float):
        return repr(v)
    return v


def write(rows, path):
    """Write the rows as CSV (``.csv``) or JSON (``.json``), by the name."""
    path = os.fspath(path)
    if path.endswith(".json"):
        text = json.dumps([{k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                            for k, v in r.items()} for r in rows], indent=1, allow_nan=False)
        with open(path, "w") as f:
            f.write(text + "\n")
    elif path.endswith(".csv"):
        with open(path, "w", newline="") as f:
            write_csv(rows, f)
    else:
        raise ValueError(f"{path}: write a .csv or a .json file")


def write_csv(rows, f):
    """The rows as CSV on the open text file f (empty cells for no value)."""
    w = csv.DictWriter(f, fieldnames=list(rows[0]) if rows else ["run"], lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: _cell(v) for k, v in r.items()})
