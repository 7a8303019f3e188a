"""``dem2d-analysis COMMAND ...``: thin command-line wrappers of the analysis.

Commands (each ``--json`` prints its numbers as JSON, ``--png FILE`` draws
its figure where it has one):

    shells [--kmax 10] [--cutoff C] [--cutoff-for R]  the lattice sums of paper 3.1
    mie-family                                         stiffness and r_1/2 of the Mie laws (figure 1)
    extraction DIR [--probe NAME] [--d D] [--gamma G]  final probe work and E / (6 d gamma)
    distributions DIR [--step N]                       sizes, velocities, neighbours, forces, g(r)
    slab-tension DIR [--normal x|y] [--from-step S]    a free slab's tension (Kirkwood-Buff) and its error
    capillary-waves DIR ... [--column C]               the slab's tension from its interfaces' broadening
    calibrate-correction SLAB ... --config-from INI --config OUT   the correction that gives the input tension
    surface-energy DIR [DIR ...] [--from-step S]       the Du Nouy probe's gamma = F/2 (paper 3.3), over seeds
    pore-sample PACKING -o CSV [--scale S]             a grain packing with a hydrate seed in a pore
    hydrate-texture DIR                                the hydrate's texture in its pore (paper 3.4)
    pore-stress DIR [--from-step S]                    the hydrate's pressure on a rigid pore against gamma / r_c
    laplace DIR [--from-step S]                        a free hydrate cluster's Laplace pressure and gamma_eff
    contact-angle DIR [--from-step S]                  a hydrate drop's contact angle on its grain
    laplace-slit DIR [DIR ...] [--from-step S]         hydrate bridges between walls: their pressure, p w/2
    texture-map DIR [--csv FILE] [--gamma-ratio R]     the texture campaign's table and map
    render DIR [--step N] [--color C] [--zoom Z|--full] [-o FILE]   a snapshot drawn as disks to scale (PNG)
    movie DIR [-o FILE.gif|.mp4] [--every K] [--zoom Z|--full]     the snapshots as an animation
    report DIR [-o FILE.html]                          one self-contained HTML page for the run
    campaign DIR [--column NAME[:STAT]] [--derive texture|tension|surface|extraction] [-o FILE]
                                                       a table of every run under DIR (CSV or JSON)
    figure N [DIR ...] [--step S] [-o FILE]            paper figure N (1, 3, 4, 5b, 6, 7 analytic; 7-16 from runs)
    layout DIR, summary DIR                            the output contract check, the run summary

Exit status: 0 done, 1 the analysis failed (its reason on stderr), 2 bad
usage. ``python -m dem2d_analysis`` is the same command.
"""
import argparse
import json
import math
import os
import sys

import numpy as np

from . import campaign, capillary, distributions, extraction, figures, layout, mie_family, pore, render, report, shells, summary, \
    surface, tension
from .run import Run


def _plain(obj):
    """JSON-ready copy: numpy to Python, nan and inf to None."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [_plain(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def _positive(text):
    """An argparse type: a finite number > 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"{text!r} is not a number > 0")
    return v


def _print_json(obj):
    print(json.dumps(_plain(obj), indent=2, allow_nan=False))


# ---------------------------------------------------------------- commands

def cmd_shells(args):
    s = shells.ShellSums(args.kmax, args.gamma, args.d, args.correction, args.cutoff).compute()
    out = s.to_dict()
    if args.cutoff_for is not None:
        out["cutoff_for"] = {"ratio": args.cutoff_for,
                             "infinite": shells.cutoff_for_ratio(args.cutoff_for)}
        try:
            out["cutoff_for"]["kmax"] = shells.cutoff_for_ratio(args.cutoff_for, args.kmax)
        except ValueError:
            out["cutoff_for"]["kmax"] = None          # kmax shells never reach it
    if args.png:
        figures.figure_7(args.png, args.kmax, (args.cutoff,) if args.cutoff else (3.0, 6.0),
                         args.gamma, args.d)
    if args.json:
        _print_json(out)
        return 0
    law = "uncut" if args.cutoff is None else f"cut at {args.cutoff:g} sigma (force work)"
    print(f"probe at a close-packed surface, gamma = {args.gamma:g} J/m^2, d = {args.d:g} m, "
          f"law {law}")
    print(" K  disks   work [J]      ratio")
    for x in out["shells"]:
        print(f"{x['K']:2d} {x['n_disks']:6d} {x['work']:12.9f} {100 * x['ratio']:9.4f} %")
    print(f"infinite half-lattice: {out['limit_work']:.9f} J, {100 * out['limit']:.4f} %")
    if "cutoff_for" in out:
        c = out["cutoff_for"]
        kmax = "never" if c["kmax"] is None else f"{c['kmax']:.4f} sigma"
        print(f"ratio {c['ratio']:g} reached from a cutoff of {c['infinite']:.4f} sigma "
              f"(infinite lattice), {kmax} on {args.kmax} shells")
    return 0


def cmd_mie_family(args):
    f = mie_family.MieFamily().compute()
    if args.png:
        figures.figure_1(args.png, f)
    if args.json:
        _print_json(f.to_dict())
        return 0
    print(" a  b  k sigma/gamma  r_1/2/sigma")
    for x in f.laws:
        print(f"{x['a']:2d} {x['b']:2d} {x['stiffness']:14g} {x['r_half']:12.5f}")
    return 0


