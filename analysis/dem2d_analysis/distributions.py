"""Distributions of one snapshot: sizes, velocities, neighbours, contact forces, g(r).

Compute objects in freud's manner (configure, ``compute(snapshot_or_run)``
returns self, results as attributes); a :class:`~dem2d_analysis.run.Run`
stands for its last snapshot. Neighbours and g(r) use freud in the run's 2D
box (periodic along the periodic axes; along a walled axis nothing wraps,
see :meth:`Box.to_freud`, and g(r), normalised by the domain's area, is low
within r of the walls, where a disk has fewer neighbours).

* :class:`SizeDistribution`: disk diameters.
* :class:`VelocityDistribution`: the free disks' velocities against the 2D
  Maxwell-Boltzmann distribution at their measured temperature. Masses
  differ, so each component is scaled, ``u = v sqrt(m)`` [sqrt(J)], which is
  Gaussian with variance kT for every disk; in 2D the mean kinetic energy
  per disk is kT (docs/model.md §11, the thermostats' ``kinetic_energy``).
* :class:`Coordination`: neighbours within ``(1 + tolerance)`` of contact
  (the contact distance ``r_i + r_j``).
* :class:`ContactForces`: the normal forces of grain contacts (both
  materials without attraction), ``kn * overlap`` with the pair's kn (its
  ``[pair.A.B] kn``, else the two disks' kn in series, docs/model.md §4); the
  elastic part, without the normal damping.
* :class:`RDF`: g(r) with freud.density.RDF.
"""
import math

import numpy as np

from . import io


def _snapshot(system):
    """The snapshot a compute object works on: a Snapshot, or a Run's last one."""
    if isinstance(system, io.Snapshot):
        return system
    snaps = getattr(system, "snapshots", None)
    if snaps is None:
        raise TypeError(f"need a Snapshot or a Run, not {type(system).__name__}")
    if len(snaps) == 0:
        raise ValueError(f"{system.path}: no snapshot")
    return snaps[-1]


def _config(snapshot):
    return io.config_dict(snapshot.config) if snapshot.config else {}


def _box(snapshot):
    box = snapshot.box
    if box is None:
        raise ValueError(f"{snapshot.path}: its configuration has no [domain]")
    return box


def histogram(values, bins, range_=None):
    """``{"edges", "counts", "density"}`` of a 1-D array (density integrates to 1)."""
    counts, edges = np.histogram(values, bins=bins, range=range_)
    width = np.diff(edges)
    total = counts.sum()
    density = counts / (total * width) if total else np.zeros(len(counts))
    return {"edges": edges, "counts": counts, "density": density}


# ---------------------------------------------------------------- sizes

class SizeDistribution:
    """Disk diameters ``d = 2 r`` [m]: ``diameters``, ``mean``, ``std``,
    ``min``, ``max``, ``ratio`` (largest over smallest radius), ``hist``."""

    def __init__(self, bins=30):
        self.bins = bins

    def compute(self, system):
        s = _snapshot(system)
        d = 2.0 * np.asarray(s.particles["radius"], float)
        if len(d) == 0:
            raise ValueError(f"{s.path}: no particle")
        self.diameters = d
        self.mean, self.std = float(d.mean()), float(d.std())
        self.min, self.max = float(d.min()), float(d.max())
        self.ratio = self.max / self.min
        lo, hi = (self.min, self.max) if self.max > self.min else (0.99 * self.min, 1.01 * self.max)
        self.hist = histogram(d, self.bins, (lo, hi))
        return self

    def to_dict(self):
        return {"n": len(self.diameters), "mean": self.mean, "std": self.std,
                "min": self.min, "max": self.max, "ratio": self.ratio}


# ---------------------------------------------------------------- velocities

def maxwell_boltzmann_speed(u, kT):
    """2D Maxwell-Boltzmann density of the scaled speed ``u = |v| sqrt(m)``:
    ``u / kT exp(-u^2 / (2 kT))`` [1/sqrt(J)]."""
    u = np.asarray(u, float)
    return u / kT * np.exp(-u * u / (2.0 * kT))


def temperature(vx, vy, m, remove_drift=True):
    """``(kT, error)`` [J] of disks of masses m: ``sum m |v - V|^2 / (2 f)``,
    V the centre-of-mass velocity (when removed) and f the disks' count
    less one for it; the error ``kT / sqrt(f)`` is that of a mean of 2f
    squared Gaussians."""
    vx, vy, m = (np.asarray(a, float) for a in (vx, vy, m))
    n = len(m)
    if n < 2:
        raise ValueError("need at least two disks for a temperature")
    if remove_drift:
        vx = vx - np.sum(m * vx) / np.sum(m)
        vy = vy - np.sum(m * vy) / np.sum(m)
    f = n - 1 if remove_drift else n
    kT = float(np.sum(m * (vx * vx + vy * vy)) / (2.0 * f))
    return kT, kT / math.sqrt(f)


