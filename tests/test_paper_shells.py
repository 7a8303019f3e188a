"""The paper's 3.1 (figures 6, 7) from configs/paper/shells.ini and the
`shells` generator:

- the generator makes the sites of a close packing within K neighbour steps
  of the probe's site on its -x side, a flat face whose shell 1 is the two
  disks the probe touches: 2, 7, 15, 26, ... disks, each at a lattice site;
- one shell gives E_sep = 2 g sigma = 1 J (d = 0.5 m, gamma = 1) within
  0.5 %;
- the simulated work matches the lattice sum, computed here from the pair law of docs/model.md §2
  over the same sites, for every K from 1 to 10 within 0.1 %, and the
  sums reach 132.9 % of one shell's at 10 shells (132.0 % at 4);
- coarse steps show the time-step error: 20 steps for 10 d fall 42 % short
  (the trapezoidal work of a force that acts within 0.1 d of contact),
  50 steps 9.6 % (the paper's "about 10 %"), 200 steps 0.7 %.
"""
import math
from pathlib import Path

import numpy as np
import pytest

from dem2d_analysis import io

CONFIG = Path(__file__).resolve().parent.parent / "configs" / "paper" / "shells.ini"
SIGMA, G, A = 0.5, 1.0, 0.5


def sites(K):
    """The generator's sites, independently: axial (q, t), q <= -1, hex distance <= K."""
    h = A * math.sqrt(3) / 2
    return np.array([(q * h, q * 0.5 * A + t * A) for q in range(-K, 0) for t in range(-K, K + 1)
                     if (abs(q) + abs(t) + abs(q + t)) // 2 <= K])


def w(r):
    """docs/model.md §2: w = -A r^-6 + B r^-7, A = 7 g sigma^7, B = 6 g sigma^8."""
    return -7 * G * SIGMA**7 * r**-6.0 + 6 * G * SIGMA**8 * r**-7.0


def lattice_work(K, to=5.0):
    """The work to move the probe from the face to x = to against every site (uncut: cutoff 20 sigma = 10 m
    covers every pair of 10 shells at 10 d)."""
    p = sites(K)
    return float(np.sum(w(np.hypot(p[:, 0] - to, p[:, 1])) - w(np.hypot(p[:, 0], p[:, 1]))))


def pull(run_dem2d, tmp_path, K, steps):
    out = tmp_path / f"k{K}_s{steps}"
    res = run_dem2d([CONFIG, "-o", out, "--quiet", "--set", f"particles.block.shells={K}",
                     "--set", f"run.steps={steps}", "--set", f"group.probe.vx={5.0 / (steps * 1e-3)!r}",
                     "--set", f"output.log_every={max(1, steps // 10)}"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    return out


@pytest.mark.parametrize("K", [1, 2, 4, 10])
def test_the_generator_makes_the_shells(run_dem2d, tmp_path, K):
    run = pull(run_dem2d, tmp_path, K, 20)
    p = io.read_snapshot(io.list_snapshots(run)[0]).particles
    block = p["motion"] == 1
    want = sites(K)
    assert block.sum() == len(want) and (~block).sum() == 1
    got = np.c_[p["x"][block], p["y"][block]]
    key = lambda a: np.lexsort((np.round(a[:, 1], 9), np.round(a[:, 0], 9)))  # noqa: E731
    np.testing.assert_allclose(got[key(got)], want[key(want)], atol=1e-12)
    np.testing.assert_array_equal(p["radius"], 0.25)
    assert p["x"][~block][0] == 0 and p["y"][~block][0] == 0
    # the probe touches exactly the two disks of shell 1
    d = np.hypot(got[:, 0], got[:, 1])
    assert np.sum(np.abs(d - SIGMA) < 1e-12) == 2 and d.min() > SIGMA - 1e-12


def test_one_shell_gives_one_joule(run_dem2d, tmp_path):
    e = io.read_energy(pull(run_dem2d, tmp_path, 1, 2000))
    assert abs(e["probe_work_attractive"][-1] - 1.0) < 0.005
    # the probe never overlaps: the total work is the attractive work
    assert e["probe_work_total"][-1] == e["probe_work_attractive"][-1]


def test_the_work_matches_the_lattice_sum_for_every_shell_count(run_dem2d, tmp_path):
    ratios = []
    for K in range(1, 11):
        e = io.read_energy(pull(run_dem2d, tmp_path, K, 2000))
        sim, ref = e["probe_work_attractive"][-1], lattice_work(K)
        assert abs(sim / ref - 1) < 1e-3, (K, sim, ref)
        ratios.append(ref / lattice_work(1))
    assert abs(ratios[3] - 1.3204) < 1e-4 and abs(ratios[9] - 1.3289) < 1e-4
    assert all(b > a for a, b in zip(ratios, ratios[1:]))  # every shell adds attraction


def test_coarse_steps_show_the_time_step_error(run_dem2d, tmp_path):
    work = {s: io.read_energy(pull(run_dem2d, tmp_path, 1, s))["probe_work_attractive"][-1]
            for s in (20, 50, 200, 2000)}
    assert 0.5 < work[20] < 0.7
    # the paper's "up to about 10 %": 50 steps for 10 d (one shell: 0.9037 J of 1 J)
    assert 0.88 < work[50] < 0.92
    assert 0.99 < work[200] < work[2000]


def test_a_cut_force_falls_short_by_more_than_the_cut_energy_sum(run_dem2d, tmp_path):
    """At cutoff_factor 6 (r_cut = 3 m) the 8-shell probe gets 132.3 % of one shell's, against 132.8 % uncut: the
    force is cut, so each of the 55 pairs within r_cut gives w(r_cut) - w(r0), less than the -w(r0) of the energy
    with the pairs beyond r_cut left out (132.7 %)."""
    out = tmp_path / "cut"
    res = run_dem2d([CONFIG, "-o", out, "--quiet", "--set", "particles.block.shells=8", "--set",
                     "material.disk.cutoff_factor=6"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    sim = io.read_energy(out)["probe_work_attractive"][-1]
    p = sites(8)
    r0 = np.hypot(p[:, 0], p[:, 1])
    rc = 6 * SIGMA
    near = r0 < rc
    force_work = float(np.sum(w(rc) - w(r0[near])))
    energy_sum = float(-np.sum(w(r0[near])))
    assert abs(sim / force_work - 1) < 1e-3
    assert abs(sim / lattice_work(1) - 1.3234) < 2e-4
    assert lattice_work(8) - sim > lattice_work(8) - energy_sum > 0
