"""Hydrate in a pore (the paper's 3.4): the pore, its seed and the texture.

A *pore* of a packing of grain disks is a set of Delaunay triangles of the
grain centres: the triangle that holds the seed point, joined across every
edge whose throat (the gap between the two grains' surfaces) is wider than
``throat_fraction`` times the grains' mean radius. In a dense random
packing most pores are one triangle (three grains) or two (four grains
with a wide throat); the threshold keeps a loose packing from joining into
one pore. The pore's *void area* is the triangles' area less the grains'
sectors in them, exact for grains that do not overlap (the packings here
overlap by 1e-4 of a radius).

The pore is fixed by the grains' ids at the start, so it is followed as the
grains move: its area at the end is the same triangles' void area at the
end positions.

Texture measures (:func:`texture`), each with the reason it is there:

- ``opening``: the mean over the pore's grains of how far each moved away
  from their centroid (the pore's centre, taken at the start and again at
  the end: a drift of the whole pore does not count), over the mean grain
  diameter. A grain-displacing
  hydrate opens its pore (Clennell et al. 1999: lenses and nodules push
  grains apart); a pore-filling one leaves the grains where they were.
- ``pore_area_change``: the pore's void area at the end over the start,
  minus 1.
- ``saturation``: the hydrate area over the pore's void area at the end,
  and ``saturation_initial`` over the start (what ``target_area`` sets).
- ``circularity``: ``4 pi A / P^2`` of the convex hull of the hydrate disks:
  1 for a disk, 0.60 for an equilateral triangle. A pore-filling hydrate
  takes the pore's shape (three or four concave sides: its hull is the
  pore's polygon), a displacing one stays round under its own tension.
- ``solidity``: the hydrate's area over its hull's.

``texture`` is ``"grain-displacing"`` when ``opening`` passes
``DISPLACING_OPENING``, ``"pore-filling"`` otherwise, unless the hydrate
stopped short of 95 % of its target area (``[growth] max_pressure`` held
it): then ``"growth-limited"``. The threshold is
1 % of a grain diameter: a packing held at an effective stress sigma'
between grains of stiffness kn closes by about ``sigma' / kn`` of a
diameter (3e-5 at 1 MPa and 3.8e10 N/m), so an opening of 1 % is the
hydrate's doing, not the grains' elasticity.
"""
import math

import numpy as np

from . import io, stats

#: a pore whose grains moved apart by more than this fraction of a grain
#: diameter, on average, is called grain-displacing
DISPLACING_OPENING = 0.01


def _min_image(dx, length):
    """``dx`` wrapped into [-length/2, length/2) (length None or 0: unchanged)."""
    if not length:
        return dx
    return dx - length * np.round(dx / length)


def _periodic_copies(x, y, box):
    """Positions with their images across periodic edges (for a Delaunay
    mesh that has no seam) and the index of the original of each."""
    shifts = [0.0]
    if box is not None and box.periodic_x:
        shifts = [0.0, -(box.xmax - box.xmin), box.xmax - box.xmin]
    yshifts = [0.0]
    if box is not None and box.periodic_y:
        yshifts = [0.0, -(box.ymax - box.ymin), box.ymax - box.ymin]
    xs, ys, idx = [], [], []
    for sx in shifts:
        for sy in yshifts:
            xs.append(x + sx)
            ys.append(y + sy)
            idx.append(np.arange(len(x)))
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(idx)


def gap_field(px, py, x, y, r, box=None):
    """Distance from each point (px, py) to the nearest grain surface [m]
    (negative inside a grain), with the nearest image across periodic edges."""
    from scipy.spatial import cKDTree

    cx, cy, idx = _periodic_copies(x, y, box)
    tree = cKDTree(np.column_stack([cx, cy]))
    k = min(16, len(cx))
    d, j = tree.query(np.column_stack([px, py]), k=k)
    d = np.asarray(d).reshape(len(px), -1)
    j = np.asarray(j).reshape(len(px), -1)
    return np.min(d - r[idx[j]], axis=1)


def widest_point(x, y, r, box, region, resolution=200):
    """The point of ``region`` = (xmin, xmax, ymin, ymax) farthest from every
    grain surface: the centre of the largest empty circle, to a grid of
    ``resolution`` points a side refined once around the best. Returns
    ``(px, py, gap)``."""
    x0, x1, y0, y1 = region
    best = None
    for _ in range(2):
        gx, gy = np.meshgrid(np.linspace(x0, x1, resolution),
                             np.linspace(y0, y1, resolution))
        g = gap_field(gx.ravel(), gy.ravel(), x, y, r, box)
        k = int(np.argmax(g))
        best = (float(gx.ravel()[k]), float(gy.ravel()[k]), float(g[k]))
        hx = 2 * (x1 - x0) / resolution
        hy = 2 * (y1 - y0) / resolution
        x0, x1, y0, y1 = best[0] - hx, best[0] + hx, best[1] - hy, best[1] + hy
    return best


def _triangle_void(p, rad):
    """Void area of the triangle of centres p (3 x 2) less the three grains'
    sectors (radii rad) inside it."""
    a, b, c = p
    area = 0.5 * abs((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]))
    sectors = 0.0
    for i in range(3):
        u = p[(i + 1) % 3] - p[i]
        v = p[(i + 2) % 3] - p[i]
        cosang = np.dot(u, v) / (np.linalg.norm(u) * np.linalg.norm(v))
        sectors += 0.5 * math.acos(max(-1.0, min(1.0, cosang))) * rad[i] ** 2
    return area - sectors


