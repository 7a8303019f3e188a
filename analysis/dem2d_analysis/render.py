"""A picture of one snapshot: the disks to scale, as PNG (matplotlib).

:func:`render` draws every disk as a circle of its radius, coloured by
``material`` (one colour each), ``group``, or a number per disk on a colour
scale: ``speed`` (|v|, m/s), ``pe`` (J), ``radius`` (m), ``omega`` (rad/s),
``force`` (|f|, N). A disk that crosses a periodic edge is drawn again on
the other side, as its image, so the picture shows what the box holds.
The domain's edges are drawn as thick lines where they are walls and thin
dashed ones where the box is periodic; each ``[wall.NAME]`` segment at its
position at that step (the configuration's ends moved by the log's
``wall_NAME_dx, dy``, interpolated between logged steps); the disks of
prescribed groups (probes) are outlined in black.

What the picture shows (:func:`view`): by default the particles, cropped
to the bounding box of every disk (radii included) and every
``[wall.NAME]`` segment with a margin of :data:`CROP_MARGIN` of its larger
side (never past a periodic edge, at most that margin past a wall edge),
so the empty box above a lid is left out; ``zoom=NAME`` the disks of a
material or a group (material first): their bounding box, radii included,
with a margin on every side of :data:`ZOOM_MARGIN` of its larger side and
at least :data:`ZOOM_DIAMETERS` of their largest diameter, then widened
(centred) to an aspect ratio between ``1 / MAX_ASPECT`` and
:data:`MAX_ASPECT`, the frame's; ``zoom=(x0, x1, y0, y1)`` exactly those
bounds [m]; ``full=True`` the whole domain. A movie keeps one view over
its frames: the union of the frames' boxes (for a zoom, the union of the
disks' boxes, then the margin). The figure's shape follows the view.
"""
import math

import numpy as np

from . import io

#: the colourings by a number per disk: its unit and how to get it
SCALARS = {
    "speed": ("m/s", lambda p: np.hypot(p["vx"], p["vy"])),
    "pe": ("J", lambda p: p["pe"]),
    "radius": ("m", lambda p: p["radius"]),
    "omega": ("rad/s", lambda p: p["omega"]),
    "force": ("N", lambda p: np.hypot(p["fx"], p["fy"])),
}
COLORINGS = ("material", "group") + tuple(SCALARS)

#: a zoom's margin on every side: this share of the larger side of the disks' box ...
ZOOM_MARGIN = 0.15
#: ... and at least this many of the largest diameter among them
ZOOM_DIAMETERS = 3.0
#: a zoom is widened so that its height over width lies in [1 / MAX_ASPECT, MAX_ASPECT]
MAX_ASPECT = 2.0
#: the automatic crop's margin: this share of the larger side of the particles' box
CROP_MARGIN = 0.03


class ZoomError(ValueError):
    """A zoom that cannot be: not a material or group, no such disks, bad
    bounds (bad usage: the command exits with 2)."""


def parse_zoom(text):
    """``--zoom``'s value: ``"x0,x1,y0,y1"`` (metres) as a tuple of four
    floats, anything without a comma as a material or group name (str).
    ZoomError for bounds that are not four finite numbers with x0 < x1 and
    y0 < y1, or an empty name."""
    if isinstance(text, (tuple, list)):
        parts = list(text)
    else:
        text = str(text).strip()
        if "," not in text:
            if not text:
                raise ZoomError("give a material, a group or x0,x1,y0,y1")
            return text
        parts = text.split(",")
    if len(parts) != 4:
        raise ZoomError(f"{text!r}: bounds are four numbers x0,x1,y0,y1 (metres), not {len(parts)}")
    try:
        v = tuple(float(a) for a in parts)
    except (TypeError, ValueError):
        raise ZoomError(f"{text!r}: bounds x0,x1,y0,y1 must be numbers (metres)") from None
    if not all(math.isfinite(a) for a in v):
        raise ZoomError(f"{text!r}: bounds x0,x1,y0,y1 must be finite numbers")
    if not (v[0] < v[1] and v[2] < v[3]):
        raise ZoomError(f"{text!r}: bounds x0,x1,y0,y1 need x0 < x1 and y0 < y1")
    return v