def cmd_extraction(args):
    ex = extraction.Extraction(args.probe, args.d, args.gamma, args.neighbours).compute(Run(args.dir))
    if args.png:
        figures.plot_extraction(args.png, ex)
    if args.json:
        _print_json(ex.to_dict())
        return 0
    print(f"probe {ex.probe} at step {ex.step}: work against the attraction "
          f"{ex.work_attractive:.9g} J, against the whole force {ex.work_total:.9g} J")
    print(f"E / ({ex.neighbours:g} d gamma) = {ex.normalised:.6g} (total: {ex.normalised_total:.6g}), "
          f"d = {ex.d:.6g} m ({ex.d_source}), gamma = {ex.gamma:.6g} J/m^2 ({ex.gamma_source})")
    return 0


def cmd_distributions(args):
    run = Run(args.dir)
    system = run if args.step is None else run.snapshots.at_step(args.step)
    d = distributions.Distributions(args.bins, args.tolerance, args.frames,
                                    r_max=args.r_max).compute(system)
    if args.png:
        figures.plot_distributions(args.png, d)
    if args.json:
        _print_json(d.to_dict())
        return 0
    s, v, c, f, g = d.size, d.velocity, d.coordination, d.contact_forces, d.rdf
    print(f"step {d.step}, t = {d.time:.6g} s")
    print(f"sizes: {len(s.diameters)} disks, diameter {s.mean:.6g} +- {s.std:.3g} m "
          f"({s.min:.6g} to {s.max:.6g}, ratio {s.ratio:.4g})")
    target = ", ".join(f"{k} {t:g} J" for k, t in v.targets.items()) or "none"
    print(f"velocities: kT = {v.kT:.6g} +- {v.kT_error:.2g} J (fit {v.kT_fit:.6g} +- "
          f"{v.kT_fit_error:.2g}), Kolmogorov-Smirnov p = {v.ks_pvalue:.3g}; thermostat target {target}")
    print(f"coordination (within {1 + c.tolerance:g} of contact): mean {c.mean:.4g}, "
          f"free disks {c.mean_free:.4g}")
    if f.n_contacts:
        print(f"grain contact forces: {f.n_contacts} contacts, mean {f.mean:.6g} N, "
              f"max {f.max:.6g} N, tail beta {f.beta:.3g}")
    else:
        print("grain contact forces: no grain contact")
    print(f"g(r): first peak at {g.first_peak:.6g} m (mean diameter {g.mean_diameter:.6g} m)")
    return 0


def cmd_slab_tension(args):
    t = tension.SlabTension(args.normal, args.from_step).compute(Run(args.dir))
    if args.json:
        # the run named, so that outputs gathered from many runs say whose each is
        _print_json({"run": os.path.abspath(args.dir), **t.to_dict()})
        return 0
    print(f"{args.dir}: gamma = {t.gamma:.6g} +- {t.gamma_se:.2g} J/m^2 (blocked error; {t.gamma_se_naive:.2g} if the rows "
          f"were independent), normal {t.normal_axis}, {t.n_samples} rows from step {t.from_step_used}, "
          f"kinetic energy {t.kinetic_energy:.6g} J per disk")
    if not t.se_levelled:
        print("the blocked error had not levelled off: the rows stay correlated over the longest blocks, and "
              "the error is too small (run longer, or take the spread of several seeds)")
    return 0


def cmd_capillary_waves(args):
    c = tension.CapillaryWaves(args.from_step, args.column).compute([Run(d) for d in args.dirs])
    if args.json:
        _print_json(c)
        return 0
    for p in c["points"]:
        print(f"{p['run']}: L = {p['length']:g} m, w^2 = {p['w2']:.4g} +- {p['w2_se']:.2g} m^2 "
              f"({p['n_samples']} interface profiles)")
    print(f"w^2 = {c['intercept']:.4g} + {c['slope']:.4g} L (slope +- {c['slope_se']:.2g}): gamma = kT / (12 slope) = "
          f"{c['gamma']:.5g} +- {c['gamma_se']:.2g} J/m^2 at kT = {c['kinetic_energy']:.5g} J, columns of "
          f"{c['column']:g} m")
    return 0


def cmd_calibrate_correction(args):
    out = tension.calibrate_config(args.slabs, args.config_from, args.config, args.material, args.gamma,
                                   args.kinetic_energy, args.sigma)
    if args.json:
        _print_json({k: v for k, v in out.items() if k != "material"})
        return 0
    print(f"correction {out['correction']:.6g} gives {out['material']!r} the tension {out['gamma']:g} J/m^2 at "
          f"{out['kinetic_energy']:g} J (kT / (g sigma) = {out['reduced_temperature']:.4g}, gamma_slab / g = "
          f"{out['ratio']:.4g}); written into {args.config}")
    return 0