def find_pore(x, y, r, ids, point, box=None, throat_fraction=0.3):
    """The pore that holds ``point``: its triangles, as a list of triples of
    grain ids, and their void area [m^2].

    Joins Delaunay triangles across edges whose throat (centre distance
    minus the two radii) is wider than ``throat_fraction`` times the mean
    radius. ValueError when the point is in no triangle or inside a grain.
    """
    from scipy.spatial import Delaunay

    cx, cy, idx = _periodic_copies(x, y, box)
    pts = np.column_stack([cx, cy])
    tri = Delaunay(pts)
    start = int(tri.find_simplex(np.array([point]))[0])
    if start < 0:
        raise ValueError(f"the point {point} is in no triangle of the grains' centres")
    if gap_field([point[0]], [point[1]], x, y, r, box)[0] <= 0:
        raise ValueError(f"the point {point} is inside a grain")
    limit = throat_fraction * float(np.mean(r))
    seen, todo = {start}, [start]
    while todo:
        s = todo.pop()
        for k in range(3):
            nb = int(tri.neighbors[s][k])
            if nb < 0 or nb in seen:
                continue
            # the edge opposite vertex k is shared with neighbour k
            e = [tri.simplices[s][m] for m in range(3) if m != k]
            gap = np.hypot(*(pts[e[0]] - pts[e[1]])) - r[idx[e[0]]] - r[idx[e[1]]]
            if gap > limit:
                seen.add(nb)
                todo.append(nb)
    triangles = [tuple(int(ids[idx[v]]) for v in tri.simplices[s]) for s in sorted(seen)]
    return triangles, pore_void_area(triangles, x, y, r, ids, box, point)


def pore_void_area(triangles, x, y, r, ids, box=None, centre=None):
    """Void area [m^2] of the pore made of ``triangles`` (triples of grain ids)
    at the positions given, each vertex taken at its image nearest ``centre``
    (the first vertex of the first triangle when None)."""
    where = {int(i): k for k, i in enumerate(ids)}
    lx = (box.xmax - box.xmin) if box is not None and box.periodic_x else None
    ly = (box.ymax - box.ymin) if box is not None and box.periodic_y else None
    if centre is None:
        k0 = where[triangles[0][0]]
        centre = (x[k0], y[k0])
    total = 0.0
    for t in triangles:
        ks = [where[i] for i in t]
        p = np.array([[centre[0] + _min_image(x[k] - centre[0], lx),
                       centre[1] + _min_image(y[k] - centre[1], ly)] for k in ks])
        total += _triangle_void(p, r[ks])
    return total


def hull_shape(x, y, r, points_per_disk=48):
    """Convex hull of a set of disks: ``(area, perimeter, circularity)`` with
    circularity ``4 pi area / perimeter^2``; a single disk gives 1."""
    from scipy.spatial import ConvexHull

    t = np.linspace(0.0, 2 * math.pi, points_per_disk, endpoint=False)
    px = (x[:, None] + r[:, None] * np.cos(t)[None, :]).ravel()
    py = (y[:, None] + r[:, None] * np.sin(t)[None, :]).ravel()
    h = ConvexHull(np.column_stack([px, py]))
    # in 2D scipy's "volume" is the area and "area" the perimeter
    area, perim = float(h.volume), float(h.area)
    return area, perim, 4 * math.pi * area / perim ** 2


def _material_index(snap, name):
    names = snap.materials.get("name", [])
    if name not in names:
        raise ValueError(f"{snap.path}: no material {name!r} (materials: {', '.join(names)})")
    return names.index(name)


def seed_pore(snap, hydrate="hydrate", throat_fraction=0.3):
    """The pore of the first snapshot's hydrate seed(s): the seeds' centroid,
    the pore's triangles and void area, the grains around it."""
    p = snap.particles
    h = p["material"] == _material_index(snap, hydrate)
    if not np.any(h):
        raise ValueError(f"{snap.path}: no {hydrate} disk to find the pore by")
    g = ~h
    if np.count_nonzero(g) < 3:
        raise ValueError(f"{snap.path}: {np.count_nonzero(g)} disks besides the {hydrate}: a pore is bounded by "
                         "three grains at least")
    box = snap.box
    centre = (float(np.mean(p["x"][h])), float(np.mean(p["y"][h])))
    tris, area = find_pore(p["x"][g], p["y"][g], p["radius"][g], p["id"][g],
                           centre, box, throat_fraction)
    return centre, tris, area


def _run(run):
    from .run import Run

    return run if isinstance(run, Run) else Run(run)


def _snapshot_at(run, step):
    """The run's snapshot at ``step`` (through its cache), the error naming the run."""
    try:
        return run.snapshots.at_step(step)
    except ValueError as e:
        raise ValueError(f"{run.path}: {e}") from None


def growth_start(run):
    """``[growth] start_step`` of a run's configuration (a directory or a
    :class:`Run`; 0 when not set)."""
    run = _run(run)
    if "growth" not in run.config:
        raise ValueError(f"{run.path}: the configuration has no [growth]")
    return int(run.config["growth"].get("start_step", 0))


