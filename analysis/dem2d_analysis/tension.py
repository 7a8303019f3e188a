"""The fluid's surface tension from a free liquid slab (Kirkwood and Buff).

A slab of liquid, periodic along its two flat interfaces, has in its
pressure tensor the mechanical definition of the tension (Kirkwood and
Buff, J. Chem. Phys. 17, 338, 1949; in 2D a line tension per unit
thickness, J/m^2 for dem2d's unit-thickness disks):

    gamma = (L_n / 2) (p_nn - p_tt)

L_n the box side along the interfaces' normal n, p_nn and p_tt the normal
and tangential components of the whole box's pressure tensor (the
``p_xx, p_yy`` of energy.csv, docs/model.md "Pressure tensor"), the 1/2 for
the two interfaces. Each logged row gives one value; their mean over the
rows from ``from_step`` on is the tension, and its error the blocked error
of the mean (:func:`dem2d_analysis.stats.block_error`), since consecutive
rows are correlated.

The normal is the axis along which the last snapshot's density varies (the
slab fills the box across it), unless it is given; where neither axis's
profile varies twice as much as the other's (no slab left: a homogeneous
fluid, a gas) it must be given. The formula needs the box periodic along
both axes and nothing outside the disks pushing on them: walls, fixed and
prescribed disks add forces the tensor leaves out, and such runs are
refused.
"""
import numpy as np

from . import stats
from .box import Box
from .run import Run


def density_profile(snapshot, axis, bins):
    """The disks' area fraction in ``bins`` slices across ``axis`` ("x" or
    "y") of the snapshot's domain, from their centres (each disk's whole
    area in the slice of its centre, the centres wrapped into the box)."""
    box = snapshot.box
    if box is None:
        raise ValueError(f"{getattr(snapshot, 'path', 'the snapshot')}: carries no [domain]")
    lo, hi, across = (box.xmin, box.xmax, box.Ly) if axis == "x" else (box.ymin, box.ymax, box.Lx)
    p = snapshot.particles
    at = lo + np.mod(p[axis] - lo, hi - lo)
    h, _ = np.histogram(at, bins=bins, range=(lo, hi), weights=np.pi * p["radius"] ** 2)
    return h / ((hi - lo) / bins * across)


def normal_axis(snapshot, bins=20, contrast=2.0):
    """The axis ("x" or "y") across which the area fraction varies most:
    the normal of a slab's interfaces. ValueError where it varies less than
    ``contrast`` times as much as along the other (no slab to tell it by)."""
    spread = {a: float(np.std(density_profile(snapshot, a, bins))) for a in ("x", "y")}
    axis = max(spread, key=spread.get)
    other = "y" if axis == "x" else "x"
    if not spread[axis] >= contrast * spread[other]:
        raise ValueError(f"{getattr(snapshot, 'path', 'the snapshot')}: no slab to find the normal by (the "
                         f"area fraction's spread is {spread['x']:.3g} across x and {spread['y']:.3g} across "
                         f"y): give the normal")
    return axis


