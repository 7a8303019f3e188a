"""Bad input is refused before anything runs: every class of bad configuration
and bad particle-CSV row gives its exact message (FILE:LINE: [section] key:
problem), exit status 2, and no output directory, and `--check` finds
exactly the same (it reads the particle files and checks the initial state
as a run does before step 0).

Each case is ``tests/data/bad/NAME.ini`` (with ``NAME.csv`` for the CSV
cases); ``NAME.expect`` holds the stderr lines it must print."""
from pathlib import Path

import pytest

BAD = Path(__file__).resolve().parent / "data" / "bad"
CASES = sorted(p.stem for p in BAD.glob("*.ini"))

GOOD = """[run]
steps = 3
dt = 0.1

[domain]
xmin = 0
xmax = 10
ymin = 0
ymax = 10
wall_stiffness = 100

[material.fluid]
density = 1000
gamma = 0.078

[particles.box]
generator = hex
material = fluid
radius = 0.5
"""


def test_there_are_cases():
    assert len(CASES) >= 30


@pytest.mark.parametrize("mode", ["run", "check"])
@pytest.mark.parametrize("name", CASES)
def test_bad_file(name, mode, run_dem2d, tmp_path):
    out = tmp_path / "out"
    res = run_dem2d([f"{name}.ini", "-o", out] + (["--check"] if mode == "check" else []), cwd=BAD)
    lines = res.stderr.splitlines()
    for want in (BAD / f"{name}.expect").read_text().splitlines():
        assert want in lines, f"missing line {want!r} in:\n{res.stderr}"
    assert res.returncode == 2, res.stderr
    assert not out.exists(), "an output directory was created for bad input"
    assert lines[-1].startswith("dem2d: ") and "nothing was run" in lines[-1]


@pytest.mark.parametrize("setting, message", [
    ("run.steps=-1", "--set:1: [run] steps: -1 is out of range (allowed: an integer >= 0 and <= 1e+15)"),
    ("material.fluid.gama=1", "--set:1: [material.fluid] gama: unknown key (did you mean gamma?)"),
    ("run.dt", "--set:1: 'run.dt' is not SECTION.KEY=VALUE"),
    ("steps=3", "--set:1: 'steps=3' is not SECTION.KEY=VALUE"),
    ("domian.xmax=3", "--set:1: [domian] unknown section (did you mean [domain]?)"),
    ("material.fliud.gamma=0.1", "--set:1: [material.fliud] unknown section: good.ini has no [material.fliud] "
     "(did you mean [material.fluid]?) (--set changes keys of the sections a file has)"),
    ("domain.periodic_x=2", "--set:1: [domain] periodic_x: '2' is not a boolean (allowed: true, false)"),
])
def test_bad_set(setting, message, run_dem2d, tmp_path):
    (tmp_path / "good.ini").write_text(GOOD)
    res = run_dem2d(["good.ini", "-o", "out", "--set", setting], cwd=tmp_path)
    assert message in res.stderr.splitlines(), res.stderr
    assert res.returncode == 2
    assert not (tmp_path / "out").exists()


def test_set_is_validated_like_the_file(run_dem2d, tmp_path):
    """--set overrides a key; the resolved value shows in --check."""
    (tmp_path / "good.ini").write_text(GOOD)
    res = run_dem2d(["good.ini", "--check", "--set", "run.dt=0.05", "--set", "material.fluid.correction=0.8"],
                    cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "dt = 0.05" in res.stdout.splitlines()
    assert "correction = 0.8" in res.stdout.splitlines()
    assert "seed = 1" in res.stdout.splitlines()  # defaults are printed too
    # each key's help, wrapped into comment lines short enough to read back
    comments = " ".join(line[2:] for line in res.stdout.splitlines() if line.startswith("; "))
    assert ("time step, or auto: dt_safety times the critical mass-spring step, re-estimated as contacts "
            "change (allowed: a number > 0 and <= 1e+300, in s, or auto)") in comments
    assert max(len(line) for line in res.stdout.splitlines()) <= 198


@pytest.mark.parametrize("args, message", [
    ([], "dem2d: error: no configuration file given"),
    (["good.ini", "--frobnicate"], "dem2d: error: unknown option --frobnicate"),
    (["good.ini", "other.ini"], "dem2d: error: more than one configuration file (good.ini, other.ini)"),
    (["good.ini", "-o"], "dem2d: error: -o needs a value"),
    (["missing.ini"], "missing.ini: cannot open: No such file or directory"),
])
def test_bad_usage(args, message, run_dem2d, tmp_path):
    (tmp_path / "good.ini").write_text(GOOD)
    res = run_dem2d(args, cwd=tmp_path)
    assert message in res.stderr.splitlines(), res.stderr
    assert res.returncode == 2


def test_results_are_not_overwritten_without_force(run_dem2d, tmp_path):
    (tmp_path / "good.ini").write_text(GOOD)
    first = run_dem2d(["good.ini", "-o", "out", "--quiet"], cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    before = (tmp_path / "out" / "energy.csv").read_bytes()
    again = run_dem2d(["good.ini", "-o", "out", "--set", "run.steps=5"], cwd=tmp_path)
    assert again.returncode == 2
    assert ("dem2d: error: out: holds the results of an earlier run; use --force to replace them, "
            "or -o to choose another directory") in again.stderr.splitlines()
    assert (tmp_path / "out" / "energy.csv").read_bytes() == before
    forced = run_dem2d(["good.ini", "-o", "out", "--force", "--quiet", "--set", "run.steps=5"], cwd=tmp_path)
    assert forced.returncode == 0, forced.stderr
    rows = (tmp_path / "out" / "energy.csv").read_text().splitlines()
    assert rows[-1].startswith("5,")
    snaps = sorted(p.name for p in (tmp_path / "out" / "snapshots").iterdir())
    assert snaps == ["snap_0000000000.h5", "snap_0000000005.h5"]  # the old snap of step 3 is gone


def test_check_beside_a_results_directory_says_what_a_run_would_find(run_dem2d, tmp_path):
    """--check looks beside a finished run without --force (it writes
    nothing), says that a run there would need --force, and changes
    nothing, with or without --force."""
    (tmp_path / "good.ini").write_text(GOOD)
    assert run_dem2d(["good.ini", "-o", "out", "--quiet"], cwd=tmp_path).returncode == 0
    before = sorted(p.name for p in (tmp_path / "out").rglob("*"))
    res = run_dem2d(["good.ini", "-o", "out", "--check"], cwd=tmp_path)
    assert res.returncode == 0 and "out holds an earlier run's results: a run there needs --force" in res.stderr
    assert run_dem2d(["good.ini", "-o", "out"], cwd=tmp_path).returncode == 2     # as a run would find
    res = run_dem2d(["good.ini", "-o", "out", "--check", "--force"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert sorted(p.name for p in (tmp_path / "out").rglob("*")) == before   # --check removed nothing