def cmd_surface_energy(args):
    layers = None if args.layers is None else tuple(args.layers)
    se = surface.SurfaceEnergy(args.probe, args.from_step, args.skip, layers)
    results = [se.compute(Run(d)) for d in args.dirs]
    if len(results) == 1:
        out = results[0].to_dict()
    else:
        out = surface.over_seeds(results)
        out["runs"] = [r.to_dict() for r in results]
    if args.json:
        _print_json(out)
        return 0
    for r in results:
        print(f"{r.run}: gamma = {r.gamma_mean:.5g} +- {r.gamma_se:.2g} J/m^2 (whole force; attractive part "
              f"{r.attractive_mean:.5g} +- {r.attractive_se:.2g}), per-step sd {r.gamma_std:.3g}, "
              f"{r.n_samples} steps from {r.from_step}, layers {r.layers[0]}-{r.layers[1]} of {r.n_layers}, "
              f"half-life {r.half_life_steps:.3g} steps = {r.half_life_time:.3g} s, normality p {r.normal_pvalue:.2g}"
              + ("" if r.se_levelled else " (the blocked error had not levelled off)"))
    r = results[0]
    print(f"input gamma {r.gamma_input:g} J/m^2, correction {r.correction:g}: g = {r.gamma_input * r.correction:.5g}")
    if len(results) > 1:
        print(f"over {out['n_runs']} runs: gamma = {out['gamma_mean']:.5g} +- {out['gamma_se']:.2g} "
              f"(sd {out['gamma_sd']:.2g}); attractive part {out['attractive_mean']:.5g} +- {out['attractive_se']:.2g}")
    return 0


def cmd_pore_sample(args):
    if (args.config is None) != (args.config_from is None):
        raise ValueError("--config and --config-from go together")
    s = pore.make_sample(args.packing, args.scale, args.saturation, drop=args.drop)
    pore.write_sample(s, args.output)
    if args.config:
        import os

        rel = os.path.relpath(os.path.abspath(args.output), os.path.dirname(os.path.abspath(args.config)))
        from . import io

        io.write_config(args.config, pore.sample_config(args.config_from, s, args.scale, rel))
    out = {k: v for k, v in s.items() if k not in ("x", "y", "radius", "material")}
    out["file"] = args.output
    if args.json:
        _print_json(out)
        return 0
    x, y, r = s["seed"]
    print(f"{args.output}: {len(s['x']) - 1} grains (mean diameter {s['grain_diameter']:.6g} m) and a seed "
          f"of radius {r:.6g} m at ({x:.6g}, {y:.6g}) m in a pore of {len(s['pore_grains'])} grains")
    print(f"pore void area {s['pore_area']:.10g} m^2; [growth] target_area = {s['target_area']!r} "
          f"for saturation {s['saturation']:g}; the packing's top (the lid) at y = {s['packing_top']:.10g} m")
    return 0


def cmd_hydrate_texture(args):
    if args.png:
        t = figures.plot_hydrate_pore(args.png, args.dir, args.hydrate, args.step, args.from_step)
        t.pop("png")
    else:
        t = pore.texture(args.dir, args.hydrate, args.step, args.from_step)
    if args.json:
        _print_json(t)
        return 0
    d = t["grain_diameter"]
    print(f"texture: {t['texture']} (the pore's grains moved {100 * t['opening']:.2f} % of a grain "
          f"diameter away from their centre on average, the most {100 * t['opening_max']:.2f} %; "
          f"{100 * pore.DISPLACING_OPENING:g} % divides the two)")
    print(f"pore: {t['n_pore_grains']} grains of mean diameter {d:.4g} m, void area "
          f"{t['pore_area_initial']:.4g} -> {t['pore_area']:.4g} m^2 ({100 * t['pore_area_change']:+.2f} %)")
    print(f"hydrate: {t['n_hydrate']} disks, area {t['hydrate_area']:.4g} m^2, pore saturation "
          f"{t['saturation']:.3f} (of the pore as it was: {t['saturation_initial']:.3f}"
          f"{'' if t['reached_target'] else ', short of its target area'}), circularity "
          f"{t['circularity']:.3f}, solidity {t['solidity']:.3f}; step {t['step']}")
    if args.png:
        print(f"picture: {args.png}")
    return 0


def cmd_pore_stress(args):
    t = capillary.pore_stress(args.dir, args.hydrate, args.from_step)
    if args.json:
        _print_json(t)
        return 0
    print(f"{t['run']}: the hydrate presses its pore's grains with p_face = {t['p_face']:.5g} Pa "
          f"(+- {t['p_face_se']:.2g}, {t['n_snapshots']} snapshots from step {t['from_step']}), {t['n_hydrate']} disks")
    if math.isfinite(t["p_face_log"]):
        print(f"the face bound's own average over the log's rows: {t['p_face_log']:.5g} Pa (+- {t['p_face_log_se']:.2g})")
    print(f"its phase fills {t['saturation']:.4f} of the void (its disks {t['saturation_disks']:.4f}, at "
          f"{t['c_bulk']:.3f} of its own area) and keeps a film of {t['film']:.3g} m "
          f"({t['film'] / t['hydrate_radius']:.2f} of its disks' radius) from the grains")
    print(f"the pore's capillary radius at {t['saturation_accessible']:.4f} of the void the film leaves, r_c = "
          f"{t['r_c']:.5g} m = {t['r_c_over_d']:.4f} d (without the film {t['r_c_no_film']:.5g} m); "
          f"p_face r_c = {t['gamma_eff']:.4g} J/m^2")
    return 0


