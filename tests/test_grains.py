"""Sediment grains: frictional contacts, walls, damping and the time step,
against textbook solutions (docs/model.md §4 and §6 and §7 and §9).

- head-on collision without damping: restitution 1 to 1e-6, contact time
  pi sqrt(m_eff / kn) within 1 %;
- a disk on an inclined wall sticks below atan(friction) and slides above
  it with a = g (sin theta - mu cos theta) within 1 %;
- a spinning disk dropped on a floor: angular momentum about the contact
  point conserved, rolling at v = omega_0 r / 3 after t = omega_0 r / (3 mu g);
  a rolling disk keeps rolling;
- dt = auto on a pair of disks is dt_safety times the critical step, and a
  larger fixed dt draws a warning that says by how much.
"""
import numpy as np
import pytest

from dem2d_analysis.io import list_snapshots, read_energy, read_snapshot

G = 9.81


def grain(name="grain", kn=1e5, ks=5e4, friction=0.5, extra=""):
    return (f"[material.{name}]\ndensity = 2650\nattraction = false\nkn = {kn}\nks = {ks}\n"
            f"friction = {friction}\n{extra}\n")


def run_case(run_dem2d, tmp_path, ini, rows, *args):
    (tmp_path / "case.ini").write_text(ini)
    (tmp_path / "p.csv").write_text(rows)
    res = run_dem2d(["case.ini", "-o", "out", "--quiet", *args], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return read_energy(tmp_path / "out"), [read_snapshot(s) for s in list_snapshots(tmp_path / "out")]


def box(extra="", size=2.0):
    return (f"[domain]\nxmin = {-size}\nxmax = {size}\nymin = {-size}\nymax = {size}\n"
            f"wall_stiffness = 1\n{extra}\n")


def test_head_on_collision(run_dem2d, tmp_path):
    r, kn, v = 0.5, 1e6, 0.1
    m = 2650 * np.pi * r**2
    duration = np.pi * np.sqrt(0.5 * m / (0.5 * kn))   # m_eff = m/2, the two kn in series
    dt = duration / 2000
    ini = (f"[run]\nsteps = 2600\ndt = {float(dt)}\n" + box(size=5) + grain(kn=kn, ks=0, friction=0)
           + "[particles]\nfile = p.csv\n[output]\nlog_every = 1\n")
    rows = f"x,y,radius,material,vx,vy\n-0.5005,0,{r},grain,{v},0\n0.5005,0,{r},grain,{-v},0\n"
    e, snaps = run_case(run_dem2d, tmp_path, ini, rows)
    p = snaps[-1].particles
    restitution = (p["vx"][1] - p["vx"][0]) / (2 * v)
    assert abs(restitution - 1) < 1e-6, restitution
    contact = np.sum(e["spring"] > 0) * dt
    assert abs(contact - duration) < 0.01 * duration, (contact, duration)


def incline_case(theta_deg, mu=0.5, r=0.01, steps=5000, dt=1e-4):
    th = np.radians(theta_deg)
    s0 = 0.6
    # resting on the wall at the static overlap m g cos(theta) / kn_contact
    m = 2650 * np.pi * r**2
    d = r - m * G * np.cos(th) / 5e4
    cx, cy = s0 * np.cos(th) - d * np.sin(th), s0 * np.sin(th) + d * np.cos(th)
    ini = (f"[run]\nsteps = {steps}\ndt = {dt}\n" + box("gravity_y = -9.81")
           + grain(friction=mu, extra="normal_damping = 0.5\nrotation = false")
           + f"[wall.slope]\nx1 = 0\ny1 = 0\nx2 = {float(np.cos(th))}\ny2 = {float(np.sin(th))}\nkn = 1e5\nks = 5e4\n"
           "friction = 1\n\n[particles]\nfile = p.csv\n[output]\nsnapshot_every = 100\n")
    return ini, f"x,y,radius,material\n{float(cx)},{float(cy)},{r},grain\n", th, m


def along_slope(snaps, th):
    t = np.array([s.time for s in snaps])
    s = np.array([s.particles["x"][0] * np.cos(th) + s.particles["y"][0] * np.sin(th) for s in snaps])
    return t, s


@pytest.mark.parametrize("theta", [20.0, 25.0])
def test_incline_sticks_below_the_friction_angle(theta, run_dem2d, tmp_path):
    assert theta < np.degrees(np.arctan(0.5))
    ini, rows, th, m = incline_case(theta)
    _, snaps = run_case(run_dem2d, tmp_path, ini, rows)
    t, s = along_slope(snaps, th)
    stretch = m * G * np.sin(th) / 2.5e4     # the shear spring under the load, ks in series
    late = t > t[-1] / 2
    # it only rocks on its shear spring: no progress down the slope in the second half
    assert np.ptp(s[late]) < 2.5 * stretch, (np.ptp(s[late]), stretch)
    # the first overshoot of the unloaded shear spring may slip a little; sliding at 28 degrees goes 34 mm
    assert abs(s[-1] - s[0]) < 0.2 * 0.01


@pytest.mark.parametrize("theta", [28.0, 35.0, 45.0])
def test_incline_slides_above_the_friction_angle(theta, run_dem2d, tmp_path):
    assert theta > np.degrees(np.arctan(0.5))
    ini, rows, th, m = incline_case(theta)
    _, snaps = run_case(run_dem2d, tmp_path, ini, rows)
    t, s = along_slope(snaps, th)
    late = t > 0.1
    a = 2 * np.polyfit(t[late], s[late], 2)[0]
    want = -G * (np.sin(th) - 0.5 * np.cos(th))
    assert abs(a - want) < 0.01 * abs(want), (a, want)


def floor_case(vx, omega, steps, mu=0.3, r=0.01, dt=2e-5):
    m = 2650 * np.pi * r**2
    y = r - m * G / 5e6    # resting at the static overlap (kn 1e7 in series with 1e7)
    ini = (f"[run]\nsteps = {steps}\ndt = {dt}\n" + box("gravity_y = -9.81")
           + grain(kn=1e7, ks=5e6, friction=mu)
           + "[wall.floor]\nx1 = -1.5\ny1 = 0\nx2 = 1.5\ny2 = 0\nkn = 1e7\nks = 5e6\nfriction = 1\n\n"
           "[particles]\nfile = p.csv\n[output]\nsnapshot_every = 500\n")
    return ini, f"x,y,radius,material,vx,omega\n0,{float(y)},{r},grain,{vx},{omega}\n", m


def test_spinning_disk_starts_rolling(run_dem2d, tmp_path):
    r, w0, mu = 0.01, 100.0, 0.3
    t_roll = w0 * r / (3 * mu * G)            # 0.113 s
    ini, rows, m = floor_case(0.0, w0, steps=10000)
    _, snaps = run_case(run_dem2d, tmp_path, ini, rows)
    inertia = 0.5 * m * r**2
    for s in snaps:
        p = s.particles
        # angular momentum about a point of the floor: I omega - m r v_x (the lever arm is r)
        L = inertia * p["omega"][0] - m * p["y"][0] * p["vx"][0]
        assert abs(L - inertia * w0) < 2e-3 * inertia * w0, (s.time, L)
        if s.time < 0.9 * t_roll:   # slipping: friction mu m g decelerates the spin
            assert abs(p["vx"][0] + mu * G * s.time) < 0.01 * mu * G * t_roll
    p = snaps[-1].particles
    assert snaps[-1].time > 1.5 * t_roll
    assert abs(p["vx"][0] + w0 * r / 3) < 0.01 * w0 * r / 3, p["vx"][0]
    assert abs(p["omega"][0] - w0 / 3) < 0.01 * w0 / 3, p["omega"][0]


def test_rolling_disk_keeps_rolling(run_dem2d, tmp_path):
    r, v = 0.01, 0.5
    y = r - 2650 * np.pi * r**2 * G / 5e6
    ini, rows, _ = floor_case(v, -v / y, steps=5000)   # the contact point is on the floor, y below the centre
    _, snaps = run_case(run_dem2d, tmp_path, ini, rows)
    p0, p1 = snaps[0].particles, snaps[-1].particles
    np.testing.assert_allclose(p1["vx"][0], v, rtol=1e-6)
    np.testing.assert_allclose(p1["omega"][0], -v / y, rtol=1e-6)
    np.testing.assert_allclose(p1["x"][0] - p0["x"][0], v * snaps[-1].time, rtol=1e-6)


def pair_ini(dt):
    return (f"[run]\nsteps = 0\ndt = {dt}\n" + box() + grain(kn=1e6, ks=4e5)
            + "[particles]\nfile = p.csv\n")


PAIR = "x,y,radius,material\n-0.499,0,0.5,grain\n0.499,0,0.5,grain\n"


def critical_pair_step():
    """sqrt(m / K) and sqrt(I / K_rot) of one disk of the pair: K = kn/2 (two kn
    in series), K_rot = (ks/2) r^2."""
    m = 2650 * np.pi * 0.25
    return min(np.sqrt(m / 5e5), np.sqrt(0.5 * m * 0.25 / (2e5 * 0.25)))


def test_dt_auto_on_a_pair(run_dem2d, tmp_path):
    e, _ = run_case(run_dem2d, tmp_path, pair_ini("auto"), PAIR)
    np.testing.assert_allclose(e["dt"][0], 0.8 * critical_pair_step(), rtol=1e-14)
    e, _ = run_case(run_dem2d, tmp_path, pair_ini("auto"), PAIR, "--force", "--set", "run.dt_safety=0.5")
    np.testing.assert_allclose(e["dt"][0], 0.5 * critical_pair_step(), rtol=1e-14)


def test_fixed_dt_above_the_estimate_warns(run_dem2d, tmp_path):
    dt = 2 * 0.8 * critical_pair_step()
    (tmp_path / "case.ini").write_text(pair_ini(float(dt)))
    (tmp_path / "p.csv").write_text(PAIR)
    res = run_dem2d(["case.ini", "-o", "out"], cwd=tmp_path)
    assert res.returncode == 0
    assert "is 2 times the critical estimate" in res.stderr, res.stderr
    res = run_dem2d(["case.ini", "-o", "out2", "--set", f"run.dt={float(dt / 2.5)}"], cwd=tmp_path)
    assert res.returncode == 0 and "warning" not in res.stderr