def texture(run_dir, hydrate="hydrate", step=None, from_step=None, throat_fraction=0.3):
    """Texture of the hydrate grown in ``run_dir`` (a directory or a
    :class:`Run`, whose snapshot cache a caller may go on using; a dict,
    module docstring).

    The pore is found around the hydrate seed of the snapshot at
    ``from_step`` (default ``[growth] start_step``: what the grains did
    before the hydrate grew, settling under a servo, is not the hydrate's
    doing) and followed by its grains' ids to the snapshot at ``step``
    (default the last). Keys: texture, opening, opening_max (the largest single grain's,
    over the diameter; the most a grain moved towards the centre is the
    negative opening_min), pore_area_initial, pore_area, pore_area_change,
    hydrate_area, saturation_initial (the target's saturation: the final
    hydrate area over the initial pore), saturation, circularity, solidity,
    n_hydrate, n_pore_grains, grain_diameter, step, time.
    """
    run = _run(run_dir)
    run_dir = run.path
    if from_step is None:
        from_step = growth_start(run)
    first = _snapshot_at(run, from_step)
    if step is None and len(run.snapshots) == 0:
        raise ValueError(f"{run_dir}: no snapshot")
    last = run.snapshots[-1] if step is None else _snapshot_at(run, step)
    if last.step <= first.step:
        raise ValueError(f"{run_dir}: texture needs a snapshot after step {first.step}, "
                         f"the hydrate's start")
    centre, tris, area0 = seed_pore(first, hydrate, throat_fraction)
    box = first.box
    lx = (box.xmax - box.xmin) if box is not None and box.periodic_x else None
    ly = (box.ymax - box.ymin) if box is not None and box.periodic_y else None
    pore_ids = sorted({i for t in tris for i in t})

    def positions(snap):
        p = snap.particles
        where = {int(i): k for k, i in enumerate(p["id"])}
        missing = [i for i in pore_ids if i not in where]
        if missing:
            raise ValueError(f"{snap.path}: the pore's grains {missing} are gone")
        ks = [where[i] for i in pore_ids]
        return p["x"][ks], p["y"][ks], p["radius"][ks]

    x0, y0, r0 = positions(first)
    x1, y1, _ = positions(last)
    p = last.particles
    h = p["material"] == _material_index(last, hydrate)
    if not np.any(h):
        raise ValueError(f"{last.path}: no {hydrate} disk is left to measure")
    hx, hy, hr = p["x"][h], p["y"][h], p["radius"][h]
    # hydrate and pore centre at the end, on the image nearest the start
    hx = centre[0] + _min_image(hx - centre[0], lx)
    hy = centre[1] + _min_image(hy - centre[1], ly)
    c1 = (float(np.sum(hx * hr ** 2) / np.sum(hr ** 2)),
          float(np.sum(hy * hr ** 2) / np.sum(hr ** 2)))
    # each grain's distance from the pore grains' own centroid (on the images
    # nearest the seed): a measure of the pore's size that neither a shift of
    # the whole pore nor where in it the hydrate sits changes
    ux0, uy0 = centre[0] + _min_image(x0 - centre[0], lx), centre[1] + _min_image(y0 - centre[1], ly)
    ux1, uy1 = centre[0] + _min_image(x1 - centre[0], lx), centre[1] + _min_image(y1 - centre[1], ly)
    d0 = np.hypot(ux0 - ux0.mean(), uy0 - uy0.mean())
    d1 = np.hypot(ux1 - ux1.mean(), uy1 - uy1.mean())
    diameter = 2 * float(np.mean(first.particles["radius"][
        first.particles["material"] != _material_index(first, hydrate)]))
    opening = (d1 - d0) / diameter
    gp = last.particles
    g = gp["material"] != _material_index(last, hydrate)
    area1 = pore_void_area(tris, gp["x"][g], gp["y"][g], gp["radius"][g],
                           gp["id"][g], box, c1)
    hydrate_area = float(np.sum(math.pi * hr ** 2))
    hull_area, _, circ = hull_shape(hx, hy, hr)
    mean_open = float(np.mean(opening))
    growth = run.config["growth"]
    target = float(growth["target_area"]) if "target_area" in growth else None
    reached = target is None or hydrate_area >= REACHED * target
    if mean_open > DISPLACING_OPENING:
        kind = "grain-displacing"
    else:
        kind = "pore-filling" if reached else "growth-limited"
    return {
        "texture": kind,
        "target_area": target,
        "reached_target": bool(reached),
        "opening": mean_open,
        "opening_max": float(np.max(opening)),
        "opening_min": float(np.min(opening)),
        "pore_area_initial": float(area0),
        "pore_area": float(area1),
        "pore_area_change": float(area1 / area0 - 1),
        "hydrate_area": hydrate_area,
        "saturation_initial": hydrate_area / float(area0),
        "saturation": hydrate_area / float(area1),
        "circularity": float(circ),
        "solidity": hydrate_area / hull_area,
        "n_hydrate": int(np.sum(h)),
        "n_pore_grains": len(pore_ids),
        "grain_diameter": diameter,
        "step": int(last.step),
        "time": float(last.time),
    }


#: a run whose hydrate stopped below this fraction of its target area (held
#: by [growth] max_pressure) and did not open its pore is growth-limited
REACHED = 0.95

#: a seed's radius as a fraction of the smallest grain radius: below the split
#: radius of the paper's rule (1/30 of the grains around it, docs/model.md §13)
SEED_FRACTION = 1.0 / 40.0


