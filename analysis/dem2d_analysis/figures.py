"""The paper's figures, and the plots of the analysis commands, as PNG files.

Each ``figure_N(path, ...)`` draws one figure of the paper from the analysis
functions and returns the numbers it plotted (a dict, the ``--json`` of
``dem2d-analysis figure N``). :data:`FIGURES` maps the figure's name to its
function; :func:`figure` dispatches. Figures 8-16 are drawn from runs of
configs/paper; without them they raise :class:`NeedsCampaign`.
matplotlib is used without pyplot (no display, no global state).
"""
import numpy as np

from . import mie, mie_family, pore, shells, splitting
from .distributions import maxwell_boltzmann_speed


class NeedsCampaign(NotImplementedError):
    """A figure drawn from runs that are not there yet."""


def _figure(nrows=1, ncols=1, size=(6.4, 4.8)):
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, layout="constrained")
    return fig, fig.subplots(nrows, ncols, squeeze=False)


def _save(fig, path):
    fig.savefig(path, dpi=120)
    return str(path)


# ---------------------------------------------------------------- figure 1

def figure_1(path, family=None):
    """Effective range r_1/2 against the stiffness at contact of the Mie laws
    3 <= a < b <= 12 (paper figure 1), the chosen 6/7 and Lennard-Jones 6/12
    labelled."""
    f = family or mie_family.MieFamily().compute()
    fig, ax = _figure()
    ax = ax[0, 0]
    sc = ax.scatter(f.stiffness, f.r_half, c=f.a, cmap="viridis", s=22, zorder=2)
    fig.colorbar(sc, ax=ax, label="attractive exponent a")
    for (a, b), text, offset in (((6, 7), "6/7 (chosen)", (10, 70)),
                                 ((6, 12), "6/12 (Lennard-Jones)", (25, 55)),
                                 ((7, 8), "7/8", (15, -38))):
        law = f.law(a, b)
        ax.scatter([law["stiffness"]], [law["r_half"]], s=80, facecolors="none",
                   edgecolors="red", zorder=3)
        ax.annotate(f"{text}\n$k\\sigma/\\gamma$ = {law['stiffness']:g}, "
                    f"$r_{{1/2}}$ = {law['r_half']:.3f} $\\sigma$",
                    (law["stiffness"], law["r_half"]), textcoords="offset points",
                    xytext=offset, fontsize=8, color="red",
                    arrowprops=dict(arrowstyle="-", color="red", lw=0.6))
    ax.set_xlabel(r"stiffness at contact $k\,\sigma/\gamma = a\,b$")
    ax.set_ylabel(r"effective range $r_{1/2}/\sigma$")
    ax.set_ylim(1.0, None)
    ax.set_title(r"Mie laws $w = -A r^{-a} + B r^{-b}$, $3 \leq a < b \leq 12$")
    ax.grid(alpha=0.3)
    _save(fig, path)
    return f.to_dict()


# ---------------------------------------------------------------- figures 3, 4

def _law_curves(d, gamma, stiffness_factor, r):
    """The chosen law (spring below sigma) and the bare Mie 6/7 law continued below sigma."""
    g, sigma = gamma, d
    c = mie.curves(sigma=sigma, gamma=gamma, stiffness_factor=stiffness_factor,
                   cutoff_factor=1e3, r=r)
    s = sigma / r
    bare = {"energy": g * sigma * s**6 * (6 * s - 7),
            "force": mie.K_MIE * g * s**7 * (s - 1.0),
            "stiffness": mie.K_MIE * g * s**7 * (8 * s - 7) / r}
    return c, bare


def figure_3(path, d=1.0, gamma=0.039, stiffness_factor=4.0):
    """Pair energy and force of the chosen law against the distance (paper
    figure 3): two disks of diameter d = 1 m, gamma = 0.039 J/m^2; below
    sigma the spring of stiffness 4 k_mie (solid) and, dashed, the bare Mie
    law it replaces."""
    r = np.linspace(0.94 * d, 3.0 * d, 1031)
    c, bare = _law_curves(d, gamma, stiffness_factor, r)
    fig, axes = _figure(2, 1, (6.4, 6.4))
    inside = r < d
    for ax, key, label in ((axes[0, 0], "energy", "pair energy $w$ [J]"),
                           (axes[1, 0], "force", "force $-dw/dr$ [N] (positive: repulsive)")):
        ax.plot(r[~inside], c[key][~inside], color="C0", label="Mie 6/7 ($r > \\sigma$)")
        ax.plot(r[inside], c[key][inside], color="C3",
                label=f"spring $k_{{rep}} = {stiffness_factor:g}\\cdot 42 g/\\sigma$ ($r < \\sigma$)")
        ax.plot(r[inside], bare[key][inside], color="C0", ls="--", lw=1,
                label="Mie 6/7 continued")
        ax.axvline(d, color="gray", lw=0.6)
        ax.axhline(0, color="gray", lw=0.6)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylim(-1.15 * gamma * d, 0.15 * gamma * d)
    axes[0, 0].legend(fontsize=8)
    axes[1, 0].set_ylim(-2.6 * gamma, 1.08 * float(c["force"][0]))
    axes[1, 0].set_xlabel(r"centre distance $r$ [m] ($\sigma$ = d = %g m)" % d)
    axes[0, 0].set_title(f"the chosen law, d = {d:g} m, $\\gamma$ = {gamma:g} J/m$^2$")
    _save(fig, path)
    k = np.argmin(c["force"])
    return {"d": d, "gamma": gamma, "stiffness_factor": stiffness_factor,
            "energy_min": float(c["energy"].min()), "r_energy_min": float(r[np.argmin(c["energy"])]),
            "force_min": float(c["force"][k]), "r_force_min": float(r[k]),
            "r_first": float(r[0]), "force_first": float(c["force"][0])}


def figure_4(path, d=1.0, gamma=0.039, stiffness_factor=4.0):
    """Stiffness d^2w/dr^2 against the distance (paper figure 4): the chosen
    law (the spring's k_rep = 4 * 42 g / sigma below sigma, a jump at
    sigma) and the bare Mie law it replaces there."""
    r = np.linspace(0.9 * d, 3.0 * d, 841)
    c, bare = _law_curves(d, gamma, stiffness_factor, r)
    k_mie = mie.K_MIE * gamma / d
    k_rep = stiffness_factor * k_mie
    fig, ax = _figure()
    ax = ax[0, 0]
    inside = r < d
    ax.plot(r[~inside], c["stiffness"][~inside], color="C0", label="Mie 6/7 ($r > \\sigma$)")
    ax.plot(r[inside], c["stiffness"][inside], color="C3", label="chosen: spring ($r < \\sigma$)")
    ax.plot(r[inside], bare["stiffness"][inside], color="C0", ls="--", lw=1,
            label="Mie 6/7 continued")
    ax.axhline(k_rep, color="C3", lw=0.6, ls=":")
    ax.axhline(k_mie, color="C0", lw=0.6, ls=":")
    ax.annotate(f"$k_{{rep}}$ = {k_rep:.4g} N/m", (2.0 * d, k_rep), xytext=(0, 4),
                textcoords="offset points", fontsize=8, color="C3")
    ax.annotate(f"$k_{{mie}} = 42 g/\\sigma$ = {k_mie:.4g} N/m", (1.6 * d, k_mie),
                xytext=(0, 4), textcoords="offset points", fontsize=8, color="C0")
    ax.axvline(d, color="gray", lw=0.6)
    ax.axhline(0, color="gray", lw=0.6)
    ax.set_ylim(-0.3 * k_mie, 1.5 * k_rep)
    ax.set_xlabel(r"centre distance $r$ [m] ($\sigma$ = d = %g m)" % d)
    ax.set_ylabel(r"stiffness $d^2w/dr^2$ [N/m]")
    ax.set_title(f"stiffness of the chosen law, d = {d:g} m, $\\gamma$ = {gamma:g} J/m$^2$")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _save(fig, path)
    return {"d": d, "gamma": gamma, "k_mie": k_mie, "k_rep": k_rep,
            "r_zero_stiffness": 8.0 / 7.0 * d}


