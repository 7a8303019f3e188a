"""Check a dem2d run directory against the output contract.

The contract: ``config.ini``; ``energy.csv`` whose header is the list of
``energy_columns.csv`` (name, unit and meaning of each column, written by the
engine from its table of columns), with finite values and increasing steps;
``snapshots/snap_<10 digits>.h5``, each with root attributes step (int64,
equal to the file name), time, config (the text of config.ini), version, seed
(int64), a ``/particles`` group of equal-length 1-D datasets (float64 ones with
a ``units`` string attribute, unique ids), a ``/materials`` group and a
``/groups`` group naming the group indices. A snapshot's config may differ
from config.ini only in the keys config.ini marks as ones ``--resume`` may
change (a snapshot written before a resume keeps the configuration it was
written under).

Command line: ``python -m dem2d_analysis.layout DIR`` prints each deviation
and exits 1 if there is any, 0 otherwise.
"""
import os
import sys

import numpy as np

from . import io

PARTICLE_DTYPES = {"id": "i8", "material": "i4", "motion": "i4", "group": "i4",
                   **{k: "f8" for k in ("x", "y", "vx", "vy", "omega",
                                        "radius", "fx", "fy", "pe")}}
MATERIAL_FLOATS = ("density", "gamma", "correction", "cutoff_factor",
                   "stiffness_factor")
ROOT_ATTRS = ("step", "time", "config", "version", "seed", "kernels")
KERNEL_SETS = ("portable", "avx2", "avx512")


def _check_energy(run_dir, bad):
    path = os.path.join(run_dir, "energy.csv")
    if not os.path.isfile(path):
        bad.append("energy.csv is missing")
        return
    try:
        columns = io.read_energy_columns(run_dir)
    except ValueError as e:
        bad.append(f"energy_columns.csv: {e}")
        return
    with open(path) as f:
        header = f.readline().strip().split(",")
    want = [c["name"] for c in columns]
    if header != want:
        bad.append(f"energy.csv header is {','.join(header)}, "
                   f"wanted the columns of energy_columns.csv: {','.join(want)}")
        return
    try:
        rows = io.read_energy(run_dir)
    except ValueError as e:
        bad.append(f"energy.csv: {e}")
        return
    for col in header:
        if not np.all(np.isfinite(rows[col])):
            bad.append(f"energy.csv: column {col} has a non-finite value")
    if np.any(np.diff(rows["step"]) <= 0):
        bad.append("energy.csv: steps do not increase")


#: The comment dem2d writes before each key of config.ini that --resume may change.
RESUME_SAFE_NOTE = "; --resume may change it"


def _config_entries(text):
    """``{section.key: value}`` of a resolved configuration, and the keys its
    comments mark as ones a resume may change."""
    entries, safe, section, marked = {}, set(), "", False
    for line in text.splitlines():
        if line == RESUME_SAFE_NOTE:
            marked = True
        elif line.startswith("[") and line.endswith("]"):
            section = line[1:-1]
        elif line and not line.startswith((";", "#")) and " = " in line:
            key, value = line.split(" = ", 1)
            entries[f"{section}.{key}"] = value
            if marked:
                safe.add(f"{section}.{key}")
            marked = False
    return entries, safe


def _config_differences(snapshot_text, config_text):
    """The keys in which a snapshot's configuration differs from config.ini,
    but for those a resumed run may change (a snapshot written before a
    resume keeps the configuration it was written under)."""
    if snapshot_text == config_text:
        return []
    old, _ = _config_entries(snapshot_text)
    new, safe = _config_entries(config_text)
    keys = sorted(set(old) | set(new))
    return [k for k in keys if old.get(k) != new.get(k) and k not in safe] or (
        [] if old or new else ["its text"])


def _check_strings(name, key, value, bad):
    if not isinstance(value, (str, bytes, np.bytes_)):
        bad.append(f"{name}: attribute {key} is {type(value).__name__}, "
                   "wanted a string")