def make_sample(packing_dir, scale=1.0, saturation=0.8, region=(0.3, 0.7),
                seed_fraction=SEED_FRACTION, throat_fraction=0.3, drop=None):
    """A grain packing with a hydrate seed in one of its pores.

    Takes the last snapshot of ``packing_dir`` (a run of
    configs/paper/pore_packing.ini), finds the widest point of the middle
    of the packing (``region``: that fraction of the box's width and of the
    packing's height, away from the walls and the lid), puts a seed of
    ``seed_fraction`` of the smallest grain radius there, and scales every
    length by ``scale`` (0.1 turns the sand into the silt, the same
    relative geometry). Returns a dict: x, y, radius, material (the grains
    ``quartz``, the seed ``hydrate``), seed (x, y, radius), pore_area (its
    void area, m^2), target_area (``saturation`` times it, for
    ``[growth] target_area``), pore_grains, inscribed_radius (the seed
    point's gap to the nearest grain surface), packing_top (the grains'
    highest point: where the lid goes), all in the scaled lengths.

    ``drop`` names a material whose disks are left out first: the seed of a
    run that settled a sample (``[growth] control = true``), so that the
    settled grains get a seed and a target of the pore they now make.
    """
    if not (scale > 0 and math.isfinite(scale)):
        raise ValueError(f"scale must be a positive number, not {scale}")
    if not (0 < saturation <= 1):
        raise ValueError(f"saturation must be in (0, 1], not {saturation}")
    if not (0 <= region[0] < region[1] <= 1):
        raise ValueError(f"region must be 0 <= a < b <= 1, not {region}")
    snaps = io.list_snapshots(packing_dir)
    if not snaps:
        raise ValueError(f"{packing_dir}: no snapshot (run configs/paper/pore_packing.ini there)")
    snap = io.read_snapshot(snaps[-1])
    p = snap.particles
    box = snap.box
    if drop is not None:
        if drop not in snap.materials["name"]:
            raise ValueError(f"{packing_dir}: no material {drop!r} to leave out (it has "
                             f"{', '.join(snap.materials['name'])})")
        keep = p["material"] != snap.materials["name"].index(drop)
        p = {k: v[keep] for k, v in p.items()}
    if len(set(int(m) for m in p["material"])) != 1 or np.any(p["motion"] != 0):
        raise ValueError(f"{packing_dir}: a packing of free disks of one grain material is needed (it has "
                         f"{len(set(int(m) for m in p['material']))} materials and "
                         f"{int(np.count_nonzero(p['motion'] != 0))} disks that are not free)")
    x, y, r, ids = p["x"], p["y"], p["radius"], p["id"]
    top = float(np.max(y + r))
    bottom = float(np.min(y - r))
    w = box.xmax - box.xmin
    a, b = region
    reg = (box.xmin + a * w, box.xmin + b * w,
           bottom + a * (top - bottom), bottom + b * (top - bottom))
    px, py, gap = widest_point(x, y, r, box, reg)
    tris, area = find_pore(x, y, r, ids, (px, py), box, throat_fraction)
    seed_r = seed_fraction * float(np.min(r))
    if seed_r >= gap:
        raise ValueError(f"{packing_dir}: the widest pore ({gap:.3g} m) is too narrow for a seed "
                         f"of {seed_r:.3g} m")
    s = float(scale)
    return {
        "x": np.append(x, px) * s, "y": np.append(y, py) * s,
        "radius": np.append(r, seed_r) * s,
        "material": ["quartz"] * len(x) + ["hydrate"],
        "seed": (px * s, py * s, seed_r * s),
        "pore_area": float(area) * s * s, "target_area": saturation * float(area) * s * s,
        "saturation": saturation, "pore_grains": sorted({i for t in tris for i in t}),
        "inscribed_radius": gap * s, "packing_top": top * s,
        "grain_diameter": 2 * float(np.mean(r)) * s,
    }


def write_sample(sample, path):
    """Write :func:`make_sample`'s particles as a particle CSV (all free)."""
    import os

    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    return io.write_particles_csv(path, sample["x"], sample["y"], sample["radius"],
                                  sample["material"])


def sample_config(template, sample, scale, particle_file):
    """A configuration for a sample of :func:`make_sample`, as ``{section:
    {key: value}}`` for :func:`io.write_config`.

    ``template`` is a growth configuration at the packing's own scale
    (configs/paper/hydrate_sand.ini): its ``[domain]`` bounds and the
    ``[wall.lid]`` ends are multiplied by ``scale``, the lid put at the
    sample's top, ``[growth] target_area`` set to the sample's,
    ``[particles] file`` to ``particle_file`` (relative to where the
    configuration is written) and ``[output] dir`` dropped (give -o). The
    stiffnesses, gamma, densities and the lid's stress stay as they are.

    What carries a time is scaled with the hydrate's own time, which goes as
    ``scale**1.5`` (docs/model.md §15), so that a liquid hydrate grows and is
    thermalised at the same rates against its own relaxation at every
    size: ``[growth] area_rate``, a thermostat's ``damping`` and the growing
    material's ``viscous_damping`` by ``scale**-1.5``, a thermostat's
    ``kinetic_energy`` by ``scale`` (the Mie energy g sigma's). A
    ``reduced_temperature`` needs nothing. Per step the rates differ where
    the grains' fixed kn sets dt (it goes as ``scale``, not ``scale**1.5``):
    the sand's growth takes about twice the silt's steps. The grains'
    own damping stays. A template with gravity is refused: its scaling is
    not this one.
    """
    import configparser

    cp = configparser.ConfigParser(interpolation=None, inline_comment_prefixes=(";", "#"))
    cp.optionxform = str
    if not cp.read(template):
        raise ValueError(f"{template}: no such file")
    for sec in ("domain", "growth", "particles", "wall.lid"):
        if sec not in cp:
            raise ValueError(f"{template}: a template needs [{sec}]")
    sections = io.config_dict(cp)
    if any(float(sections["domain"].get(k, 0) or 0) != 0 for k in ("gravity_x", "gravity_y")):
        raise ValueError(f"{template}: a template with gravity cannot be scaled to another grain size")
    rate = scale ** -1.5
    if "area_rate" in sections["growth"]:
        sections["growth"]["area_rate"] = float(sections["growth"]["area_rate"]) * rate
    for name, keys in sections.items():
        if name.startswith("thermostat."):
            if "damping" in keys:
                keys["damping"] = float(keys["damping"]) * rate
            if "kinetic_energy" in keys:
                keys["kinetic_energy"] = float(keys["kinetic_energy"]) * scale
        if name == f"material.{sections['growth'].get('material')}" and "viscous_damping" in keys:
            keys["viscous_damping"] = float(keys["viscous_damping"]) * rate
    for k in ("xmin", "xmax", "ymin", "ymax"):
        sections["domain"][k] = float(sections["domain"][k]) * scale
    lid = sections["wall.lid"]
    lid["x1"] = float(lid["x1"]) * scale
    lid["x2"] = float(lid["x2"]) * scale
    lid["y1"] = lid["y2"] = float(sample["packing_top"])
    sections["growth"]["target_area"] = float(sample["target_area"])
    sections["particles"] = {"file": str(particle_file)}
    sections.get("output", {}).pop("dir", None)
    return sections