# ---------------------------------------------------------------- figure 5b

def figure_5b(path):
    """Child over parent radius and area lost for n = 2..7 equal children
    inside the parent (paper figure 5b)."""
    t = splitting.table()
    n = [x["n"] for x in t]
    fig, ax = _figure()
    ax = ax[0, 0]
    ax.plot(n, [x["radius_ratio"] for x in t], "o-", label="radius ratio r/R")
    ax.plot(n, [x["area_lost"] for x in t], "s-", label="area lost $1 - n (r/R)^2$")
    for x in t:
        ax.annotate(f"{x['radius_ratio']:.4f}", (x["n"], x["radius_ratio"]), xytext=(4, 6),
                    textcoords="offset points", fontsize=7, color="C0")
        ax.annotate(f"{x['area_lost']:.4f}", (x["n"], x["area_lost"]), xytext=(-38, -12),
                    textcoords="offset points", fontsize=7, color="C1")
    ax.axvline(3, color="gray", lw=0.6, ls=":")
    ax.set_xlabel("number of children n")
    ax.set_ylabel("fraction of the parent")
    ax.set_title("splitting a parent disk into n equal children (3 chosen)")
    ax.set_ylim(0.15, 0.55)
    ax.set_xlim(1.5, 7.5)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _save(fig, path)
    return {"children": t}


# ---------------------------------------------------------------- figure 6

def shells_geometry(n_shells=4, d=0.5):
    """The fixed disks of ``n_shells`` shells around the probe's site at the
    origin, as configs/paper/shells.ini's generator places them (columns
    along y, the flat face at x = -h, h = d sqrt(3) / 2, the packing on the
    -x side): arrays ``x, y`` [m] and ``shell`` (1 = the probe's two
    neighbours), in the order of :func:`shells.shell_sites` mapped from its
    rows (``r``, parallel to the face) to these columns."""
    q, r, _, k = shells.shell_sites(n_shells)
    h = d * np.sqrt(3.0) / 2.0
    # shell_sites' row r is the generator's column q (x = r h), its q along the column
    return r * h, (q + 0.5 * r) * d, k


def figure_6(path, n_shells=4, d=0.5, gamma=1.0, shift=1.0, cutoff_factor=20.0):
    """Paper figure 6: a probe disk pulled off the flat face of a fixed
    close packing of ``n_shells`` shells (paper 3.1, configs/paper/shells.ini:
    d = 0.5 m, gamma = 1 J/m^2, cut at 20 sigma), drawn from the model: the
    shells in grey shades (shell 1, the probe's two neighbours, darkest),
    the probe's start (touching them) dashed, the probe ``shift`` diameters
    to the right of it with the arrow of its motion, and on every disk the
    direction of the Mie force of all the others (the probe included) as a
    line from its centre. Returns the disks, their shells and forces."""
    from matplotlib.patches import Circle

    if int(n_shells) != n_shells or n_shells < 1:
        raise ValueError(f"n_shells must be a whole number >= 1, not {n_shells!r}")
    if not (shift >= 0 and np.isfinite(shift)):
        raise ValueError(f"shift must be a number >= 0 (diameters), not {shift!r}")
    x, y, k = shells_geometry(int(n_shells), d)
    px = shift * d
    ax_all = np.concatenate([x, [px]])
    ay_all = np.concatenate([y, [0.0]])
    dx = ax_all[:, None] - ax_all[None, :]
    dy = ay_all[:, None] - ay_all[None, :]
    r = np.hypot(dx, dy)
    np.fill_diagonal(r, 1.0)
    f = mie.force(r, d, gamma, cutoff_factor=cutoff_factor)      # positive: repulsive
    np.fill_diagonal(f, 0.0)
    fx, fy = (f * dx / r).sum(axis=1), (f * dy / r).sum(axis=1)
    fig, ax = _figure(size=(6.4, 6.0))
    ax = ax[0, 0]
    shade = {j: str(0.35 + 0.5 * (j - 1) / max(1, n_shells - 1)) for j in range(1, int(n_shells) + 1)}
    for a, b, j in zip(x, y, k):
        ax.add_patch(Circle((a, b), d / 2, facecolor=shade[int(j)], edgecolor="0.2", linewidth=0.4))
    ax.add_patch(Circle((0.0, 0.0), d / 2, fill=False, linestyle="--", edgecolor="k", linewidth=0.9))
    ax.add_patch(Circle((px, 0.0), d / 2, facecolor="0.1", edgecolor="k", linewidth=0.6))
    big = float(np.max(np.hypot(fx, fy)))
    for a, b, u, v in zip(ax_all, ay_all, fx, fy):
        n = float(np.hypot(u, v))
        if n > 1e-9 * big:
            ax.plot([a, a + 0.4 * d * u / n], [b, b + 0.4 * d * v / n], "-", color="w" if a == px else "k",
                    lw=0.8)
    ax.annotate("", xy=(px + 1.4 * d, 0.0), xytext=(px + 0.6 * d, 0.0),
                arrowprops=dict(arrowstyle="->", color="k", lw=1.2))
    ax.set_aspect("equal")
    ax.set_xlim(float(np.min(x)) - d, px + 2.0 * d)
    ax.set_ylim(float(np.min(y)) - d, float(np.max(y)) + d)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{len(x)} fixed disks in {int(n_shells)} shells (grey shades) and the probe, moved "
                 f"{shift:g} d to the right\n(dashed: its start); lines: the direction of the force on each "
                 f"disk (d = {d:g} m, $\\gamma$ = {gamma:g} J/m$^2$)", fontsize=9)
    _save(fig, path)
    return {"shells": int(n_shells), "d": d, "gamma": gamma, "shift": shift, "cutoff_factor": cutoff_factor,
            "n_disks": int(len(x)),
            "disks": [{"x": float(a), "y": float(b), "shell": int(j), "fx": float(u), "fy": float(v)}
                      for a, b, j, u, v in zip(x, y, k, fx[:-1], fy[:-1])],
            "probe": {"x0": 0.0, "y0": 0.0, "x": float(px), "y": 0.0, "fx": float(fx[-1]), "fy": float(fy[-1])}}


