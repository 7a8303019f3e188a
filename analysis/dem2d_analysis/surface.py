"""The fluid's surface energy read off a Du Noüy probe (the paper's 3.3).

A rigid close-packed probe stands through the surface of a liquid that
wets it. The liquid's surface, meeting the probe's two sides, pulls it down
with its tension on each side: per unit thickness the vertical force on the
probe is ``F = 2 gamma`` (eq. 19, ``gamma = F / 2``). dem2d writes the force
of the rest of the system on each horizontal layer of the probe at every
step (``probes.h5``, ``[group.NAME] layers``); the reading is the vertical
force on the *middle section*, the layers away from the probe's two ends:

- the lowest layers carry the probe's bottom face, where the liquid below
  pushes up (buoyancy) and attracts down, and the highest its top face;
  neither is the surface's pull on the sides (the paper's "end artefacts");
- on a side layer inside the liquid, or in the vapour, the vertical forces
  cancel on average; where the surface meets the side they do not.

So ``gamma(t) = -sum over the middle layers of fy(t) / 2`` (fy < 0 pulls
down), for the whole force and for its attractive (Mie branch) part. The
mean is taken over a hold phase (from the probe's ``stop_step`` on, unless
``from_step`` says otherwise). The per-step reading is noisy and
correlated, so its error is the blocked error of the mean
(:func:`stats.block_error`), and the half-life of its autocorrelation
(an exponential fitted to it, :func:`stats.exponential_fit`) says how many
steps make one independent value. A single run's error understates the
truth where slow modes outlast the blocks: the spread over seeds
(:func:`over_seeds`) is the error to report.
"""
import dataclasses
import math

import numpy as np

from . import stats
from .run import Run

#: layers left out at each end of the probe: the attraction of the liquid
#: at its bottom face reaches about three layers of close-packed rows in
#: (the per-layer means of configs/paper/du_nouy.ini fall from 0.48 N at the
#: lowest layer to 0.002 N at the fourth)
SKIP_LAYERS = 3
#: the paper's moving average (figure 14)
MOVING_AVERAGE = 500


@dataclasses.dataclass
class SurfaceEnergyResult:
    """The probe's reading of one run. Forces in N, gamma in J/m^2."""
    run: str
    probe: str
    gamma_mean: float
    gamma_std: float
    gamma_se: float
    se_levelled: bool
    gamma_se_naive: float
    attractive_mean: float
    attractive_std: float
    attractive_se: float
    gamma_input: float
    correction: float
    half_life_steps: float
    half_life_time: float
    tau_steps: float
    reached_floor: bool
    normal_pvalue: float
    skew: float
    n_samples: int
    from_step: int
    layers: tuple
    n_layers: int
    dt: float
    step: np.ndarray = dataclasses.field(repr=False)
    gamma: np.ndarray = dataclasses.field(repr=False)
    gamma_attractive: np.ndarray = dataclasses.field(repr=False)
    layer_fy: np.ndarray = dataclasses.field(repr=False)
    y_edges: np.ndarray = dataclasses.field(repr=False)
    acf: np.ndarray = dataclasses.field(repr=False)

    def to_dict(self):
        """The numbers (not the series) as a dict for JSON."""
        skip = {"step", "gamma", "gamma_attractive", "layer_fy", "y_edges", "acf"}
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name not in skip}
        out["layers"] = list(self.layers)
        return out


def _probe_group(run, probe):
    probes = run.probes
    if not probes:
        raise ValueError(f"{run.path}: no probes.h5 (a prescribed [group.NAME] needs layers = N)")
    if probe is None:
        if len(probes) != 1:
            raise ValueError(f"{run.path}: several layered probes ({', '.join(probes)}): give the probe")
        probe = next(iter(probes))
    if probe not in probes:
        raise ValueError(f"{run.path}: no layered probe {probe!r} (probes: {', '.join(probes)})")
    return probe, probes[probe]


def _probe_material(run, probe):
    """gamma and correction of the probe's material (of its first disk)."""
    snap = run.snapshots[0]
    p = snap.particles
    if probe not in snap.groups:
        raise ValueError(f"{run.path}: the first snapshot has no group {probe!r}")
    mine = p["group"] == snap.groups.index(probe)
    mats = set(int(m) for m in p["material"][mine])
    if len(mats) != 1:
        raise ValueError(f"{run.path}: the probe {probe!r} is made of {len(mats)} materials; one is needed")
    name = snap.materials["name"][mats.pop()]
    sec = run.config.get(f"material.{name}", {})
    if "gamma" not in sec:
        raise ValueError(f"{run.path}: the probe's material {name!r} has no gamma")
    return float(sec["gamma"]), float(sec.get("correction", 1.0))