#: the boundary the issue and the literature frame (Clennell et al. 1999; Dai
#: et al. 2012): grain-displacing where the hydrate's capillary pressure,
#: about gamma over the pore radius, beats the effective stress; with the
#: paper's gamma near 11 kPa for its 91 um sand and 110 kPa for its silt,
#: sigma'_c = gamma / (PI_C d) with PI_C = 0.078 / (11 kPa 91 um)
PI_C_PAPER = 0.078 / (11e3 * 91e-6)


def _run_point(run, hydrate="hydrate"):
    """``(stress, gamma, max_pressure)`` of a growth run (a :class:`Run`):
    the target stress of its servo wall (``[wall.lid]`` first; 0 where none
    holds the sample), the hydrate's gamma (None without one) and ``[growth]
    max_pressure`` (None where not set)."""
    walls = run.sections("wall")
    servo = [w for _, w in sorted(walls.items(), key=lambda kv: kv[0] != "lid")
             if w.get("motion") == "servo" and "target_stress" in w]
    stress = float(servo[0]["target_stress"]) if servo else 0.0
    gamma = run.config.get(f"material.{hydrate}", {}).get("gamma")
    limit = run.config["growth"].get("max_pressure")
    return stress, (float(gamma) if gamma is not None else None), (float(limit) if limit is not None else None)


def crossing_stress(stresses, openings, threshold=DISPLACING_OPENING):
    """The first stress (ascending) at which the opening falls through
    ``threshold``: linear in log stress between the two points around it;
    None when it never falls through (all above, all below, or rising)."""
    pairs = sorted(zip(stresses, openings))
    for (sa, oa), (sb, ob) in zip(pairs, pairs[1:]):
        if oa > threshold >= ob:
            la, lb = math.log10(sa), math.log10(sb)
            return 10 ** (la + (oa - threshold) / (oa - ob) * (lb - la))
    return None


#: configuration keys that tell replicates of one set-up apart (a seed, a
#: packing, where the run was written): :func:`texture_map` averages over them
REPLICATE_KEYS = ("run.seed", "output.dir", "particles.file", "particles.from")
#: keys that change how a run is computed or written, not its physics: runs
#: that differ only in them are replicates too (a kernel set or a thread
#: count changes a seed's digits within its scatter, docs/reproduction.md)
HOW_KEYS = ("run.threads", "run.simd", "output.log_every", "output.snapshot_every", "output.checkpoint_every",
            "output.format")
#: the texture measures averaged over a point's replicates (each with _sd and _se)
MAP_MEASURES = ("opening", "opening_max", "pore_area_change", "saturation_initial", "saturation",
                "circularity", "solidity")
#: a control ([growth] control = true) has settled when its pore opened by
#: less than this fraction of a diameter and its void area changed by less
#: than CONTROL_AREA over the growth run's window (issue 26's controls)
CONTROL_OPENING = 0.001
CONTROL_AREA = 0.005
#: the bootstrap of a point's interval and of the boundary's (stats.bootstrap_interval)
BOOTSTRAP_LEVEL = 0.95
BOOTSTRAP_RESAMPLES = 4000


def opening_key(tm):
    """The points' opening a :func:`texture_map` result is read by:
    ``opening_rel`` (less the control's) where every run has a control,
    else ``opening`` (from the growth's start)."""
    return "opening_rel" if tm.get("opening_basis") == "control" else "opening"


def is_control(run):
    """True for a no-growth control run (``[growth] control = true``)."""
    return run.config.get("growth", {}).get("control") is True


#: keys a control and its growth run may differ in: where it was written, and
#: its length (it is read at the growth run's end time)
_CONTROL_FREE = ("output.dir", "growth.control", "run.steps")


def control_signature(run):
    """What a growth run and its control share: every configuration value
    but where it was written, ``growth.control``, ``run.steps`` and the keys
    that change only how a run is computed (HOW_KEYS)."""
    items = []
    for section, keys in run.config.items():
        for k, v in keys.items():
            key = f"{section}.{k}"
            if key not in _CONTROL_FREE and key not in HOW_KEYS:
                items.append((key, repr(v)))
    return tuple(sorted(items))


def snapshot_at_time(run, time):
    """The step of the first snapshot of ``run`` at ``time`` or later (within
    1e-9 of it), found by bisection; None when the run ends before it."""
    snaps = run.snapshots
    if len(snaps) == 0 or snaps[-1].time < time * (1 - 1e-9):
        return None
    lo, hi = 0, len(snaps) - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if snaps[mid].time >= time * (1 - 1e-9):
            hi = mid
        else:
            lo = mid + 1
    return snaps[lo].step


