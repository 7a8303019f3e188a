"""The analysis package on seeded synthetic data with known answers (no dem2d run)."""
import os

import h5py
import numpy as np

import sumblock
import pytest
from numpy.testing import assert_allclose

from dem2d_analysis import io, layout, mie, summary

SIGMAS_G = [(1.0, 0.039), (0.5, 1.0), (3e-5, 0.078), (2.7, 1.3)]


# --- mie: analytic values -------------------------------------------------

@pytest.mark.parametrize("sigma,g", SIGMAS_G)
def test_minimum_at_contact_is_minus_g_sigma(sigma, g):
    assert_allclose(mie.energy(sigma, sigma, g), -g * sigma, rtol=1e-14)
    assert_allclose(mie.force(sigma, sigma, g), 0.0, atol=1e-14 * g)
    r = np.linspace(0.8 * sigma, 3 * sigma, 22001)     # contains sigma exactly
    assert_allclose(r[np.argmin(mie.energy(r, sigma, g))], sigma, rtol=1e-12)


@pytest.mark.parametrize("sigma,g", SIGMAS_G)
def test_mie_branch_equals_a_b_form(sigma, g):
    a, b = mie.coefficients(sigma, g)
    assert_allclose(b, 6 * a * sigma / 7, rtol=1e-14)
    r = np.random.default_rng(1).uniform(sigma, 6 * sigma, 200)
    assert_allclose(mie.energy(r, sigma, g), -a * r**-6 + b * r**-7,
                    rtol=1e-12, atol=1e-15 * g * sigma)
    assert_allclose(mie.force(r, sigma, g), -(6 * a * r**-7 - 7 * b * r**-8),
                    rtol=1e-12, atol=1e-15 * g)


@pytest.mark.parametrize("sigma,g", SIGMAS_G)
@pytest.mark.parametrize("sf", [4.0, 1.0, 2.5])
def test_force_and_stiffness_are_derivatives(sigma, g, sf):
    """Central finite differences of w and F away from sigma and the cutoff."""
    rng = np.random.default_rng(2)
    r = np.concatenate([rng.uniform(0.7, 0.99, 50), rng.uniform(1.01, 5.9, 50)])
    r *= sigma
    h = 1e-6 * sigma
    kw = dict(stiffness_factor=sf)
    dw = (mie.energy(r + h, sigma, g, **kw)
          - mie.energy(r - h, sigma, g, **kw)) / (2 * h)
    assert_allclose(mie.force(r, sigma, g, **kw), -dw, rtol=1e-6,
                    atol=1e-8 * g)
    df = (mie.force(r + h, sigma, g, **kw)
          - mie.force(r - h, sigma, g, **kw)) / (2 * h)
    assert_allclose(mie.stiffness(r, sigma, g, **kw), -df, rtol=1e-6,
                    atol=1e-8 * g / sigma)


@pytest.mark.parametrize("sigma,g", SIGMAS_G)
def test_contact_stiffness_is_42_g_over_sigma(sigma, g):
    h = 1e-7 * sigma
    fd = -(mie.force(sigma + h, sigma, g) - mie.force(sigma, sigma, g)) / h
    assert_allclose(fd, 42 * g / sigma, rtol=1e-5)
    assert_allclose(mie.stiffness(sigma, sigma, g), 42 * g / sigma, rtol=1e-14)
    # the paper's figure 1 value k sigma / gamma = a b = 42
    assert_allclose(mie.stiffness(sigma, sigma, g) * sigma / g, 42, rtol=1e-14)
    # overlap branch: spring of stiffness_factor * k_mie
    assert_allclose(mie.stiffness(0.9 * sigma, sigma, g), 4 * 42 * g / sigma,
                    rtol=1e-14)
    assert_allclose(mie.force(0.9 * sigma, sigma, g),
                    4 * 42 * g / sigma * 0.1 * sigma, rtol=1e-12)


def test_overlap_energy_and_parts():
    sigma, g, sf = 1.5, 0.2, 3.0
    r = np.array([0.0, 0.5, 1.2, 1.5])
    k = sf * 42 * g / sigma
    mie_part, spring = mie.energy_parts(r, sigma, g, stiffness_factor=sf)
    assert_allclose(mie_part, -g * sigma, rtol=1e-14)
    assert_allclose(spring, 0.5 * k * (sigma - r)**2, rtol=1e-14)
    assert_allclose(mie.energy(r, sigma, g, stiffness_factor=sf),
                    mie_part + spring, rtol=1e-14)