def _check_snapshot(path, config_text, bad):
    import h5py

    name = os.path.basename(path)
    try:
        h = io.open_hdf5(path)
    except ValueError as e:
        bad.append(f"{name}: cannot be read ({e})")
        return
    with h:
        for a in ROOT_ATTRS:
            if a not in h.attrs:
                bad.append(f"{name}: root attribute {a} is missing")
        for a in ("step", "seed"):
            if a in h.attrs and np.asarray(h.attrs[a]).dtype != np.int64:
                bad.append(f"{name}: attribute {a} is "
                           f"{np.asarray(h.attrs[a]).dtype}, wanted int64")
        if "step" in h.attrs and int(h.attrs["step"]) != io.snapshot_step(path):
            bad.append(f"{name}: attribute step {int(h.attrs['step'])} "
                       "differs from the file name")
        for a in ("config", "version", "kernels"):
            if a in h.attrs:
                _check_strings(name, a, h.attrs[a], bad)
        if "kernels" in h.attrs and io._as_str(h.attrs["kernels"]) not in KERNEL_SETS:
            bad.append(f"{name}: attribute kernels is {io._as_str(h.attrs['kernels'])!r}, "
                       f"not one of {', '.join(KERNEL_SETS)}")
        if "config" in h.attrs and config_text is not None:
            changed = _config_differences(io._as_str(h.attrs["config"]), config_text)
            if changed:
                bad.append(f"{name}: attribute config differs from config.ini in "
                           f"{', '.join(changed)}")
        n = _check_group(name, h, "particles", PARTICLE_DTYPES, True, bad)
        if n is not None and "id" in h["particles"]:
            ids = h["particles/id"][()]
            if len(np.unique(ids)) != len(ids):
                bad.append(f"{name}: ids are not unique")
        if "groups" not in h or "name" not in h["groups"]:
            bad.append(f"{name}: /groups/name is missing")
        elif n and "group" in h["particles"]:
            g = h["particles/group"][()]
            if g.min() < -1 or g.max() >= h["groups/name"].shape[0]:
                bad.append(f"{name}: /particles/group outside -1..{h['groups/name'].shape[0] - 1}")
        want = {k: "f8" for k in MATERIAL_FLOATS}
        m = _check_group(name, h, "materials", want, False, bad)
        if "materials" in h:
            g = h["materials"]
            if "name" not in g:
                bad.append(f"{name}: /materials/name is missing")
            elif h5py.check_string_dtype(g["name"].dtype) is None:
                bad.append(f"{name}: /materials/name is {g['name'].dtype}, "
                           "wanted strings")
            elif m is not None and g["name"].shape != (m,):
                bad.append(f"{name}: /materials/name has shape "
                           f"{g['name'].shape}, wanted ({m},)")
            if (m is not None and n is not None and n > 0
                    and "material" in h["particles"]):
                mat = h["particles/material"][()]
                if mat.min() < 0 or mat.max() >= m:
                    bad.append(f"{name}: /particles/material outside 0..{m - 1}")


def _check_group(name, h, group, dtypes, units, bad):
    """Check datasets of one group; return their common length or None."""
    if group not in h:
        bad.append(f"{name}: group /{group} is missing")
        return None
    g = h[group]
    n = None
    for k, t in dtypes.items():
        if k not in g:
            bad.append(f"{name}: /{group}/{k} is missing")
            continue
        d = g[k]
        if d.dtype != np.dtype(t):
            bad.append(f"{name}: /{group}/{k} is {d.dtype}, "
                       f"wanted {np.dtype(t)}")
        if d.ndim != 1:
            bad.append(f"{name}: /{group}/{k} has shape {d.shape}, wanted (N,)")
            continue
        if n is None:
            n = d.shape[0]
        elif d.shape[0] != n:
            bad.append(f"{name}: /{group}/{k} has {d.shape[0]} rows, "
                       f"others {n}")
        if units and t == "f8":
            if "units" not in d.attrs:
                bad.append(f"{name}: /{group}/{k} has no units attribute")
            else:
                _check_strings(name, f"units of /{group}/{k}",
                               d.attrs["units"], bad)
    return n


def check_run(run_dir):
    """List every deviation of ``run_dir`` from the output contract (empty if none)."""
    bad = []
    config_path = os.path.join(run_dir, "config.ini")
    config_text = None
    if os.path.isfile(config_path):
        with open(config_path) as f:
            config_text = f.read()
    else:
        bad.append("config.ini (the resolved configuration) is missing")
    _check_energy(run_dir, bad)
    folder = os.path.join(run_dir, "snapshots")
    names = sorted(os.listdir(folder)) if os.path.isdir(folder) else []
    for n in names:
        if not io.SNAPSHOT_RE.fullmatch(n):
            bad.append(f"snapshots/{n} does not match snap_<10 digits>.h5")
    snaps = io.list_snapshots(run_dir)
    if not snaps:
        bad.append("no snapshots/snap_<step>.h5 file")
    for path in snaps:
        _check_snapshot(path, config_text, bad)
    return bad


def main(argv=None):
    """Command line: print the deviations of one run directory; 1 if any."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or argv[0].startswith("-"):
        print("usage: python -m dem2d_analysis.layout RUN_DIR", file=sys.stderr)
        return 2
    bad = check_run(argv[0])
    for b in bad:
        print(b)
    print(f"{len(io.list_snapshots(argv[0]))} snapshots checked, "
          f"{len(bad)} deviations")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
