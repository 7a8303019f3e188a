"""One self-contained HTML page per run (``dem2d-analysis report DIR``).

The page holds, with its pictures inlined as PNG data (no other file, no
network): the run's summary (summary.summarize), its resolved
configuration, the energies and the balance over time, the last snapshot
drawn as disks (render.render), and where the run is one:

- a layered probe (``probes.h5``): the Du Noüy reading and figures 13-15
  (surface.SurfaceEnergy), when it has a hold phase;
- a slab (a box periodic along both axes, no walls, and the last
  snapshot's density varying across one axis): its Kirkwood-Buff tension
  (tension.SlabTension);
- a growth run with a seed in a pore: its texture (pore.texture).

An analysis that does not apply to the run is left out; one that fails is
named on the page with its reason.
"""
import base64
import contextlib
import html
import io as _io
import os


from . import io, summary


def _png(fig):
    buf = _io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _img(src, alt):
    return f'<img src="{src}" alt="{html.escape(alt)}" style="max-width:100%">'


def _table(rows):
    return "<table>" + "".join(f"<tr><th>{html.escape(str(k))}</th><td>{html.escape(str(v))}</td></tr>"
                               for k, v in rows) + "</table>"


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        return ", ".join(_fmt(x) for x in v)
    return str(v)


def _energy_figure(e):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 5.5), layout="constrained")
    a, b = fig.subplots(2, 1, sharex=True)
    t = e["time"]
    for name in ("total", "kinetic", "potential"):
        if name in e.dtype.names:
            a.plot(t, e[name], lw=0.8, label=name)
    a.set_ylabel("energy [J]")
    a.legend(fontsize=7)
    b.plot(t, e["balance"] - e["balance"][0], lw=0.8, color="k")
    b.set_ylabel("balance - balance(0) [J]")
    b.set_xlabel("time [s]")
    return fig


def _file_picture(path_fn):
    """Run a figure function that writes a PNG file; return it as data."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        p = os.path.join(tmp, "f.png")
        path_fn(p)
        with open(p, "rb") as f:
            return "data:image/png;base64," + base64.b64encode(f.read()).decode("ascii")


def build(run_dir):
    """The page's HTML (str) for ``run_dir``."""
    from . import figures, pore, render, surface, tension
    from .run import Run

    run = Run(run_dir)
    name = os.path.basename(os.path.abspath(run_dir))
    parts = [f"<h1>dem2d run {html.escape(name)}</h1>"]
    problems = []
    try:
        s = summary.summarize(run_dir)
        parts += ["<h2>Summary</h2>", _table([(k, _fmt(v)) for k, v in s.items()])]
    except ValueError as err:
        problems.append(("summary", str(err)))
    e = None
    try:
        e = io.read_energy(run_dir)
        parts += ["<h2>Energies and balance</h2>", _img(_png(_energy_figure(e)), "energies")]
    except ValueError as err:
        problems.append(("energy.csv", str(err)))
    snaps = io.list_snapshots(run_dir)
    if snaps:
        last = io.read_snapshot(snaps[-1])
        pic = _file_picture(lambda p: render.render(last, p, "material", run_dir=run_dir, dpi=90))
        parts += [f"<h2>The last snapshot (step {last.step})</h2>", _img(pic, "last snapshot")]
    cfg = run.config
    if run.probes:
        try:
            r = surface.SurfaceEnergy().compute(run)
            d = r.to_dict()
            parts += ["<h2>The probe's surface energy (Du Noüy)</h2>",
                      _table([(k, _fmt(d[k])) for k in ("gamma_mean", "gamma_se", "gamma_std", "attractive_mean",
                                                         "attractive_se", "gamma_input", "correction",
                                                         "half_life_steps", "half_life_time", "normal_pvalue",
                                                         "n_samples", "from_step", "layers")])]
            for n in ("13", "14", "15"):
                parts.append(_img(_file_picture(lambda p, n=n: figures.figure(n, p, [run_dir])), f"figure {n}"))
        except (ValueError, figures.NeedsCampaign) as err:
            problems.append(("surface energy", str(err)))
    dom = cfg.get("domain", {})
    slab = False
    if dom.get("periodic_x") is True and dom.get("periodic_y") is True and snaps and \
            not any(k.startswith("wall.") for k in cfg):
        try:
            tension.normal_axis(last)
            slab = True
        except ValueError:
            pass                                   # a homogeneous fluid or a gas: no slab to measure
    if slab:
        try:
            t = tension.SlabTension().compute(run)
            parts += ["<h2>The slab's tension (Kirkwood-Buff)</h2>",
                      _table([(k, _fmt(v)) for k, v in t.to_dict().items()])]
        except ValueError as err:
            problems.append(("slab tension", str(err)))
    if "growth" in cfg and any(k == "material.hydrate" for k in cfg):
        try:
            t = pore.texture(run_dir)
            parts += ["<h2>The hydrate's texture in its pore</h2>", _table([(k, _fmt(v)) for k, v in t.items()])]
        except ValueError as err:
            problems.append(("texture", str(err)))
    text = ""
    path = os.path.join(run_dir, "config.ini")
    if os.path.isfile(path):
        with open(path) as f:
            text = f.read()
    parts += ["<h2>Configuration (config.ini, resolved)</h2>", f"<pre>{html.escape(text)}</pre>"]
    if problems:
        parts += ["<h2>Not shown</h2>", _table(problems)]
    style = ("body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em}"
             "table{border-collapse:collapse}th,td{border:1px solid #ccc;padding:2px 8px;text-align:left}"
             "pre{background:#f6f6f6;padding:1em;overflow-x:auto;font-size:80%}")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>dem2d run {html.escape(name)}</title><style>{style}</style></head><body>\n"
            + "\n".join(parts) + "\n</body></html>\n")


def write(run_dir, path=None):
    """Write the page to ``path`` (default ``run_dir/report.html``) through a
    temporary file and a rename, so that a reader never sees half a page;
    returns the path."""
    path = path or os.path.join(run_dir, "report.html")
    page = build(run_dir)
    if os.path.isdir(path):
        raise ValueError(f"{path}: is a folder; give the report's file name (FILE.html)")
    tmp = f"{path}.{os.getpid()}.tmp"
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(page)
        os.replace(tmp, path)
    except OSError as e:
        # nothing half-written is left behind, whatever stopped it
        with contextlib.suppress(OSError):
            os.remove(tmp)
        raise ValueError(f"{path}: cannot be written: {e.strerror or e}") from None
    return path