@pytest.mark.parametrize("cutoff", [2.5, 3.0, 6.0])
def test_cutoff_and_shift(cutoff):
    sigma, g = 0.8, 0.5
    rc = cutoff * sigma
    r = np.array([rc, rc * 1.5, 100.0])
    for shift in (False, True):
        assert_allclose(mie.energy(r, sigma, g, cutoff_factor=cutoff,
                                   shift=shift), 0.0, atol=0)
    assert np.all(mie.force(r, sigma, g, cutoff_factor=cutoff) == 0)
    below = rc * (1 - 1e-12)
    w_cut = mie.energy(below, sigma, g, cutoff_factor=cutoff)
    assert w_cut < 0
    assert_allclose(mie.energy(below, sigma, g, cutoff_factor=cutoff,
                               shift=True), 0.0, atol=1e-9 * abs(w_cut))
    rr = np.linspace(0.5 * sigma, rc * 0.999, 50)
    assert_allclose(mie.energy(rr, sigma, g, cutoff_factor=cutoff, shift=True)
                    - mie.energy(rr, sigma, g, cutoff_factor=cutoff),
                    -g * sigma * cutoff**-6 * (6 / cutoff - 7), rtol=1e-12,
                    atol=1e-14 * g * sigma)


@pytest.mark.parametrize("kwargs", [
    dict(r=-1.0), dict(r=np.nan), dict(sigma=0.0), dict(sigma=-1.0),
    dict(g=-0.1), dict(stiffness_factor=0.0), dict(cutoff_factor=1.0),
])
@pytest.mark.parametrize("func", [mie.energy, mie.force, mie.stiffness])
def test_bad_pair_input_raises(func, kwargs):
    args = dict(r=1.0, sigma=1.0, g=0.039)
    args.update(kwargs)
    with pytest.raises(ValueError):
        func(**args)


def test_separation_energy_paper_check():
    """gamma = 1 J/m^2, sigma = 0.5 m: E_sep = 1 J (paper eqs 8, 9)."""
    assert_allclose(mie.separation_energy(0.5, 1.0), 1.0, rtol=1e-15)
    assert_allclose(mie.gamma_from_separation(1.0, 0.5), 1.0, rtol=1e-15)
    assert_allclose(mie.separation_energy(0.5, 1.0, n_neighbours=6), 3.0)
    with pytest.raises(ValueError):
        mie.separation_energy(0.0, 1.0)
    with pytest.raises(ValueError):
        mie.gamma_from_separation(1.0, -1.0)


def test_curves_for_figures():
    c = mie.curves()
    assert set(c) == {"r", "energy", "force", "stiffness"}
    assert_allclose(c["energy"].min(), -0.039, rtol=1e-4)
    assert np.all(np.diff(c["r"]) > 0)


def test_pair_parameters_mixing_and_override():
    a = dict(gamma=0.04, correction=0.8, cutoff_factor=3.0,
             stiffness_factor=4.0)
    b = dict(gamma=0.09, correction=0.5, cutoff_factor=5.0,
             stiffness_factor=1.0, energy_shift=True)
    p = mie.pair_parameters(a, b)
    assert_allclose([p["gamma"], p["correction"], p["cutoff_factor"],
                     p["stiffness_factor"]], [0.06, np.sqrt(0.4), 5.0, 2.0],
                    rtol=1e-15)
    assert p["energy_shift"] is True
    assert_allclose(p["g"], 0.06 * np.sqrt(0.4), rtol=1e-15)
    q = mie.pair_parameters(a, b, {"gamma": 0.5, "energy_shift": False})
    assert q["gamma"] == 0.5 and q["energy_shift"] is False
    assert mie.pair_parameters(dict(gamma=1.0), dict(gamma=1.0)) == dict(
        gamma=1.0, correction=1.0, cutoff_factor=6.0, stiffness_factor=4.0,
        energy_shift=False, g=1.0)
    with pytest.raises(ValueError):
        mie.pair_parameters(a, b, {"density": 3.0})