def control_texture(control, time, hydrate="hydrate"):
    """:func:`texture` of a control run (a :class:`Run`) over a growth run's
    window: at its first snapshot at or after ``time``, the growth run's end
    (dt = auto differs between the two), with ``covers`` True; at its own
    end, with ``covers`` False, where it ends before that time."""
    step = snapshot_at_time(control, time)
    if step is None:
        return dict(texture(control, hydrate), covers=False)
    return dict(texture(control, hydrate, step=step), covers=True)


def _psi(gamma, stress, d):
    """gamma / (stress d); None without a finite stress or a gamma."""
    return gamma / (stress * d) if stress and math.isfinite(stress) and gamma is not None else None


def psi_interval(gamma, stress_interval, d):
    """``[low, high]`` of Psi = gamma / (sigma' d) over a stress interval:
    Psi falls as the stress rises, so the stress's high end is Psi's low one."""
    lo, hi = stress_interval
    return [_psi(gamma, hi, d), _psi(gamma, lo, d)]


def settled(control):
    """A control's texture() settled: its pore opened by less than
    CONTROL_OPENING of a diameter and its void area changed by less than
    CONTROL_AREA."""
    return bool(abs(control["opening"]) < CONTROL_OPENING and abs(control["pore_area_change"]) < CONTROL_AREA)


def _control_fields(row, control, rel):
    """The control's numbers on a growth run's row (``control``: its
    texture() at the growth run's end time, with ``covers`` False where it
    ended before); the opening relative to it."""
    row["control"] = rel
    if control is None:
        row.update({"control_opening": None, "control_pore_area_change": None, "control_settled": None,
                    "control_time": None, "control_covers": None, "opening_rel": None})
        return
    row.update({"control_opening": control["opening"], "control_pore_area_change": control["pore_area_change"],
                "control_time": control["time"], "control_covers": control["covers"],
                "control_settled": control["covers"] and settled(control),
                # a control that ended before the growth run did says nothing of the rest of its window
                "opening_rel": row["opening"] - control["opening"] if control["covers"] else None})


def _boundary_interval(confined, seed=0):
    """The bootstrap of a line's crossing stress: each point's replicates
    resampled, their means' crossing (:func:`crossing_stress`) computed
    again. ``(low, high, share)``: the interval at BOOTSTRAP_LEVEL of the
    resamples that cross, and the share that does; nan where fewer than
    two do."""
    if len(confined) < 2 or any(len(p["_values"]) < 2 for p in confined):
        return math.nan, math.nan, math.nan
    rng = np.random.Generator(np.random.PCG64(seed))
    stresses = [p["stress"] for p in confined]
    found = []
    for _ in range(BOOTSTRAP_RESAMPLES):
        means = [float(np.mean(rng.choice(p["_values"], size=len(p["_values"])))) for p in confined]
        c = crossing_stress(stresses, means)
        if c is not None:
            found.append(c)
    share = len(found) / BOOTSTRAP_RESAMPLES
    if len(found) < 2:
        return math.nan, math.nan, share
    lo, hi = np.quantile(found, [(1 - BOOTSTRAP_LEVEL) / 2, (1 + BOOTSTRAP_LEVEL) / 2])
    return float(lo), float(hi), share


def _is_replicate_key(key):
    """A key that names a replicate: REPLICATE_KEYS, and a particle block's
    file (``particles.NAME.file``)."""
    return (key in REPLICATE_KEYS or key in HOW_KEYS
            or (key.startswith("particles.") and key.rsplit(".", 1)[-1] in ("file", "from")))


def _is_sample_key(key):
    """A key that ``pore-sample`` writes for each sample (:func:`sample_config`):
    the domain's bounds, a wall's ends, ``[growth] target_area``."""
    section, _, name = key.rpartition(".")
    return ((section == "domain" and name in ("xmin", "xmax", "ymin", "ymax"))
            or (section.startswith("wall.") and name in ("x1", "y1", "x2", "y2"))
            or key == "growth.target_area")


def split_varied_keys(runs, keys):
    """``(point_keys, replicate_keys)``: the varied ``keys`` of ``runs``
    (Run objects) that set a point of the map apart, and those over which a
    point is averaged. Replicates: the seed, the particle file or earlier
    run a run starts from (a packing), output.dir; and a key of the
    sample's geometry (domain bounds, wall ends, growth.target_area, which
    pore-sample sets from each packing) where it follows the packing, one
    value for all the runs of one particle file. Every other key (gamma, a
    growth key, a stress, a sample key swept on one packing) sets points apart."""
    replicate = [k for k in keys if _is_replicate_key(k)]
    sample = {r.path: tuple(repr(r.value(k, None)) for k in replicate if k.startswith("particles."))
              for r in runs}
    for k in keys:
        if k in replicate or not _is_sample_key(k):
            continue
        per_sample = {}
        for r in runs:
            per_sample.setdefault(sample[r.path], set()).add(repr(r.value(k, None)))
        if all(len(v) == 1 for v in per_sample.values()):
            replicate.append(k)
    return [k for k in keys if k not in replicate], sorted(replicate)


def _order(value):
    """A sort key for configuration values of any type (None first, then
    numbers, then text)."""
    if value is None:
        return (0, 0.0, "")
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return (1, float(value), "")
    return (2, 0.0, str(value))


def _is_stress_key(key):
    return key.startswith("wall.") and key.endswith(".target_stress")


def _skip_reason(run):
    """Why ``run`` is left out of the map, or None: only a complete growth run
    (summary.json ``"status": "complete"``, a ``[growth]``) is measured."""
    import json
    import os

    path = os.path.join(run.path, "summary.json")
    if not os.path.isfile(path):
        return "no summary.json (running, killed, or written by an older dem2d)"
    try:
        with open(path, encoding="utf-8") as f:
            status = json.load(f).get("status")
    except (ValueError, UnicodeDecodeError, AttributeError):
        return "summary.json is not a summary dem2d wrote"
    if status != "complete":
        return f"status {status!r}, not 'complete'"
    try:
        if "growth" not in run.config:
            return "not a growth run (no [growth])"
    except ValueError as e:
        return str(e)
    return None


