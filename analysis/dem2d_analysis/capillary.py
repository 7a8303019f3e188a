"""The hydrate's pressure: against a rigid pore, and inside a free cluster
(docs/model.md, "The hydrate's pressure on its pore").

Two measurements that say whether the hydrate presses its pore with a
capillary pressure (its surface tension over a curvature of the pore's
size) or with something the disks' size sets:

- :func:`pore_stress`, on a pore whose grains are fixed
  (``configs/paper/pore_rigid.ini``): ``p_face``, the hydrate's normal
  force on the pore's grains over the arc of their perimeters it wets
  (its disks within six of their radii of them), and ``r_c``, the pore's
  capillary radius at the saturation reached: the radius rho of the disks
  whose union, over every place in the pore such a disk fits without
  entering a grain, covers that fraction of the void (a non-wetting phase
  of curvature 1/rho, computed on a grid from the actual grains), the
  grains inflated by the film the hydrate keeps from them
  (:func:`depletion`). A capillary hydrate presses with ``gamma / r_c``.
- :func:`laplace`, on a free cluster (``configs/paper/laplace.ini``): the
  pressure inside minus outside by the virial (the disks within half the
  drop's radius; outside, its vapour) and ``gamma_eff = dp R``.

Both average over the snapshots from ``from_step`` on (default: the last
third of the run's snapshots), with blocked standard errors; pore_stress
also reads the face bound's own averages from the log when the run has
them (``[growth] crystallisation_pressure``).
"""
import math

import numpy as np

from . import mie, pore, stats


#: a hydrate disk within this many of its radii of a grain's surface wets it (dem2d's GROWTH_WET): the
#: liquid keeps a film of two to four radii from a grain that does not attract it, and its phase lies
#: against the grain beyond that (docs/model.md §14)
WET = 6.0


def _material(config, name):
    key = f"material.{name}"
    if key not in config:
        raise ValueError(f"the configuration has no [{key}]")
    return config[key]


def _disk_kn(mat, r):
    """A disk's normal stiffness: its kn, or the Mie spring of a like pair of its size."""
    kn = mat.get("kn")
    if isinstance(kn, (int, float)) and kn > 0:
        return float(kn)
    return float(mat.get("stiffness_factor", 4.0)) * mie.K_MIE * float(mat["gamma"]) * \
        float(mat.get("correction", 1.0)) / (2.0 * np.asarray(r, float))


def contact_kn(config, a, b, ra, rb):
    """Normal stiffness of a contact between materials a and b (the pair's kn,
    or the disks' in series), as dem2d's materials_contact_kn."""
    pair = config.get(f"pair.{a}.{b}") or config.get(f"pair.{b}.{a}") or {}
    kn = pair.get("kn")
    if isinstance(kn, (int, float)) and kn > 0:
        return np.full(np.shape(ra), float(kn))
    ka, kb = _disk_kn(_material(config, a), ra), _disk_kn(_material(config, b), rb)
    return ka * kb / (ka + kb)


def adhesion_params(config, a, b):
    """The adhesion of the pair of materials a and b (docs/model.md §5):
    (W, range), or None when it has none."""
    pair = config.get(f"pair.{a}.{b}") or config.get(f"pair.{b}.{a}") or {}
    w = pair.get("adhesion")
    if not isinstance(w, (int, float)) or not w > 0:
        return None
    return float(w), float(pair["adhesion_range"])


def adhesion_force(adh, a, sigma, d):
    """The adhesion tail's normal force (repulsive positive, so negative)
    on a hydrate disk of radius a at distance d of a grain, sigma = a + R:
    -6 e x (1 - x) / l at the gap x l, l = range sigma, e = 2 pi W a^2 / l,
    0 under overlap and beyond the reach, as dem2d's pair_adhesion."""
    a, sigma, d = (np.asarray(v, float) for v in (a, sigma, d))
    if adh is None:
        return np.zeros(np.broadcast(a, sigma, d).shape)
    w, q = adh
    ell = q * sigma
    e = 2 * math.pi * w * a * a / ell
    x = (d - sigma) / ell
    return np.where((x >= 0) & (x < 1), -6 * e * x * (1 - x) / ell, 0.0)