def select(snapshot, name):
    """The disks of the material ``name`` or else of the group ``name``: a
    boolean mask. ZoomError naming the choices when it is neither."""
    p = snapshot.particles
    materials = list(snapshot.materials.get("name", []))
    if name in materials:
        return p["material"] == materials.index(name)
    if name in snapshot.groups:
        return p["group"] == snapshot.groups.index(name)
    raise ZoomError(f"{name!r} is neither a material ({', '.join(materials) or 'none'}) nor a group "
                    f"({', '.join(snapshot.groups) or 'none'}), nor bounds x0,x1,y0,y1")


def _unwrapped(c, r, periodic, lo, hi):
    """Centres ``c`` on one axis, those below the widest empty stretch of a
    periodic axis moved up by its length, so that a set of disks across
    the periodic edge comes out as one interval."""
    if not periodic or len(c) < 2:
        return c
    L = hi - lo
    u = np.sort(np.mod(c - lo, L))
    gaps = np.diff(np.concatenate([u, [u[0] + L]]))
    k = int(np.argmax(gaps))
    if k == len(u) - 1:                      # the widest gap is across the edge: nothing wraps
        return c
    cut = 0.5 * (u[k] + u[k + 1])
    w = np.mod(c - lo, L)
    return lo + np.where(w < cut, w + L, w)


def disk_bounds(snapshot, mask=None, unwrap=True):
    """``(x0, x1, y0, y1)`` [m] of the disks under ``mask`` (default all),
    their radii included. With ``unwrap``, a set that crosses a periodic
    edge is taken together across it (its bounds can then pass the edge)."""
    p, box = snapshot.particles, snapshot.box
    m = np.ones(len(p["x"]), bool) if mask is None else np.asarray(mask, bool)
    if not np.any(m):
        raise ZoomError(f"{snapshot.path}: no disks to bound")
    x, y, r = p["x"][m], p["y"][m], p["radius"][m]
    if unwrap and box is not None:
        x = _unwrapped(x, r, box.periodic_x, box.xmin, box.xmax)
        y = _unwrapped(y, r, box.periodic_y, box.ymin, box.ymax)
    return (float(np.min(x - r)), float(np.max(x + r)), float(np.min(y - r)), float(np.max(y + r)))


def zoom_bounds(bounds, diameter, margin=ZOOM_MARGIN, diameters=ZOOM_DIAMETERS, max_aspect=MAX_ASPECT):
    """A zoom on disks whose box is ``bounds`` and largest diameter
    ``diameter``: the box grown by ``max(margin * its larger side,
    diameters * diameter)`` on every side, then widened about its centre
    to an aspect ratio (height / width) between 1 / max_aspect and
    max_aspect."""
    x0, x1, y0, y1 = (float(v) for v in bounds)
    m = max(margin * max(x1 - x0, y1 - y0), diameters * float(diameter))
    x0, x1, y0, y1 = x0 - m, x1 + m, y0 - m, y1 + m
    w, h = x1 - x0, y1 - y0
    if h > max_aspect * w:
        cx, w = 0.5 * (x0 + x1), h / max_aspect
        x0, x1 = cx - w / 2, cx + w / 2
    elif w > max_aspect * h:
        cy, h = 0.5 * (y0 + y1), w / max_aspect
        y0, y1 = cy - h / 2, cy + h / 2
    return (x0, x1, y0, y1)


def crop_bounds(snapshot, run_dir=None, margin=CROP_MARGIN):
    """The automatic crop of ``snapshot``: the box of all its disks (radii
    included) and its ``[wall.NAME]`` segments, grown by ``margin`` of its
    larger side, then cut to the domain on a periodic axis and to the
    domain plus that margin on a walled one."""
    box = snapshot.box
    x0, x1, y0, y1 = disk_bounds(snapshot, unwrap=False)
    for (a, b), (c, d) in _snapshot_walls(snapshot, run_dir).values():
        x0, x1, y0, y1 = min(x0, a, c), max(x1, a, c), min(y0, b, d), max(y1, b, d)
    m = margin * max(x1 - x0, y1 - y0)
    out = []
    for lo, hi, blo, bhi, periodic in ((x0, x1, box.xmin, box.xmax, box.periodic_x),
                                       (y0, y1, box.ymin, box.ymax, box.periodic_y)):
        pad = 0.0 if periodic else m
        out += [max(lo - m, blo - pad), min(hi + m, bhi + pad)]
    return tuple(out)