# --- io and layout on a synthetic run directory ---------------------------

CONFIG = "[run]\nsteps = 20\ndt = 0.5\nseed = 7\n\n[material.a]\ndensity = 1000\ngamma = 0.039\n"


#: The columns of the synthetic runs below, as (name, role): a run of
#: dem2d describes its own in energy_columns.csv, which write_energy writes too.
COLUMNS = (("step", "state"), ("time", "state"), ("kinetic", "state"), ("potential", "state"),
           ("total", "state"), ("n_particles", "state"), ("mie", "state"), ("spring", "state"),
           ("px", "state"), ("py", "state"), ("balance", "state"), ("dissipated_local", "out"),
           ("work_probes", "in"))
NAMES = tuple(c for c, _ in COLUMNS)
COL = {c: k for k, c in enumerate(NAMES)}


def write_energy(run_dir, rows, columns=COLUMNS):
    with open(os.path.join(run_dir, "energy.csv"), "w") as f:
        f.write(",".join(c for c, _ in columns) + "\n")
        for row in rows:
            f.write(",".join("%.17g" % v for v in row) + "\n")
    with open(os.path.join(run_dir, "energy_columns.csv"), "w") as f:
        f.write("name,unit,role,meaning\n")
        for c, role in columns:
            f.write(f'{c},J,{role},"the {c} of a synthetic run"\n')


def energy_rows(rng, steps, n):
    """Rows of a conservative run: nothing dissipated, no work, balance = total."""
    rows = []
    for s in steps:
        ke, mie_e, spring = rng.uniform(0, 1), -rng.uniform(1, 2), rng.uniform(0, .1)
        pot = mie_e + spring
        rows.append([s, 0.5 * s, ke, pot, ke + pot, n, mie_e, spring,
                     rng.normal(), rng.normal(), ke + pot, 0.0, 0.0])
    return np.array(rows)


def write_snapshot(path, step, n, rng, config=CONFIG):
    """A snapshot as dem2d writes it, its sum block included (the analysis checks it)."""
    with h5py.File(path, "w", userblock_size=sumblock.SUM_BYTES) as h:
        h.attrs["step"] = np.int64(step)
        h.attrs["time"] = 0.5 * step
        h.attrs["config"] = config
        h.attrs["version"] = "test"
        h.attrs["kernels"] = "portable"
        h.attrs["seed"] = np.int64(7)
        p = h.create_group("particles")
        p["id"] = np.arange(n, dtype=np.int64)
        for k in ("x", "y", "vx", "vy", "omega", "radius", "fx", "fy", "pe"):
            p[k] = rng.normal(size=n)
            p[k].attrs["units"] = "m"
        p["material"] = np.zeros(n, dtype=np.int32)
        p["motion"] = np.zeros(n, dtype=np.int32)
        p["group"] = np.full(n, -1, dtype=np.int32)
        m = h.create_group("materials")
        m["name"] = np.array([b"a"], dtype="S8")
        h.create_group("groups")["name"] = np.array([b"probe"], dtype="S8")
        for k in layout.MATERIAL_FLOATS:
            m[k] = np.ones(1)
    sumblock.seal(path)


def make_run(run_dir, steps=(0, 10, 20), n=6, seed=3):
    rng = np.random.default_rng(seed)
    os.makedirs(os.path.join(run_dir, "snapshots"))
    with open(os.path.join(run_dir, "config.ini"), "w") as f:
        f.write(CONFIG)
    rows = energy_rows(rng, steps, n)
    write_energy(run_dir, rows)
    for s in steps:
        write_snapshot(os.path.join(run_dir, "snapshots", f"snap_{s:010d}.h5"),
                       s, n, rng)
    return rows


def test_read_energy_round_trip(tmp_path):
    rows = make_run(tmp_path)
    e = io.read_energy(tmp_path)
    assert e.dtype.names == NAMES
    assert e["step"].dtype == np.int64 and e["n_particles"].dtype == np.int64
    for i, col in enumerate(NAMES):
        assert_allclose(e[col], rows[:, i], rtol=0, atol=0)
    cols = io.read_energy_columns(tmp_path)
    assert [c["name"] for c in cols] == list(NAMES)
    assert [c["role"] for c in cols] == [r for _, r in COLUMNS]
    assert cols[2]["meaning"] == "the kinetic of a synthetic run" and cols[2]["unit"] == "J"


