"""The pressure tensor of energy.csv against physics (docs/model.md,
"Pressure tensor").

    P_ab = (sum_i m_i v_ia v_ib + sum_pairs r_ij,a F_ij,b) / A

over the box area A, free particles in the kinetic part, r_ij = x_i - x_j
(minimum image), F_ij the whole force on i from j; walls add nothing.

- an ideal gas (disks under `law = none`, a Langevin bath): every logged
  p_xx, p_yy, p_xy is sum m v_a v_b / A of the snapshot's velocities to
  rounding, and over time p = N kT / A, p_xx = p_yy and p_xy = 0 within
  their statistical errors;
- static hexagonal crystals of Mie disks in a periodic box, stretched in x
  and compressed in y, or sheared, with random velocities, at step 0: the
  kinetic part plus an independent numpy sum over all pairs (the law of docs/model.md §2
  in its A, B form, the overlap spring, the cutoff, minimum images) to
  1e-10 relative; a polydisperse Mie system (size classes) the same, on 1
  and 2 threads, which agree to rounding (and 2 threads twice to the bit);
- frictional, damped grains in an overlapping cluster: at step 0 the
  contact law (normal spring and damping) summed in numpy, and at later
  steps, when the shear forces act, the identity sum_pairs r_ij F_ij =
  sum_i x_i F_i of a cluster that does not reach across a periodic edge,
  with the snapshot's forces;
- walls add nothing: rows of grains at rest between two walls give
  A p_xx = (x_R - x_L - 2 d) H sigma_x with the walls' logged stress.
"""
import sys
from pathlib import Path

import numpy as np
import pytest

from dem2d_analysis import io

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_forces_bruteforce import min_image, snapshot_particles  # noqa: E402

TOL = 1e-10
DENSITY = 1000.0
TENSOR = ("p_xx", "p_yy", "p_xy")


