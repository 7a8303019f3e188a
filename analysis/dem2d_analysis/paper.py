"""Every figure of the paper and the numbers of both parts from the campaign
runs, for ``make paper``.

``python -m dem2d_analysis.paper RUNS DOCS`` reads the runs of
configs/campaigns/Makefile under RUNS (shells, blocks, du_nouy, slab,
capillary, hydrate, texture, texture_p1e6), draws ``DOCS/figures/figure_N.png`` and the
texture maps, and writes ``DOCS/paper_results.md``: the tables the report
(docs/reproduction.md) quotes, each number with the runs it comes from.
A campaign that is missing is named in the page and its figures are left as
they were; the exit status is then 1.
"""
import glob
import json
import os
import re
import sys

import numpy as np

from . import campaign, figures, pore, surface, tension
from .run import Run


def _dirs(pattern):
    return sorted(d for d in glob.glob(pattern) if os.path.isfile(os.path.join(d, ".done")))


def _table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def slab_table(runs):
    """Per campaign point of the slab campaign (kt<T>_s<seed>, cut7_..., dunouy_...):
    the mean tension over the seeds, their standard deviation and error."""
    by = {}
    for d in _dirs(os.path.join(runs, "slab", "*")):
        name = os.path.basename(d)
        point = name.rsplit("_s", 1)[0]
        st = tension.slab_state(Run(d))
        by.setdefault(point, []).append((st["gamma"], st["kinetic_energy"], st["g"], st["sigma"]))
    rows = []
    for point in sorted(by):
        v = np.array(by[point])
        n = len(v)
        sd = float(np.std(v[:, 0], ddof=1)) if n > 1 else float("nan")
        rows.append({"point": point, "n": n, "gamma": float(v[:, 0].mean()), "sd": sd,
                     "se": sd / np.sqrt(n) if n > 1 else float("nan"),
                     "kinetic_energy": float(v[:, 1].mean()), "g": float(v[0, 2]),
                     "reduced_temperature": float(v[:, 1].mean() / (v[0, 2] * v[0, 3]))})
    return rows


#: slab_reference.ini's settling: the production is the log from this step on
SLABREF_FROM_STEP = 16000


def slab_reference_table(runs, from_step=SLABREF_FROM_STEP):
    """The slab-reference campaign (slab_reference/t<T>_c<cut>_s<seed>): per
    point the mean gamma / g over the seeds with its error, and for each
    cutoff beyond 6 sigma the difference from 6 sigma on the same seeds
    (paired, with its error); the tension from ``from_step`` on."""
    by = {}
    for d in _dirs(os.path.join(runs, "slab_reference", "*")):
        m = re.fullmatch(r"(t[^_]+_c[^_]+)_s(\d+)", os.path.basename(d))
        if not m:
            raise ValueError(f"{d}: not a run of the slab-reference campaign (t<T>_c<cutoff>_s<seed>)")
        by.setdefault(m.group(1), {})[m.group(2)] = tension.slab_state(Run(d), from_step=from_step)
    rows = []
    for point in sorted(by):
        st = by[point]
        ratio = np.array([v["ratio"] for v in st.values()])
        n = len(ratio)
        sd = float(np.std(ratio, ddof=1)) if n > 1 else float("nan")
        t, cut = point.split("_c")
        row = {"point": point, "n": n, "reduced_temperature": float(np.mean([v["reduced_temperature"]
                                                                              for v in st.values()])),
               "cutoff": float(cut), "ratio": float(ratio.mean()), "sd": sd,
               "se": sd / np.sqrt(n) if n > 1 else float("nan"), "g": float(next(iter(st.values()))["g"])}
        base = by.get(f"{t}_c6")
        if cut != "6" and base:
            same = sorted(set(st) & set(base))
            diff = np.array([st[k]["ratio"] - base[k]["ratio"] for k in same])
            row["minus_6"] = float(diff.mean()) if len(diff) else float("nan")
            row["minus_6_se"] = float(np.std(diff, ddof=1) / np.sqrt(len(diff))) if len(diff) > 1 else float("nan")
        rows.append(row)
    return rows


def slab_reference_section(rows, from_step=SLABREF_FROM_STEP):
    """The slab-reference section of docs/paper_results.md from slab_reference_table's rows."""
    return ["## The 3.3 fluid's slab: the reference", "",
            "slab_reference.ini (the polydisperse Du Noüy fluid, g = 0.0312 J/m^2), the production from step "
            f"{from_step} on; gamma in units of g; the last column: the cutoff's change from 6 sigma "
            "on the same seeds.", "",
            _table(["point", "seeds", "kT / (g sigma)", "cutoff [sigma]", "gamma / g", "sd", "error",
                    "minus 6 sigma"],
                   [(r["point"], r["n"], f"{r['reduced_temperature']:.3f}", f"{r['cutoff']:g}",
                     f"{r['ratio']:.4f}", f"{r['sd']:.4f}", f"{r['se']:.4f}",
                     f"{r['minus_6']:+.4f} +- {r['minus_6_se']:.4f}" if "minus_6" in r else "")
                    for r in rows]), ""]


