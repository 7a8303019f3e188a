"""The work to pull a probe out, and its normalised extraction energy (paper 3.1-3.2).

A prescribed group (``[group.NAME] motion = prescribed``) logs in energy.csv
the work done against the attraction, ``probe_work_attractive`` (eq 18,
``E = sum over steps of F . dr`` with F the Mie branch only: "repulsion
forces due to overlaps are not recorded", 3.2), and against the whole force,
``probe_work_total`` (``_NAME`` appended to both when there are several
prescribed groups). The normalised extraction energy of 3.2 (docs/model.md §8) is

    E / (6 d gamma)

a disk leaving the bulk loses six neighbours, each holding ``gamma d`` of
surface energy (eqs 8-9). Here:

* E is the log's final value of each work (the last row);
* d is the probe disk's diameter, ``2 r`` of the probe group's disk in the
  first snapshot; when the group has several disks (a rigid probe) their
  mean diameter, and ``d_source`` says so with the smallest and largest;
* gamma is the probe material's ``gamma``, the surface energy the run is
  meant to reproduce, without its ``correction``: the correction (1/1.329
  close packed, about 1/1.2 random) is what the normalised energy measures,
  so a run with the right correction gives about 1 and an uncorrected run
  gives the factor's inverse. ``correction`` is reported beside it.

Either can be given instead (``d=``, ``gamma=``), and ``neighbours`` replaces
the six (the paper's one-neighbour pull of configs/probe_pull.ini loses one).
"""
import numpy as np

ATTRACTIVE = "probe_work_attractive"
TOTAL = "probe_work_total"


def prescribed_groups(config):
    """Names of the prescribed groups, in the order of the configuration."""
    return [s.split(".", 1)[1] for s, keys in config.items()
            if s.startswith("group.") and keys.get("motion") == "prescribed"]


def probe_column_names(config, probe=None):
    """``(attractive, total, probe)``: the energy.csv columns of one probe's work.

    ``probe`` may be omitted when the run has exactly one prescribed group.
    ValueError when there is none, or several and ``probe`` names none of them.
    """
    groups = prescribed_groups(config)
    if not groups:
        raise ValueError("the run has no prescribed group ([group.NAME] motion = prescribed)")
    if probe is None:
        if len(groups) > 1:
            raise ValueError(f"the run has several probes ({', '.join(groups)}): name one")
        probe = groups[0]
    if probe not in groups:
        raise ValueError(f"no prescribed group {probe!r} (the run has {', '.join(groups)})")
    suffix = "" if len(groups) == 1 else "_" + probe
    return ATTRACTIVE + suffix, TOTAL + suffix, probe


def probe_disks(snapshot, probe):
    """Indices into ``snapshot.particles`` of the disks of group ``probe``."""
    if probe not in snapshot.groups:
        raise ValueError(f"{snapshot.path}: no group {probe!r} in /groups/name")
    return np.flatnonzero(snapshot.particles["group"] == snapshot.groups.index(probe))


class Extraction:
    """The final probe work of a run and its normalised value, a compute object.

    ``Extraction(probe=None, d=None, gamma=None, neighbours=6).compute(run)``
    sets ``work_attractive``, ``work_total`` [J] (last log row, at ``step``),
    ``d`` [m] with ``d_source``, ``gamma`` [J/m^2] with ``gamma_source`` and
    ``correction``, ``normalised`` = work_attractive / (neighbours d gamma)
    and ``normalised_total`` likewise for the total work; ``step_log`` and
    ``work_log`` hold the log's steps and attractive work for a plot.
    """

    def __init__(self, probe=None, d=None, gamma=None, neighbours=6):
        if d is not None and not d > 0:
            raise ValueError("d must be > 0")
        if gamma is not None and not gamma > 0:
            raise ValueError("gamma must be > 0")
        if not neighbours > 0:
            raise ValueError("neighbours must be > 0")
        self.probe_name, self._d, self._gamma = probe, d, gamma
        self.neighbours = neighbours

    def compute(self, run):
        """Read ``run`` (a :class:`~dem2d_analysis.run.Run`); returns self."""
        att, tot, probe = probe_column_names(run.config, self.probe_name)
        e = run.energy
        for name in (att, tot):
            if name not in e.dtype.names:
                raise ValueError(f"{run.path}: energy.csv has no column {name}")
        self.probe = probe
        self.step = int(e["step"][-1])
        self.work_attractive = float(e[att][-1])
        self.work_total = float(e[tot][-1])
        self.step_log, self.work_log = e["step"].copy(), e[att].copy()
        self.work_total_log = e[tot].copy()
        need_disks = self._d is None or self._gamma is None
        snap = run.snapshots[0] if need_disks else None
        idx = probe_disks(snap, probe) if need_disks else None
        if need_disks and len(idx) == 0:
            raise ValueError(f"{snap.path}: the group {probe!r} has no disk")
        if self._d is not None:
            self.d, self.d_source = float(self._d), "given"
        else:
            diam = 2.0 * snap.particles["radius"][idx]
            self.d = float(np.mean(diam))
            if len(idx) == 1:
                self.d_source = "the probe disk's diameter"
            elif np.ptp(diam) == 0:
                self.d_source = f"the diameter of the probe's {len(idx)} equal disks"
            else:
                self.d_source = (f"the mean diameter of the probe's {len(idx)} disks "
                                 f"({diam.min():.6g} to {diam.max():.6g} m)")
        if self._gamma is not None:
            self.gamma, self.gamma_source, self.correction = float(self._gamma), "given", None
        else:
            materials = sorted({snap.materials["name"][m] for m in snap.particles["material"][idx]})
            if len(materials) != 1:
                raise ValueError(f"the probe's disks are of several materials "
                                 f"({', '.join(materials)}): give gamma")
            keys = run.config.get("material." + materials[0], {})
            if "gamma" not in keys:
                raise ValueError(f"[material.{materials[0]}] has no gamma (not attracting?): give gamma")
            self.gamma = float(keys["gamma"])
            self.correction = float(keys.get("correction", 1.0))
            self.gamma_source = (f"[material.{materials[0]}] gamma (its correction "
                                 f"{self.correction:g} not applied)")
        scale = self.neighbours * self.d * self.gamma
        self.normalised = self.work_attractive / scale
        self.normalised_total = self.work_total / scale
        return self

    def to_dict(self):
        """The ``--json`` of ``dem2d-analysis extraction``."""
        return {k: getattr(self, k) for k in (
            "probe", "step", "work_attractive", "work_total", "normalised",
            "normalised_total", "neighbours", "d", "d_source", "gamma",
            "gamma_source", "correction")}