def cmd_laplace_slit(args):
    runs = [capillary.slit(d, args.hydrate, args.from_step) for d in args.dirs]
    fit = capillary.slit_fit(runs) if any(sum(t["w"] == u["w"] for u in runs) >= 2 for t in runs) else None
    if args.json:
        _print_json({"runs": runs, "fit": fit})
        return 0
    for t in runs:
        print(f"{t['run']}: w = {t['w']:.4g} m, the walls' force {t['force']:.5g} N (+- {t['force_se']:.2g}), the "
              f"bridge {t['length']:.4g} m long at mid-height; with half-circle menisci p = {t['p_no_film']:.5g} Pa")
    for x in (fit or {}).get("widths", []):
        print(f"w = {x['w']:.4g} m, from {x['n']} lengths: p = {x['p']:.5g} Pa (+- {x['p_se']:.2g}), "
              f"p w/2 = {x['p_half_w']:.4g} J/m^2")
    if fit and math.isfinite(fit["gamma"]):
        print(f"p = gamma / (w/2 - delta): gamma = {fit['gamma']:.4g} +- {fit['gamma_se']:.2g} J/m^2, delta = "
              f"{fit['delta']:.3g} +- {fit['delta_se']:.2g} m")
    return 0


def cmd_laplace(args):
    t = capillary.laplace(args.dir, args.hydrate, args.from_step)
    if args.json:
        _print_json(t)
        return 0
    print(f"{t['run']}: a drop of {t['n_disks']} disks, R = {t['R']:.5g} m ({t['R_over_r']:.1f} mean radii; its "
          f"disks fill {t['phi_core']:.3f} of it): dp = {t['dp']:.5g} Pa (+- {t['dp_se']:.2g}, {t['n_snapshots']} "
          f"snapshots from step {t['from_step']})")
    print(f"gamma_eff = dp R = {t['gamma_eff']:.4g} +- {t['gamma_eff_se']:.2g} J/m^2 against the input "
          f"{t['gamma_input']:g} (ratio {t['gamma_eff'] / t['gamma_input']:.3f})")
    return 0


def cmd_contact_angle(args):
    t = capillary.contact_angle(args.dir, args.hydrate, args.from_step)
    if args.json:
        _print_json(t)
        return 0
    adh = (f"adhesion {t['adhesion']:g} J/m^2 over {t['adhesion_range']:g} of the contact distance"
           if t["adhesion"] else "no adhesion")
    print(f"{t['run']}: a drop of {t['n_drop']} disks (rho = {t['rho']:.4g} m) on a grain of R = {t['R_grain']:.4g} m, "
          f"{adh}: theta = {t['theta_deg']:.1f} +- {t['theta_se_deg']:.1f} degrees (cos theta = "
          f"{t['cos_theta']:.4f} +- {t['cos_theta_se']:.2g}; {t['n_snapshots']} snapshots from step {t['from_step']})")
    print(f"the drop's nearest disk is {t['gap']:.3g} m ({t['gap_over_r']:.2f} mean radii) off the grain's surface")
    return 0