class SurfaceEnergy:
    """``SurfaceEnergy(probe=None, from_step=None, skip=SKIP_LAYERS).compute(run)``.

    ``skip`` layers are left out at each end (or give ``layers`` as a
    (first, last) pair of layer indices, both kept, lowest layer 0);
    ``from_step`` is the first step that counts (default: the probe's
    ``stop_step``, the start of the hold).
    """

    def __init__(self, probe=None, from_step=None, skip=SKIP_LAYERS, layers=None, min_blocks=16):
        if skip is not None and (int(skip) != skip or skip < 0):
            raise ValueError(f"skip must be a whole number >= 0, not {skip}")
        self.probe, self.from_step, self.skip = probe, from_step, skip
        self.layers, self.min_blocks = layers, min_blocks

    def compute(self, run):
        run = run if isinstance(run, Run) else Run(run)
        probe, pr = _probe_group(run, self.probe)
        n_layers = pr["fy"].shape[1]
        if self.layers is not None:
            lo, hi = (int(v) for v in self.layers)
        else:
            lo, hi = self.skip, n_layers - 1 - self.skip
        if not (0 <= lo <= hi < n_layers):
            raise ValueError(f"{run.path}: the middle section {lo}..{hi} is not within the probe's "
                             f"{n_layers} layers")
        group = run.config.get(f"group.{probe}", {})
        from_step = self.from_step
        if from_step is None:
            if "stop_step" not in group:
                raise ValueError(f"{run.path}: the probe {probe!r} has no stop_step, so no hold phase to "
                                 f"measure in: give from_step")
            from_step = int(group["stop_step"])
        step = np.asarray(pr["step"])
        keep = step >= from_step
        if np.count_nonzero(keep) < 4 * self.min_blocks:
            raise ValueError(f"{run.path}: {np.count_nonzero(keep)} steps from step {from_step} on; "
                             f"at least {4 * self.min_blocks} are needed")
        fy = np.asarray(pr["fy"])[keep]
        fya = np.asarray(pr["fy_attractive"])[keep]
        g = -fy[:, lo:hi + 1].sum(axis=1) / 2
        ga = -fya[:, lo:hi + 1].sum(axis=1) / 2
        be = stats.block_error(g, self.min_blocks)
        ba = stats.block_error(ga, self.min_blocks)
        dt = run.config.get("run", {}).get("dt")
        if not isinstance(dt, (int, float)):
            # dt = auto: the mean step of the hold
            t = np.asarray(pr["time"])[keep]
            dt = float((t[-1] - t[0]) / (step[keep][-1] - step[keep][0]))
        dt = float(dt)
        acf = stats.autocorrelation(g, min(len(g) - 1, 2000))
        fit = stats.exponential_fit(acf, dt)
        nf = stats.normal_fit(g)
        gamma_in, corr = _probe_material(run, probe)
        return SurfaceEnergyResult(
            run=str(run.path), probe=probe,
            gamma_mean=float(np.mean(g)), gamma_std=float(np.std(g, ddof=1)), gamma_se=be["se"],
            se_levelled=be["levelled"], gamma_se_naive=be["se_naive"],
            attractive_mean=float(np.mean(ga)), attractive_std=float(np.std(ga, ddof=1)),
            attractive_se=ba["se"], gamma_input=gamma_in, correction=corr,
            half_life_steps=fit["half_life_lags"], half_life_time=fit["half_life_time"],
            tau_steps=fit["tau_lags"], reached_floor=fit["reached_floor"],
            normal_pvalue=nf["normality_p"], skew=nf["skew"], n_samples=int(len(g)),
            from_step=int(from_step), layers=(lo, hi), n_layers=int(n_layers), dt=dt,
            step=step[keep], gamma=g, gamma_attractive=ga, layer_fy=np.asarray(pr["fy"]),
            y_edges=np.asarray(pr["y_edges"]), acf=acf)


def over_seeds(results):
    """The spread of several runs' readings (seeds of one set-up): the mean
    of their means, its standard deviation and standard error
    (sd / sqrt(n)), for the whole force and its attractive part."""
    if len(results) < 2:
        raise ValueError("the spread over seeds needs at least two runs")
    m = np.array([r.gamma_mean for r in results])
    a = np.array([r.attractive_mean for r in results])
    n = len(m)
    return {"n_runs": n, "gamma_mean": float(m.mean()), "gamma_sd": float(m.std(ddof=1)),
            "gamma_se": float(m.std(ddof=1) / math.sqrt(n)),
            "attractive_mean": float(a.mean()), "attractive_sd": float(a.std(ddof=1)),
            "attractive_se": float(a.std(ddof=1) / math.sqrt(n)),
            "gamma_input": results[0].gamma_input, "correction": results[0].correction,
            "half_life_steps": float(np.mean([r.half_life_steps for r in results]))}