# ---------------------------------------------------------------- figure 7

def figure_7(path, kmax=10, cutoffs=(3.0, 6.0), gamma=1.0, d=0.5, runs=()):
    """Separation energy against the number of shells (paper figure 7): the
    analytic sums of the uncut law (filled) and the work of the law cut at
    each of ``cutoffs`` sigma (open), and with ``runs`` (directories of
    configs/paper/shells.ini runs, `make -C configs/campaigns shells`) the
    simulated work, one line per step count."""
    sims = {}
    for r in runs:
        from .extraction import Extraction
        from .run import Run

        run = Run(r)
        if "shells" not in run.config.get("particles.block", {}):
            raise ValueError(f"{run.path}: not a run of configs/paper/shells.ini (its configuration has no "
                             "[particles.block] shells); figure 7 draws the shells campaign")
        k = int(run.config["particles.block"]["shells"])
        sims.setdefault(int(run.config["run"]["steps"]), []).append((k, Extraction().compute(run).work_attractive))
    base = shells.ShellSums(kmax, gamma, d).compute()
    cut = [shells.ShellSums(kmax, gamma, d, cutoff=c).compute() for c in cutoffs]
    fig, ax = _figure()
    ax = ax[0, 0]
    ax.plot(base.K, base.work, "o", color="k", label="analytic, uncut")
    for c, s, m in zip(cutoffs, cut, "^sdv"):
        ax.plot(s.K, s.work, m, mfc="none", label=f"analytic, cut at {c:g} $\\sigma$ (force work)")
    for steps in sorted(sims):
        k, w = np.array(sorted(sims[steps])).T
        ax.plot(k, w, "-", lw=1, label=f"dem2d, {steps} steps to 10 d")
    ax.axhline(base.limit_work, color="k", lw=0.6, ls="--")
    ax.annotate(f"infinite lattice, uncut: {base.limit_work:.4f} J ({100 * base.limit:.2f} %)",
                (kmax, base.limit_work), xytext=(-230, -45), textcoords="offset points",
                fontsize=8)
    ax.set_ylim(None, base.limit_work + 0.02 * (base.limit_work - min(base.work)))
    ax.set_xlabel("number of shells K")
    ax.set_ylabel("separation energy [J]")
    ax.set_xticks(base.K)
    ax.set_title(f"probe at a close-packed surface, d = {d:g} m, $\\gamma$ = {gamma:g} J/m$^2$")
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    _save(fig, path)
    return {"uncut": base.to_dict(), "cut": [s.to_dict() for s in cut],
            "simulated": {str(n): [{"K": int(a), "work": float(b)} for a, b in sorted(v)] for n, v in sims.items()}}


# ---------------------------------------------------------------- plots of the commands