def texture_section(name, tm):
    """A texture campaign's section of docs/paper_results.md from pore.texture_map's result."""
    k = pore.opening_key(tm)
    head = "opening less control [% d]" if k == "opening_rel" else "opening [% d]"
    return [f"## 3.4: the texture map ({name})", "",
            _table(["d [um]", "sigma' [Pa]", head, "se", "sd", "displacing", "saturation", "texture"],
                   [(f"{1e6 * p['grain_diameter']:.3g}", f"{p['stress']:g}", f"{100 * p[k]:.2f}",
                     f"{100 * p[k + '_se']:.2f}", f"{100 * p[k + '_sd']:.2f}",
                     f"{p['displacing_share'] * p['n']:.0f}/{p['n']}",
                     f"{p['saturation_initial']:.2f}", p["texture"]) for p in tm["points"]]), "",
            "Boundaries: " + "; ".join(
                f"d = {1e6 * b['grain_diameter']:.3g} um: " +
                (f"{b['stress']:.3g} Pa, gamma / (sigma' d) = {b['pi']:.3g}" if b["stress"] else
                 "all displacing" if b["all_displacing"] else "all filling" if b["all_filling"] else
                 "no single crossing") for b in tm["boundary"]) + ".", ""]


def _kernels(run_dir):
    """The kernel set a run's summary.json records ("?" without one, or
    with one dem2d did not write whole)."""
    try:
        s = campaign.read_summary(Run(run_dir))
    except ValueError:
        return "?"
    return (s or {}).get("kernels") or "?"


def blocks_section(f10):
    """The 3.2 section of docs/paper_results.md from figure 10's result."""
    lines = ["## 3.2: E / (6 d gamma) by block size", "",
             _table(["side [m]", "disks", "area fraction", "contacts per disk", "E / (6 d gamma)", "sd", "error",
                     "runs"],
                    [(f"{r['side']:g}", f"{r['disks']:.0f}", f"{r['area_fraction']:.2f}", f"{r['coordination']:.2f}",
                      f"{r['normalised']:.4f}", f"{r['sd']:.4f}", _num(r["se"]), r["runs"])
                     for r in f10["sizes"]]), ""]
    pl = f10.get("plateau")
    if pl:
        lines += [f"Blocks of {pl['disks_min']} disks or more ({pl['runs']} runs of {pl['sizes']} sizes, area "
                  f"fraction {pl['area_fraction']:.2f}): E / (6 d gamma) = {pl['normalised']:.4f} +- {_num(pl['se'])} "
                  f"(the runs as one sample; +- {_num(pl['se_sizes'])} from the sizes' means). The probe is "
                  f"{f10['probe']} (laid on the block, no disk taken out).", ""]
    return lines