def run_case(run_dem2d, tmp_path, name, sections, particles=None, *sets):
    """Write and run one case into tmp_path/name; returns (energy rows, snapshots)."""
    if particles is not None:
        io.write_particles_csv(tmp_path / f"{name}.csv", **particles)
        sections = dict(sections, particles=dict(file=f"{name}.csv"))
    io.write_config(tmp_path / f"{name}.ini", sections)
    res = run_dem2d([f"{name}.ini", "-o", name, "--quiet", *sets], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return io.read_energy(tmp_path / name), io.list_snapshots(tmp_path / name)


def box(domain):
    lx, ly = domain["xmax"] - domain["xmin"], domain["ymax"] - domain["ymin"]
    return lx, ly, lx * ly


def kinetic_tensor(m, vx, vy):
    """sum m v_a v_b [J] as (xx, yy, xy)."""
    return np.array([np.sum(m * vx * vx), np.sum(m * vy * vy), np.sum(m * vx * vy)])


def rel_err(got, want):
    """The largest component error over the largest component [1]."""
    return np.max(np.abs(np.asarray(got) - want)) / np.max(np.abs(want))


def row_tensor(row):
    return np.array([row[k] for k in TENSOR])


# ----------------------------------------------------------------- ideal gas

GAS_DOMAIN = dict(xmin=0.0, xmax=200.0, ymin=0.0, ymax=200.0, periodic_x=True, periodic_y=True)
GAS_N, GAS_KT = 800, 0.01


def test_ideal_gas_is_its_kinetic_tensor_and_n_kt_over_a(run_dem2d, tmp_path):
    sections = {
        "run": dict(steps=3000, dt=0.05, seed=7),
        "domain": GAS_DOMAIN,
        "material.ghost": dict(density=DENSITY, attraction=False, kn=1.0),
        "pair.ghost.ghost": dict(law="none"),
        "particles.gas": dict(generator="random", material="ghost", radius_min=0.4, radius_max=0.6,
                              count=GAS_N, kinetic_energy=GAS_KT),
        "thermostat.bath": dict(method="langevin", kinetic_energy=GAS_KT, damping=0.5, remove_drift=False),
        "output": dict(log_every=10, snapshot_every=500),
    }
    e, snaps = run_case(run_dem2d, tmp_path, "gas", sections)
    _, _, area = box(GAS_DOMAIN)
    # each snapshot's step: the row is sum m v_a v_b / A of its velocities, to rounding
    worst = 0.0
    for path in snaps:
        s = io.read_snapshot(path)
        p = s.particles
        m = DENSITY * np.pi * p["radius"] ** 2
        want = kinetic_tensor(m, p["vx"], p["vy"]) / area
        row = e[e["step"] == s.step][0]
        got = row_tensor(row)
        err = np.abs(got - want) / want[:2].mean()
        worst = max(worst, err.max())
        assert err.max() < 1e-13, (s.step, got, want)
        # consistent with `kinetic`: p_xx + p_yy = 2 (kinetic - rotation) / A
        rot = 0.25 * np.sum(m * p["radius"] ** 2 * p["omega"] ** 2)
        assert abs((got[0] + got[1]) * area / 2 - (row["kinetic"] - rot)) < 1e-12 * row["kinetic"]
    print(f"ideal gas: kinetic tensor at {len(snaps)} snapshots, worst error {worst:.2e} of p")

    # over time: relaxed after 10 / damping = 20 s = 400 steps; rows every 0.5 s, the kinetic
    # energy correlated over 1 / (2 damping) = 1 s, counted as 2 s (test_thermostat.py)
    late = e[e["step"] >= 1000]
    n_eff = len(late) * 0.5 / 2.0
    p_ideal = GAS_N * GAS_KT / area
    # per row: sum of 2N squares of Gaussians, sd of sum m vx^2 = kT sqrt(2N); of sum m vx vy: kT sqrt(N)
    sd_p = GAS_KT * np.sqrt(GAS_N) / area / np.sqrt(n_eff)            # (p_xx + p_yy) / 2
    sd_diag = GAS_KT * np.sqrt(2 * GAS_N) / area / np.sqrt(n_eff)     # p_xx or p_yy
    sd_xy = GAS_KT * np.sqrt(GAS_N) / area / np.sqrt(n_eff)
    p_mean = 0.5 * (late["p_xx"] + late["p_yy"]).mean()
    print(f"ideal gas: <p> / (N kT / A) = {p_mean / p_ideal:.4f} (sd {sd_p / p_ideal:.4f}); "
          f"<p_xx - p_yy> = {(late['p_xx'] - late['p_yy']).mean() / (np.sqrt(2) * sd_diag):.2f} sd, "
          f"<p_xy> = {late['p_xy'].mean() / sd_xy:.2f} sd")
    assert abs(p_mean - p_ideal) < 4 * sd_p, (p_mean, p_ideal, sd_p)
    assert abs((late["p_xx"] - late["p_yy"]).mean()) < 4 * np.sqrt(2) * sd_diag
    assert abs(late["p_xy"].mean()) < 4 * sd_xy
    # the statistics test something: one row's p is off by about its own sd
    assert np.std(0.5 * (late["p_xx"] + late["p_yy"])) > 0.5 * GAS_KT * np.sqrt(GAS_N) / area


# ------------------------------------------------------------ Mie, by pairs

MIE = dict(density=DENSITY, gamma=0.078, correction=0.8, cutoff_factor=6.0, stiffness_factor=4.0)


def mie_pair_force(r, sigma, g, stiffness_factor, cutoff_factor):
    """Repulsive-positive pair force [N] from docs/model.md §2 in the A, B form:
    w = -A r^-6 + B r^-7, A = 7 g sigma^7, B = 6 A sigma / 7; beyond sigma
    F = -dw/dr = -(6 A r^-7 - 7 B r^-8); under overlap k_rep (sigma - r),
    k_rep = stiffness_factor * 42 g / sigma; zero from cutoff_factor sigma on."""
    a = 7.0 * g * sigma**7
    b = 6.0 * a * sigma / 7.0
    rr = np.where(r > 0, r, 1.0)
    attract = -(6.0 * a * rr**-7 - 7.0 * b * rr**-8)
    spring = stiffness_factor * 42.0 * g / sigma * (sigma - r)
    return np.where(r >= cutoff_factor * sigma, 0.0, np.where(r < sigma, spring, attract))


def mie_virial(x, y, radius, domain, mat=MIE):
    """sum over pairs of r_ij,a F_ij,b [J] as (xx, yy, xy), numpy over all pairs."""
    lx, ly, _ = box(domain)
    dx = min_image(x[:, None] - x[None, :], lx, domain["periodic_x"])
    dy = min_image(y[:, None] - y[None, :], ly, domain["periodic_y"])
    r = np.hypot(dx, dy)
    sigma = radius[:, None] + radius[None, :]
    other = ~np.eye(len(x), dtype=bool)
    g = mat["gamma"] * mat["correction"]
    f = mie_pair_force(np.where(other, r, 1.0), sigma, g, mat["stiffness_factor"], mat["cutoff_factor"]) * other
    f_over_r = np.divide(f, r, out=np.zeros_like(f), where=other)
    # each pair twice over (i, j) and (j, i): the same term
    return 0.5 * np.array([np.sum(f_over_r * dx * dx), np.sum(f_over_r * dy * dy), np.sum(f_over_r * dx * dy)])


def hex_crystal(nx, ny, a, ex=0.0, ey=0.0, shear_rows=0):
    """A hexagonal crystal of nx x ny sites (ny even), spacing a, in its
    periodic box, deformed by x' = (1 + ex) x + s y, y' = (1 + ey) y; the
    shear s moves the top edge by shear_rows lattice spacings, so the
    deformed crystal is periodic in the same box. Returns x, y, domain."""
    h = a * np.sqrt(3.0) / 2.0
    j, i = np.divmod(np.arange(nx * ny), nx)
    x0, y0 = (i + 0.5 * (j % 2)) * a, j * h
    lx, ly = (1 + ex) * nx * a, (1 + ey) * ny * h
    s = shear_rows * (1 + ex) * a / (ny * h)
    x = np.mod((1 + ex) * x0 + s * y0, lx)
    y = (1 + ey) * y0
    return x, y, dict(xmin=0.0, xmax=lx, ymin=0.0, ymax=ly, periodic_x=True, periodic_y=True)


def static_sections(domain, threads=1, mat=MIE):
    return {"run": dict(steps=0, dt=0.1, seed=1, threads=threads), "domain": domain,
            "material.fluid": mat, "output": dict(log_every=1, snapshot_every=0)}


def check_static(e, x, y, radius, vx, vy, domain, label):
    """Step 0's tensor against the kinetic part and the numpy pair sum."""
    _, _, area = box(domain)
    m = DENSITY * np.pi * radius**2
    kin = kinetic_tensor(m, vx, vy)
    vir = mie_virial(x, y, radius, domain)
    want = (kin + vir) / area
    got = row_tensor(e[0])
    err = rel_err(got, want)
    print(f"{label}: p = {got} Pa, numpy {want}, relative error {err:.2e} (virial / kinetic {np.abs(vir).max() / np.abs(kin).max():.1f})")
    assert e["step"][0] == 0 and err < TOL, (got, want, err)
    return got, vir


CRYSTALS = {   # name: (ex, ey, shear rows)
    "stretched_x_compressed_y": (0.01, -0.01, 0),
    "sheared": (0.0, 0.0, 1),
}


@pytest.mark.parametrize("case", sorted(CRYSTALS))
def test_static_crystal_against_pair_sum(case, run_dem2d, tmp_path):
    ex, ey, rows = CRYSTALS[case]
    # disks of diameter 1 touching at spacing 1: the strain overlaps some neighbours and pulls others apart
    x, y, domain = hex_crystal(24, 28, 1.0, ex, ey, rows)
    n = len(x)
    rng = np.random.default_rng(11)
    vx, vy = rng.normal(0.0, 0.005, (2, n))
    radius = np.full(n, 0.5)
    part = dict(x=x, y=y, radius=radius, material=["fluid"] * n, vx=vx, vy=vy)
    e, _ = run_case(run_dem2d, tmp_path, case, static_sections(domain), part)
    got, vir = check_static(e, x, y, radius, vx, vy, domain, case)
    if rows:
        # simple shear x += s y: the bonds along (1, 1) stretch and pull, those along (-1, 1) shorten
        # and push; both give r_x F_y < 0: the crystal resists with P_xy < 0
        assert vir[2] < -0.1 * abs(vir[0]), vir
    else:
        # the pairs squeezed along y push, those pulled apart along x pull: p_yy > p_xx (both are
        # negative, the attraction of the neighbours out to the cutoff outweighs the overlap)
        assert vir[1] > vir[0], vir
        assert abs(vir[2]) < 1e-9 * abs(vir[1])  # mirror symmetric


def polydisperse(rng, n_big=60, n_small=1500):
    """Disks of radii 0.5 and 0.05 (ratio 10: size classes), none closer than 0.9 sigma."""
    domain = dict(xmin=0.0, xmax=25.0, ymin=0.0, ymax=25.0, periodic_x=True, periodic_y=True)
    lx, ly, _ = box(domain)
    radius = np.concatenate([np.full(n_big, 0.5), np.full(n_small, 0.05)])
    x, y = np.empty(len(radius)), np.empty(len(radius))
    k = 0
    while k < len(radius):
        cx, cy = rng.uniform(0, lx), rng.uniform(0, ly)
        d = np.hypot(min_image(cx - x[:k], lx, True), min_image(cy - y[:k], ly, True))
        if np.all(d >= 0.9 * (radius[k] + radius[:k])):
            x[k], y[k] = cx, cy
            k += 1
    return x, y, radius, domain


def test_size_classes_on_one_and_two_threads(run_dem2d, tmp_path):
    """Size classes: thread t runs block t into its own buffers and its own
    totals, added in thread order. 1 and 2 threads agree with numpy and with
    each other to rounding; 2 threads twice give the same bits."""
    rng = np.random.default_rng(5)
    x, y, radius, domain = polydisperse(rng)
    n = len(x)
    vx, vy = rng.normal(0.0, 0.002, (2, n))
    part = dict(x=x, y=y, radius=radius, material=["fluid"] * n, vx=vx, vy=vy)
    mat = dict(MIE, cutoff_factor=3.0)
    got = {}
    for name, threads in (("t1", 1), ("t2", 2), ("t2_again", 2)):
        sections = dict(static_sections(domain, threads, mat), run=dict(steps=20, dt=0.05, seed=1, threads=threads))
        sections["output"] = dict(log_every=10, snapshot_every=0)
        e, _ = run_case(run_dem2d, tmp_path, name, sections, part)
        got[name] = e
    m = DENSITY * np.pi * radius**2
    _, _, area = box(domain)
    want = (kinetic_tensor(m, vx, vy) + mie_virial(x, y, radius, domain, mat)) / area
    for name in ("t1", "t2"):
        err = rel_err(row_tensor(got[name][0]), want)
        print(f"size classes, {name}: step 0 relative error {err:.2e} against numpy")
        assert err < TOL, (name, err)
    d12 = rel_err(row_tensor(got["t2"][0]), row_tensor(got["t1"][0]))
    print(f"size classes: 2 threads against 1 at step 0, relative {d12:.2e}")
    assert d12 < 1e-13
    for k in TENSOR:
        np.testing.assert_array_equal(got["t2"][k], got["t2_again"][k], err_msg=k)


# ------------------------------------------------------------------ grains

GRAIN = dict(density=2650.0, attraction=False, kn=1.0e5, ks=5.0e4, friction=0.3, normal_damping=0.2)
GRAIN_DOMAIN = dict(xmin=-20.0, xmax=20.0, ymin=-20.0, ymax=20.0, periodic_x=True, periodic_y=True)


def grain_cluster(rng, spread=4.0, a=0.97):
    """Grains of radius 0.45-0.55 on a jittered hexagonal lattice of
    spacing a within `spread` of the origin: most neighbours overlap, by up
    to 15 % of sigma; moving and spinning."""
    x, y, _ = hex_crystal(20, 20, a)
    x, y = x - 10 * a, y - 10 * a * np.sqrt(3) / 2
    keep = np.hypot(x, y) < spread
    n = np.count_nonzero(keep)
    x, y = x[keep] + rng.uniform(-0.02, 0.02, n), y[keep] + rng.uniform(-0.02, 0.02, n)
    radius = rng.uniform(0.45, 0.55, n)
    vx, vy = rng.normal(0.0, 0.05, (2, n))
    omega = rng.normal(0.0, 0.2, n)
    return dict(x=x, y=y, radius=radius, material=["grain"] * n, vx=vx, vy=vy, omega=omega)


def contact_virial_at_rest_history(p):
    """The contact law (docs/model.md §4) with no shear history yet: F_ij = (kn overlap - c vn) n,
    kn = kn1 kn2 / (kn1 + kn2), c = 2 beta sqrt(m_eff kn); sum over pairs r_ij,a F_ij,b."""
    x, y, rad, vx, vy = (np.asarray(p[k]) for k in ("x", "y", "radius", "vx", "vy"))
    m = GRAIN["density"] * np.pi * rad**2
    dx, dy = x[:, None] - x[None, :], y[:, None] - y[None, :]
    r = np.hypot(dx, dy)
    overlap = rad[:, None] + rad[None, :] - r
    touch = (overlap > 0) & ~np.eye(len(x), dtype=bool)
    r = np.where(touch, r, 1.0)
    nx, ny = dx / r, dy / r
    vn = (vx[:, None] - vx[None, :]) * nx + (vy[:, None] - vy[None, :]) * ny
    kn = GRAIN["kn"] / 2.0
    c = 2.0 * GRAIN["normal_damping"] * np.sqrt(m[:, None] * m[None, :] / (m[:, None] + m[None, :]) * kn)
    fn = np.where(touch, kn * overlap - c * vn, 0.0)
    fx, fy = fn * nx, fn * ny
    return 0.5 * np.array([np.sum(dx * fx), np.sum(dy * fy), np.sum(dx * fy)]), np.count_nonzero(touch) // 2


def test_grain_contacts_normal_damping_and_shear(run_dem2d, tmp_path):
    rng = np.random.default_rng(3)
    p = grain_cluster(rng)
    sections = {
        "run": dict(steps=60, dt=0.004, seed=1),
        "domain": GRAIN_DOMAIN,
        "material.grain": GRAIN,
        "output": dict(log_every=20, snapshot_every=20),
    }
    e, snaps = run_case(run_dem2d, tmp_path, "grains", sections, p)
    _, _, area = box(GRAIN_DOMAIN)
    m = GRAIN["density"] * np.pi * np.asarray(p["radius"]) ** 2

    # step 0: no shear history yet; the normal spring and its damping, by pairs
    vir, n_contacts = contact_virial_at_rest_history(p)
    assert n_contacts >= 100, n_contacts
    want = (kinetic_tensor(m, p["vx"], p["vy"]) + vir) / area
    err = rel_err(row_tensor(e[0]), want)
    print(f"grains, step 0: {n_contacts} contacts, relative error {err:.2e} against the contact law")
    assert err < TOL, (row_tensor(e[0]), want)

    # later steps: shear forces act; sum_pairs r_ij F_ij = sum_i x_i F_i (Newton's third law) as long
    # as no contact reaches across a periodic edge, with F_i the snapshot's force (contacts and damping)
    assert [io.snapshot_step(s) for s in snaps] == [0, 20, 40, 60]
    for path in snaps[1:]:
        s = snapshot_particles(io.read_snapshot(path))
        assert np.max(np.hypot(s["x"], s["y"])) < 10.0
        row = e[e["step"] == io.snapshot_step(path)][0]
        ms = GRAIN["density"] * np.pi * s["radius"] ** 2
        vir = np.array([np.sum(s["x"] * s["fx"]), np.sum(s["y"] * s["fy"]), np.sum(s["x"] * s["fy"])])
        want = (kinetic_tensor(ms, s["vx"], s["vy"]) + vir) / area
        err = rel_err(row_tensor(row), want)
        # the shear forces make the pair sum asymmetric: r_x F_y and r_y F_x differ
        asym = abs(np.sum(s["x"] * s["fy"]) - np.sum(s["y"] * s["fx"])) / np.abs(vir).max()
        print(f"grains, step {row['step']}: relative error {err:.2e} against sum x_i F_i; "
              f"shear energy {row['shear']:.3g} J, |W_xy - W_yx| / |W| = {asym:.2e}")
        assert err < TOL, (row["step"], row_tensor(row), want)
        assert row["shear"] > 0 and asym > 1e-4


# ------------------------------------------------------------------- walls

def test_walls_add_nothing_and_a_static_pack_matches_their_stress(run_dem2d, tmp_path):
    """Rows of grains at rest between two walls, each contact (pair and
    wall) overlapping by delta: every free disk's force balances. The walls
    add nothing to the tensor, and the static identity of docs/model.md
    holds: A p_xx = (x_R - x_L - 2 d) H sigma_x, d = r - delta the distance
    from a touching disk's centre to the wall, sigma_x the walls' stress."""
    r, delta, n_row, rows, kn = 0.5, 0.01, 10, 5, 1.0e5
    d = r - delta
    x_l, x_r = 0.0, 2 * d + (n_row - 1) * (2 * r - delta)
    y_lo, y_hi = -1.0, 11.0                    # the walls' ends: length H = 12
    domain = dict(xmin=-5.0, xmax=15.0, ymin=-5.0, ymax=15.0, periodic_x=True, periodic_y=True)
    x = np.tile(x_l + d + np.arange(n_row) * (2 * r - delta), rows)
    y = np.repeat(1.0 + 2.0 * np.arange(rows), n_row)     # rows 2 m apart: they do not touch
    n = len(x)
    part = dict(x=x, y=y, radius=np.full(n, r), material=["grain"] * n)
    wall = dict(kn=kn)   # in series with the disk's kn, as two disks: the same force at the same overlap
    sections = {
        "run": dict(steps=0, dt=0.001, seed=1),
        "domain": domain,
        "material.grain": dict(GRAIN, kn=kn),
        # normals into the pack: to the left of the way from end 1 to end 2
        "wall.left": dict(wall, x1=x_l, y1=y_hi, x2=x_l, y2=y_lo),
        "wall.right": dict(wall, x1=x_r, y1=y_lo, x2=x_r, y2=y_hi),
        "output": dict(log_every=1, snapshot_every=0),
    }
    e, snaps = run_case(run_dem2d, tmp_path, "walls", sections, part)
    row = e[0]
    f = kn / 2 * delta                          # each contact's force
    s = snapshot_particles(io.read_snapshot(snaps[0]))
    assert np.abs(np.hypot(s["fx"], s["fy"])).max() < 1e-12 * f, "the pack should be at rest in balance"
    _, _, area = box(domain)
    height = y_hi - y_lo
    sigma_l, sigma_r = row["wall_left_stress"], row["wall_right_stress"]
    np.testing.assert_allclose([sigma_l, sigma_r], rows * f / height, rtol=1e-12)
    # the pairs alone: rows * (n_row - 1) contacts of length 2 r - delta pushing with f
    want = rows * (n_row - 1) * (2 * r - delta) * f / area
    err_pairs = abs(row["p_xx"] - want) / want
    err_walls = abs(row["p_xx"] * area - (x_r - x_l - 2 * d) * height * sigma_r) / (row["p_xx"] * area)
    enclosed = row["p_xx"] * area / ((x_r - x_l) * height) / sigma_r
    print(f"walls: p_xx against the pair sum {err_pairs:.2e}, against (x_R - x_L - 2 d) H sigma_x "
          f"{err_walls:.2e}; over the enclosed area / sigma_x = {enclosed:.4f} = 1 - 2 d / L = "
          f"{1 - 2 * d / (x_r - x_l):.4f}")
    assert err_pairs < 1e-12 and err_walls < 1e-12
    assert row["p_yy"] == 0 and row["p_xy"] == 0