def plot_extraction(path, ex):
    """The probe's work against the step, attractive and total, of an
    :class:`~dem2d_analysis.extraction.Extraction`."""
    fig, ax = _figure()
    ax = ax[0, 0]
    ax.plot(ex.step_log, ex.work_log, label="against the attraction")
    ax.plot(ex.step_log, ex.work_total_log, ls="--", label="against the whole force")
    ax.set_xlabel("step")
    ax.set_ylabel("work on the probe [J]")
    ax.set_title(f"[group.{ex.probe}]: E / ({ex.neighbours:g} d $\\gamma$) = {ex.normalised:.4g} "
                 f"(d = {ex.d:.4g} m, $\\gamma$ = {ex.gamma:.4g} J/m$^2$)", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_distributions(path, dist):
    """Six panels of a :class:`~dem2d_analysis.distributions.Distributions`."""
    from matplotlib.ticker import MaxNLocator
    from scipy import stats

    fig, axes = _figure(2, 3, (13, 7.5))
    s, v, c, f, g = (dist.size, dist.velocity, dist.coordination, dist.contact_forces, dist.rdf)

    def bars(ax, hist, **kw):
        e = hist["edges"]
        ax.stairs(hist["density"], e, fill=True, alpha=0.5, **kw)

    ax = axes[0, 0]
    bars(ax, s.hist)
    ax.xaxis.set_major_locator(MaxNLocator(5))
    ax.set_xlabel("diameter [m]")
    ax.set_ylabel("density")
    ax.set_title(f"sizes: {len(s.diameters)} disks, ratio {s.ratio:.3g}")

    ax = axes[0, 1]
    target = ", ".join(f"{k} {t:g}" for k, t in v.targets.items())
    if v.hist_z is None:
        for ax in axes[0, 1:]:
            ax.text(0.5, 0.5, "no free disk moves", ha="center", va="center",
                    transform=ax.transAxes)
            ax.set_title("velocities")
            ax.set_xticks([])
            ax.set_yticks([])
    else:
        bars(ax, v.hist_z)
        z = np.linspace(-4.5, 4.5, 300)
        ax.plot(z, stats.norm.pdf(z), color="k", label="Maxwell-Boltzmann")
        ax.set_xlabel(r"$v_x \sqrt{m/kT}$, $v_y \sqrt{m/kT}$")
        ax.set_title(f"velocity components (KS p = {v.ks_pvalue:.3g})")
        ax.legend(fontsize=8)

        ax = axes[0, 2]
        bars(ax, v.hist_u)
        u = np.linspace(0, v.hist_u["edges"][-1], 300)
        ax.plot(u, maxwell_boltzmann_speed(u, v.kT), color="k", label=f"kT = {v.kT:.4g} J (mean)")
        ax.plot(u, maxwell_boltzmann_speed(u, v.kT_fit), color="C3", ls="--",
                label=f"fit {v.kT_fit:.4g} ± {v.kT_fit_error:.2g} J")
        ax.set_xlabel(r"$|v| \sqrt{m}$ [$\sqrt{J}$]")
        ax.set_title("speeds" + (f" (target {target} J)" if target else ""), fontsize=10)
        ax.legend(fontsize=8)

    ax = axes[1, 0]
    keys = sorted(c.hist)
    ax.bar(keys, [c.hist[k] for k in keys])
    ax.set_xticks(keys)
    ax.set_xlabel(f"neighbours within {1 + c.tolerance:g} contact")
    ax.set_ylabel("disks")
    ax.set_title(f"coordination: mean {c.mean:.3g}")

    ax = axes[1, 1]
    if f.n_contacts:
        bars(ax, f.hist)
        ax.set_yscale("log")
        ax.set_xlabel(r"$f / \langle f \rangle$")
        ax.set_title(f"grain contact forces: {f.n_contacts}, "
                     f"<f> = {f.mean:.3g} N, $\\beta$ = {f.beta:.3g}", fontsize=10)
    else:
        ax.text(0.5, 0.5, "no grain contact", ha="center", va="center", transform=ax.transAxes)
        ax.set_title("grain contact forces")
        ax.set_xticks([])
        ax.set_yticks([])

    ax = axes[1, 2]
    ax.plot(g.r, g.g)
    ax.axvline(g.first_peak, color="gray", lw=0.6, ls=":")
    ax.set_xlabel("r [m]")
    ax.set_ylabel("g(r)")
    ax.set_title(f"g(r) (freud): first peak {g.first_peak:.4g} m")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
    fig.suptitle(f"step {dist.step}, t = {dist.time:.6g} s")
    return _save(fig, path)


# ---------------------------------------------------------- figures 8-10

def _probe_run(d):
    """A probe run of configs/paper/random_block.ini: the Run, its Extraction,
    the probe disk's index in the first snapshot and its x along the log."""
    from .extraction import Extraction
    from .run import Run

    run = Run(d)
    ex = Extraction().compute(run)
    snap = run.snapshots[0]
    p = snap.particles
    probe = np.flatnonzero(p["motion"] == 2)
    if len(probe) != 1:
        raise ValueError(f"{d}: figures 8-10 need one prescribed probe disk, found {len(probe)}")
    name = [s for s in run.config if s.startswith("group.") and run.config[s].get("motion") == "prescribed"][0]
    vx = float(run.config[name].get("vx", 0.0))
    x = p["x"][probe[0]] + vx * np.asarray(run.energy["time"], dtype=float)
    return run, ex, probe[0], x


def figure_8(path, d=None):
    """Paper figure 8: a random block (fixed, grey) and the probe (dark) at the
    start of a run, the probe's path as an arrow, and the direction of the
    force on each disk (the snapshot's fx, fy: the attraction and the overlap
    springs; the paper draws the attraction) as a short line from its
    centre."""
    if d is None:
        raise NeedsCampaign("figure 8 needs a run of configs/paper/random_block.ini (DIR)")
    run, ex, k, x = _probe_run(d)
    p = run.snapshots[0].particles
    fig, ax = _figure(size=(6.0, 6.0))
    ax = ax[0][0]
    from matplotlib.patches import Circle

    for i in range(len(p["x"])):
        ax.add_patch(Circle((p["x"][i], p["y"][i]), p["radius"][i], facecolor="0.35" if i == k else "0.82",
                            edgecolor="0.2", linewidth=0.4))
        f = np.hypot(p["fx"][i], p["fy"][i])
        if f > 0:
            u = 0.8 * p["radius"][i] / f
            ax.plot([p["x"][i], p["x"][i] + u * p["fx"][i]], [p["y"][i], p["y"][i] + u * p["fy"][i]], "k-", lw=0.6)
    ax.add_patch(Circle((p["x"][k], p["y"][k]), p["radius"][k], fill=False, linestyle="--", edgecolor="k"))
    ax.annotate("", xy=(x[-1], p["y"][k]), xytext=(p["x"][k], p["y"][k]),
                arrowprops=dict(arrowstyle="->", color="k"))
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{len(p['x']) - 1} fixed disks and the probe (dashed: its start)")
    return {"png": _save(fig, path), "disks": int(len(p["x"]) - 1)}


def figure_9(path, *dirs):
    """Paper figure 9: the work against the attraction as the probe moves
    out of the block, against its position, one line per run."""
    if not dirs:
        raise NeedsCampaign("figure 9 needs runs of configs/paper/random_block.ini (DIR ...)")
    fig, ax = _figure()
    ax = ax[0][0]
    out = []
    for d in dirs:
        run, ex, k, x = _probe_run(d)
        w = np.asarray(ex.work_log, dtype=float)
        ax.plot(x * 1e3, w * 1e3, lw=0.8, label=run.name)
        out.append({"run": run.name, "plateau": float(w[-1])})
        half = float(run.config["particles.block"]["xmax"])
        ax.axvline(half * 1e3, color="0.6", lw=0.5)
    ax.axhline(0, color="0.6", lw=0.5)
    ax.set_xlabel("probe position x [mm] (grey: the block's edge)")
    ax.set_ylabel("work against the attraction [mJ]")
    if len(dirs) <= 8:
        ax.legend(fontsize=7)
    return {"png": _save(fig, path), "runs": out}


def block_packing(run, k):
    """What the block of a probe run (configs/paper/random_block.ini) is
    like at step 0: its area fraction (the fixed disks' area over the
    region of [particles.block]), its coordination (contacts, pairs closer
    than the sum of their radii, per disk, both sides), its contacts' mean
    overlap over the mean radius, and how many of its disks the probe
    (index k) overlaps: the probe is laid on the block (superposed), no
    disk is taken out for it."""
    from scipy.spatial import cKDTree

    p = run.snapshots[0].particles
    b = run.config["particles.block"]
    block = np.flatnonzero(np.arange(len(p["x"])) != k)
    x, y, r = p["x"][block], p["y"][block], p["radius"][block]
    area = (float(b["xmax"]) - float(b["xmin"])) * (float(b["ymax"]) - float(b["ymin"]))
    pairs = cKDTree(np.column_stack([x, y])).query_pairs(2.0 * r.max(), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    overlap = r[i] + r[j] - np.hypot(x[i] - x[j], y[i] - y[j])
    touch = overlap > 0
    gap = p["radius"][k] + r - np.hypot(x - p["x"][k], y - p["y"][k])
    return {"area_fraction": float(np.sum(np.pi * r ** 2) / area),
            "coordination": float(2.0 * np.count_nonzero(touch) / len(block)),
            "mean_overlap": float(np.mean(overlap[touch]) / np.mean(r)) if touch.any() else 0.0,
            "probe_overlaps": int(np.count_nonzero(gap > 0))}


def figure_10(path, *dirs):
    """Paper figure 10: the normalised extraction energy E / (6 d gamma)
    against the number of disks in the block (log scale), the mean and
    standard deviation over the runs of one block size (its seeds), and each
    run as a dot. Each size also gets the standard error of its mean and its
    blocks' packing (block_packing: area fraction, coordination, mean
    overlap, the disks the superposed probe overlaps); ``plateau`` pools the
    runs of blocks of at least 100 disks."""
    if not dirs:
        raise NeedsCampaign("figure 10 needs runs of configs/paper/random_block.ini (DIR ...)")
    by_size = {}
    for d in dirs:
        run, ex, k, x = _probe_run(d)
        n = int(len(run.snapshots[0].particles["x"]) - 1)
        key = float(run.config["particles.block"]["xmax"]) - float(run.config["particles.block"]["xmin"])
        by_size.setdefault(key, []).append((n, ex.normalised, block_packing(run, k)))
    fig, ax = _figure()
    ax = ax[0][0]
    rows, big = [], []
    for side in sorted(by_size):
        n = np.array([a for a, _, _ in by_size[side]], dtype=float)
        e = np.array([b for _, b, _ in by_size[side]], dtype=float)
        packs = [c for _, _, c in by_size[side]]
        sd = float(e.std(ddof=1)) if len(e) > 1 else 0.0
        ax.plot(n, e, ".", color="0.6")
        ax.errorbar([n.mean()], [e.mean()], yerr=[sd], fmt="ko", capsize=3)
        row = {"side": side, "disks": float(n.mean()), "normalised": float(e.mean()), "sd": sd,
               "se": sd / np.sqrt(len(e)) if len(e) > 1 else None, "runs": len(e)}
        for key in ("area_fraction", "coordination", "mean_overlap", "probe_overlaps"):
            row[key] = float(np.mean([c[key] for c in packs]))
        rows.append(row)
        big += [(a, b, c) for a, b, c in by_size[side] if a >= 100]
    out = {"png": None, "sizes": rows, "probe": "superposed", "plateau": None}
    if big:
        e = np.array([b for _, b, _ in big], dtype=float)
        means = np.array([r["normalised"] for r in rows if r["disks"] >= 100])
        out["plateau"] = {"disks_min": 100, "runs": len(e), "sizes": len(means), "normalised": float(e.mean()),
                          # the runs pooled as one sample, and the sizes' means as one (the
                          # larger when the sizes differ by more than their runs' scatter)
                          "se": float(e.std(ddof=1) / np.sqrt(len(e))) if len(e) > 1 else None,
                          "se_sizes": float(means.std(ddof=1) / np.sqrt(len(means))) if len(means) > 1 else None,
                          "area_fraction": float(np.mean([c["area_fraction"] for _, _, c in big]))}
        ax.axhline(out["plateau"]["normalised"], color="0.6", lw=0.6, ls="--",
                   label=f"blocks of 100 disks or more: {out['plateau']['normalised']:.3f}")
        ax.legend(fontsize=8, loc="lower right")
    ax.set_xscale("log")
    from matplotlib.ticker import NullFormatter

    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("disks in the block")
    ax.set_ylabel("E / (6 d gamma)")
    out["png"] = _save(fig, path)
    return out


# ---------------------------------------------------------------- figure 16

def _draw_disks(ax, p, hydrate_index, unit):
    """Disks of a snapshot to scale: grains sand-coloured, hydrate blue."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    h = p["material"] == hydrate_index
    for mask, face, lw in ((~h, "#d8c08f", 0.4), (h, "#2b6cb0", 0.1)):
        patches = [Circle((x / unit, y / unit), r / unit)
                   for x, y, r in zip(p["x"][mask], p["y"][mask], p["radius"][mask])]
        ax.add_collection(PatchCollection(patches, facecolor=face, edgecolor="0.25", linewidth=lw))


def _pore_panels(ax, dx, last, t, hydrate, headroom, unit=1e-6):
    """The sample at ``last`` in ``ax`` (to the grains' top plus ``headroom``
    of the box's width) and its pore in ``dx`` (1.1 grain diameters around
    the hydrate), in um."""
    k = last.materials["name"].index(hydrate)
    p = last.particles
    box = last.box
    top = float(np.max(p["y"] + p["radius"]))
    for a in (ax, dx):
        _draw_disks(a, p, k, unit)
        a.set_aspect("equal")
        a.set_xlabel("x [um]")
        a.set_ylabel("y [um]")
    ax.set_xlim(box.xmin / unit, box.xmax / unit)
    ax.set_ylim(box.ymin / unit, top / unit + headroom * (box.xmax - box.xmin) / unit)
    h = p["material"] == k
    cx, cy = np.mean(p["x"][h]) / unit, np.mean(p["y"][h]) / unit
    half = 1.1 * t["grain_diameter"] / unit
    dx.set_xlim(cx - half, cx + half)
    dx.set_ylim(cy - half, cy + half)


def _start_outlines(ax, first, hydrate, unit=1e-6, color="tab:red", style=":"):
    """The grains (every disk not of ``hydrate``) of the snapshot ``first``
    as outlines (red dotted: where they were when the hydrate began; a
    control's in another colour) over the disks in ``ax`` (lengths in
    ``unit``); returns how many."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    p0 = first.particles
    g = p0["material"] != first.materials["name"].index(hydrate)
    ax.add_collection(PatchCollection([Circle((x / unit, y / unit), r / unit)
                                       for x, y, r in zip(p0["x"][g], p0["y"][g], p0["radius"][g])],
                                      facecolor="none", edgecolor=color, linestyle=style, linewidth=1.0,
                                      zorder=3))
    return int(np.count_nonzero(g))


def plot_hydrate_pore(path, run_dir, hydrate="hydrate", step=None, from_step=None):
    """One hydrate-in-a-pore run (hydrate_sand.ini, hydrate_silt.ini): the
    whole sample at the end, and the pore in detail at the hydrate's start
    (its grains outlined) and at the end, with the texture numbers."""
    from . import pore
    from .run import Run

    run = Run(run_dir)
    t = pore.texture(run, hydrate, step, from_step)
    first = run.snapshots.at_step(pore.growth_start(run) if from_step is None else from_step)
    last = run.snapshots.at_step(t["step"])
    unit = 1e-6
    fig, axes = _figure(1, 2, size=(11.0, 5.4))
    ax, dx = axes[0]
    _pore_panels(ax, dx, last, t, hydrate, 0.05, unit)
    ax.set_title(f"step {last.step}: {t['n_hydrate']} hydrate disks, {len(last.particles['x']) - t['n_hydrate']} grains")
    _start_outlines(dx, first, hydrate, unit)
    dx.set_title(f"{t['texture']}: opening {100 * t['opening']:.2f} % of d, pore area "
                 f"{100 * t['pore_area_change']:+.1f} %\nsaturation {t['saturation']:.2f}, "
                 f"circularity {t['circularity']:.2f} (red dotted: the grains when it began)", fontsize=9)
    return {"png": _save(fig, path), **t}


def figure_16(path, *dirs):
    """Paper figure 16: the hydrate in the sand's pore and in the silt's (runs
    of hydrate_sand.ini and hydrate_silt.ini, in that order), each as its
    sample and its pore in detail, the two samples on their own scales; in
    the detail the grains where they were when the hydrate began to grow
    (its growth's start_step) are outlined, dotted, over where they are at
    the end, so that the silt's pushed-open pore shows against the sand's
    filled one. Two more runs, the no-growth controls of the two (``[growth]
    control = true``), add the controls' grains at the growth runs' end
    time, dashed green: what the pore did without the hydrate."""
    if len(dirs) not in (2, 4):
        raise NeedsCampaign("figure 16 needs two runs, hydrate_sand.ini's and hydrate_silt.ini's (DIR DIR), "
                            "and may take their controls after them (DIR DIR CONTROL CONTROL)")
    from .run import Run

    fig, axes = _figure(2, 2, size=(10.0, 10.0))
    out = {}
    controls = dirs[2:] or (None, None)
    for row, (d, c, name) in enumerate(zip(dirs[:2], controls, ("sand", "silt"))):
        run = Run(d)
        t = pore.texture(run)
        ax, dx = axes[row]
        last = run.snapshots.at_step(t["step"])
        first = run.snapshots.at_step(pore.growth_start(run))
        _pore_panels(ax, dx, last, t, "hydrate", 0.0)
        n = _start_outlines(dx, first, "hydrate")
        out[name] = {**t, "start_step": int(first.step), "outlines": n}
        title = f"({'cd'[row]}) {t['texture']}: opening {100 * t['opening']:.2f} % of d"
        legend = f"red dotted: the grains at step {first.step}, when the hydrate began"
        if c is not None:
            crun = Run(c)
            if not pore.is_control(crun):
                raise ValueError(f"{c}: not a control ([growth] control = true)")
            if pore.control_signature(crun) != pore.control_signature(run):
                raise ValueError(f"{c}: not the control of {d} (their configurations differ in more than "
                                 "growth.control, run.steps, output.dir and how they are computed)")
            ct = pore.control_texture(crun, t["time"])
            if not ct["covers"]:
                raise ValueError(f"{c}: the control ends before its growth run's end time ({t['time']:.4g} s)")
            step = ct["step"]
            _start_outlines(dx, crun.snapshots.at_step(step), "hydrate", color="tab:green", style="--")
            title += f", {100 * (t['opening'] - ct['opening']):.2f} % less the control's"
            legend += ";\ngreen dashed: the control's at the same time"
            out[name].update({"control_opening": ct["opening"], "control_step": int(step),
                              "opening_rel": t["opening"] - ct["opening"]})
        ax.set_title(f"({'ab'[row]}) {name}, d = {t['grain_diameter'] / 1e-6:.3g} um")
        dx.set_title(f"{title}\n({legend})", fontsize=9)
    return {"png": _save(fig, path), **out}


def _decade_ticks(axis, lo, hi, values):
    """Small grey ticks at the powers of ten between lo and hi on a log axis
    whose major ticks are ``values``, leaving out those within a factor of
    1.5 of one of them: the scale stays legible around a single value."""
    import math

    from matplotlib import ticker

    decades = [10.0 ** k for k in range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1)
               if lo <= 10.0 ** k <= hi and all(abs(math.log10(10.0 ** k / v)) > math.log10(1.5) for v in values)]
    axis.set_minor_locator(ticker.FixedLocator(decades))
    axis.set_minor_formatter(ticker.FixedFormatter([f"{d:g}" for d in decades]))
    axis.set_tick_params(which="minor", labelsize=7, labelcolor="0.45")


def plot_texture_map(path, tm):
    """The texture map (:func:`pore.texture_map`): grain size against the
    effective stress, each point coloured by its mean opening (the
    unconfined runs in a row of their own), its standard error and the
    replicates' share that displaced written beside it, and the boundaries
    drawn: the paper's sigma'_c = gamma / (PI_C d) (one line per gamma) and
    where each size's mean opening crossed the threshold. Points that share
    a grain size and a stress but differ in another key (a gamma sweep) sit
    side by side, each labelled with its keys' values. The axes are ticked
    at the sizes and stresses there are, so that a single size or stress
    gives a readable axis around it."""
    import math

    from matplotlib import colors, ticker

    pts = tm["points"]
    fig, axes = _figure(size=(7.6, 5.6))
    ax = axes[0][0]
    confined = sorted({p["stress"] for p in pts if p["stress"] > 0})
    unconfined = any(p["stress"] <= 0 for p in pts)
    zero_at = confined[0] / 10 if confined else 1.0
    shown = [k for k in tm.get("point_keys", []) if not k.endswith(".target_stress")]
    # points of one cell (size, stress) side by side, in log x
    cells = {}
    for i, p in enumerate(pts):
        cells.setdefault((round(math.log10(p["grain_diameter"]), 1), p["stress"]), []).append(i)
    spread = max(len(v) for v in cells.values())
    step = 1.25 if spread < 5 else 1.7 ** (1 / (spread - 1))
    xs, below = [0.0] * len(pts), [True] * len(pts)
    for members in cells.values():
        for j, i in enumerate(members):
            xs[i] = pts[i]["grain_diameter"] * 1e6 * step ** (j - (len(members) - 1) / 2)
            below[i] = j % 2 == 0          # neighbours' labels alternate below and above
    ys = [p["stress"] if p["stress"] > 0 else zero_at for p in pts]
    key = pore.opening_key(tm)
    op = [100 * p[key] for p in pts]
    vmax = max(2.5, max(op))
    norm = colors.TwoSlopeNorm(vmin=min(min(op), -0.1), vcenter=100 * tm["threshold"], vmax=vmax)
    sc = ax.scatter(xs, ys, c=op, cmap="coolwarm", norm=norm, s=260 if spread < 3 else 160, edgecolors="k",
                    marker="s", zorder=3)
    for x, y, p, down in zip(xs, ys, pts, below):
        se = p.get(key + "_se")
        text = f"{100 * p[key]:.2f}" + (f" ±{100 * se:.2f}" if se is not None and math.isfinite(se) else "")
        text += f"\n{p['displacing_share'] * p['n']:.0f}/{p['n']}"
        text += "".join(f"\n{k.rsplit('.', 1)[-1]}={p.get('keys', {}).get(k)}" for k in shown)
        ax.annotate(text, (x, y), textcoords="offset points", xytext=(0, -12 if down else 12), ha="center",
                    va="top" if down else "bottom", fontsize=7)
    lim = [(x, y) for x, y, p in zip(xs, ys, pts) if p["texture"] == "growth-limited"]
    if lim:
        ax.plot([a for a, _ in lim], [b for _, b in lim], "kx", ms=14, mew=1.5, zorder=4,
                label="growth-limited (stopped below its target area)")
    cb = fig.colorbar(sc, ax=ax)
    cb.set_label("mean opening [% of d]" + (", less the control's" if key == "opening_rel" else "")
                 + "; white at the threshold")
    # one tick per size (the decade the points are grouped by), at its points' mean diameter
    decades = {}
    for p in pts:
        decades.setdefault(round(math.log10(p["grain_diameter"]), 1), []).append(p["grain_diameter"] * 1e6)
    sizes = sorted(float(f"{np.mean(v):.3g}") for v in decades.values())
    xlo, xhi = min(min(xs), sizes[0]), max(max(xs), sizes[-1])
    # a factor of 2.5 each side at least: one size has its own decade around it
    pad = max(2.5, math.sqrt(10 / (xhi / xlo))) if xhi / xlo < 10 else 1.8
    d = np.geomspace(xlo / pad, xhi * pad, 50)
    gammas = sorted({p["gamma"] for p in pts if p.get("gamma") is not None})
    for k, gamma in enumerate(gammas):
        ax.plot(d, gamma / (tm["pi_c_paper"] * d * 1e-6), "k", ls=("--", ":", "-.", (0, (5, 1, 1, 1)))[k % 4], lw=1,
                label=f"paper: gamma / (sigma' d) = {tm['pi_c_paper']:.3g}"
                + (f", gamma = {gamma:g}" if len(gammas) > 1 else ""))
    bx = [b["grain_diameter"] * 1e6 for b in tm["boundary"] if b["stress"]]
    by = [b["stress"] for b in tm["boundary"] if b["stress"]]
    if bx:
        ax.plot(bx, by, "g^-", label="measured: mean opening = threshold")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(xlo / pad, xhi * pad)
    ax.xaxis.set_major_locator(ticker.FixedLocator(sizes))
    ax.xaxis.set_major_formatter(ticker.FixedFormatter([f"{s:g}" for s in sizes]))
    _decade_ticks(ax.xaxis, xlo / pad, xhi * pad, sizes)
    rows = ([zero_at] if unconfined else []) + confined
    ylo, yhi = rows[0], rows[-1]
    # at least a decade each side of a single row, a factor of 3 beyond the outer ones
    ypad = max(3.0, math.sqrt(100 / (yhi / ylo))) if yhi / ylo < 100 else 3.0
    ax.set_ylim(ylo / ypad, yhi * ypad * 1.5)
    if unconfined and confined:
        ax.axhline(zero_at * math.sqrt(3), color="0.5", lw=0.5)
    ax.yaxis.set_major_locator(ticker.FixedLocator(rows))
    ax.yaxis.set_major_formatter(ticker.FixedFormatter((["0 (unconfined)"] if unconfined else [])
                                                       + [f"{s:g}" for s in confined]))
    _decade_ticks(ax.yaxis, zero_at * math.sqrt(3) if unconfined else ylo / ypad, yhi * ypad * 1.5, confined)
    ax.set_xlabel("grain diameter d [um]")
    ax.set_ylabel("effective stress sigma' [Pa]")
    limit = {r.get("max_pressure") for r in tm["runs"]}
    extra = "" if limit == {None} else f", max_pressure {', '.join(f'{v:g}' for v in sorted(v for v in limit if v))} Pa"
    ax.set_title(f"hydrate texture at pore saturation 0.8{extra}: opening of the pore's grains "
                 "[% of d, ± standard error; displaced/replicates]", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    return _save(fig, path)


# ---------------------------------------------------------------- figures 11-15

def _du_nouy(dirs, number):
    from .surface import SurfaceEnergy

    if len(dirs) != 1:
        raise NeedsCampaign(f"figure {number} needs one run of configs/paper/du_nouy.ini (DIR)")
    return SurfaceEnergy().compute(dirs[0])


def figure_11(path, *dirs, step=None):
    """Paper figure 11: the Du Nouy set-up at the snapshot of ``step``
    (default: the last, the film held out of the fluid with its meniscus;
    0: the set-up at the start): the fluid (grey) and the probe's disks
    shaded by layer (the layers of probes.h5, moved with the probe), the
    middle section the reading uses framed. ValueError when the run has no
    snapshot of ``step``."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle, Rectangle

    from .run import Run

    r = _du_nouy(dirs, 11)
    run = Run(dirs[0])
    if step is None:
        snap = run.snapshots[-1]
    else:
        try:
            snap = run.snapshots.at_step(int(step))
        except ValueError as e:
            raise ValueError(f"{run.path}: figure 11 --step {step}: {e}") from None
    p = snap.particles
    mine = p["group"] == snap.groups.index(r.probe)
    # probes.h5's layer bounds are the probe's at the start: move them with the (rigid) probe
    first = run.snapshots[0].particles
    first_mine = first["group"] == run.snapshots[0].groups.index(r.probe)
    shift = float(np.mean(p["y"][mine]) - np.mean(first["y"][first_mine])) if snap.step != run.snapshots[0].step \
        else 0.0
    edges = np.asarray(r.y_edges, dtype=float) + shift
    layer = np.clip(np.searchsorted(edges, p["y"], side="right") - 1, 0, r.n_layers - 1)
    fig, ax = _figure(size=(6.0, 6.4))
    ax = ax[0][0]
    ax.add_collection(PatchCollection([Circle((x, y), q) for x, y, q in zip(p["x"][~mine], p["y"][~mine],
                                                                        p["radius"][~mine])],
                                      facecolor="0.8", edgecolor="0.5", linewidth=0.2))
    shades = [str(0.25 + 0.5 * (k % 2)) for k in layer[mine]]
    ax.add_collection(PatchCollection([Circle((x, y), q) for x, y, q in zip(p["x"][mine], p["y"][mine],
                                                                        p["radius"][mine])],
                                      facecolor=shades, edgecolor="k", linewidth=0.3))
    lo, hi = r.layers
    x0, x1 = float(np.min(p["x"][mine] - p["radius"][mine])), float(np.max(p["x"][mine] + p["radius"][mine]))
    ax.add_patch(Rectangle((x0 - 0.3, edges[lo]), x1 - x0 + 0.6, edges[hi + 1] - edges[lo],
                           fill=False, edgecolor="r", linewidth=1.2))
    box = snap.box
    ax.set_xlim(box.xmin, box.xmax)
    ax.set_ylim(box.ymin, box.ymax)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"step {snap.step}: {int(np.sum(~mine))} fluid disks, a probe of {int(np.sum(mine))} in "
                 f"{r.n_layers} layers (red: layers {lo}-{hi})", fontsize=9)
    counts = np.bincount(layer[mine], minlength=r.n_layers)
    return {"png": _save(fig, path), "step": int(snap.step), "layers": [lo, hi], "n_layers": r.n_layers,
            "probe_shift": shift, "layer_disks": [int(c) for c in counts]}


def figure_12(path, *dirs):
    """Paper figure 12: the vertical force on each layer of the probe at each
    step as a grey shade (layers up, steps across; the darker, the more
    downward), the section and time the reading uses framed, and the
    pull-out shaded: the steps in which the probe is pulled up out of the
    fluid (its group's start_step to stop_step), where the evenly shaded,
    dry part of the probe grows from its top down (the paper's triangle)."""
    from matplotlib.patches import Rectangle

    from .run import Run

    r = _du_nouy(dirs, 12)
    run = Run(dirs[0])
    pr = run.probes[r.probe]
    fy = np.asarray(pr["fy"])
    step = np.asarray(pr["step"])
    every = max(1, len(step) // 4000)
    fig, ax = _figure(size=(8.0, 4.8))
    ax = ax[0][0]
    lim = float(np.percentile(np.abs(fy), 95))
    im = ax.imshow(fy[::every].T, aspect="auto", origin="lower", cmap="gray", vmin=-lim, vmax=lim,
                   extent=[step[0], step[-1], 0, fy.shape[1]], interpolation="nearest")
    lo, hi = r.layers
    ax.add_patch(Rectangle((r.from_step, lo), step[-1] - r.from_step, hi + 1 - lo, fill=False,
                           edgecolor="r", linewidth=1.2))
    pull = _pull_out(run, r.probe, int(step[0]), int(step[-1]))
    if pull is not None:
        ax.axvspan(pull[0], pull[1], facecolor="tab:blue", alpha=0.18, edgecolor="tab:blue", linewidth=0.8,
                   label=f"pull-out: the probe moves (steps {pull[0]}-{pull[1]})")
        ax.legend(fontsize=7, loc="upper right")
    fig.colorbar(im, ax=ax).set_label("fy on the layer [N] (dark: downward)")
    ax.set_xlabel("step")
    ax.set_ylabel("layer (0: the probe's bottom)")
    ax.set_title("the force on each layer of the probe; red: the section and steps the reading uses", fontsize=9)
    return {"png": _save(fig, path), "from_step": r.from_step, "layers": [lo, hi],
            "pull_out": None if pull is None else list(pull)}


def _pull_out(run, probe, first, last):
    """The steps ``(start, stop)`` in which the prescribed group ``probe``
    moves ([group.NAME] start_step to stop_step, default the log's
    ``first`` to ``last``), cut to the log; None when it has no velocity
    or moves outside the log."""
    g = run.config.get(f"group.{probe}", {})
    if not (float(g.get("vx", 0.0)) or float(g.get("vy", 0.0))):
        return None
    a = max(int(g.get("start_step", 0)), first)
    b = min(int(g["stop_step"]), last) if "stop_step" in g else last
    return (a, b) if a < b else None


def _reference_lines(ax, r):
    ax.axhline(r.gamma_input, color="k", lw=0.8, ls="--", label=f"input gamma {r.gamma_input:g}")
    ax.axhline(r.gamma_input * r.correction, color="k", lw=0.8, ls=":",
               label=f"g = correction x gamma = {r.gamma_input * r.correction:.4g}")


def figure_13(path, *dirs):
    """Paper figure 13: gamma = F / 2 at each step of the hold, from the whole
    force and from its attractive part, with the input."""
    r = _du_nouy(dirs, 13)
    fig, ax = _figure(size=(8.0, 4.8))
    ax = ax[0][0]
    ax.plot(r.step, r.gamma, lw=0.2, color="0.5", label="whole force")
    ax.plot(r.step, r.gamma_attractive, lw=0.2, color="tab:blue", label="attractive part")
    _reference_lines(ax, r)
    ax.set_xlabel("step")
    ax.set_ylabel("gamma = F / 2 [J/m^2]")
    ax.legend(fontsize=7, loc="upper right")
    return {"png": _save(fig, path), "gamma_mean": r.gamma_mean, "attractive_mean": r.attractive_mean}


def figure_14(path, *dirs):
    """Paper figure 14: the moving average over 500 values of figure 13's
    readings."""
    from .stats import moving_average
    from .surface import MOVING_AVERAGE

    r = _du_nouy(dirs, 14)
    n = min(MOVING_AVERAGE, len(r.gamma))
    fig, ax = _figure(size=(8.0, 4.8))
    ax = ax[0][0]
    st = r.step[n - 1:]
    ax.plot(st, moving_average(r.gamma, n), lw=0.8, color="0.3", label="whole force")
    ax.plot(st, moving_average(r.gamma_attractive, n), lw=0.8, color="tab:blue", label="attractive part")
    _reference_lines(ax, r)
    ax.set_xlabel("step (the end of each window)")
    ax.set_ylabel(f"gamma, moving average of {n} [J/m^2]")
    ax.legend(fontsize=7)
    return {"png": _save(fig, path), "window": n}


def figure_15(path, *dirs):
    """Paper figure 15: (a) the readings' histogram with the normal fitted to
    them; (b) their autocorrelation with the exponential fitted and its
    half-life."""
    from scipy import stats as st

    r = _du_nouy(dirs, 15)
    fig, axes = _figure(1, 2, size=(10.0, 4.4))
    ax, bx = axes[0]
    ax.hist(r.gamma, bins=80, density=True, color="0.7")
    x = np.linspace(np.min(r.gamma), np.max(r.gamma), 300)
    ax.plot(x, st.norm.pdf(x, r.gamma_mean, r.gamma_std), "k-", lw=1,
            label=f"normal: mean {r.gamma_mean:.4g}, sd {r.gamma_std:.3g}\nD'Agostino p = {r.normal_pvalue:.2g}")
    ax.axvline(r.gamma_input, color="k", ls="--", lw=0.8, label=f"input {r.gamma_input:g}")
    ax.set_xlabel("gamma = F / 2 [J/m^2] (whole force)")
    ax.set_ylabel("probability density")
    ax.legend(fontsize=7)
    lags = np.arange(len(r.acf))
    shown = lags <= max(10, int(10 * r.tau_steps))
    bx.plot(lags[shown], r.acf[shown], "k.", ms=3, label="autocorrelation")
    bx.plot(lags[shown], np.exp(-lags[shown] / r.tau_steps), "r-", lw=1,
            label=f"exp(-lag / {r.tau_steps:.3g}): half-life {r.half_life_steps:.3g} steps = "
                  f"{r.half_life_time:.3g} s")
    bx.axhline(0, color="0.6", lw=0.5)
    bx.set_xlabel("lag [steps]")
    bx.set_ylabel("autocorrelation")
    bx.legend(fontsize=7)
    return {"png": _save(fig, path), "half_life_steps": r.half_life_steps, "normal_pvalue": r.normal_pvalue}


# ---------------------------------------------------------------- registry

#: figure name -> function(path, ...) returning the numbers plotted
FIGURES = {"1": figure_1, "3": figure_3, "4": figure_4, "5b": figure_5b, "6": figure_6, "7": figure_7,
           "8": figure_8, "9": figure_9, "10": figure_10, "11": figure_11, "12": figure_12,
           "13": figure_13, "14": figure_14, "15": figure_15, "16": figure_16}


#: the figures drawn from one snapshot of a run that ``step`` chooses
STEP_FIGURES = ("11",)


def figure(name, path, runs=(), step=None):
    """Draw paper figure ``name`` into ``path``; returns its numbers.

    ``runs`` are run directories for the figures drawn from runs (7
    optionally, 8-10: runs of configs/paper/random_block.ini, 11-15 of
    du_nouy.ini, 16 of hydrate_sand.ini and hydrate_silt.ini); the analytic
    figures (1, 3, 4, 5b, 6) take none. ``step``: the snapshot figure 11 draws
    (default its last). ValueError for a figure that is not registered,
    runs it cannot use or a step it does not take; NeedsCampaign for a
    figure from runs without them.
    """
    name = str(name)
    if name not in FIGURES:
        raise ValueError(f"no figure {name!r} (figures: {', '.join(FIGURES)})")
    if step is not None and name not in STEP_FIGURES:
        raise ValueError(f"figure {name} takes no step (only figure {', '.join(STEP_FIGURES)} does)")
    if name in STEP_FIGURES:
        return FIGURES[name](path, *runs, step=step)
    if name in ("8", "9", "10", "12", "13", "14", "15", "16"):
        return FIGURES[name](path, *runs)
    if runs:
        if name == "7":
            return FIGURES[name](path, runs=runs)
        raise ValueError(f"figure {name} is analytic: it takes no run directory")
    return FIGURES[name](path)