def _num(v):
    return "-" if v is None else f"{v:.4f}"


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print("usage: python -m dem2d_analysis.paper RUNS DOCS", file=sys.stderr)
        return 2
    runs, docs = argv
    figs = os.path.join(docs, "figures")
    os.makedirs(figs, exist_ok=True)
    missing, lines = [], ["# Results of `make paper`", "",
                          "Generated by `python -m dem2d_analysis.paper` from the campaign runs; "
                          "docs/reproduction.md discusses them.", ""]

    def fig(name, dirs=()):
        try:
            return figures.figure(name, os.path.join(figs, f"figure_{name}.png"), list(dirs))
        except (figures.NeedsCampaign, ValueError, OSError) as e:
            missing.append(f"figure {name}: {e}")
            return None

    for n in ("1", "3", "4", "5b", "6"):
        fig(n)
    fig("7", _dirs(os.path.join(runs, "shells", "*")))
    fig("8", _dirs(os.path.join(runs, "blocks", "L24_seed1")))
    fig("9", _dirs(os.path.join(runs, "blocks", "L24_seed*")))
    f10 = fig("10", _dirs(os.path.join(runs, "blocks", "*")))
    if f10:
        lines += blocks_section(f10)
    seeds = _dirs(os.path.join(runs, "du_nouy", "seed*"))
    for n in ("11", "12", "13", "14", "15"):
        fig(n, seeds[:1])
    if len(seeds) >= 2:
        rs = [surface.SurfaceEnergy().compute(Run(d)) for d in seeds]
        o = surface.over_seeds(rs)
        lines += ["## 3.3: the Du Noüy probe", "",
                  _table(["run", "kernels", "gamma (whole force)", "blocked error", "attractive part",
                          "half-life [steps]", "normality p"],
                         [(os.path.basename(r.run), _kernels(r.run), f"{r.gamma_mean:.4f}", f"{r.gamma_se:.4f}",
                           f"{r.attractive_mean:.4f}", f"{r.half_life_steps:.1f}", f"{r.normal_pvalue:.2g}")
                          for r in rs]), "",
                  "Single seeds repeat only on their kernel set (docs/reproduction.md, \"Numbers, seeds and "
                  "kernel sets\"); the mean and its error are the result.", "",
                  f"Over {o['n_runs']} seeds: gamma = {o['gamma_mean']:.4f} +- {o['gamma_se']:.4f} J/m^2 "
                  f"(sd {o['gamma_sd']:.4f}), attractive part {o['attractive_mean']:.4f} +- "
                  f"{o['attractive_se']:.4f}; input gamma {o['gamma_input']:g}, correction {o['correction']:g}.", ""]
        cold = _dirs(os.path.join(runs, "du_nouy", "cold"))
        if cold:
            c = surface.SurfaceEnergy().compute(Run(cold[0]))
            lines += [f"Without the thermostat (cold): gamma = {c.gamma_mean:.4f} +- {c.gamma_se:.4f}, "
                      f"per-step sd {c.gamma_std:.3g} (thermostatted: "
                      f"{np.median([r.gamma_std for r in rs]):.3g}), half-life {c.half_life_steps:.1f} steps, "
                      f"normality p {c.normal_pvalue:.2g}, skew {c.skew:.2f}.", ""]
    else:
        missing.append("du_nouy: fewer than two seeds (make -C configs/campaigns du_nouy)")
    srows = slab_table(runs)
    if srows:
        lines += ["## The free slab's tension", "",
                  _table(["point", "seeds", "kT [J]", "g [J/m^2]", "kT / (g sigma)", "gamma [J/m^2]", "sd", "error"],
                         [(r["point"], r["n"], f"{r['kinetic_energy']:.4f}", f"{r['g']:.4f}",
                           f"{r['reduced_temperature']:.3f}", f"{r['gamma']:.4f}", f"{r['sd']:.4f}",
                           f"{r['se']:.4f}") for r in srows]), ""]
    else:
        missing.append("slab: no runs (make -C configs/campaigns slab)")
    try:
        rrows = slab_reference_table(runs)
    except ValueError as e:  # a run the table cannot read (too short, not of the campaign)
        rrows, why = None, str(e)
    else:
        why = "no runs (make -C configs/campaigns slab-reference)"
    if rrows:
        lines += slab_reference_section(rrows)
    else:
        missing.append(f"slab-reference: {why}")
    cap = _dirs(os.path.join(runs, "capillary", "L*"))
    try:
        c = tension.CapillaryWaves().compute([Run(d) for d in cap])
        kb = [tension.SlabTension().compute(Run(d)).gamma for d in cap]
        lines += ["## The slab's tension from capillary waves", "",
                  _table(["run", "L [m]", "w^2 [m^2]", "error", "Kirkwood-Buff gamma"],
                         [(os.path.basename(p["run"]), f"{p['length']:g}", f"{p['w2']:.3f}", f"{p['w2_se']:.3f}",
                           f"{g:.4f}") for p, g in zip(c["points"], kb)]), "",
                  f"w^2 = {c['intercept']:.3f} + {c['slope']:.4f} L (+- {c['slope_se']:.4f}): gamma = "
                  f"{c['gamma']:.4f} +- {c['gamma_se']:.4f} J/m^2 at kT = {c['kinetic_energy']:.4f} J; "
                  f"Kirkwood-Buff on the same runs {np.mean(kb):.4f} +- {np.std(kb, ddof=1) / np.sqrt(len(kb)):.4f}.",
                  ""]
    except ValueError as e:
        missing.append(f"capillary: {e}")
    pair = _dirs(os.path.join(runs, "hydrate", "sand")) + _dirs(os.path.join(runs, "hydrate", "silt"))
    controls = _dirs(os.path.join(runs, "hydrate", "sand_control")) + _dirs(os.path.join(runs, "hydrate", "silt_control"))
    fig("16", pair + controls if len(pair) == len(controls) == 2 else pair)
    for name, png in (("texture", "texture_map.png"), ("texture_p1e6", "texture_map_p1e6.png")):
        d = os.path.join(runs, name)
        try:
            tm = pore.texture_map(d)
        except ValueError as e:
            missing.append(f"{name}: {e}")
            continue
        figures.plot_texture_map(os.path.join(figs, png), tm)
        lines += texture_section(name, tm)
    if missing:
        lines += ["## Missing", ""] + [f"- {m}" for m in missing] + [""]
    with open(os.path.join(docs, "paper_results.md"), "w") as f:
        f.write("\n".join(lines))
    print(json.dumps({"results": os.path.join(docs, "paper_results.md"), "missing": missing}, indent=1))
    return 1 if missing else 0


if __name__ == "__main__":
    sys.exit(main())