@pytest.mark.parametrize("text", ["", "name,unit,meaning\nstep,1,x\n", "name,unit,role,meaning\nstep,1,sideways,x\n",
                                  "name,unit,role,meaning\nstep,,state,x\n"])
def test_read_energy_columns_refuses_a_bad_file(tmp_path, text):
    (tmp_path / "energy_columns.csv").write_text(text)
    with pytest.raises(ValueError):
        io.read_energy_columns(tmp_path)


def test_read_energy_single_row(tmp_path):
    write_energy(tmp_path, energy_rows(np.random.default_rng(0), [0], 4))
    e = io.read_energy(tmp_path)
    assert e.shape == (1,) and e["step"][0] == 0


@pytest.mark.parametrize("content", [None, "", ",".join(NAMES) + "\n"])
def test_read_energy_missing_or_empty_raises(tmp_path, content):
    if content is not None:
        (tmp_path / "energy.csv").write_text(content)
    with pytest.raises(ValueError):
        io.read_energy(tmp_path)


def test_list_and_read_snapshots(tmp_path):
    make_run(tmp_path, steps=(20, 0, 10), n=5)
    (tmp_path / "snapshots" / "snap_0000000030.h5.tmp").write_text("partial")
    paths = io.list_snapshots(tmp_path)
    assert [io.snapshot_step(p) for p in paths] == [0, 10, 20]
    s = io.read_snapshot(paths[1])
    assert (s.step, s.time, s.seed, s.n) == (10, 5.0, 7, 5)
    assert s.config == CONFIG and s.version == "test"
    assert s.materials["name"] == ["a"]
    assert s.units["x"] == "m"
    assert io.list_snapshots(tmp_path / "nowhere") == []
    assert s.groups == ["probe"]
    with pytest.raises(ValueError):
        io.snapshot_step("snap_12.h5")


def test_config_round_trip(tmp_path):
    sections = {"run": {"steps": 10, "dt": 1e-5},
                "domain": {"periodic_x": True, "xmin": -0.1},
                "pair.a.b": {"gamma": 0.1 + 0.2}}
    io.write_config(tmp_path / "config.ini", sections)
    cp = io.read_config(tmp_path)
    assert cp.getint("run", "steps") == 10
    assert cp.getfloat("run", "dt") == 1e-5
    assert cp.getboolean("domain", "periodic_x") is True
    assert cp.getfloat("pair.a.b", "gamma") == 0.1 + 0.2
    with pytest.raises(ValueError):
        io.read_config(tmp_path / "nowhere")


def test_write_particles_csv(tmp_path):
    rng = np.random.default_rng(4)
    x, y, r = rng.normal(size=(3, 7))
    path = io.write_particles_csv(tmp_path / "p.csv", x, y, r, ["a"] * 7,
                                  motion=["free"] * 6 + ["fixed"])
    back = np.genfromtxt(path, delimiter=",", names=True, dtype=None,
                         encoding="utf-8")
    assert back.dtype.names == ("x", "y", "radius", "material", "motion")
    assert_allclose(back["x"], x, rtol=0, atol=0)
    assert back["motion"][-1] == "fixed"
    with pytest.raises(ValueError):
        io.write_particles_csv(tmp_path / "q.csv", x, y[:3], r, ["a"] * 7)
    with pytest.raises(ValueError):   # ids repeat
        io.write_particles_csv(tmp_path / "q.csv", x, y, r, ["a"] * 7, id=[1] * 7)


