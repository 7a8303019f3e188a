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


def _images(x, y, r, box):
    """Indices and shifted centres of the disks and of their images across
    the periodic edges they cross."""
    idx, xs, ys = [np.arange(len(x))], [x], [y]
    for axis, periodic, lo, hi in (("x", box.periodic_x, box.xmin, box.xmax),
                                   ("y", box.periodic_y, box.ymin, box.ymax)):
        if not periodic:
            continue
        L = hi - lo
        cur_i, cur_x, cur_y = np.concatenate(idx), np.concatenate(xs), np.concatenate(ys)
        c = cur_x if axis == "x" else cur_y
        for shift, near in ((L, c - r[cur_i] < lo), (-L, c + r[cur_i] > hi)):
            idx.append(cur_i[near])
            xs.append(cur_x[near] + (shift if axis == "x" else 0.0))
            ys.append(cur_y[near] + (shift if axis == "y" else 0.0))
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


def render(snapshot, path, color="material", run_dir=None, images=True, dpi=150, size=7.0, cmap="viridis"):
    """Draw ``snapshot`` (an :class:`io.Snapshot`) into ``path``; returns a dict
    of what was drawn (disks, images, walls, colour range). ``run_dir`` gives
    the log the walls' displacement is read from (default: the snapshot's
    run directory)."""
    from matplotlib.figure import Figure

    box = snapshot.box
    if box is None:
        raise ValueError(f"{snapshot.path}: the snapshot carries no [domain]")
    aspect = (box.ymax - box.ymin) / (box.xmax - box.xmin)
    fig = Figure(figsize=(size, max(2.0, min(3 * size, size * aspect)) + 0.8), layout="constrained")
    ax = fig.subplots()
    info = draw(ax, snapshot, color, run_dir, images, cmap)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"step {snapshot.step}, t = {snapshot.time:.6g} s, {info['disks']} disks", fontsize=9)
    fig.savefig(path, dpi=dpi)
    return {"png": str(path), **info}


def draw(ax, snapshot, color="material", run_dir=None, images=True, cmap="viridis", colorbar=True, norm=None):
    """Draw ``snapshot`` into the matplotlib axes ``ax`` (limits the domain,
    aspect equal); what :func:`render` draws, without the labels
    (``colorbar``: the colour scale beside it, for a number per disk;
    ``norm``: a matplotlib Normalize for it, default the snapshot's range)."""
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
    fig = ax.figure
    p = snapshot.particles
    r = p["radius"]
    if images:
        idx, xs, ys = _images(p["x"], p["y"], r, box)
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
        ax.legend(handles=[Patch(color=palette(j % 10) if k >= 0 else (0.85, 0.85, 0.85, 1.0), label=lab)
                           for j, (k, lab) in enumerate(zip(keys, labels))], loc="upper right", fontsize=7)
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
    cfg = io.config_dict(snapshot.config)
    import os

    walls = _walls(run_dir or os.path.dirname(os.path.dirname(str(snapshot.path))), cfg, snapshot.step) \
        if cfg else {}
    for name, ((x1, y1), (x2, y2)) in walls.items():
        ax.plot([x1, x2], [y1, y2], color="tab:red", lw=2.5, solid_capstyle="butt")
        ax.annotate(name, ((x1 + x2) / 2, (y1 + y2) / 2), color="tab:red", fontsize=7,
                    textcoords="offset points", xytext=(0, 4), ha="center")
    info["walls"] = sorted(walls)
    ax.set_xlim(box.xmin, box.xmax)
    ax.set_ylim(box.ymin, box.ymax)
    ax.set_aspect("equal")
    return info


def movie(run_dir, path, color="material", every=1, fps=10, dpi=80, size=5.0):
    """An animation of a run's snapshots (every ``every``-th), each drawn as
    :func:`render` draws it: a GIF (Pillow) when ``path`` ends in .gif, an
    MP4 when it ends in .mp4 (ffmpeg on the PATH). The colour scale of a
    number per disk is the range over all the frames, so a colour means the
    same in every frame. Returns ``{"path", "frames", "steps"}``."""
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
    norm = None
    if color in SCALARS:
        values = np.concatenate([np.asarray(SCALARS[color][1](f.particles), dtype=float) for f in frames])
        lo, hi = float(np.min(values)), float(np.max(values))
        norm = colors.Normalize(lo, hi if hi > lo else lo + 1.0)
    with tempfile.TemporaryDirectory() as tmp:
        names = []
        for k, snap in enumerate(frames):
            box = snap.box
            aspect = (box.ymax - box.ymin) / (box.xmax - box.xmin)
            fig = Figure(figsize=(size, max(2.0, min(3 * size, size * aspect)) + 0.6), layout="constrained")
            ax = fig.subplots()
            draw(ax, snap, color, run_dir, True, norm=norm)
            ax.set_title(f"step {snap.step}, t = {snap.time:.6g} s", fontsize=9)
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
    return {"path": str(path), "frames": len(frames), "steps": [f.step for f in frames]}