def thermostat_targets(config):
    """``{NAME: kinetic_energy}`` of the configuration's thermostats [J]."""
    return {s.split(".", 1)[1]: float(k["kinetic_energy"]) for s, k in config.items()
            if s.startswith("thermostat.") and "kinetic_energy" in k}


class VelocityDistribution:
    """The free disks' velocities against 2D Maxwell-Boltzmann.

    ``compute(snapshot_or_run)`` sets ``kT`` and ``kT_error`` [J] (the mean
    kinetic energy per disk, :func:`temperature`), ``kT_fit`` and
    ``kT_fit_error`` (a least-squares fit of :func:`maxwell_boltzmann_speed`
    to the histogram of u, scipy), ``z`` (both components, ``u / sqrt(kT)``,
    standard normal if Maxwellian), ``ks_pvalue`` (Kolmogorov-Smirnov of z
    against the standard normal), ``hist_z`` and ``hist_u`` for plots and
    ``targets`` (the configuration's thermostat targets). With
    ``frames = n`` a Run gives its last n snapshots together. Free disks at
    rest (kT = 0), or fewer than two, leave the fit, z and the histograms out
    (nan, empty, None; kT nan without free disks).
    """

    def __init__(self, bins=40, remove_drift=True, frames=1):
        self.bins, self.remove_drift, self.frames = bins, remove_drift, int(frames)
        if self.frames < 1:
            raise ValueError("frames must be >= 1")

    def compute(self, system):
        from scipy import optimize, stats

        if isinstance(system, io.Snapshot):
            snaps = [system]
        else:
            _snapshot(system)
            snaps = system.snapshots[-self.frames:]
        ux, uy, kts, errs = [], [], [], []
        self.targets = thermostat_targets(_config(snaps[-1]))
        self.steps = [s.step for s in snaps]
        if min(int(np.sum(s.particles["motion"] == 0)) for s in snaps) < 2:
            self.n_disks, self.kT = 0, math.nan     # no free disks: no temperature
            return self._without_distribution()
        for s in snaps:
            free = s.particles["motion"] == 0
            m = s.mass[free]
            vx, vy = s.particles["vx"][free], s.particles["vy"][free]
            kT, err = temperature(vx, vy, m, self.remove_drift)
            kts.append(kT)
            errs.append(err)
            if self.remove_drift:
                vx = vx - np.sum(m * vx) / np.sum(m)
                vy = vy - np.sum(m * vy) / np.sum(m)
            ux.append(vx * np.sqrt(m))
            uy.append(vy * np.sqrt(m))
        ux, uy = np.concatenate(ux), np.concatenate(uy)
        # frames are weighted by their disks, which is the mean of kts here
        self.kT = float(np.mean(kts))
        self.kT_error = float(math.sqrt(np.sum(np.square(errs))) / len(errs))
        self.n_disks = len(ux)
        if not self.kT > 0:                      # at rest: no distribution to compare
            return self._without_distribution()
        scale = math.sqrt(self.kT)
        self.z = np.concatenate([ux, uy]) / scale
        self.ks_pvalue = float(stats.kstest(self.z, "norm").pvalue)
        u = np.hypot(ux, uy)
        self.hist_u = histogram(u, self.bins, (0.0, 4.5 * scale))
        self.hist_z = histogram(self.z, self.bins, (-4.5, 4.5))
        centres = 0.5 * (self.hist_u["edges"][1:] + self.hist_u["edges"][:-1])
        popt, pcov = optimize.curve_fit(maxwell_boltzmann_speed, centres,
                                        self.hist_u["density"], p0=[self.kT],
                                        bounds=(0.0, np.inf))
        self.kT_fit = float(popt[0])
        self.kT_fit_error = float(math.sqrt(pcov[0, 0]))
        return self

    def _without_distribution(self):
        self.kT_error = getattr(self, "kT_error", math.nan)
        self.z, self.ks_pvalue = np.zeros(0), math.nan
        self.kT_fit = self.kT_fit_error = math.nan
        self.hist_u = self.hist_z = None
        return self

    def to_dict(self):
        return {"kT": self.kT, "kT_error": self.kT_error, "kT_fit": self.kT_fit,
                "kT_fit_error": self.kT_fit_error, "ks_pvalue": self.ks_pvalue,
                "n_disks": self.n_disks, "targets": self.targets, "steps": self.steps}


# ---------------------------------------------------------------- neighbours