def _shift_to(lo, hi, ref, periodic, L):
    """``(lo, hi)`` moved by whole periods ``L`` to lie nearest ``ref``'s middle."""
    if not periodic:
        return lo, hi
    k = round((0.5 * (ref[0] + ref[1]) - 0.5 * (lo + hi)) / L)
    return lo + k * L, hi + k * L


def view(snapshots, zoom=None, full=False, run_dir=None):
    """The view ``(x0, x1, y0, y1)`` [m] of a picture of ``snapshots`` (one
    :class:`io.Snapshot` or a list, a movie's frames): see the module's
    docstring. ``zoom`` a material or group name, bounds (four numbers or
    ``"x0,x1,y0,y1"``) or None (the automatic crop); ``full`` the whole
    domain. ZoomError for a zoom that cannot be."""
    snaps = [snapshots] if isinstance(snapshots, io.Snapshot) else list(snapshots)
    if not snaps:
        raise ValueError("no snapshot to view")
    box = snaps[-1].box
    if box is None:
        raise ValueError(f"{snaps[-1].path}: the snapshot carries no [domain]")
    if full:
        if zoom is not None:
            raise ZoomError("a zoom and the full box exclude each other")
        return (box.xmin, box.xmax, box.ymin, box.ymax)
    if zoom is None:
        b = [crop_bounds(s, run_dir) for s in snaps if s.n > 0]
        if not b:
            return (box.xmin, box.xmax, box.ymin, box.ymax)
        b = np.array(b)
        return (float(b[:, 0].min()), float(b[:, 1].max()), float(b[:, 2].min()), float(b[:, 3].max()))
    z = parse_zoom(zoom)
    if isinstance(z, tuple):
        if z[1] <= box.xmin or z[0] >= box.xmax or z[3] <= box.ymin or z[2] >= box.ymax:
            raise ZoomError(f"the bounds {','.join(f'{v:g}' for v in z)} lie outside the domain "
                            f"[{box.xmin:g}, {box.xmax:g}] x [{box.ymin:g}, {box.ymax:g}]")
        return z
    boxes, diameter = [], 0.0
    for s in snaps:
        m = select(s, z)
        if np.any(m):
            boxes.append(disk_bounds(s, m))
            diameter = max(diameter, 2.0 * float(np.max(s.particles["radius"][m])))
    if not boxes:
        raise ZoomError(f"{z!r}: no disk of it in {snaps[-1].path if len(snaps) == 1 else 'any frame'}")
    ref = boxes[-1]
    x0, x1, y0, y1 = ref
    for b in boxes[:-1]:
        a0, a1 = _shift_to(b[0], b[1], ref[:2], box.periodic_x, box.xmax - box.xmin)
        c0, c1 = _shift_to(b[2], b[3], ref[2:], box.periodic_y, box.ymax - box.ymin)
        x0, x1, y0, y1 = min(x0, a0), max(x1, a1), min(y0, c0), max(y1, c1)
    return zoom_bounds((x0, x1, y0, y1), diameter)


def _figsize(v, size, extra, side=1.2):
    """The figure's size [in] for the view ``v``: its axes ``size`` wide and
    as tall as the view's aspect asks (between 2 in and 3 sizes), plus
    ``extra`` for the title and labels and ``side`` for the legend or
    colour bar beside it."""
    aspect = (v[3] - v[2]) / (v[1] - v[0])
    return (size + side, max(2.0, min(3 * size, size * aspect)) + extra)