def test_write_snapshot_csv_has_every_column_dem2d_reads(tmp_path):
    make_run(tmp_path, steps=(0,), n=4)
    path = tmp_path / "snapshots" / "snap_0000000000.h5"
    with sumblock.edit(path) as h:
        h["particles/motion"][...] = np.array([0, 1, 2, 0], dtype=np.int32)
        h["particles/group"][...] = np.array([-1, -1, 0, -1], dtype=np.int32)
        h["particles/id"][...] = np.array([7, 3, 9, 4], dtype=np.int64)
    snap = io.read_snapshot(path)
    out = io.write_snapshot_csv(snap, tmp_path / "p.csv")
    lines = out.read_text().splitlines()
    assert lines[0] == "x,y,radius,material,vx,vy,omega,motion,group,id"
    back = np.genfromtxt(out, delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert list(back["motion"]) == ["free", "fixed", "prescribed", "free"]
    assert [str(g) for g in back["group"]] == ["", "", "probe", ""]
    assert list(back["id"]) == [7, 3, 9, 4]
    for k in ("x", "y", "radius", "vx", "vy", "omega"):
        assert_allclose(back[k], snap.particles[k], rtol=0, atol=0)


def test_layout_accepts_a_good_run(tmp_path):
    make_run(tmp_path)
    assert layout.check_run(tmp_path) == []
    assert layout.main([str(tmp_path)]) == 0


def test_layout_accepts_a_resumed_runs_older_snapshots(tmp_path):
    """Resumed with run.steps raised: config.ini has the new value, the
    snapshots before the resume the old one; config.ini marks the key as one
    a resume may change. Any other key that differs is still a deviation."""
    make_run(tmp_path)
    marked = CONFIG.replace("steps = 20", layout.RESUME_SAFE_NOTE + "\nsteps = 20")
    (tmp_path / "config.ini").write_text(marked.replace("steps = 20", "steps = 40"))
    for s in io.list_snapshots(tmp_path):
        with sumblock.edit(s) as h:
            h.attrs["config"] = marked
    assert layout.check_run(tmp_path) == []
    (tmp_path / "config.ini").write_text(marked.replace("steps = 20", "steps = 40").replace("seed = 7", "seed = 8"))
    bad = layout.check_run(tmp_path)
    assert len(bad) == 3 and all("differs from config.ini in run.seed" in b for b in bad), bad


def _retype(h, key, dtype):
    data = h["particles"][key][()].astype(dtype)
    del h["particles"][key]
    h["particles"][key] = data
    h["particles"][key].attrs["units"] = "m"


CORRUPTIONS = {
    "dtype": (lambda h: _retype(h, "x", np.float32), "/particles/x is float32"),
    "id dtype": (lambda h: _retype(h, "id", np.int32), "/particles/id is int32"),
    "units": (lambda h: h["particles/vx"].attrs.__delitem__("units"),
              "/particles/vx has no units"),
    "ids": (lambda h: h["particles/id"].__setitem__(0, 1), "ids are not unique"),
    "step": (lambda h: h.attrs.__setitem__("step", np.int64(11)),
             "attribute step 11 differs"),
    "materials": (lambda h: h.__delitem__("materials"),
                  "group /materials is missing"),
    "material id": (lambda h: h["particles/material"].__setitem__(0, 3),
                    "/particles/material outside"),
    "config": (lambda h: h.attrs.__setitem__("config", "x"),
               "attribute config differs"),
    "config key": (lambda h: h.attrs.__setitem__("config", CONFIG.replace("dt = 0.5", "dt = 0.25")),
                   "attribute config differs from config.ini in run.dt"),
    "length": (lambda h: _retype(h, "fy", np.float64) or
               h["particles"].__delitem__("fy") or
               h["particles"].create_dataset("fy", data=np.zeros(2)),
               "/particles/fy has 2 rows"),
    "missing": (lambda h: h["particles"].__delitem__("pe"),
                "/particles/pe is missing"),
}


@pytest.mark.parametrize("name", sorted(CORRUPTIONS))
def test_layout_finds_snapshot_deviation(tmp_path, name):
    make_run(tmp_path)
    corrupt, message = CORRUPTIONS[name]
    with sumblock.edit(tmp_path / "snapshots" / "snap_0000000010.h5") as h:  # resealed: the layout's own checks
        corrupt(h)
    bad = layout.check_run(tmp_path)
    assert any(message in b and "snap_0000000010.h5" in b for b in bad), bad
    assert layout.main([str(tmp_path)]) == 1


def test_layout_finds_run_deviations(tmp_path):
    make_run(tmp_path)
    (tmp_path / "snapshots" / ".snap_0000000030.h5.tmp").write_text("partial")
    (tmp_path / "snapshots" / "snap_0000000040.h5").write_text("garbage")
    text = (tmp_path / "energy.csv").read_text().replace("mie,spring", "spring,mie")
    (tmp_path / "energy.csv").write_text(text)
    bad = layout.check_run(tmp_path)
    assert any("does not match snap_" in b for b in bad)
    assert any("snap_0000000040.h5: cannot be read" in b and "no sum block" in b for b in bad)
    assert any("energy.csv header" in b for b in bad)
    os.remove(tmp_path / "energy_columns.csv")
    assert any("energy_columns.csv" in b for b in layout.check_run(tmp_path))
    os.remove(tmp_path / "config.ini")
    assert any("config.ini" in b for b in layout.check_run(tmp_path))


# --- summary --------------------------------------------------------------

def test_summarize_known_answers(tmp_path):
    """A conservative run: the balance error relative to |U0|."""
    rng = np.random.default_rng(5)
    rows = energy_rows(rng, range(0, 101, 10), 40)
    rows[:, COL["balance"]] = rows[0, COL["balance"]] + np.linspace(0, 1, len(rows)) ** 2 * 1e-3
    rows[5, COL["balance"]] = rows[0, COL["balance"]] - 2e-3                    # largest deviation
    write_energy(tmp_path, rows)
    s = summary.summarize(tmp_path)
    assert (s["n_particles"], s["steps"], s["log_rows"]) == (40, 100, 11)
    assert_allclose(s["time"], 50.0)
    assert_allclose(s["balance_error"], 2e-3, rtol=1e-9)
    assert s["drift_scale"] == "potential" and s["exchanged"] == 0
    assert_allclose(s["balance_drift"], 2e-3 / abs(rows[0, COL["potential"]]), rtol=1e-9)
    assert_allclose(s["momentum"], rows[-1, [COL["px"], COL["py"]]], rtol=0, atol=0)
    assert_allclose(s["mean_kinetic_per_particle"], rows[:, COL["kinetic"]].mean() / 40,
                    rtol=1e-14)
    text = summary.format_summary(s)
    assert "particles: 40" in text and "energy balance" in text and "of |U0|" in text


def test_summarize_a_damped_run_with_work(tmp_path):
    """Energy dissipated and put in by a probe: the total changes by them, the
    balance does not but for the integrator's error, which is reported
    against the energy exchanged (the sum of the accounts' magnitudes)."""
    rng = np.random.default_rng(8)
    rows = energy_rows(rng, range(0, 51, 10), 10)
    dissipated = np.linspace(0, 3.0, len(rows))
    work = -np.linspace(0, 1.0, len(rows))         # the probe took energy out
    rows[:, COL["dissipated_local"]] = dissipated
    rows[:, COL["work_probes"]] = work
    rows[:, COL["total"]] = 5.0 - dissipated + work   # all booked ...
    rows[:, COL["balance"]] = 5.0 + np.array([0, 1, -3, 2, 0, 1]) * 1e-4   # ... up to the integrator's error
    write_energy(tmp_path, rows)
    s = summary.summarize(tmp_path)
    assert s["drift_scale"] == "exchanged"
    assert_allclose(s["exchanged"], 4.0, rtol=1e-12)
    assert_allclose(s["balance_error"], 3e-4, rtol=1e-9)
    assert_allclose(s["balance_drift"], 3e-4 / 4.0, rtol=1e-9)
    assert np.isfinite(s["balance_drift"])
    assert "of the 4 J dissipated and worked" in summary.format_summary(s)


def test_summarize_zero_potential_falls_back_to_total(tmp_path):
    rows = energy_rows(np.random.default_rng(6), [0, 1], 3)
    rows[:, COL["potential"]] = rows[:, COL["mie"]] = rows[:, COL["spring"]] = 0.0
    rows[:, COL["total"]] = rows[:, COL["balance"]] = [2.0, 2.5]
    write_energy(tmp_path, rows)
    s = summary.summarize(tmp_path)
    assert s["drift_scale"] == "total"
    assert_allclose(s["balance_drift"], 0.25)


def test_summary_cli(tmp_path, capsys):
    make_run(tmp_path)
    assert summary.main([str(tmp_path)]) == 0
    assert "energy balance" in capsys.readouterr().out
    assert summary.main([str(tmp_path / "nowhere")]) == 1
    assert summary.main([]) == 2
    with pytest.raises(ValueError):
        summary.summarize(tmp_path / "nowhere")