def neighbour_pairs(snapshot, tolerance=0.02):
    """Pairs ``(i, j, r)`` (i < j, indices into the snapshot) whose centres are
    closer than ``(1 + tolerance) (r_i + r_j)``, found with a freud AABB query
    in the run's box. ``tolerance = 0`` keeps the overlapping pairs only."""
    import freud

    if not tolerance >= 0:
        raise ValueError("tolerance must be >= 0")
    box = _box(snapshot)
    p = snapshot.particles
    radius = np.asarray(p["radius"], float)
    points = box.points(p["x"], p["y"])
    r_max = (1.0 + tolerance) * 2.0 * float(radius.max())
    fbox = box.to_freud(r_max)
    nq = freud.locality.AABBQuery(fbox, points)
    nlist = nq.query(points, {"r_max": r_max, "exclude_ii": True}).toNeighborList()
    i, j = nlist.query_point_indices, nlist.point_indices
    # freud works in single precision; recompute the distances in double
    dx = points[j, 0] - points[i, 0]
    dy = points[j, 1] - points[i, 1]
    if box.periodic_x:
        dx -= box.Lx * np.round(dx / box.Lx)
    if box.periodic_y:
        dy -= box.Ly * np.round(dy / box.Ly)
    r = np.hypot(dx, dy)
    keep = (i < j) & (r < (1.0 + tolerance) * (radius[i] + radius[j]))
    return i[keep].astype(np.int64), j[keep].astype(np.int64), r[keep]


class Coordination:
    """Neighbours of each disk within ``(1 + tolerance)`` of contact.

    ``compute`` sets ``counts`` (per disk), ``mean``, ``hist`` (``{Z: disks}``)
    and, for the free disks alone (walls of fixed disks have few),
    ``mean_free``. The default tolerance, a gap of up to a tenth of the
    contact distance, counts the first shell of a Mie fluid or of a loose
    lattice (the next shell of a close packing lies at sqrt(3) sigma);
    0 counts contacts (overlaps).
    """

    def __init__(self, tolerance=0.1):
        if not tolerance >= 0:
            raise ValueError("tolerance must be >= 0")
        self.tolerance = tolerance

    def compute(self, system):
        s = _snapshot(system)
        i, j, _ = neighbour_pairs(s, self.tolerance)
        counts = np.bincount(np.concatenate([i, j]), minlength=s.n)
        self.counts = counts
        self.mean = float(counts.mean())
        free = s.particles["motion"] == 0
        self.mean_free = float(counts[free].mean()) if free.any() else math.nan
        values, n = np.unique(counts, return_counts=True)
        self.hist = {int(v): int(c) for v, c in zip(values, n)}
        return self

    def to_dict(self):
        return {"tolerance": self.tolerance, "mean": self.mean,
                "mean_free": self.mean_free, "hist": self.hist}


# ---------------------------------------------------------------- contact forces

def pair_kn(config, a, b):
    """The normal stiffness [N/m] of a contact between materials a and b: the
    ``[pair.a.b]`` (or ``[pair.b.a]``) kn, else ``kn_a kn_b / (kn_a + kn_b)``;
    None when neither is given."""
    for name in (f"pair.{a}.{b}", f"pair.{b}.{a}"):
        if "kn" in config.get(name, {}):
            return float(config[name]["kn"])
    ka = config.get(f"material.{a}", {}).get("kn")
    kb = config.get(f"material.{b}", {}).get("kn")
    if ka is None or kb is None:
        return None
    return float(ka) * float(kb) / (float(ka) + float(kb))


