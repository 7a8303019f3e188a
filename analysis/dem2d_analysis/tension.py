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