def _images(x, y, r, box, view=None):
    """Indices and shifted centres of the disks and of their periodic
    images that reach into ``view`` (x0, x1, y0, y1; default the domain,
    where the images are those of the disks that cross a periodic edge)."""
    if view is None:
        view = (box.xmin, box.xmax, box.ymin, box.ymax)
    idx, xs, ys = [np.arange(len(x))], [x], [y]
    rmax = float(np.max(r)) if len(r) else 0.0
    for axis, periodic, lo, hi, v0, v1 in (("x", box.periodic_x, box.xmin, box.xmax, view[0], view[1]),
                                           ("y", box.periodic_y, box.ymin, box.ymax, view[2], view[3])):
        if not periodic:
            continue
        L = hi - lo
        cur_i, cur_x, cur_y = np.concatenate(idx), np.concatenate(xs), np.concatenate(ys)
        c = cur_x if axis == "x" else cur_y
        kmin = max(-4, math.floor((v0 - hi - rmax) / L))
        kmax = min(4, math.ceil((v1 - lo + rmax) / L))
        for k in range(kmin, kmax + 1):
            if k == 0:
                continue
            shifted = c + k * L
            near = (shifted - r[cur_i] < v1) & (shifted + r[cur_i] > v0)
            idx.append(cur_i[near])
            xs.append(cur_x[near] + (k * L if axis == "x" else 0.0))
            ys.append(cur_y[near] + (k * L if axis == "y" else 0.0))
    return np.concatenate(idx), np.concatenate(xs), np.concatenate(ys)


def _walls(run_dir, config, step):
    """The [wall.NAME] segments at ``step``: ((x1, y1), (x2, y2)) by name."""
    out = {}
    names = [s.split(".", 1)[1] for s in config if s.startswith("wall.")]
    if not names:
        return out
    try:
        e = io.read_energy(run_dir)
    except ValueError:
        e = None
    for name in names:
        w = config[f"wall.{name}"]
        dx = dy = 0.0
        if e is not None and f"wall_{name}_dx" in e.dtype.names:
            dx = float(np.interp(step, e["step"], e[f"wall_{name}_dx"]))
            dy = float(np.interp(step, e["step"], e[f"wall_{name}_dy"]))
        out[name] = ((float(w["x1"]) + dx, float(w["y1"]) + dy), (float(w["x2"]) + dx, float(w["y2"]) + dy))
    return out


def _snapshot_walls(snapshot, run_dir=None):
    """:func:`_walls` of ``snapshot`` at its step (``run_dir`` default: the
    snapshot's run directory)."""
    import os

    cfg = io.config_dict(snapshot.config)
    if not cfg:
        return {}
    return _walls(run_dir or os.path.dirname(os.path.dirname(str(snapshot.path))), cfg, snapshot.step)


def _zoom_label(zoom, full):
    if full:
        return "the whole domain"
    if zoom is None:
        return "cropped to the particles"
    z = parse_zoom(zoom)
    return f"zoom on {z}" if isinstance(z, str) else "zoom " + ", ".join(f"{v:.4g}" for v in z)


def render(snapshot, path, color="material", run_dir=None, images=True, dpi=150, size=7.0, cmap="viridis",
           zoom=None, full=False):
    """Draw ``snapshot`` (an :class:`io.Snapshot`) into ``path``; returns a dict
    of what was drawn (disks, images, walls, colour range, ``view``: the
    shown ``[x0, x1, y0, y1]``). ``run_dir`` gives the log the walls'
    displacement is read from (default: the snapshot's run directory);
    ``zoom`` and ``full`` choose the view (:func:`view`; default the
    automatic crop to the particles)."""
    from matplotlib.figure import Figure

    box = snapshot.box
    if box is None:
        raise ValueError(f"{snapshot.path}: the snapshot carries no [domain]")
    if snapshot.n == 0:
        raise ValueError(f"{snapshot.path}: no disks to draw (every disk was removed by then)")
    v = view(snapshot, zoom, full, run_dir)
    fig = Figure(figsize=_figsize(v, size, 0.8), layout="constrained")
    ax = fig.subplots()
    info = draw(ax, snapshot, color, run_dir, images, cmap, view=v, legend="outside")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"step {snapshot.step}, t = {snapshot.time:.6g} s, {info['disks']} disks "
                 f"({_zoom_label(zoom, full)})", fontsize=9)
    fig.savefig(path, dpi=dpi)
    return {"png": str(path), **info}