def _window(run, from_step):
    snaps = run.snapshots
    if len(snaps) == 0:
        raise ValueError(f"{run.path}: no snapshots")
    steps = [s.step for s in snaps]
    if from_step is None:
        from_step = steps[len(steps) - max(1, len(steps) // 3)]
    chosen = [s for s in snaps if s.step >= from_step]
    if not chosen:
        raise ValueError(f"{run.path}: no snapshot at or after step {from_step}")
    return chosen


def _mean_se(values):
    mean, _, se = stats.mean_sd_se(values)
    return mean, se


def _series_mean_se(values):
    """Mean and standard error of a correlated series (snapshots, log rows):
    blocked (:func:`stats.block_error`, at least 8 blocks) from 16 values on,
    naive below."""
    if len(values) >= 16:
        b = stats.block_error(values, min_blocks=8)
        return b["mean"], b["se"]
    return _mean_se(values)


def _union_length(intervals):
    """Total length of a union of angular intervals (lo, hi) on a circle."""
    if not intervals:
        return 0.0
    two_pi = 2 * math.pi
    pieces = []
    for lo, hi in intervals:
        if hi - lo >= two_pi:
            return two_pi
        lo %= two_pi
        hi = lo + (hi - lo) % two_pi if hi - lo < two_pi else lo + two_pi
        if hi > two_pi:
            pieces += [(lo, two_pi), (0.0, hi - two_pi)]
        else:
            pieces.append((lo, hi))
    pieces.sort()
    total, cur_lo, cur_hi = 0.0, pieces[0][0], pieces[0][1]
    for lo, hi in pieces[1:]:
        if lo > cur_hi:
            total += cur_hi - cur_lo
            cur_lo, cur_hi = lo, hi
        else:
            cur_hi = max(cur_hi, hi)
    return total + cur_hi - cur_lo


def face_stress(snap, config, grain_ids, hydrate="hydrate"):
    """The hydrate's normal force on the grains ``grain_ids`` summed (each
    hydrate-grain overlap's kn times the overlap, less an adhesive law's
    pull across its tail, docs/model.md §5), the arc of their
    perimeters it wets (per grain, the union of the angles that the hydrate
    disks within ``WET`` (6) of their radii of its surface subtend at its
    centre, times its radius: a thermalised hydrate touches a grain now
    here, now there, through the film it keeps from it, and the arc is
    where its phase lies against it) and their ratio
    ``p_face`` [Pa], at one snapshot. The same measure as the face bound of
    ``[growth] crystallisation_pressure`` (docs/model.md §13.2)."""
    p, box = snap.particles, snap.box
    names = snap.materials["name"]
    h = p["material"] == names.index(hydrate)
    hx, hy, hr = p["x"][h], p["y"][h], p["radius"][h]
    lx = box.xmax - box.xmin if box.periodic_x else None
    ly = box.ymax - box.ymin if box.periodic_y else None
    force = arc = 0.0
    where = {int(i): k for k, i in enumerate(p["id"])}
    for gid in grain_ids:
        k = where[int(gid)]
        dx, dy = hx - p["x"][k], hy - p["y"][k]
        if lx:
            dx -= lx * np.round(dx / lx)
        if ly:
            dy -= ly * np.round(dy / ly)
        d = np.hypot(dx, dy)
        rg = p["radius"][k]
        wet = (d - rg - hr <= WET * hr) & (d > 0)
        if not np.any(wet):
            continue
        touch = wet & (d < rg + hr)
        if np.any(touch):
            kn = contact_kn(config, names[p["material"][k]], hydrate, np.full(touch.sum(), rg), hr[touch])
            force += float(np.sum(kn * (rg + hr[touch] - d[touch])))
        adh = adhesion_params(config, names[p["material"][k]], hydrate)
        if adh:
            force += float(np.sum(adhesion_force(adh, hr[wet], rg + hr[wet], d[wet])))
        ang = np.arctan2(dy[wet], dx[wet])
        half = np.arcsin(np.clip(hr[wet] / d[wet], 0.0, 1.0))
        arc += rg * _union_length(list(zip(ang - half, ang + half)))
    return force, arc, (force / arc if arc > 0 else 0.0)


def _pore_polygon(snap, triangles, centre):
    """The pore's triangles as vertex arrays (grain centres at the images
    nearest ``centre``) and its grains' ids."""
    p, box = snap.particles, snap.box
    where = {int(i): k for k, i in enumerate(p["id"])}
    lx = box.xmax - box.xmin if box.periodic_x else None
    ly = box.ymax - box.ymin if box.periodic_y else None
    tri = []
    for t in triangles:
        ks = [where[i] for i in t]
        tri.append(np.array([[centre[0] + pore._min_image(p["x"][k] - centre[0], lx),
                              centre[1] + pore._min_image(p["y"][k] - centre[1], ly)] for k in ks]))
    ids = sorted({i for t in triangles for i in t})
    return tri, ids


def _grain_images(snap, ids, centre):
    p, box = snap.particles, snap.box
    where = {int(i): k for k, i in enumerate(p["id"])}
    lx = box.xmax - box.xmin if box.periodic_x else None
    ly = box.ymax - box.ymin if box.periodic_y else None
    ks = [where[i] for i in ids]
    gx = np.array([centre[0] + pore._min_image(p["x"][k] - centre[0], lx) for k in ks])
    gy = np.array([centre[1] + pore._min_image(p["y"][k] - centre[1], ly) for k in ks])
    return gx, gy, p["radius"][ks]


def _pore_grid(snap, triangles, centre, resolution):
    """The pore on a square grid: ``(X, Y, h, void, gap)``, void the cells in
    the triangles' union outside every grain, gap each cell's distance to
    the nearest grain's surface."""
    tri, ids = _pore_polygon(snap, triangles, centre)
    pts = np.vstack(tri)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    h = float(max(hi - lo)) / resolution
    xs = np.arange(lo[0], hi[0] + h, h)
    ys = np.arange(lo[1], hi[1] + h, h)
    X, Y = np.meshgrid(xs, ys)
    inside = np.zeros(X.shape, bool)
    for t in tri:
        a, b, c = t

        def side(p1, p2):
            return (X - p2[0]) * (p1[1] - p2[1]) - (p1[0] - p2[0]) * (Y - p2[1])
        d1, d2, d3 = side(a, b), side(b, c), side(c, a)
        neg = (d1 < 0) | (d2 < 0) | (d3 < 0)
        pos = (d1 > 0) | (d2 > 0) | (d3 > 0)
        inside |= ~(neg & pos)
    # the distance to the nearest grain surface, every grain near the pore
    p = snap.particles
    names = snap.materials["name"]
    grains = [int(i) for i, m in zip(p["id"], p["material"]) if names[m] != "hydrate"]
    gx, gy, gr = _grain_images(snap, grains, centre)
    near = np.hypot(gx - centre[0], gy - centre[1]) - gr < 2 * float(max(hi - lo))
    gap = np.full(X.shape, np.inf)
    for x0, y0, r0 in zip(gx[near], gy[near], gr[near]):
        gap = np.minimum(gap, np.hypot(X - x0, Y - y0) - r0)
    void = inside & (gap > 0)
    if not void.any():
        raise ValueError("the pore has no void")
    return X, Y, h, void, gap


def capillary_curve(snap, triangles, centre, resolution=600, inflate=0.0):
    """The saturation a non-wetting phase of curvature 1/rho reaches in the
    pore, for rho on a grid: ``(rho, saturation)`` arrays, rho decreasing
    from the pore's inscribed radius. The pore is the triangles' union less
    the grains (all the snapshot's grains, at their images near centre); a
    place is wet by a disk of radius rho when the disk fits there. With
    ``inflate`` [m] every grain is that much larger: the pore a phase sees
    that keeps a film of that thickness from the grains."""
    from scipy import ndimage

    X, Y, h, void, gap = _pore_grid(snap, triangles, centre, resolution)
    if inflate > 0:
        void, gap = void & (gap > inflate), gap - inflate
    n_void = int(void.sum())
    rho_max = float(gap[void].max())
    rhos = np.linspace(rho_max, 2 * h, 80)
    sat = []
    for rho in rhos:
        centres = void & (gap >= rho)
        if not centres.any():
            sat.append(0.0)
            continue
        reach = ndimage.distance_transform_edt(~centres) * h
        sat.append(float((void & (reach <= rho)).sum()) / n_void)
    # openings by disks are ordered (a smaller disk reaches wherever a larger one does): the grid's
    # rounding must not say otherwise
    return rhos, np.maximum.accumulate(np.array(sat))


def _hydrate_masks(snap, X, Y, h, centre, hydrate="hydrate"):
    """On the grid: the cells the hydrate's disks cover, and its phase (the
    disks with the gaps between neighbours closed, a morphological closing
    by a disk of their mean radius); and that mean radius."""
    from scipy import ndimage

    p, box = snap.particles, snap.box
    hyd = p["material"] == snap.materials["name"].index(hydrate)
    lx = box.xmax - box.xmin if box.periodic_x else None
    ly = box.ymax - box.ymin if box.periodic_y else None
    hx = np.array([centre[0] + pore._min_image(v - centre[0], lx) for v in p["x"][hyd]])
    hy = np.array([centre[1] + pore._min_image(v - centre[1], ly) for v in p["y"][hyd]])
    hr = p["radius"][hyd]
    eps = float(np.mean(hr))
    disks = np.zeros(X.shape, bool)
    grown = np.zeros(X.shape, bool)
    x0, y0 = X[0, 0], Y[0, 0]
    for cx, cy, r in zip(hx, hy, hr):
        reach = r + eps
        i0, i1 = int(max(0, (cy - reach - y0) // h)), int(min(X.shape[0], (cy + reach - y0) // h + 2))
        j0, j1 = int(max(0, (cx - reach - x0) // h)), int(min(X.shape[1], (cx + reach - x0) // h + 2))
        if i0 >= i1 or j0 >= j1:
            continue
        d2 = (X[i0:i1, j0:j1] - cx) ** 2 + (Y[i0:i1, j0:j1] - cy) ** 2
        grown[i0:i1, j0:j1] |= d2 <= reach * reach
        disks[i0:i1, j0:j1] |= d2 <= r * r
    # dilated by eps above; erode by eps back (what lies more than eps from the uncovered)
    closed = ndimage.distance_transform_edt(grown) * h > eps
    return disks, closed, eps


def envelope_saturation(snap, triangles, centre, hydrate="hydrate", resolution=600):
    """The fraction of the pore's void the hydrate phase covers: its disks,
    with the gaps between neighbours closed (a morphological closing by a
    disk of their mean radius), on the grid of :func:`capillary_curve`. A
    cluster of disks fills its outline at an area fraction below one, so
    this is larger than the disks' area over the void."""
    X, Y, h, void, gap = _pore_grid(snap, triangles, centre, resolution)
    _, closed, _ = _hydrate_masks(snap, X, Y, h, centre, hydrate)
    return float((void & closed).sum()) / float(void.sum())


def depletion(snaps, triangles, centre, hydrate="hydrate", resolution=600, reach=5.0):
    """How far the hydrate phase keeps from the grains: the thickness delta of
    the film it leaves (a Gibbs deficit), ``integral (1 - c(g) / c_bulk) dg``
    over the gap g to the nearest grain up to ``reach`` mean hydrate radii,
    c(g) the fraction of the void cells at gap g that its disks cover, among
    those within ``reach`` radii of its phase, and c_bulk that of the phase
    farther than ``reach`` from every grain; averaged over ``snaps``. A
    liquid whose disks attract each other and not the grain leaves such a
    film (drying), about two of its radii thick (docs/model.md §14).
    Returns ``{"delta", "c_bulk", "radius"}`` (delta and radius in m)."""
    from scipy import ndimage

    X, Y, h, void, gap = _pore_grid(snaps[-1], triangles, centre, resolution)
    covered = counted = 0.0
    bulk_in = bulk_n = 0
    edges = None
    cov = cnt = None
    radii = []
    for s in snaps:
        disks, closed, eps = _hydrate_masks(s, X, Y, h, centre, hydrate)
        radii.append(eps)
        if edges is None:
            edges = np.linspace(0.0, reach * eps, 21)
            cov, cnt = np.zeros(20), np.zeros(20)
        near = void & (gap < edges[-1]) & (ndimage.distance_transform_edt(~closed) * h <= edges[-1])
        b = np.digitize(gap[near], edges) - 1
        ok = (b >= 0) & (b < 20)
        np.add.at(cov, b[ok], disks[near][ok])
        np.add.at(cnt, b[ok], 1)
        inner = void & closed & (gap >= edges[-1])
        bulk_in += int((disks & inner).sum())
        bulk_n += int(inner.sum())
    if bulk_n == 0 or not np.any(cnt):
        return {"delta": math.nan, "c_bulk": math.nan, "radius": float(np.mean(radii))}
    c_bulk = bulk_in / bulk_n
    c = np.where(cnt > 0, cov / np.maximum(cnt, 1), c_bulk)
    delta = float(np.sum((1.0 - c / c_bulk) * np.diff(edges)))
    return {"delta": delta, "c_bulk": float(c_bulk), "radius": float(np.mean(radii))}


def capillary_radius(snap, triangles, centre, saturation, resolution=600, inflate=0.0):
    """The pore's capillary radius r_c at ``saturation`` (interpolated on
    :func:`capillary_curve`, grains inflated by ``inflate``) [m]."""
    rhos, sat = capillary_curve(snap, triangles, centre, resolution, inflate)
    # sat rises as rho falls, along the arrays
    return float(np.interp(saturation, sat, rhos))


def gamma_input(config, hydrate="hydrate"):
    """The hydrate's own g = gamma * correction [J/m^2]."""
    m = _material(config, hydrate)
    return float(m["gamma"]) * float(m.get("correction", 1.0))


def pore_stress(run, hydrate="hydrate", from_step=None, throat_fraction=0.3):
    """``p_face`` of a rigid pore over the snapshots from ``from_step`` on
    (the window's summed force over its summed wetted arc, :func:`face_stress`),
    with the standard error of the snapshots' own ratios (blocked), and what a
    capillary hydrate would press there: the phase's saturation (its disks'
    area over the bulk cover fraction c_bulk of its phase, over the pore's
    void), the film of thickness delta it keeps from the grains
    (:func:`depletion`), the pore's capillary radius ``r_c`` at the
    saturation of the void the film leaves it (the grains inflated by
    delta), and ``gamma_eff = p_face r_c``, the tension that would press
    so; ``r_c_no_film`` is the radius without the film."""
    run = pore._run(run)
    first = run.snapshots[0]
    centre, triangles, area0 = pore.seed_pore(first, hydrate, throat_fraction)
    _, ids = _pore_polygon(first, triangles, centre)
    chosen = _window(run, from_step)
    forces, arcs, p_face, disk_area = [], [], [], []
    for s in chosen:
        p = s.particles
        g = p["material"] != s.materials["name"].index(hydrate)
        if np.any(p["motion"][g] != 1) if "motion" in p else False:
            raise ValueError(f"{run.path}: the grains move: pore-stress needs a pore of fixed grains "
                             f"(configs/paper/pore_rigid.ini)")
        f, a, pf = face_stress(s, run.config, ids, hydrate)
        forces.append(f)
        arcs.append(a)
        p_face.append(pf)
        disk_area.append(float(np.sum(math.pi * p["radius"][~g] ** 2)))
    mean = float(np.sum(forces) / np.sum(arcs)) if np.sum(arcs) > 0 else 0.0
    se = _series_mean_se(p_face)[1]
    last = chosen[-1]
    env = envelope_saturation(last, triangles, centre, hydrate)
    film = depletion(chosen[::max(1, len(chosen) // 10)], triangles, centre, hydrate)
    X, Y, h, void, gap = _pore_grid(last, triangles, centre, 600)
    n_void = float(void.sum())
    sat_disks = float(np.mean(disk_area)) / area0
    c_bulk, delta = film["c_bulk"], film["delta"]
    sat = sat_disks / c_bulk if c_bulk > 0 else math.nan
    delta_used = max(delta, 0.0) if math.isfinite(delta) else 0.0
    n_acc = float((void & (gap > delta_used)).sum())
    sat_acc = min(1.0, sat * n_void / n_acc) if n_acc > 0 and math.isfinite(sat) else math.nan
    # no bulk to measure the phase against (a pore too small for it): no saturation, no radius
    r_c = capillary_radius(last, triangles, centre, sat_acc, inflate=delta_used) if math.isfinite(sat_acc) \
        else math.nan
    r_no = capillary_radius(last, triangles, centre, min(1.0, sat)) if math.isfinite(sat) else math.nan
    _, _, radii = _grain_images(first, ids, centre)
    d = float(np.mean(2 * radii))
    # the bound's own averages, logged every row (a liquid's contacts decorrelate within a few steps: the
    # log's rows sample it far more often than the snapshots)
    p_log = p_log_se = math.nan
    e = run.energy
    if e is not None and "face_pressure" in e.dtype.names:
        rows = e["face_pressure"][e["step"] >= chosen[0].step]
        if rows.size:
            p_log, p_log_se = _series_mean_se(rows)
    return {"run": str(run.path), "p_face": mean, "p_face_se": se, "p_face_log": p_log, "p_face_log_se": p_log_se,
            "r_c": r_c, "gamma_eff": mean * r_c,
            "gamma_input": gamma_input(run.config, hydrate), "saturation": sat, "saturation_disks": sat_disks,
            "saturation_envelope": env, "saturation_accessible": sat_acc, "film": delta, "c_bulk": c_bulk,
            "hydrate_radius": film["radius"], "r_c_no_film": r_no, "grain_diameter": d, "r_c_over_d": r_c / d,
            "n_snapshots": len(chosen), "from_step": chosen[0].step,
            "n_hydrate": int(np.sum(last.particles["material"] == first.materials["name"].index(hydrate)))}


def _pair_virial(snap, config, hydrate):
    """Per disk, half the sum over its pairs of r_ij . F_ij (F repulsive
    positive along r_ij) [J], and its kinetic m v^2 [J], for a system of
    hydrate disks alone under their Mie law."""
    from scipy.spatial import cKDTree

    p, box = snap.particles, snap.box
    m = _material(config, hydrate)
    law = mie.pair_parameters(m, m, None)
    x, y, r = p["x"], p["y"], p["radius"]
    pts = np.column_stack([x, y])
    boxsize = None
    if box.periodic_x and box.periodic_y:
        pts = np.column_stack([x - box.xmin, y - box.ymin])
        pts[:, 0] %= box.xmax - box.xmin
        pts[:, 1] %= box.ymax - box.ymin
        boxsize = [box.xmax - box.xmin, box.ymax - box.ymin]
    tree = cKDTree(pts, boxsize=boxsize)
    pairs = tree.query_pairs(law["cutoff_factor"] * 2 * float(r.max()), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    dx, dy = pts[i, 0] - pts[j, 0], pts[i, 1] - pts[j, 1]
    if boxsize:
        dx -= boxsize[0] * np.round(dx / boxsize[0])
        dy -= boxsize[1] * np.round(dy / boxsize[1])
    d = np.hypot(dx, dy)
    sigma = r[i] + r[j]
    f = mie.force(d, sigma, law["g"], law["stiffness_factor"], law["cutoff_factor"])
    w = 0.5 * d * f  # r . F with F repulsive positive along r, half to each disk
    vir = np.zeros(len(x))
    np.add.at(vir, i, w)
    np.add.at(vir, j, w)
    kin = p["radius"] ** 2 * math.pi * float(m["density"]) * (p["vx"] ** 2 + p["vy"] ** 2)
    return vir, kin


def laplace(run, hydrate="hydrate", from_step=None, inner=0.5, outer=1.5):
    """A free hydrate cluster's pressure inside minus outside by the virial,
    ``dp``, with its standard error (blocked over the snapshots), its radius
    ``R`` and ``gamma_eff = dp R``.

    R is the radius of the cluster's phase, not of a disk of its disks'
    area: a thermalised cluster is a liquid whose disks fill a fraction
    phi of its area (phi_core, measured within ``inner`` times the disk
    radius R_disks = sqrt(sum r^2) of its centre), so R = R_disks /
    sqrt(phi_core) (the equimolar radius). Inside: the disks within
    ``inner`` R of the centre, their kinetic ``m v^2`` and half of each of
    their pairs' ``r_ij . F_ij``, over pi (inner R)^2; outside: the disks
    beyond ``outer`` R (the vapour), over the rest of the box. The disks
    beyond 2.5 R_disks (the vapour) are left out of R_disks and of the
    centre."""
    run = pore._run(run)
    chosen = _window(run, from_step)
    dps, radii, phis, rdisks = [], [], [], []
    for s in chosen:
        p, box = s.particles, s.box
        if np.any(p["material"] != s.materials["name"].index(hydrate)):
            raise ValueError(f"{run.path}: laplace needs a cluster of {hydrate} disks alone")
        x, y = p["x"], p["y"]
        # the centre: the mean through the periodic images (the circular mean on each periodic axis)
        cx, cy = _periodic_mean(x, box.xmin, box.xmax, box.periodic_x), _periodic_mean(y, box.ymin, box.ymax,
                                                                                      box.periodic_y)
        lx, ly = box.xmax - box.xmin, box.ymax - box.ymin
        dx, dy = x - cx, y - cy
        if box.periodic_x:
            dx -= lx * np.round(dx / lx)
        if box.periodic_y:
            dy -= ly * np.round(dy / ly)
        r2 = p["radius"] ** 2
        R0 = math.sqrt(float(np.sum(r2)))
        for _ in range(3):  # the cluster without its vapour, and its centre among its own disks
            dist = np.hypot(dx, dy)
            own = dist <= 2.5 * R0
            cx, cy = cx + float(np.mean(dx[own])), cy + float(np.mean(dy[own]))
            dx, dy = x - cx, y - cy
            if box.periodic_x:
                dx -= lx * np.round(dx / lx)
            if box.periodic_y:
                dy -= ly * np.round(dy / ly)
        dist = np.hypot(dx, dy)
        R0 = math.sqrt(float(np.sum(r2[dist <= 2.5 * R0])))
        core0 = dist < inner * R0
        if np.count_nonzero(core0) < 3:
            raise ValueError(f"{run.path}: step {s.step}: no drop (fewer than 3 disks within {inner} of its radius "
                             f"of the centre): it evaporated, or is not one cluster")
        phi = float(np.sum(math.pi * r2[core0])) / (math.pi * (inner * R0) ** 2)
        R = R0 / math.sqrt(phi) if phi > 0 else R0
        vir, kin = _pair_virial(s, run.config, hydrate)
        core, far = dist < inner * R, dist > outer * R
        a_in, a_out = math.pi * (inner * R) ** 2, lx * ly - math.pi * (outer * R) ** 2
        p_out = float(np.sum(kin[far] + vir[far])) / (2 * a_out) if a_out > 0 else 0.0
        dps.append(float(np.sum(kin[core] + vir[core])) / (2 * a_in) - p_out)
        radii.append(R)
        phis.append(phi)
        rdisks.append(R0)
    dp, dp_se = _series_mean_se(dps)
    R = float(np.mean(radii))
    last = chosen[-1].particles
    return {"run": str(run.path), "R": R, "R_over_r": R / float(np.mean(last["radius"])), "dp": dp,
            "dp_se": dp_se, "gamma_input": gamma_input(run.config, hydrate), "gamma_eff": dp * R,
            "gamma_eff_se": dp_se * R, "R_disks": float(np.mean(rdisks)), "phi_core": float(np.mean(phis)),
            "n_disks": int(len(last["radius"])), "n_snapshots": len(chosen), "from_step": chosen[0].step}


def _longest_run(xs, L, gap):
    """The longest extent along a periodic axis of length L covered by the
    sorted positions xs without a gap wider than ``gap``."""
    gaps = np.diff(np.concatenate([xs, [xs[0] + L]]))
    cut = np.flatnonzero(gaps > gap)
    if cut.size == 0:
        return L
    ends = np.concatenate([cut, [cut[0] + xs.size]])
    xx = np.concatenate([xs, xs + L])
    return max(float(xx[ends[k + 1]] - xx[ends[k] + 1]) for k in range(cut.size))


def slit(run, hydrate="hydrate", from_step=None, floor="floor", roof="roof"):
    """A hydrate bridge between two flat walls w apart, periodic along them
    (``configs/paper/laplace_slit.ini``): ``force``, the walls' mean normal
    force (the log's ``wall_NAME_fy``, every row from ``from_step``, with
    its blocked error), and ``length``, the bridge's length at mid-height
    (the periodic x-extent of its disks within w/4 of the middle, the
    longest run without a gap of four mean radii: its vapour left out;
    averaged over the snapshots). A capillary liquid of tension gamma that
    keeps a film delta from the walls ends in two menisci of radius
    R = w/2 - delta and presses the walls with gamma / R along its flat
    part; bridges of two lengths give that pressure without the ends, and
    of two widths gamma and delta (:func:`slit_fit`). ``p_no_film`` is
    force / (length - w), the pressure were the menisci half circles across
    the whole slit."""
    run = pore._run(run)
    cfg = run.config
    if f"wall.{floor}" not in cfg or f"wall.{roof}" not in cfg:
        raise ValueError(f"{run.path}: no [wall.{floor}] and [wall.{roof}]: laplace-slit needs the walls of "
                         f"configs/paper/laplace_slit.ini")
    y0 = float(cfg[f"wall.{floor}"]["y1"])
    w = abs(float(cfg[f"wall.{roof}"]["y1"]) - y0)
    chosen = _window(run, from_step)
    e = run.energy
    for name in (floor, roof):
        if e is None or f"wall_{name}_fy" not in e.dtype.names:
            raise ValueError(f"{run.path}: no log column wall_{name}_fy: laplace-slit needs the walls "
                             f"'{floor}' and '{roof}' of configs/paper/laplace_slit.ini")
    rows = e["step"] >= chosen[0].step
    force = 0.5 * (np.abs(e[f"wall_{roof}_fy"][rows]) + np.abs(e[f"wall_{floor}_fy"][rows]))
    force_mean, force_se = _series_mean_se(force)
    lengths, radii = [], []
    for s in chosen:
        p, box = s.particles, s.box
        hyd = p["material"] == s.materials["name"].index(hydrate)
        x, y, r = p["x"][hyd], p["y"][hyd], p["radius"][hyd]
        rbar = float(np.mean(r))
        radii.append(rbar)
        xs = np.sort((x[np.abs(y - y0 - w / 2) < w / 4] - box.xmin) % (box.xmax - box.xmin))
        if xs.size >= 2:
            lengths.append(_longest_run(xs, box.xmax - box.xmin, 4 * rbar))
    if not lengths:
        raise ValueError(f"{run.path}: no hydrate in the middle of the slit: no bridge")
    length, length_se = _mean_se(lengths)
    flat = length - w
    return {"run": str(run.path), "w": w, "force": force_mean, "force_se": force_se, "length": length,
            "length_se": length_se, "p_no_film": force_mean / flat if flat > 0 else math.nan,
            "hydrate_radius": float(np.mean(radii)), "gamma_input": gamma_input(cfg, hydrate),
            "n_snapshots": len(chosen), "from_step": chosen[0].step}


def slit_fit(results):
    """The pressure of the bridges of :func:`slit`, from their length: at
    each width w with two lengths or more, the slope p of force = p length
    + c (least squares weighted by the forces' errors), the pressure of the
    flat part against the walls, the menisci at the ends taken out (they
    add the same to every length); ``p_half_w = p w / 2``, the tension a
    liquid whose menisci span the whole slit would need; and across two
    widths or more the gamma and delta of p = gamma / (w/2 - delta), delta
    the film the liquid keeps from the walls:
    ``{"widths": [{"w", "p", "p_se", "p_half_w", "n"}], "gamma", "gamma_se", "delta", "delta_se"}``
    (the last four NaN with fewer than two widths)."""
    from scipy.optimize import curve_fit

    by = {}
    for t in results:
        by.setdefault(t["w"], []).append(t)
    widths = []
    for w, ts in sorted(by.items()):
        L = np.array([t["length"] for t in ts])
        F = np.array([t["force"] for t in ts])
        se = np.array([t["force_se"] for t in ts])
        if len(ts) < 2 or np.ptp(L) <= 0:
            continue
        wt = 1.0 / np.maximum(se, 1e-300) ** 2
        A = np.column_stack([L, np.ones_like(L)])
        cov = np.linalg.inv(A.T @ (A * wt[:, None]))
        slope = float((cov @ (A.T @ (wt * F)))[0])
        widths.append({"w": float(w), "p": slope, "p_se": float(math.sqrt(cov[0, 0])),
                       "p_half_w": slope * w / 2, "n": len(ts)})
    if not widths:
        raise ValueError("slit_fit needs bridges of two lengths or more at one width")
    out = {"widths": widths, "gamma": math.nan, "gamma_se": math.nan, "delta": math.nan, "delta_se": math.nan}
    if len(widths) >= 2:
        w = np.array([x["w"] for x in widths])
        p = np.array([x["p"] for x in widths])
        pse = np.array([x["p_se"] for x in widths])

        def law(w, gamma, delta):
            return gamma / (w / 2 - delta)

        opt, cov = curve_fit(law, w, p, p0=[float(np.mean(p * w / 2)), 0.0], sigma=pse, absolute_sigma=True)
        out.update(gamma=float(opt[0]), gamma_se=float(math.sqrt(cov[0, 0])), delta=float(opt[1]),
                   delta_se=float(math.sqrt(cov[1, 1])))
    return out


def _periodic_mean(v, lo, hi, periodic):
    if not periodic:
        return float(np.mean(v))
    L = hi - lo
    a = 2 * math.pi * (v - lo) / L
    return lo + L * (math.atan2(float(np.mean(np.sin(a))), float(np.mean(np.cos(a)))) % (2 * math.pi)) / (2 * math.pi)


def _kasa_circle(x, y):
    """The circle through the points (x, y) by least squares on
    x^2 + y^2 + D x + E y + F = 0 (Kasa): centre and radius."""
    A = np.column_stack([x, y, np.ones_like(x)])
    rhs = -(x * x + y * y)
    (D, E, F), *_ = np.linalg.lstsq(A, rhs, rcond=None)
    cx, cy = -D / 2, -E / 2
    return float(cx), float(cy), float(math.sqrt(max(cx * cx + cy * cy - F, 0.0)))


def _drop(p, h, reach=1.25):
    """The indices (into p) of the largest cluster of the disks h: disks
    within ``reach`` times their contact distance of each other, joined,
    as the capillary rule's condensed phase (docs/model.md §13.1)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    idx = np.flatnonzero(h)
    x, y, r = p["x"][idx], p["y"][idx], p["radius"][idx]
    tree = cKDTree(np.column_stack([x, y]))
    pairs = tree.query_pairs(2 * reach * float(r.max()), output_type="ndarray")
    if len(pairs):
        d = np.hypot(x[pairs[:, 0]] - x[pairs[:, 1]], y[pairs[:, 0]] - y[pairs[:, 1]])
        pairs = pairs[d < reach * (r[pairs[:, 0]] + r[pairs[:, 1]])]
    n = len(idx)
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n)) if len(pairs) else \
        coo_matrix((n, n))
    _, label = connected_components(g, directed=False)
    big = np.argmax(np.bincount(label))
    return idx[label == big]


def _lens(r1, r2, d):
    """The area of the intersection of two disks of radii r1, r2 whose
    centres are d apart."""
    if d >= r1 + r2:
        return 0.0
    if d <= abs(r1 - r2):
        return math.pi * min(r1, r2) ** 2
    a1 = math.acos(max(-1.0, min(1.0, (d * d + r1 * r1 - r2 * r2) / (2 * d * r1))))
    a2 = math.acos(max(-1.0, min(1.0, (d * d + r2 * r2 - r1 * r1) / (2 * d * r2))))
    return r1 * r1 * (a1 - math.sin(2 * a1) / 2) + r2 * r2 * (a2 - math.sin(2 * a2) / 2)


def drop_angle(snap, hydrate="hydrate", bins=72, exclude=None):
    """The contact angle of a hydrate drop on a grain at one snapshot
    (``configs/paper/contact_angle.ini``, docs/model.md §5).

    The drop is the largest cluster of hydrate disks (:func:`_drop`), the
    grain the non-hydrate disk nearest it. The face's centre F: a circle
    fitted (Kasa) to the drop's outermost disk centre in each of ``bins``
    angular bins about the drop's centroid, leaving out the bins whose ray
    meets the grain within ``exclude`` (default: four of the largest disk
    radii) beyond that disk, the contact. The face's radius rho: the
    circle about F whose part outside the grain holds the drop's phase,
    its disks' area over their own area fraction phi (measured two of the
    largest radii inside the face and off the grain): the equimolar
    face. The angle the circle meets the grain with, inside the liquid:
    cos theta = (R^2 + rho^2 - D^2) / (2 R rho), D = |F - G|, held at
    180 degrees when the circles do not meet (a drop on a film of its
    vapour). A cap of lattice disks 100 times smaller than the grain reads
    within 4 degrees from 90 to 180 degrees; below 90 its free face is
    short and the centre's fit poor (60 reads 68). Returns a dict of
    theta_deg, cos_theta, rho, the grain's R, the smallest gap between the drop's disks and the grain (``gap``,
    negative an overlap), phi and the drop's disks."""
    p, box = snap.particles, snap.box
    if box.periodic_x or box.periodic_y:
        raise ValueError("contact-angle needs a box without periodic sides (configs/paper/contact_angle.ini)")
    names = snap.materials["name"]
    if hydrate not in names:
        raise ValueError(f"no material '{hydrate}' in the snapshot")
    h = p["material"] == names.index(hydrate)
    if np.count_nonzero(h) < 10 or np.all(h):
        raise ValueError(f"step {snap.step}: contact-angle needs a drop of at least 10 {hydrate} disks and a grain")
    drop = _drop(p, h)
    x, y, r = p["x"][drop], p["y"][drop], p["radius"][drop]
    a = math.pi * r * r
    cx, cy = float(np.sum(a * x) / np.sum(a)), float(np.sum(a * y) / np.sum(a))
    g = np.flatnonzero(~h)
    k = g[np.argmin(np.hypot(p["x"][g] - cx, p["y"][g] - cy) - p["radius"][g])]
    gx, gy, R = float(p["x"][k]), float(p["y"][k]), float(p["radius"][k])
    rmax = float(r.max())
    # the outermost disk of each bin about the centroid
    ang = np.arctan2(y - cy, x - cx)
    dist = np.hypot(x - cx, y - cy)
    width = 2 * math.pi / bins
    which = np.minimum(((ang + math.pi) / width).astype(int), bins - 1)
    far = np.full(bins, -1.0)
    np.maximum.at(far, which, dist)
    mid = -math.pi + (np.arange(bins) + 0.5) * width
    ux, uy = np.cos(mid), np.sin(mid)
    # where each bin's ray from the centroid first meets the grain, inf where it does not
    ox, oy = cx - gx, cy - gy
    b = ux * ox + uy * oy
    c = ox * ox + oy * oy - R * R
    disc = b * b - c
    t_hit = np.where(disc >= 0, -b - np.sqrt(np.maximum(disc, 0)), np.inf)
    t_hit = np.where(t_hit > 0, t_hit, np.inf) if c > 0 else np.zeros(bins)
    margin = exclude if exclude is not None else 4 * rmax
    free = (far > 0) & (t_hit > far + margin)
    if np.count_nonzero(free) < bins // 4:
        raise ValueError(f"step {snap.step}: fewer than a quarter of the drop's face is free of the grain")
    # the face's centre from the outermost centres; their circle lies inside the face by about a radius
    sel = np.flatnonzero(free)
    px = np.array([x[(which == q)][np.argmax(dist[which == q])] for q in sel])
    py = np.array([y[(which == q)][np.argmax(dist[which == q])] for q in sel])
    fx, fy, rho_c = _kasa_circle(px, py)
    D = math.hypot(fx - gx, fy - gy)
    # the drop's own area fraction, inside the face and off the grain
    m = 2 * rmax
    inner = max(rho_c - m, 0.0)
    inside = (np.hypot(x - fx, y - fy) < inner) & (np.hypot(x - gx, y - gy) > R + m)
    region = math.pi * inner * inner - _lens(inner, R + m, D)
    if np.count_nonzero(inside) < 3 or region <= 0:
        raise ValueError(f"step {snap.step}: the drop is too thin to measure its own area fraction")
    phi = float(np.sum(a[inside])) / region
    want = float(np.sum(a)) / phi
    lo, hi = 0.0, rho_c + 10 * rmax
    while math.pi * hi * hi - _lens(hi, R, D) < want:
        hi *= 2
    for _ in range(80):
        mid_r = 0.5 * (lo + hi)
        if math.pi * mid_r * mid_r - _lens(mid_r, R, D) < want:
            lo = mid_r
        else:
            hi = mid_r
    rho = 0.5 * (lo + hi)
    cos_t = (R * R + rho * rho - D * D) / (2 * R * rho)
    cos_t = min(1.0, max(-1.0, cos_t))
    gap = float(np.min(np.hypot(x - gx, y - gy) - R - r))
    return {"theta_deg": math.degrees(math.acos(cos_t)), "cos_theta": cos_t, "rho": rho, "R": R, "gap": gap,
            "grain_material": names[p["material"][k]],
            "gap_over_r": gap / float(np.mean(r)), "n_drop": int(len(drop)), "phi": phi,
            "free_bins": int(np.count_nonzero(free))}


def contact_angle(run, hydrate="hydrate", from_step=None, bins=72, exclude=None):
    """The contact angle of ``configs/paper/contact_angle.ini``'s drop on
    its grain (:func:`drop_angle`) over the snapshots from ``from_step``
    on (default: the last third): the mean of cos theta with its blocked
    error, theta from it, the drop's radius, and the gap between the drop
    and the grain. The adhesion of the pair, when it has one, is reported
    beside it (``adhesion``, ``adhesion_range``) with the liquid's input
    gamma."""
    run = pore._run(run)
    chosen = _window(run, from_step)
    rows = [drop_angle(s, hydrate, bins, exclude) for s in chosen]
    cos_m, cos_se = _series_mean_se([t["cos_theta"] for t in rows])
    gap_m, gap_se = _series_mean_se([t["gap"] for t in rows])
    theta = math.degrees(math.acos(min(1.0, max(-1.0, cos_m))))
    # the error of theta from that of cos theta (d theta = d cos / sin theta)
    sin_t = math.sqrt(max(1e-12, 1 - cos_m * cos_m))
    adh = adhesion_params(run.config, rows[-1]["grain_material"], hydrate)
    return {"run": str(run.path), "theta_deg": theta, "theta_se_deg": math.degrees(cos_se / sin_t),
            "cos_theta": cos_m, "cos_theta_se": cos_se, "rho": float(np.mean([t["rho"] for t in rows])),
            "R_grain": rows[-1]["R"], "gap": gap_m, "gap_se": gap_se,
            "gap_over_r": float(np.mean([t["gap_over_r"] for t in rows])),
            "n_drop": int(np.mean([t["n_drop"] for t in rows])), "phi": float(np.mean([t["phi"] for t in rows])),
            "adhesion": adh[0] if adh else 0.0, "adhesion_range": adh[1] if adh else None,
            "gamma_input": gamma_input(run.config, hydrate), "n_snapshots": len(chosen),
            "from_step": chosen[0].step}