class ContactForces:
    """Normal forces of the grain contacts (both materials ``attraction =
    false``, pair law not ``none``): ``forces`` [N], ``mean``, ``std``,
    ``max``, ``n_contacts``, ``hist`` of f / mean, and ``beta``, the decay
    rate of the exponential tail ``P(f > <f>) ~ exp(-beta f / <f>)``
    (maximum likelihood over the forces above the mean). With no grain
    contact ``n_contacts`` is 0 and the rest nan."""

    def __init__(self, bins=30):
        self.bins = bins

    def compute(self, system):
        s = _snapshot(system)
        config = _config(s)
        names = s.materials["name"]
        grain = np.array([not config.get(f"material.{n}", {}).get("attraction", True)
                          for n in names], bool)
        p = s.particles
        i, j, r = neighbour_pairs(s, 0.0)
        mi, mj = p["material"][i], p["material"][j]
        keep = grain[mi] & grain[mj]
        forces = []
        for a in range(len(names)):
            for b in range(a, len(names)):
                sel = keep & (((mi == a) & (mj == b)) | ((mi == b) & (mj == a)))
                if not sel.any():
                    continue
                law = (config.get(f"pair.{names[a]}.{names[b]}", {}).get("law")
                       or config.get(f"pair.{names[b]}.{names[a]}", {}).get("law"))
                if law == "none":
                    continue
                kn = pair_kn(config, names[a], names[b])
                if kn is None:
                    raise ValueError(f"no kn for the {names[a]}-{names[b]} contacts")
                overlap = p["radius"][i[sel]] + p["radius"][j[sel]] - r[sel]
                forces.append(kn * overlap)
        f = np.concatenate(forces) if forces else np.zeros(0)
        self.forces = f
        self.n_contacts = len(f)
        if len(f):
            self.mean, self.std, self.max = float(f.mean()), float(f.std()), float(f.max())
            x = f / self.mean
            self.hist = histogram(x, self.bins, (0.0, max(4.0, float(x.max()))))
            tail = x[x > 1.0]
            self.beta = float(1.0 / np.mean(tail - 1.0)) if len(tail) > 1 else math.nan
        else:
            self.mean = self.std = self.max = self.beta = math.nan
            self.hist = None
        return self

    def to_dict(self):
        return {"n_contacts": self.n_contacts, "mean": self.mean, "std": self.std,
                "max": self.max, "beta": self.beta}


# ---------------------------------------------------------------- g(r)

def first_peak(r, g, window):
    """The first peak of g(r): the highest bin within ``window`` of the first
    bin where g exceeds 1 (the first shell's rising edge; later shells lie a
    diameter further out). nan when g never exceeds 1."""
    above = np.flatnonzero(g > 1.0)
    if len(above) == 0:
        return math.nan
    inside = np.flatnonzero((r >= r[above[0]]) & (r <= r[above[0]] + window))
    return float(r[inside[np.argmax(g[inside])]])


class RDF:
    """g(r) with ``freud.density.RDF`` in the run's 2D box.

    ``RDF(bins=200, r_max=None)``; r_max defaults to five mean diameters,
    kept below half the box along a periodic axis. ``compute`` sets
    ``r`` (bin centres, m), ``g``, ``first_peak`` (:func:`first_peak`, m)
    and ``mean_diameter``.
    """

    def __init__(self, bins=200, r_max=None):
        if r_max is not None and not r_max > 0:
            raise ValueError("r_max must be > 0")
        self.bins, self._r_max = int(bins), r_max

    def compute(self, system):
        import freud

        s = _snapshot(system)
        box = _box(s)
        self.mean_diameter = float(2.0 * np.mean(s.particles["radius"]))
        r_max = self._r_max or 5.0 * self.mean_diameter
        halves = [L / 2 for L, per in ((box.Lx, box.periodic_x), (box.Ly, box.periodic_y)) if per]
        if halves:
            r_max = min(r_max, 0.999 * min(halves))
        rdf = freud.density.RDF(bins=self.bins, r_max=r_max)
        rdf.compute(system=(box.to_freud(r_max), box.points(s.particles["x"], s.particles["y"])),
                    reset=True)
        self.r_max = r_max
        self.r = np.asarray(rdf.bin_centers, float)
        # freud normalises by its box; the disks fill the domain (no change when periodic)
        self.g = np.asarray(rdf.rdf, float) * box.area / box.freud_area(r_max)
        self.first_peak = first_peak(self.r, self.g, 0.5 * self.mean_diameter)
        return self

    def to_dict(self):
        return {"r_max": self.r_max, "first_peak": self.first_peak,
                "mean_diameter": self.mean_diameter,
                "r": self.r.tolist(), "g": self.g.tolist()}


class Distributions:
    """All of the above for one snapshot (``dem2d-analysis distributions``)."""

    def __init__(self, bins=40, tolerance=0.1, frames=1, rdf_bins=200, r_max=None):
        self.size = SizeDistribution(bins)
        self.velocity = VelocityDistribution(bins, frames=frames)
        self.coordination = Coordination(tolerance)
        self.contact_forces = ContactForces(bins)
        self.rdf = RDF(rdf_bins, r_max)

    def compute(self, system):
        s = _snapshot(system)
        self.step, self.time = s.step, s.time
        self.size.compute(s)
        self.velocity.compute(system if self.velocity.frames > 1 else s)
        self.coordination.compute(s)
        self.contact_forces.compute(s)
        self.rdf.compute(s)
        return self

    def to_dict(self):
        return {"step": self.step, "time": self.time, "sizes": self.size.to_dict(),
                "velocities": self.velocity.to_dict(),
                "coordination": self.coordination.to_dict(),
                "contact_forces": self.contact_forces.to_dict(), "rdf": self.rdf.to_dict()}