def draw(ax, snapshot, color="material", run_dir=None, images=True, cmap="viridis", colorbar=True, norm=None,
         view=None, legend="upper right"):
    """Draw ``snapshot`` into the matplotlib axes ``ax`` (limits ``view``,
    ``(x0, x1, y0, y1)``, default the domain; aspect equal); what
    :func:`render` draws, without the labels (``colorbar``: the colour
    scale beside it, for a number per disk; ``norm``: a matplotlib
    Normalize for it, default the snapshot's range; ``legend``: where the
    materials' or groups' legend goes, a matplotlib ``loc`` or
    ``"outside"``, right of the axes)."""
    from matplotlib import colormaps, colors
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    if color not in COLORINGS:
        raise ValueError(f"no colouring {color!r} (choose from {', '.join(COLORINGS)})")
    if snapshot.n == 0:
        raise ValueError(f"{snapshot.path}: no disks to draw (every disk was removed by then)")
    box = snapshot.box
    if box is None:
        raise ValueError(f"{snapshot.path}: the snapshot carries no [domain]")
    if view is None:
        view = (box.xmin, box.xmax, box.ymin, box.ymax)
    view = tuple(float(a) for a in view)
    fig = ax.figure
    p = snapshot.particles
    r = p["radius"]
    if images:
        idx, xs, ys = _images(p["x"], p["y"], r, box, view)
    else:
        idx, xs, ys = np.arange(len(r)), p["x"], p["y"]
    patches = [Circle((a, b), q) for a, b, q in zip(xs, ys, r[idx])]
    info = {"disks": int(len(r)), "images": int(len(idx) - len(r)), "color": color}
    if color in ("material", "group"):
        if color == "material":
            codes, names = p["material"], snapshot.materials.get("name", [])
        else:
            codes, names = p["group"], snapshot.groups
        palette = colormaps["tab10"]
        keys = sorted(set(int(c) for c in codes))
        face = [palette(keys.index(int(codes[i])) % 10) if int(codes[i]) >= 0 else (0.85, 0.85, 0.85, 1.0)
                for i in idx]
        coll = PatchCollection(patches, facecolor=face, edgecolor="0.3", linewidth=0.2)
        ax.add_collection(coll)
        from matplotlib.patches import Patch

        labels = [(names[k] if 0 <= k < len(names) else "none") for k in keys]
        where = dict(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0) if legend == "outside" \
            else dict(loc=legend)
        ax.legend(handles=[Patch(color=palette(j % 10) if k >= 0 else (0.85, 0.85, 0.85, 1.0), label=lab)
                           for j, (k, lab) in enumerate(zip(keys, labels))], fontsize=7, **where)
        info["legend"] = labels
    else:
        unit, get = SCALARS[color]
        v = np.asarray(get(p), dtype=float)
        if norm is None:
            lo, hi = float(np.min(v)), float(np.max(v))
            norm = colors.Normalize(lo, hi if hi > lo else lo + 1.0)
        coll = PatchCollection(patches, cmap=cmap, norm=norm, edgecolor="0.3", linewidth=0.2)
        coll.set_array(v[idx])
        ax.add_collection(coll)
        if colorbar:
            fig.colorbar(coll, ax=ax, shrink=0.8).set_label(f"{color} [{unit}]")
        info["range"] = [float(norm.vmin), float(norm.vmax)]
    probes = p["motion"] == 2
    if np.any(probes):
        ax.add_collection(PatchCollection([Circle((a, b), q) for a, b, q in
                                           zip(p["x"][probes], p["y"][probes], r[probes])],
                                          facecolor="none", edgecolor="k", linewidth=0.8))
    for (a0, a1, b0, b1, periodic) in ((box.xmin, box.xmin, box.ymin, box.ymax, box.periodic_x),
                                       (box.xmax, box.xmax, box.ymin, box.ymax, box.periodic_x),
                                       (box.xmin, box.xmax, box.ymin, box.ymin, box.periodic_y),
                                       (box.xmin, box.xmax, box.ymax, box.ymax, box.periodic_y)):
        ax.plot([a0, a1], [b0, b1], "k--" if periodic else "k-", lw=0.6 if periodic else 2.0)
    walls = _snapshot_walls(snapshot, run_dir)
    for name, ((x1, y1), (x2, y2)) in walls.items():
        ax.plot([x1, x2], [y1, y2], color="tab:red", lw=2.5, solid_capstyle="butt")
        mx, my = (x1 + x2) / 2, (y1 + y2) / 2
        if not (view[0] <= mx <= view[1] and view[2] <= my <= view[3]):
            # its middle is out of the view: label it where it crosses the view, if it does
            t = np.linspace(0.0, 1.0, 201)
            px, py = x1 + t * (x2 - x1), y1 + t * (y2 - y1)
            inside = (px >= view[0]) & (px <= view[1]) & (py >= view[2]) & (py <= view[3])
            if not np.any(inside):
                continue
            k = np.flatnonzero(inside)[len(np.flatnonzero(inside)) // 2]
            mx, my = float(px[k]), float(py[k])
        ax.annotate(name, (mx, my), color="tab:red", fontsize=7,
                    textcoords="offset points", xytext=(0, 4), ha="center")
    info["walls"] = sorted(walls)
    ax.set_xlim(view[0], view[1])
    ax.set_ylim(view[2], view[3])
    ax.set_aspect("equal")
    info["view"] = list(view)
    return info


def movie(run_dir, path, color="material", every=1, fps=10, dpi=80, size=5.0, zoom=None, full=False):
    """An animation of a run's snapshots (every ``every``-th), each drawn as
    :func:`render` draws it: a GIF (Pillow) when ``path`` ends in .gif, an
    MP4 when it ends in .mp4 (ffmpeg on the PATH). The colour scale of a
    number per disk is the range over all the frames, so a colour means the
    same in every frame; so is the view (``zoom``, ``full``: :func:`view`
    over all the frames), so the picture holds still. Returns ``{"path",
    "frames", "steps", "view"}``."""
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f"fps = {fps!r}: frames per second must be a number > 0")
    if int(every) < 1:
        raise ValueError(f"every = {every!r}: must be a whole number >= 1")
    import os
    import shutil
    import subprocess
    import tempfile

    from matplotlib import colors
    from matplotlib.figure import Figure
    from PIL import Image

    if every < 1:
        raise ValueError(f"every must be at least 1, not {every}")
    ext = os.path.splitext(str(path))[1].lower()
    if ext not in (".gif", ".mp4"):
        raise ValueError(f"{path}: a movie is a .gif or an .mp4")
    if ext == ".mp4" and shutil.which("ffmpeg") is None:
        raise ValueError("an .mp4 needs ffmpeg on the PATH; write a .gif instead")
    snaps = io.list_snapshots(run_dir)[::every]
    if len(snaps) < 2:
        raise ValueError(f"{run_dir}: a movie needs two snapshots at least, found {len(snaps)}")
    frames = [io.read_snapshot(s) for s in snaps]
    v = view(frames, zoom, full, run_dir)
    norm = None
    if color in SCALARS:
        values = np.concatenate([np.asarray(SCALARS[color][1](f.particles), dtype=float) for f in frames])
        lo, hi = float(np.min(values)), float(np.max(values))
        norm = colors.Normalize(lo, hi if hi > lo else lo + 1.0)
    with tempfile.TemporaryDirectory() as tmp:
        names = []
        label = _zoom_label(zoom, full)
        for k, snap in enumerate(frames):
            fig = Figure(figsize=_figsize(v, size, 0.6), layout="constrained")
            ax = fig.subplots()
            draw(ax, snap, color, run_dir, True, norm=norm, view=v, legend="outside")
            ax.set_title(f"step {snap.step}, t = {snap.time:.6g} s ({label})", fontsize=9)
            name = os.path.join(tmp, f"frame_{k:06d}.png")
            fig.savefig(name, dpi=dpi)
            names.append(name)
        if ext == ".gif":
            images = [Image.open(n).convert("P", palette=Image.ADAPTIVE) for n in names]
            images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
        else:
            subprocess.run(["ffmpeg", "-y", "-loglevel", "error", "-framerate", str(fps), "-i",
                            os.path.join(tmp, "frame_%06d.png"), "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                            "-pix_fmt", "yuv420p", str(path)], check=True)
    return {"path": str(path), "frames": len(frames), "steps": [f.step for f in frames], "view": list(v)}