def cmd_texture_map(args):
    tm = pore.texture_map(args.dir, gamma_ratio=args.gamma_ratio)
    if args.png:
        figures.plot_texture_map(args.png, tm)
    if args.csv:
        import csv

        keys = ["run", "grain_diameter", "stress", "gamma", "gamma_eff", "max_pressure", "pi", "texture", "opening",
                "opening_max", "pore_area_change", "saturation_initial", "saturation", "reached_target",
                "circularity", "solidity", "n_hydrate", "control", "control_opening", "control_pore_area_change",
                "control_time", "control_settled", "opening_rel", "texture_rel"]
        with open(args.csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(keys + [k for k in tm["point_keys"] if k not in keys])
            for r in tm["runs"]:
                w.writerow([r[k] for k in keys] + [r["keys"][k] for k in tm["point_keys"] if k not in keys])
    if args.json:
        _print_json(tm)
        return 0

    def num(v, scale=100.0):
        return "-" if v is None or not math.isfinite(v) else f"{scale * v:.2f}"

    shown = [k for k in tm["point_keys"] if not k.endswith(".target_stress")]
    over = (f"the replicates that differ in {', '.join(tm['replicate_keys'])}" if tm["replicate_keys"]
            else "the runs of one set-up (here no seed or packing differs)")
    basis = ("less its no-growth control's" if tm["opening_basis"] == "control"
             else "from the growth's start (not every run has a control that covers it: [growth] control = true)")
    print(f"{len(tm['runs'])} runs in {len(tm['points'])} points; opening [% of d] {basis}: the mean over {over}, "
          f"its standard error (se), standard deviation (sd) and 95 % bootstrap interval; grain-displacing above "
          f"{100 * tm['threshold']:g} %")
    if tm["controls"]:
        bad = [c for c in tm["controls"] if c["matched"] and not c["settled"]]
        print(f"controls: {sum(c['matched'] for c in tm['controls'])} matched, {len(bad)} not settled (opening "
              f"over {100 * pore.CONTROL_OPENING:g} % of d or void area over {100 * pore.CONTROL_AREA:g} %)"
              + "".join(f"\n  not settled: {c['run']}: opening {num(c['opening'])} %, void area "
                        f"{num(c['pore_area_change'])} %" for c in bad[:10])
              + "".join(f"\n  read from the start: {u['run']}: {u['reason']}" for u in tm["uncontrolled"][:10]))
    if tm["skipped"]:
        why = {}
        for s in tm["skipped"]:
            why.setdefault(s["reason"], []).append(s["run"])
        for reason, runs in why.items():
            print(f"skipped {len(runs)}: {reason} ({', '.join(runs[:3])}{', ...' if len(runs) > 3 else ''})")
    print("   d [um]   sigma' [Pa]  n   opening   (se)   (sd)   [95 % interval]  displacing  saturation  "
          "circularity  texture" + "".join(f"  {k}" for k in shown))
    rel = pore.opening_key(tm)
    for p in tm["points"]:
        lo, hi = p["opening_ci"]
        print(f"{1e6 * p['grain_diameter']:9.3g} {p['stress']:12g} {p['n']:3d}   {num(p[rel]):>6} "
              f"({num(p[rel + '_se']):>4}) ({num(p[rel + '_sd']):>4})   [{num(lo):>6}, {num(hi):>6}]  "
              f"{p['displacing_share'] * p['n']:3.0f}/{p['n']:<3d}      {p['saturation_initial']:.3f}"
              f"       {p['circularity']:.3f}     {p['texture']}"
              + "".join(f"  {p['keys'][k]}" for k in shown))
    for b in tm["boundary"]:
        lo, hi = b["pi_ci"]
        ci = (f" (95 % bootstrap {lo:.3g} - {hi:.3g}, {100 * b['crossing_share']:.0f} % of resamples cross)"
              if lo is not None and hi is not None else "")
        where = (f"sigma'_c = {b['stress']:.3g} Pa, gamma / (sigma'_c d) = {b['pi']:.3g}{ci}" if b["stress"]
                 else "no confined run (stress > 0) to find it by" if not b["n_confined"]
                 else f"one stress only ({'displacing' if b['all_displacing'] else 'filling'}): no crossing to find"
                 if b["n_confined"] == 1
                 else "all displacing" if b["all_displacing"] else "all filling" if b["all_filling"]
                 else "no single crossing")
        at = "".join(f", {k} = {v}" for k, v in b["keys"].items())
        print(f"boundary at d = {1e6 * b['grain_diameter']:.3g} um{at}: {where} (paper: {tm['pi_c_paper']:.3g})")
    return 0


def cmd_render(args):
    run = Run(args.dir)
    snap = run.snapshots[-1] if args.step is None else run.snapshots.at_step(args.step)
    path = args.output or f"{run.name}_{snap.step}.png"
    try:
        render.view(snap, args.zoom, args.full, args.dir)
    except render.ZoomError as e:
        return _zoom_refused(args, e)
    info = render.render(snap, path, args.color, run_dir=args.dir, images=not args.no_images,
                         zoom=args.zoom, full=args.full)
    if args.json:
        _print_json(info)
    else:
        print(f"{path}: step {snap.step}, {info['disks']} disks and {info['images']} periodic images, "
              f"coloured by {args.color}")
    return 0


def cmd_movie(args):
    run = Run(args.dir)
    path = args.output or f"{run.name}.gif"
    try:
        info = render.movie(args.dir, path, args.color, args.every, args.fps, zoom=args.zoom, full=args.full)
    except render.ZoomError as e:
        return _zoom_refused(args, e)
    if args.json:
        _print_json(info)
    else:
        print(f"{path}: {info['frames']} frames, steps {info['steps'][0]} to {info['steps'][-1]}")
    return 0


def cmd_report(args):
    path = report.write(args.dir, args.output)
    if args.json:
        _print_json({"html": path})
    else:
        print(f"report: {path}")
    return 0


def cmd_campaign(args):
    rows = campaign.table(args.dir, columns=args.column or ["total"], keys=args.key, derive=args.derive)
    if args.output:
        campaign.write(rows, args.output)
        print(f"{args.output}: {len(rows)} runs, {len(rows[0])} columns")
    elif args.json:
        _print_json(rows)
    else:
        campaign.write_csv(rows, sys.stdout)
    return 0


def cmd_figure(args):
    path = args.output or f"figure_{args.number}.png"
    if args.step is not None and args.number not in figures.STEP_FIGURES:
        print(f"dem2d-analysis figure: error: argument --step: figure {args.number} takes no step (only "
              f"{', '.join(figures.STEP_FIGURES)})", file=sys.stderr)
        return 2
    numbers = figures.figure(args.number, path, args.dirs, step=args.step)
    if args.json:
        _print_json({"figure": args.number, "png": path, **numbers})
    else:
        print(f"figure {args.number}: {path}")
    return 0


def cmd_layout(args):
    return layout.main([args.dir])


def cmd_summary(args):
    return summary.main([args.dir])


# ---------------------------------------------------------------- parser

def _zoom_refused(args, e):
    """A --zoom the run cannot show (render.ZoomError): bad usage, exit 2, said as argparse says it."""
    print(f"dem2d-analysis {args.command}: error: argument --zoom: {e}", file=sys.stderr)
    return 2


def _zoom(text):
    """An argparse type: --zoom's value (render.parse_zoom)."""
    try:
        return render.parse_zoom(text)
    except render.ZoomError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _view_options(c, movie=False):
    """render's and movie's --zoom and --full."""
    g = c.add_mutually_exclusive_group()
    g.add_argument("--zoom", type=_zoom, metavar="MATERIAL|GROUP|x0,x1,y0,y1",
                   help="show the disks of a material or group (their box, radii included, plus "
                   f"{100 * render.ZOOM_MARGIN:g} %% of its larger side and at least "
                   f"{render.ZOOM_DIAMETERS:g} of their diameters on every side)"
                   + (", one view over the frames" if movie else "") + ", or exactly these bounds in metres "
                   "(default: cropped to the particles and walls)")
    g.add_argument("--full", action="store_true", help="show the whole domain, uncropped")


def parser():
    """The argparse parser of ``dem2d-analysis``."""
    p = argparse.ArgumentParser(prog="dem2d-analysis",
                                description="Analyse dem2d runs and draw the paper's figures.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)

    def command(name, func, help_):
        c = sub.add_parser(name, help=help_, description=help_)
        c.set_defaults(func=func)
        return c

    def outputs(c, png=True):
        c.add_argument("--json", action="store_true", help="print the numbers as JSON")
        if png:
            c.add_argument("--png", metavar="FILE", help="draw the figure into FILE")

    def hydrate_window(c, ini, material, many=False):
        """The arguments of a measurement over a hydrate run's last snapshots:
        its run directory (or several), the material and the first step."""
        if many:
            c.add_argument("dirs", metavar="DIR", nargs="+", help=f"run directories ({ini})")
        else:
            c.add_argument("dir", metavar="DIR", help=f"run directory ({ini})")
        c.add_argument("--hydrate", default="hydrate", help=f"{material} (default hydrate)")
        c.add_argument("--from-step", type=int, help="average from this snapshot on (default: the last third)")
        outputs(c, png=False)

    c = command("shells", cmd_shells, "close-packed lattice sums of the paper's 3.1: the work "
                "to pull a probe off K shells, over the one-shell value")
    c.add_argument("--kmax", type=int, default=10, help="shells 1..KMAX (default 10)")
    c.add_argument("--cutoff", type=float, default=None,
                   help="cut the law at CUTOFF sigma (default: uncut)")
    c.add_argument("--gamma", type=float, default=1.0, help="J/m^2 (default 1, the paper's)")
    c.add_argument("--d", type=float, default=0.5, help="disk diameter, m (default 0.5)")
    c.add_argument("--correction", type=float, default=1.0, help="factor on gamma (default 1)")
    c.add_argument("--cutoff-for", type=float, default=None, metavar="RATIO",
                   help="also the smallest cutoff whose work reaches RATIO (e.g. 1.3285)")
    outputs(c)

    c = command("mie-family", cmd_mie_family, "stiffness at contact and effective range "
                "r_1/2 of every Mie law 3 <= a < b <= 12 (paper figure 1)")
    outputs(c)

    c = command("extraction", cmd_extraction, "final probe work of a run and E / (6 d gamma)")
    c.add_argument("dir", metavar="DIR", help="run directory")
    c.add_argument("--probe", help="the prescribed group (when there are several)")
    c.add_argument("--d", type=float, help="disk diameter, m (default: the probe disk's)")
    c.add_argument("--gamma", type=float, help="J/m^2 (default: the probe material's)")
    c.add_argument("--neighbours", type=float, default=6.0,
                   help="neighbours lost (default 6, the paper's 3.2)")
    outputs(c)

    c = command("slab-tension", cmd_slab_tension, "a free liquid slab's surface tension, "
                "(L_n / 2) <p_nn - p_tt> (Kirkwood-Buff), with its blocked error")
    c.add_argument("dir", metavar="DIR", help="run directory (both axes periodic)")
    c.add_argument("--normal", choices=("x", "y"), help="the interfaces' normal (default: the axis "
                   "across which the last snapshot's density varies)")
    c.add_argument("--from-step", type=int, help="the first logged step that counts (default: the "
                   "second half of the log)")
    outputs(c, png=False)

    c = command("capillary-waves", cmd_capillary_waves, "a free slab's tension from the capillary broadening "
                "of its interfaces, w^2 = w0^2 + kT L / (12 gamma), over slab runs of two box lengths or more")
    c.add_argument("dirs", metavar="DIR", nargs="+", help="slab run directories (two lengths at least)")
    c.add_argument("--column", type=float, default=2.0, help="column width for the heights, m (default 2)")
    c.add_argument("--from-step", type=int, help="the first snapshot that counts (default: the second half)")
    outputs(c, png=False)

    c = command("calibrate-correction", cmd_calibrate_correction, "the correction that gives a fluid its "
                "input gamma as its true tension at its temperature, from slab runs of its law "
                "(configs/paper/slab.ini at several kinetic energies), written into a copy of its configuration")
    c.add_argument("slabs", metavar="SLAB", nargs="+", help="slab run directories")
    c.add_argument("--config-from", metavar="INI", required=True, help="the run's configuration")
    c.add_argument("--config", metavar="OUT", required=True, help="the calibrated configuration to write")
    c.add_argument("--material", help="the fluid (default: the only attracting material)")
    c.add_argument("--gamma", type=float, help="the tension wanted, J/m^2 (default: the material's gamma)")
    c.add_argument("--kinetic-energy", type=float, help="kT per disk, J (default: the thermostat's)")
    c.add_argument("--sigma", type=float, help="disk diameter, m (default: twice the blocks' radius)")
    outputs(c, png=False)

    c = command("surface-energy", cmd_surface_energy, "the Du Nouy probe's reading gamma = F / 2 from the "
                "middle layers of its probe in the hold phase (configs/paper/du_nouy.ini); with several runs "
                "(seeds), their mean and spread")
    c.add_argument("dirs", metavar="DIR", nargs="+", help="run directories")
    c.add_argument("--probe", help="the layered probe (when there are several)")
    c.add_argument("--from-step", type=int, help="the first step that counts (default: the probe's stop_step)")
    c.add_argument("--skip", type=int, default=surface.SKIP_LAYERS,
                   help=f"layers left out at each end (default {surface.SKIP_LAYERS})")
    c.add_argument("--layers", type=int, nargs=2, metavar=("FIRST", "LAST"),
                   help="the middle section as layer indices, both kept (instead of --skip)")
    outputs(c, png=False)

    c = command("pore-sample", cmd_pore_sample, "put a hydrate seed into the widest pore in the middle of "
                "a grain packing (a run of configs/paper/pore_packing.ini) and write the particle file")
    c.add_argument("packing", metavar="PACKING", help="run directory of the packing")
    c.add_argument("-o", "--output", metavar="CSV", required=True, help="particle file to write")
    c.add_argument("--scale", type=float, default=1.0,
                   help="multiply every length by SCALE (0.1: the sand packing becomes silt; default 1)")
    c.add_argument("--saturation", type=float, default=0.8,
                   help="the pore saturation the target area is for (default 0.8)")
    c.add_argument("--drop", metavar="MATERIAL",
                   help="leave this material's disks out first: the seed of a run that settled a sample "
                        "([growth] control = true), to seed the pore the settled grains make")
    c.add_argument("--config-from", metavar="TEMPLATE", help="a growth configuration at the packing's "
                   "scale (configs/paper/hydrate_sand.ini) to write a configuration for the sample from")
    c.add_argument("--config", metavar="INI", help="the configuration to write (with --config-from): "
                   "the template's domain and lid scaled, the target area and particle file the sample's")
    outputs(c, png=False)

    c = command("hydrate-texture", cmd_hydrate_texture, "the texture of hydrate grown in a pore: how far "
                "it pushed the pore's grains, the pore's area, saturation and the hydrate's shape")
    c.add_argument("dir", metavar="DIR", help="run directory (hydrate_sand.ini, hydrate_silt.ini)")
    c.add_argument("--hydrate", default="hydrate", help="the growing material (default hydrate)")
    c.add_argument("--step", type=int, help="the snapshot to measure (default: the last)")
    c.add_argument("--from-step", type=int, help="the snapshot the pore is found in (default: the "
                   "growth's start_step)")
    outputs(c)

    c = command("pore-stress", cmd_pore_stress, "the hydrate's normal stress on the grains of a rigid pore "
                "(configs/paper/pore_rigid.ini) over the arc it wets, p_face, beside the pore's capillary radius "
                "r_c at the saturation reached")
    hydrate_window(c, "configs/paper/pore_rigid.ini", "the growing material")

    c = command("laplace", cmd_laplace, "a free hydrate cluster's pressure inside minus outside by the virial "
                "(configs/paper/laplace.ini), its radius R and gamma_eff = dp R")
    hydrate_window(c, "configs/paper/laplace.ini", "the cluster's material")

    c = command("contact-angle", cmd_contact_angle, "a hydrate drop's contact angle on its grain "
                "(configs/paper/contact_angle.ini): the angle its free face, a circle, meets the grain with")
    hydrate_window(c, "configs/paper/contact_angle.ini", "the drop's material")

    c = command("laplace-slit", cmd_laplace_slit, "hydrate bridges between two flat walls w apart "
                "(configs/paper/laplace_slit.ini): each one's force on the walls and length; with two lengths at "
                "a width their pressure p and p w/2, and with two widths the gamma and delta of "
                "p = gamma / (w/2 - delta)")
    hydrate_window(c, "configs/paper/laplace_slit.ini", "the bridge's material", many=True)

    c = command("texture-map", cmd_texture_map, "tabulate the texture campaign (configs/campaigns "
                "texture): opening, texture and boundary per grain size and effective stress")
    c.add_argument("dir", metavar="DIR", help="the campaign's directory (runs/texture)")
    c.add_argument("--csv", metavar="FILE", help="write one row per run into FILE")
    c.add_argument("--gamma-ratio", type=_positive, default=1.0, metavar="R",
                   help="the measured tension over the input gamma, for Psi = R gamma / (sigma' d) (default 1; "
                        "0.5 for the capillary rule's liquid at T* = 0.45, the slab's 0.039 / 0.078)")
    outputs(c)

    c = command("distributions", cmd_distributions, "disk sizes, velocities against "
                "Maxwell-Boltzmann, coordination, grain contact forces and g(r) of a snapshot")
    c.add_argument("dir", metavar="DIR", help="run directory")
    c.add_argument("--step", type=int, help="the snapshot of this step (default: the last)")
    c.add_argument("--frames", type=int, default=1,
                   help="velocities of the last FRAMES snapshots together (default 1)")
    c.add_argument("--bins", type=int, default=40, help="histogram bins (default 40)")
    c.add_argument("--tolerance", type=float, default=0.1,
                   help="neighbours within (1 + TOLERANCE) of contact (default 0.1)")
    c.add_argument("--r-max", type=float, help="g(r) range, m (default: 5 mean diameters)")
    outputs(c)

    c = command("render", cmd_render, "draw a snapshot as disks to scale, with their periodic images, the "
                "walls and the probes (PNG)")
    c.add_argument("dir", metavar="DIR", help="run directory")
    c.add_argument("--step", type=int, help="the snapshot of this step (default: the last)")
    c.add_argument("--color", default="material", choices=render.COLORINGS,
                   help="colour by material (default), group, speed, pe, radius, omega or force")
    c.add_argument("-o", "--output", metavar="FILE", help="PNG file (default RUN_STEP.png)")
    c.add_argument("--no-images", action="store_true", help="leave the periodic images out")
    _view_options(c)
    outputs(c, png=False)

    c = command("movie", cmd_movie, "the run's snapshots as an animation: a GIF, or an MP4 where ffmpeg is there")
    c.add_argument("dir", metavar="DIR", help="run directory")
    c.add_argument("-o", "--output", metavar="FILE", help="FILE.gif or FILE.mp4 (default RUN.gif)")
    c.add_argument("--color", default="material", choices=render.COLORINGS, help="as for render")
    c.add_argument("--every", type=int, default=1, help="every K-th snapshot (default 1)")
    c.add_argument("--fps", type=_positive, default=10, help="frames per second (default 10)")
    _view_options(c, movie=True)
    outputs(c, png=False)

    c = command("report", cmd_report, "one self-contained HTML page for a run: its summary, energies, last "
                "snapshot, configuration, and its probe, slab or pore analysis where it has one")
    c.add_argument("dir", metavar="DIR", help="run directory")
    c.add_argument("-o", "--output", metavar="FILE", help="HTML file (default DIR/report.html)")
    outputs(c, png=False)

    c = command("campaign", cmd_campaign, "tabulate every run under DIR: its summary.json (status, steps, "
                "particles, times, rates, seed, hash), the configuration keys that differ between the runs, "
                "and chosen energy.csv values; CSV on stdout, or FILE.csv / FILE.json")
    c.add_argument("dir", metavar="DIR", help="a folder of run directories, at any depth")
    c.add_argument("--column", action="append", metavar="NAME[:STAT]",
                   help="an energy.csv column, its last value or STAT: last, first, mean or std (over the "
                   "second half of the rows), min, max; repeatable (default: total)")
    c.add_argument("--key", action="append", metavar="SECTION.KEY",
                   help="a configuration key to tabulate; repeatable (default: every key that differs "
                   "between the runs)")
    c.add_argument("--derive", action="append", metavar="NAME[,NAME]",
                   help="add each run's derived results as columns NAME:KEY and NAME:note: texture "
                   "(hydrate-texture: a growth run), tension (slab-tension: a free periodic slab), surface "
                   "(surface-energy: a Du Nouy probe), extraction (extraction: one prescribed probe), each with "
                   "its defaults, for every complete run; a run it does not apply to gets empty cells and the "
                   "reason in NAME:note; repeatable or a comma list")
    c.add_argument("-o", "--output", metavar="FILE", help="write FILE.csv or FILE.json instead")
    outputs(c, png=False)

    c = command("figure", cmd_figure, "draw the paper's figure N "
                f"({', '.join(figures.FIGURES)}; 8-10 from runs of configs/paper/random_block.ini)")
    c.add_argument("number", metavar="N", choices=list(figures.FIGURES), help="figure")
    c.add_argument("dirs", metavar="DIR", nargs="*", help="run directories (figures from runs)")
    c.add_argument("-o", "--output", metavar="FILE", help="PNG file (default figure_N.png)")
    c.add_argument("--step", type=int, help="figure 11: the snapshot of this step (default: the last, the film "
                   "held out of the fluid; 0: the set-up at the start)")
    outputs(c, png=False)

    c = command("layout", cmd_layout, "check a run directory against the output contract")
    c.add_argument("dir", metavar="DIR")
    c = command("summary", cmd_summary, "the energy balance summary of a run")
    c.add_argument("dir", metavar="DIR")
    return p


def main(argv=None):
    """Entry point of ``dem2d-analysis``; returns the exit status."""
    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
    try:
        return args.func(args)
    except figures.NeedsCampaign as e:
        print(f"dem2d-analysis {args.command}: {e}", file=sys.stderr)
        return 1
    except (ValueError, KeyError, OSError) as e:
        msg = e.args[0] if isinstance(e, KeyError) and e.args else e
        print(f"dem2d-analysis {args.command}: {msg}", file=sys.stderr)
        return 1
    except Exception as e:  # noqa: BLE001 (one line, never a traceback; DEM2D_ANALYSIS_DEBUG=1 shows it)
        import os

        if os.environ.get("DEM2D_ANALYSIS_DEBUG"):
            raise
        print(f"dem2d-analysis {args.command}: {type(e).__name__}: {e} (an input this command cannot read; "
              "DEM2D_ANALYSIS_DEBUG=1 shows where)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
