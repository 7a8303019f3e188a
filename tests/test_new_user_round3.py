"""What a new user hit, round three (the engine's side): each case fails on
the tree before the fix.

- item 4: ``--check`` beside a finished run writes nothing, needs no
  ``--force``, and prints the particle count, the resolved dt and the
  absolute paths; ``--unset SECTION.KEY`` takes a key back to its default.
- item 5: a run prints the absolute paths it reads and writes.
- item 8: the expand message says what failed (the overlap, not the
  fraction) where the fraction was reached (tests/data/bad/
  expand_overlapping.*, run by test_config_errors.py).
- item 9: booleans are true or false only; ``--force`` removes a stale
  report.html; ``slab-tension`` names its run.
- item 10: tests/test_scaling.py.
"""
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cases import SMALL_FLUID_ROWS, small_fluid

REPO = Path(__file__).resolve().parent.parent
SANITIZED = bool(os.environ.get("DEM2D_SANITIZED"))
plain_only = pytest.mark.skipif(SANITIZED, reason="long or analysis-only: run on the plain build")

MELT = small_fluid(steps=20, dt="auto", particles="file = rows.csv") + """[output]
dir = out
log_every = 10
snapshot_every = 10
"""
ROWS = SMALL_FLUID_ROWS


def run(dem2d, args, cwd, timeout=120):
    return subprocess.run([str(dem2d), *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=timeout)


@pytest.fixture
def case(tmp_path):
    (tmp_path / "cfg").mkdir()
    (tmp_path / "cfg" / "melt.ini").write_text(MELT)
    (tmp_path / "cfg" / "rows.csv").write_text(ROWS)
    return tmp_path


def tree(d):
    """Every file under d with its size and modification time."""
    return {str(p): (p.stat().st_size, p.stat().st_mtime_ns) for p in Path(d).rglob("*") if p.is_file()}


def setup_lines(stderr):
    """The ``dem2d: --check: key = value`` lines --check prints on stderr."""
    return dict(re.findall(r"^dem2d: --check: (.+?) = (.+)$", stderr, flags=re.M))


def test_check_beside_a_finished_run(dem2d, case):
    assert run(dem2d, ["cfg/melt.ini"], case).returncode == 0
    before = tree(case / "out")
    r = run(dem2d, ["cfg/melt.ini", "--check"], case)
    assert r.returncode == 0, r.stderr
    assert tree(case / "out") == before                       # nothing written, nothing removed
    got = setup_lines(r.stderr)
    assert int(got["particles"]) == 25
    # dt = auto resolves to dt_safety sqrt(m / K) (docs/model.md §9): the disks are apart, so K is one
    # contact of the Mie spring of two equal disks, 4 * 42 g / sigma (§2), and m = rho pi r^2
    m, k = 1000 * np.pi * 0.25, 4 * 42 * 0.039 / 1.0
    assert float(got["dt"].split()[0]) == pytest.approx(0.8 * np.sqrt(m / k), rel=1e-8)
    assert got["configuration"] == str((case / "cfg" / "melt.ini").resolve())
    assert got["input [particles] file"] == str((case / "cfg" / "rows.csv").resolve())
    assert got["output"] == str((case / "out").resolve())       # [output] dir: from the working directory
    assert "out holds an earlier run's results: a run there needs --force" in r.stderr
    # stdout is the resolved configuration alone: saved, it checks to itself
    (case / "cfg" / "resolved.ini").write_text(r.stdout)
    again = run(dem2d, ["cfg/resolved.ini", "--check"], case)
    assert again.returncode == 0 and again.stdout == r.stdout
    # and the run itself still refuses without --force
    assert run(dem2d, ["cfg/melt.ini"], case).returncode == 2


def test_unset_under_check(dem2d, case):
    r = run(dem2d, ["cfg/melt.ini", "--check", "--set", "output.log_every=7", "--unset", "output.log_every"], case)
    assert r.returncode == 0, r.stderr
    assert re.search(r"^log_every = 100$", r.stdout, flags=re.M)   # the default, not 10 nor 7
    r = run(dem2d, ["cfg/melt.ini", "--check", "--unset", "output.log_every", "--set", "output.log_every=7"], case)
    assert re.search(r"^log_every = 7$", r.stdout, flags=re.M)     # applied in order
    r = run(dem2d, ["cfg/melt.ini", "--check", "--unset", "output.log_evry"], case)
    assert r.returncode == 2
    assert "--unset:1: [output] log_evry: unknown key" in r.stderr and "log_every" in r.stderr
    r = run(dem2d, ["cfg/melt.ini", "--check", "--unset", "material.flud.gamma"], case)
    assert r.returncode == 2 and "has no [material.flud]" in r.stderr
    r = run(dem2d, ["cfg/melt.ini", "--check", "--unset", "material.fluid.density"], case)
    assert r.returncode == 2 and "a required key cannot be unset" in r.stderr
    r = run(dem2d, ["cfg/melt.ini", "--check", "--unset", "run.seed=2"], case)
    assert r.returncode == 2 and "without a value" in r.stderr
    assert not (case / "out").exists()


def test_unset_a_key_without_default(dem2d, case):
    """A key with no default is not set after --unset: the file's
    particles.file gone, the run has no particles source and says so."""
    r = run(dem2d, ["cfg/melt.ini", "--check", "--unset", "particles.file"], case)
    assert r.returncode == 2 and "particles" in r.stderr


def test_run_prints_its_paths(dem2d, case):
    r = run(dem2d, ["cfg/melt.ini", "-o", "sub/run"], case)
    assert r.returncode == 0, r.stderr
    assert f"dem2d: input [particles] file = {(case / 'cfg' / 'rows.csv').resolve()}\n" in r.stderr
    assert f"dem2d: output = {(case / 'sub' / 'run').resolve()}\n" in r.stderr
    assert "input" not in run(dem2d, ["cfg/melt.ini", "-o", "q", "--quiet"], case).stderr
    # a directory not made yet, named through . and ..: the path the run will make
    r = run(dem2d, ["cfg/melt.ini", "-o", "cfg/../new/./x/../run", "--check"], case)
    assert f"dem2d: --check: output = {(case / 'new' / 'run').resolve()}\n" in r.stderr


@pytest.mark.parametrize("word", ["yes", "no", "on", "off", "1", "0", "True"])
def test_booleans_are_true_or_false(dem2d, case, word):
    r = run(dem2d, ["cfg/melt.ini", "--check", "--set", f"domain.periodic_x={word}"], case)
    assert r.returncode == 2
    assert f"[domain] periodic_x: '{word}' is not a boolean (allowed: true, false)" in r.stderr


def test_force_removes_a_stale_report(dem2d, case):
    assert run(dem2d, ["cfg/melt.ini"], case).returncode == 0
    (case / "out" / "report.html").write_text("<html>the old run</html>")
    r = run(dem2d, ["cfg/melt.ini"], case)
    assert r.returncode == 2                                   # a report alone is a run's: refused
    assert run(dem2d, ["cfg/melt.ini", "--force"], case).returncode == 0
    assert not (case / "out" / "report.html").exists()
    assert (case / "out" / "summary.json").exists()


def test_summary_json_records_kernels_and_threads(dem2d, case):
    assert run(dem2d, ["cfg/melt.ini", "--set", "run.simd=portable"], case).returncode == 0
    s = json.loads((case / "out" / "summary.json").read_text())
    assert s["kernels"] == "portable" and s["threads"] == 1


@plain_only
def test_slab_tension_names_its_run(dem2d, tmp_path):
    slab = REPO / "configs" / "paper" / "slab.ini"
    out = tmp_path / "slab"
    assert run(dem2d, [slab, "-o", out, "--quiet", "--set", "run.steps=400", "--set", "output.log_every=10",
                       "--set", "output.snapshot_every=400"], tmp_path).returncode == 0
    r = subprocess.run([sys.executable, "-m", "dem2d_analysis", "slab-tension", str(out), "--json",
                        "--from-step", "0"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["run"] == str(out.resolve())
    r = subprocess.run([sys.executable, "-m", "dem2d_analysis", "slab-tension", str(out), "--from-step", "0"],
                       capture_output=True, text=True)
    assert r.stdout.startswith(f"{out}: gamma = ")


def test_unset_switches_du_nouy_to_kicks(dem2d, tmp_path):
    """Item 6: the Du Noüy run under the paper's kick thermostat, without a
    copied file: the Langevin-only damping key removed with --unset."""
    du = REPO / "configs" / "paper" / "du_nouy.ini"
    kick = ["--check", "-o", tmp_path / "k", "--set", "thermostat.heat.method=kick"]
    r = run(dem2d, [du, *kick], tmp_path)
    assert r.returncode == 2 and "[thermostat.heat] damping: only used by method = langevin" in r.stderr
    r = run(dem2d, [du, *kick, "--unset", "thermostat.heat.damping"], tmp_path)
    assert r.returncode == 0, r.stderr
    block = r.stdout.split("[thermostat.heat]", 1)[1].split("\n[", 1)[0]
    assert re.search(r"^method = kick$", block, flags=re.M) and not re.search(r"^damping = ", block, flags=re.M)


@plain_only
def test_summary_says_why_a_growth_run_drifts(dem2d, tmp_path):
    """Item 8: the balance drift of a growth run is labelled (the booking is
    exact; the drift is the integrator's, first order in dt), and it is
    about a per cent of the booked work, not the 72 % of before."""
    from dem2d_analysis import summary
    silt = REPO / "configs" / "paper" / "hydrate_silt.ini"
    out = tmp_path / "silt"
    assert run(dem2d, [silt, "-o", out, "--quiet", "--set", "run.steps=2500", "--set", "growth.start_step=500",
                       "--set", "output.log_every=50"], tmp_path).returncode == 0
    s = summary.summarize(out)
    assert s["drift_note"].startswith(summary.GROWTH_DRIFT) and "first order in dt" in summary.format_summary(s)
    e = np.genfromtxt(out / "energy.csv", delimiter=",", names=True)
    share = s["balance_error"] / np.max(np.abs(e["work_growth"]))
    assert 0 < share < summary.GROWTH_DRIFT_EXPECTED and s["drift_note"].endswith(f"here {share:.2g} of |work_growth|")
    assert 0 < s["balance_drift"] < 0.05
    # a balance that jumps by a fifth of the booked work is not the integrator's: said so
    bad = tmp_path / "bad"
    shutil.copytree(out, bad)
    lines = (bad / "energy.csv").read_text().splitlines()
    col = lines[0].split(",").index("balance")
    last = lines[-1].split(",")
    last[col] = repr(float(last[col]) + 0.2 * float(np.max(np.abs(e["work_growth"]))))
    (bad / "energy.csv").write_text("\n".join(lines[:-1] + [",".join(last)]) + "\n")
    assert "more than the integrator's error" in summary.summarize(bad)["drift_note"]
    plain = tmp_path / "melt"
    (tmp_path / "melt.ini").write_text(MELT.replace("dir = out", "dir = melt"))
    (tmp_path / "rows.csv").write_text(ROWS)
    assert run(dem2d, ["melt.ini"], tmp_path).returncode == 0
    assert summary.summarize(plain)["drift_note"] is None


def test_check_refuses_what_a_run_refuses_about_its_directory(dem2d, case):
    """--check looks beside a finished run, but a file where the directory
    should be is an error for it as for a run; --quiet keeps stderr empty."""
    (case / "afile").write_text("not a directory")
    for args in (["cfg/melt.ini", "-o", "afile", "--check"], ["cfg/melt.ini", "-o", "afile"]):
        r = run(dem2d, args, case)
        assert r.returncode == 2 and "afile: exists and is not a directory" in r.stderr
    assert (case / "afile").read_text() == "not a directory"
    r = run(dem2d, ["cfg/melt.ini", "--check", "--quiet"], case)
    assert r.returncode == 0 and r.stderr == "" and r.stdout.startswith("; dem2d")


def test_errors_after_an_override_name_it(dem2d, case):
    """A cross-field rule an --unset broke is reported at the file's line of
    the other key; the errors end with what the command line changed."""
    r = run(dem2d, ["cfg/melt.ini", "--check", "--unset", "domain.periodic_x", "--set", "run.seed=3"], case)
    assert r.returncode == 2
    lines = r.stderr.splitlines()
    assert any("[domain] wall_stiffness: required when an edge is a wall" in x for x in lines)
    assert "dem2d: note: the file as changed on the command line by --unset domain.periodic_x --set run.seed=3" \
        in lines