class SlabTension:
    """gamma = (L_n / 2) <p_nn - p_tt> of a run's energy log (module docstring).

    ``normal``: "x" or "y" (default: from the last snapshot's density);
    ``from_step``: the first logged step that counts (default: the second
    half of the log, the first being taken as the slab's settling; the
    report gives the step). ``compute(run)`` (a Run or its directory) fills:

    gamma, gamma_se (blocked), gamma_se_naive, se_levelled (False: the
    blocked error had not levelled off and is too small, stats.block_error),
    n_blocks, block_length, n_samples, normal_axis, from_step_used,
    kinetic_energy (the mean kinetic energy per disk over those rows, J,
    translation and spin: the tension depends on it), series (the per-row
    values), steps.
    """

    def __init__(self, normal=None, from_step=None, min_blocks=16):
        if normal not in (None, "x", "y"):
            raise ValueError(f"normal must be 'x' or 'y', not {normal!r}")
        if from_step is not None and (int(from_step) != from_step or from_step < 0):
            raise ValueError(f"from_step must be a step (an integer >= 0), not {from_step!r}")
        if int(min_blocks) != min_blocks or min_blocks < 2:
            raise ValueError(f"min_blocks must be an integer >= 2, not {min_blocks!r}")
        self.normal = normal
        self.from_step = from_step
        self.min_blocks = int(min_blocks)

    def compute(self, run):
        if not isinstance(run, Run):
            run = Run(run)
        box = Box.from_config(run.config)
        if not (box.periodic_x and box.periodic_y):
            raise ValueError(f"{run.path}: a free slab needs both axes periodic ([domain] periodic_x, periodic_y)")
        held = [f"[wall.{w}]" for w in run.sections("wall")]
        held += [f"[group.{g}] ({k.get('motion')})" for g, k in run.sections("group").items()
                 if k.get("motion") in ("fixed", "prescribed")]
        if not held and len(run.snapshots):
            motion = run.snapshots[-1].particles.get("motion")
            if motion is not None and np.any((motion == 1) | (motion == 2)):
                held.append(f"{int(np.count_nonzero((motion == 1) | (motion == 2)))} fixed or prescribed disks")
        if held:
            raise ValueError(f"{run.path}: forces from outside the disks ({', '.join(held)}) are not in the "
                             f"pressure tensor: the slab's tension needs none")
        e = run.energy
        for c in ("p_xx", "p_yy", "kinetic", "n_particles"):
            if c not in e.dtype.names:
                raise ValueError(f"{run.path}: energy.csv has no column {c!r}")
        normal = self.normal
        if normal is None:
            if len(run.snapshots) == 0:
                raise ValueError(f"{run.path}: no snapshot to find the slab's normal from: give it")
            normal = normal_axis(run.snapshots[-1])
        steps = e["step"]
        start = int(steps[len(steps) // 2]) if self.from_step is None else int(self.from_step)
        keep = steps >= start
        if np.count_nonzero(keep) < 2 * self.min_blocks:
            raise ValueError(f"{run.path}: {np.count_nonzero(keep)} logged rows from step {start}: need at "
                             f"least {2 * self.min_blocks} (log more often, or run longer)")
        L = box.Ly if normal == "y" else box.Lx
        pn, pt = (e["p_yy"], e["p_xx"]) if normal == "y" else (e["p_xx"], e["p_yy"])
        g = 0.5 * L * (pn - pt)[keep]
        try:
            b = stats.block_error(g, self.min_blocks)
        except ValueError as err:
            raise ValueError(f"{run.path}: energy.csv p_xx, p_yy from step {start}: {err}") from None
        self.gamma, self.gamma_se, self.gamma_se_naive = b["mean"], b["se"], b["se_naive"]
        self.se_levelled = b["levelled"]
        self.n_blocks, self.block_length = b["n_blocks"], b["block_length"]
        self.n_samples = int(g.size)
        self.normal_axis, self.from_step_used = normal, start
        self.kinetic_energy = float(np.mean(e["kinetic"][keep] / e["n_particles"][keep]))
        self.series, self.steps = g, steps[keep]
        return self

    def to_dict(self):
        return {"gamma": self.gamma, "gamma_se": self.gamma_se, "gamma_se_naive": self.gamma_se_naive,
                "se_levelled": self.se_levelled,
                "normal_axis": self.normal_axis, "kinetic_energy": self.kinetic_energy,
                "n_blocks": self.n_blocks, "block_length": self.block_length,
                "n_samples": self.n_samples, "from_step": self.from_step_used}


def calibrate_correction(points, gamma, kinetic_energy, sigma):
    """The correction that gives a fluid the tension ``gamma`` at a kinetic
    energy per disk ``kinetic_energy`` [J], from a slab scan of its law.

    ``points`` are ``(reduced_temperature, ratio)`` pairs from slab runs of
    one pair law: ``kT / (g sigma)`` and the measured ``gamma_slab / g``
    (g = gamma x correction; the law is one curve in these units, whatever
    g). The correction c must satisfy ``c ratio(kT / (c gamma sigma)) = 1``:
    raising c raises g and also cools the fluid in its own units. The ratio
    is interpolated linearly in the reduced temperature between the scan's
    points (their means where several seeds share one), and only within the
    scan: no extrapolation. Runs whose reduced temperatures agree to 0.02
    (seeds of one scan point, whose measured kinetic energies differ a
    little) count as one point.

    Returns ``{"correction", "reduced_temperature", "ratio"}`` at the root;
    ValueError when no correction within the scan gives ``gamma``, with the
    largest tension it can give.
    """
    if not (gamma > 0 and kinetic_energy > 0 and sigma > 0):
        raise ValueError("gamma, kinetic_energy and sigma must be positive")
    pts = sorted((float(t), float(f)) for t, f in points)
    for t, f in pts:
        if not f < 1:
            raise ValueError(f"a slab at kT / (g sigma) = {t:.3g} has gamma_slab / g = {f:.3g}: above the law's g, "
                             f"a solid's surface stress rather than a liquid's tension; leave that run out")
    # neighbours within 0.02 of the group's first are one point: its mean temperature and ratio
    groups = []
    for t, f in pts:
        if groups and t - groups[-1][0][0] <= 0.02:
            groups[-1].append((t, f))
        else:
            groups.append([(t, f)])
    ts = np.array([np.mean([t for t, _ in g]) for g in groups])
    fs = np.array([np.mean([f for _, f in g]) for g in groups])
    if len(ts) < 2:
        raise ValueError("a calibration needs slab runs at two temperatures at least")
    # c on a fine grid across the scan: T* = kT / (c gamma sigma) within [ts[0], ts[-1]]
    c = np.geomspace(kinetic_energy / (gamma * sigma * ts[-1]), kinetic_energy / (gamma * sigma * ts[0]), 4001)
    h = c * np.interp(kinetic_energy / (c * gamma * sigma), ts, fs)
    above = np.flatnonzero(np.diff(np.sign(h - 1.0)) != 0)
    if above.size == 0:
        scan = (f"no correction within the scanned temperatures (kT / (g sigma) from {ts[0]:.3g} to "
                f"{ts[-1]:.3g}) gives a tension of {gamma:g} J/m^2 at {kinetic_energy:g} J")
        if h.max() < 1:
            k = int(np.argmax(h))
            raise ValueError(f"{scan}: the most is {h[k] * gamma:.3g} J/m^2, at correction {c[k]:.4g} "
                             f"(kT / (g sigma) = {kinetic_energy / (c[k] * gamma * sigma):.3g}); a larger g needs a "
                             f"higher kinetic energy to stay liquid: heat the fluid, or scan colder")
        k = int(np.argmin(h))
        raise ValueError(f"{scan}: the least is {h[k] * gamma:.3g} J/m^2, at correction {c[k]:.4g} "
                         f"(kT / (g sigma) = {kinetic_energy / (c[k] * gamma * sigma):.3g}); cool the fluid, or "
                         f"scan hotter")
    k = int(above[0])
    # linear between the grid points around the root
    c0 = c[k] + (1.0 - h[k]) * (c[k + 1] - c[k]) / (h[k + 1] - h[k])
    t0 = kinetic_energy / (c0 * gamma * sigma)
    return {"correction": float(c0), "reduced_temperature": float(t0),
            "ratio": float(np.interp(t0, ts, fs))}


def slab_state(run, from_step=None):
    """A slab run's tension in its law's own units: a dict of ``gamma`` (its
    Kirkwood-Buff tension from ``from_step`` on, SlabTension's default
    without), ``kinetic_energy`` (per disk), ``g`` (gamma x correction of its
    one attracting material), ``sigma`` (the first snapshot's mean disk
    diameter), ``reduced_temperature`` (kT / (g sigma)) and ``ratio``
    (gamma / g)."""
    run = run if isinstance(run, Run) else Run(run)
    t = SlabTension(from_step=from_step).compute(run)
    mats = [k for k, v in run.config.items() if k.startswith("material.") and v.get("attraction", True)
            is not False and "gamma" in v]
    if len(mats) != 1:
        raise ValueError(f"{run.path}: a slab of one attracting material is needed, found {len(mats)}")
    m = run.config[mats[0]]
    g = float(m["gamma"]) * float(m.get("correction", 1.0))
    sigma = 2 * float(np.mean(run.snapshots[0].particles["radius"]))
    return {"gamma": t.gamma, "kinetic_energy": t.kinetic_energy, "g": g, "sigma": sigma,
            "reduced_temperature": t.kinetic_energy / (g * sigma), "ratio": t.gamma / g}


def slab_points(runs):
    """``(kT / (g sigma), gamma_slab / g)`` of slab runs (directories or
    :class:`Run`), for :func:`calibrate_correction` (:func:`slab_state`)."""
    out = []
    for r in runs:
        st = slab_state(r)
        out.append((st["reduced_temperature"], st["ratio"]))
    return out


def write_calibrated(template, out_path, material, correction, note):
    """Copy the configuration ``template`` to ``out_path`` with ``[material.NAME]
    correction`` set to ``correction`` and ``note`` as a comment above it
    (the rest, comments too, as it was)."""
    with open(template) as f:
        lines = f.read().splitlines()
    header = f"[material.{material}]"
    try:
        start = next(k for k, s in enumerate(lines) if s.strip() == header)
    except StopIteration:
        raise ValueError(f"{template}: no {header}") from None
    end = next((k for k in range(start + 1, len(lines)) if lines[k].strip().startswith("[")), len(lines))
    body = [s for s in lines[start + 1:end] if not s.split("=")[0].strip() == "correction"]
    new = [header] + [f"; {s}" for s in note.splitlines()] + [f"correction = {correction!r}"] + body
    with open(out_path, "w") as f:
        f.write("\n".join(lines[:start] + new + lines[end:]) + "\n")
    return out_path


# ---------------------------------------------------------------- capillary waves

def interface_heights(snapshot, column=2.0, normal="y"):
    """The heights of a slab's two interfaces in columns along it.

    The slab lies across ``normal`` in a box periodic along both axes. In
    each column of width about ``column`` (the box's side split into whole
    columns), each interface's height is its Gibbs dividing surface: the
    slab's centre (the circular mean of the centres across ``normal``) plus
    the disks' area in that half of the column over the liquid's area
    fraction (taken in the middle fifth of the slab) and the column's width.
    Returns ``(upper, lower)``, arrays of one height per column [m], lower
    counted downwards, and the column width.
    """
    box = snapshot.box
    p = snapshot.particles
    if normal == "y":
        a, n, la, ln = p["x"], p["y"], box.Lx, box.Ly
        a0, n0 = box.xmin, box.ymin
    else:
        a, n, la, ln = p["y"], p["x"], box.Ly, box.Lx
        a0, n0 = box.ymin, box.xmin
    area = np.pi * p["radius"] ** 2
    theta = 2 * np.pi * (n - n0) / ln
    centre = n0 + ln * (np.arctan2(np.sum(area * np.sin(theta)), np.sum(area * np.cos(theta))) / (2 * np.pi)) % ln
    rel = (n - centre + ln / 2) % ln - ln / 2          # in [-ln/2, ln/2): 0 at the slab's centre
    ncol = max(1, int(round(la / column)))
    w = la / ncol
    col = np.minimum(((a - a0) % la / w).astype(int), ncol - 1)
    half_thick = np.sum(area) / (la * 2)               # if it were all liquid of fraction 1
    mid = np.abs(rel) < 0.2 * half_thick
    if not np.any(mid):
        raise ValueError(f"{snapshot.path}: no disks in the middle of the slab")
    rho = np.sum(area[mid]) / (la * 0.4 * half_thick)
    up = np.bincount(col[rel >= 0], weights=area[rel >= 0], minlength=ncol) / (rho * w)
    down = np.bincount(col[rel < 0], weights=area[rel < 0], minlength=ncol) / (rho * w)
    return up, down, w


class CapillaryWaves:
    """``CapillaryWaves(from_step=None, column=2.0).compute(runs)``: the
    tension from the capillary broadening of a slab's interfaces.

    In 2D an interface of length L between periodic edges has a mean square
    width ``w^2 = w0^2 + kT L / (12 gamma)`` (each mode q of amplitude
    kT / (gamma L q^2), summed: sum 1/n^2 = pi^2 / 6), w0 the part that does
    not grow with L (the columns' own density noise, the interface's
    intrinsic width). Each run gives w^2: the variance of its interfaces'
    heights along them (:func:`interface_heights`), over both interfaces
    and every snapshot from ``from_step`` (default: the second half of the
    run). The slope of w^2 against L over runs of two lengths or more (a
    least-squares line through every run) gives ``gamma = kT / (12 slope)``
    with kT the runs' mean kinetic energy per disk; its error is the
    slope's, from the runs' scatter about the line.
    """

    def __init__(self, from_step=None, column=2.0):
        self.from_step, self.column = from_step, column

    def width(self, run):
        run = run if isinstance(run, Run) else Run(run)
        snaps = run.snapshots
        last = snaps[-1].step
        start = self.from_step if self.from_step is not None else last // 2
        w2 = []
        for s in snaps:
            if s.step < start:
                continue
            up, down, _ = interface_heights(s, self.column)
            w2 += [float(np.var(up)), float(np.var(down))]
        if len(w2) < 4:
            raise ValueError(f"{run.path}: {len(w2) // 2} snapshots from step {start}; at least 2 are needed")
        e = run.energy
        keep = e["step"] >= start
        kt = float(np.mean(e["kinetic"][keep] / e["n_particles"][keep]))
        return {"run": str(run.path), "length": float(snaps[-1].box.Lx), "w2": float(np.mean(w2)),
                "w2_se": float(np.std(w2, ddof=1) / np.sqrt(len(w2))), "n_samples": len(w2),
                "kinetic_energy": kt}

    def compute(self, runs):
        pts = [self.width(r) for r in runs]
        L = np.array([p["length"] for p in pts])
        w2 = np.array([p["w2"] for p in pts])
        if len(set(L)) < 2 or len(L) < 3:
            raise ValueError("capillary waves need runs of two box lengths at least, and three runs for the "
                             "slope's error")
        A = np.column_stack([np.ones_like(L), L])
        coef, res, _, _ = np.linalg.lstsq(A, w2, rcond=None)
        dof = len(L) - 2
        resid = w2 - A @ coef
        s2 = float(resid @ resid / dof) if dof > 0 else float("nan")
        cov = s2 * np.linalg.inv(A.T @ A)
        slope, slope_se = float(coef[1]), float(np.sqrt(cov[1, 1]))
        kt = float(np.mean([p["kinetic_energy"] for p in pts]))
        gamma = kt / (12 * slope)
        return {"gamma": gamma, "gamma_se": abs(gamma) * slope_se / abs(slope), "slope": slope,
                "slope_se": slope_se, "intercept": float(coef[0]), "kinetic_energy": kt,
                "column": self.column, "points": pts}


def calibrate_config(slabs, template, out_path, material=None, gamma=None, kinetic_energy=None, sigma=None):
    """:func:`calibrate_correction` for the run configured by ``template``,
    from the slab runs ``slabs``, written into ``out_path``
    (:func:`write_calibrated`). Unless given: the material is the only
    attracting one, gamma its gamma, the kinetic energy its one
    thermostat's, sigma twice the one radius its blocks give. Returns the
    calibration with ``material, gamma, kinetic_energy, sigma, n_runs,
    config``."""
    import configparser

    cp = configparser.ConfigParser(interpolation=None, inline_comment_prefixes=(";", "#"))
    cp.optionxform = str
    if not cp.read(template):
        raise ValueError(f"{template}: no such file")
    if material is None:
        mats = [s.split(".", 1)[1] for s in cp.sections() if s.startswith("material.") and "gamma" in cp[s]]
        if len(mats) != 1:
            raise ValueError(f"{template}: give --material (attracting materials: {', '.join(mats)})")
        material = mats[0]
    sec = cp[f"material.{material}"]
    gamma = gamma if gamma is not None else float(sec["gamma"])
    if kinetic_energy is None:
        ths = [s for s in cp.sections() if s.startswith("thermostat.")]
        if len(ths) != 1:
            raise ValueError(f"{template}: give --kinetic-energy ({len(ths)} thermostats)")
        kinetic_energy = float(cp[ths[0]]["kinetic_energy"])
    if sigma is None:
        radii = [float(cp[s]["radius"]) for s in cp.sections() if s.startswith("particles.")
                 and cp[s].get("material") == material and "radius" in cp[s]]
        if not radii or len(set(radii)) != 1:
            raise ValueError(f"{template}: give --sigma (the disks of {material!r} have no one radius)")
        sigma = 2 * radii[0]
    pts = slab_points(slabs)
    cal = calibrate_correction(pts, gamma, kinetic_energy, sigma)
    note = (f"correction calibrated by dem2d-analysis calibrate-correction: a free slab of this law has the "
            f"tension gamma = {gamma:g} J/m^2 at {kinetic_energy:g} J per disk\n"
            f"with it (kT / (g sigma) = {cal['reduced_temperature']:.4g}, gamma_slab / g = {cal['ratio']:.4g}), "
            f"from {len(pts)} slab runs; was {sec.get('correction', '1')}")
    write_calibrated(template, out_path, material, cal["correction"], note)
    return {**cal, "material": material, "gamma": gamma, "kinetic_energy": kinetic_energy, "sigma": sigma,
            "n_runs": len(pts), "config": str(out_path)}