def _reason(run, error):
    """A texture() error of ``run`` as a skipped run's reason, without the run's path."""
    msg = str(error)
    return "texture: " + (msg[len(run.path) + 2:] if msg.startswith(run.path + ": ") else msg)


def texture_map(campaign_dir, hydrate="hydrate", gamma_ratio=1.0):
    """Tabulate the texture of every complete growth run under
    ``campaign_dir``: the texture campaign of configs/campaigns/Makefile, or
    any folder of runs (a sweep of one's own), at any depth.

    A run is measured when its summary.json says ``"status": "complete"``
    and its configuration has a ``[growth]``; every other run (no summary:
    running or killed; another status; a packing) is left out and listed in
    ``skipped`` with the reason. The configuration keys that differ between
    the measured runs (:func:`campaign.varied_keys`) are split by
    :func:`split_varied_keys`: seeds and packings are the replicates, every
    other key (gamma, growth, stress, ...) sets points apart, and so does
    the grain size (its decade, as the sizes of one scale differ a little
    between packings).

    A run with ``[growth] control = true`` is a no-growth control: it is
    paired with the growth run whose configuration it shares
    (:func:`control_signature`), read at that run's end time, and each
    opening is then taken less its control's (``opening_rel``; the
    ``opening_basis`` says which). ``gamma_ratio`` is the measured
    tension over the input gamma (the slab's 0.039 / 0.078 = 0.5 for the
    capillary rule's liquid at T* = 0.45, docs/model.md §14): Psi =
    gamma_ratio gamma / (sigma' d).

    Returns a dict: ``runs`` (one row per run: run, grain_diameter, stress,
    gamma, gamma_eff, max_pressure, pi = gamma_eff / (stress d) (inf
    unconfined), ``keys`` (the values of the point keys), the
    :func:`texture` keys and the control's: control, control_opening,
    control_pore_area_change, control_time, control_settled, opening_rel);
    ``points`` (one per grain size and values of the point keys: ``keys``
    with those values, n and the runs, the mean, ``_sd`` and ``_se``
    (standard error of the mean over the replicates; nan for one) of each
    of MAP_MEASURES, the share of replicates that displaced and that were
    growth-limited, the texture of the mean); ``boundary`` (per grain size
    and values of the point keys other than the stress: the stress where
    the mean opening falls through :data:`DISPLACING_OPENING`, interpolated
    in log stress between the two stresses around it, and gamma / (stress d)
    there, with their bootstrap intervals; None where it does not cross);
    ``point_keys``, ``replicate_keys``, ``opening_basis``, ``controls``,
    ``controls_settled``, ``gamma_ratio``, ``skipped`` (``{"run",
    "reason"}`` each) and ``n_skipped``.
    """
    import os

    from . import campaign

    if not (isinstance(gamma_ratio, (int, float)) and gamma_ratio > 0 and math.isfinite(gamma_ratio)):
        raise ValueError(f"gamma_ratio must be a positive number, not {gamma_ratio}")
    if not os.path.isdir(campaign_dir):
        raise ValueError(f"{campaign_dir}: not a folder")
    root = os.fspath(campaign_dir)
    measured, skipped = [], []
    for run in campaign.find_runs(root):
        why = _skip_reason(run)
        if why is None:
            measured.append(run)
        else:
            skipped.append({"run": os.path.relpath(run.path, root), "reason": why})
    rows, controls = [], {}
    for run in measured:
        rel = os.path.relpath(run.path, root)
        if is_control(run):
            # measured once, against the growth run it controls (below)
            controls.setdefault(control_signature(run), []).append((run, rel))
            continue
        try:
            t = texture(run, hydrate)
        except ValueError as e:
            skipped.append({"run": rel, "reason": _reason(run, e)})
            continue
        stress, gamma, limit = _run_point(run, hydrate)
        dg = t["grain_diameter"]
        g_eff = gamma * gamma_ratio if gamma is not None else None
        rows.append((run, {"run": rel, "stress": stress, "gamma": gamma, "gamma_eff": g_eff, "max_pressure": limit,
                           "pi": (g_eff / (stress * dg) if stress > 0 else math.inf) if gamma is not None else None,
                           **t}))
    if not rows:
        if controls:
            raise ValueError(f"{campaign_dir}: only controls ([growth] control = true), no growth run to measure")
        why = {}
        for s in skipped:
            why[s["reason"]] = why.get(s["reason"], 0) + 1
        raise ValueError(f"{campaign_dir}: no complete growth run to measure under it (" +
                         "; ".join(f"{n} skipped: {r}" for r, n in why.items()) + ")")
    read = {}                      # each control's texture, as its first growth run reads it
    for run, row in rows:
        mine = controls.get(control_signature(run), [])
        if not mine:
            _control_fields(row, None, None)
            continue
        c_run, c_rel = mine[0]
        try:
            c = control_texture(c_run, row["time"], hydrate)
        except ValueError as e:
            # a control that cannot be read leaves its run uncontrolled
            skipped.append({"run": c_rel, "reason": f"control of {row['run']}: {_reason(c_run, e)}"})
            _control_fields(row, None, None)
            continue
        read.setdefault(c_rel, c)
        _control_fields(row, c, c_rel)
    point_keys, replicate_keys = split_varied_keys([r for r, _ in rows], campaign.varied_keys([r for r, _ in rows]))
    runs = []
    for run, row in rows:
        row["keys"] = {k: run.value(k, None) for k in point_keys}
        runs.append(row)
    control_rows = []
    for cs in controls.values():
        for c_run, c_rel in cs:
            matched = c_rel in read
            if not matched:
                # at its own end
                try:
                    read[c_rel] = dict(texture(c_run, hydrate), covers=False)
                except ValueError as e:
                    skipped.append({"run": c_rel, "reason": _reason(c_run, e)})
                    continue
            c = read[c_rel]
            control_rows.append({"run": c_rel, "matched": matched, "opening": c["opening"],
                                 "pore_area_change": c["pore_area_change"], "time": c["time"],
                                 "settled": bool(c["covers"] and settled(c)) if matched else settled(c)})
    controlled = bool(runs) and all(r["opening_rel"] is not None for r in runs)
    uncontrolled = [{"run": r["run"], "reason": "no control" if r["control"] is None else
                     f"its control {r['control']} ends at {r['control_time']:.6g} s, before it ({r['time']:.6g} s)"}
                    for r in runs if r["opening_rel"] is None]
    groups = {}
    for r in runs:
        # the sizes of one scale agree across seeds' packings only roughly
        # (each packing's mean radius): group by the scale's decade
        size = round(math.log10(r["grain_diameter"]), 1)
        groups.setdefault((size, tuple(_order(r["keys"][k]) for k in point_keys)), []).append(r)
    rest = [k for k in point_keys if not _is_stress_key(k)]
    points = []
    for key in sorted(groups, key=lambda g: (g[0], g[1], groups[g][0]["stress"])):
        rs = groups[key]
        # the opening relative to the control where every run has one, else from the start
        o = np.array([r["opening_rel" if controlled else "opening"] for r in rs])
        for r in rs:
            # each run's texture by the same opening as its point's
            r["texture_rel"] = (None if not controlled else "grain-displacing" if r["opening_rel"] > DISPLACING_OPENING
                                else "pore-filling" if r["reached_target"] else "growth-limited")
        limited = float(np.mean([r["texture_rel" if controlled else "texture"] == "growth-limited" for r in rs]))
        p = {"grain_diameter": float(np.mean([r["grain_diameter"] for r in rs])), "stress": rs[0]["stress"],
             "gamma": rs[0]["gamma"], "max_pressure": rs[0]["max_pressure"], "keys": dict(rs[0]["keys"]),
             "n": len(rs), "runs": [r["run"] for r in rs]}
        for m in MAP_MEASURES + (("opening_rel",) if controlled else ()):
            p[m], p[f"{m}_sd"], p[f"{m}_se"] = stats.mean_sd_se([r[m] for r in rs])
        if not controlled:
            p["opening_rel"] = p["opening_rel_sd"] = p["opening_rel_se"] = None
        lo, hi = stats.bootstrap_interval(o, level=BOOTSTRAP_LEVEL, resamples=BOOTSTRAP_RESAMPLES)
        mean_o = float(np.mean(o))
        p.update({"opening_basis": "control" if controlled else "start", "opening_ci": [lo, hi],
                  "controls_settled": (all(r["control_settled"] for r in rs) if controlled else None),
                  "displacing_share": float(np.mean(o > DISPLACING_OPENING)), "limited_share": limited,
                  "texture": ("grain-displacing" if mean_o > DISPLACING_OPENING else
                              "growth-limited" if limited > 0.5 else "pore-filling"),
                  "_size": key[0], "_rest": tuple(_order(p["keys"][k]) for k in rest), "_values": o,
                  "_mean": mean_o})
        points.append(p)
    boundary = []
    lines = {}
    for p in points:
        lines.setdefault((p["_size"], p["_rest"]), []).append(p)
    for key in sorted(lines):
        pts = lines[key]
        confined = [p for p in pts if p["stress"] > 0]
        crossing = crossing_stress([p["stress"] for p in confined], [p["_mean"] for p in confined])
        d_mean = float(np.mean([p["grain_diameter"] for p in pts]))
        gamma = pts[0]["gamma"] * gamma_ratio if pts[0]["gamma"] is not None else None
        lo, hi, share = _boundary_interval(confined)
        boundary.append({"grain_diameter": d_mean, "gamma": pts[0]["gamma"], "gamma_eff": gamma,
                         "keys": {k: pts[0]["keys"][k] for k in rest},
                         "stress": crossing, "pi": _psi(gamma, crossing, d_mean),
                         "stress_ci": [lo, hi], "pi_ci": psi_interval(gamma, (lo, hi), d_mean),
                         "crossing_share": share,
                         "n_confined": len(confined),
                         "all_displacing": bool(confined) and all(p["_mean"] > DISPLACING_OPENING for p in confined),
                         "all_filling": bool(confined) and all(p["_mean"] <= DISPLACING_OPENING for p in confined)})
    for p in points:
        del p["_size"], p["_rest"], p["_values"], p["_mean"]
    return {"runs": runs, "points": points, "boundary": boundary, "threshold": DISPLACING_OPENING,
            "gamma_ratio": gamma_ratio,
            "pi_c_paper": PI_C_PAPER, "point_keys": point_keys, "replicate_keys": replicate_keys,
            "opening_basis": "control" if controlled else "start", "controls": control_rows,
            # the growth runs that leave the map reading from the start, where some have controls
            "uncontrolled": uncontrolled if control_rows else [],
            "controls_settled": (all(c["settled"] for c in control_rows if c["matched"]) if controlled else None),
            "skipped": skipped, "n_skipped": len(skipped)}
