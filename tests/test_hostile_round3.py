"""Hostile inputs of the third round (the engine's classes): files that
are not regular files, older checkpoints (test_checkpoint_integrity.py)
and the rest as they land. Each case ends in bounded time with a clear
message, never a wait that does not end.

4. A FIFO with no writer as `[particles] from`, as the newest
   checkpoint's name or as energy.csv of a run to resume: each is refused
   (or passed over, for a checkpoint that has one before it) at once,
   saying it is not a regular file. (A particle CSV may be a pipe, as
   `dem2d` reads a stream of rows: tests/test_hostile_input.py.)
5. `[particles] from` inside the run's own output directory.
8. A crafted name with control characters in a message.
"""
import os
import subprocess

import pytest

from cases import SMALL_FLUID_ROWS, small_fluid

MELT = small_fluid() + """[output]
log_every = 10
snapshot_every = 0
checkpoint_every = 10
"""

#: under the sanitizers (make test's second pass) the tests that only read or run long are left to the plain
#: build: their C paths are the plain run's, and their time would double the pass
SANITIZED = bool(os.environ.get("DEM2D_SANITIZED"))
plain_only = pytest.mark.skipif(SANITIZED, reason="long or analysis-only: run on the plain build")

ROWS = SMALL_FLUID_ROWS


@pytest.fixture(scope="module")
def asan(dem2d):
    """Whether the binary under test is built with AddressSanitizer."""
    return b"__asan_init" in open(dem2d, "rb").read()


def run(dem2d, args, cwd, timeout=30):
    return subprocess.run([str(dem2d), *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=timeout)


def fifo(path):
    os.mkfifo(path)
    return path


def test_a_fifo_as_particles_from_is_refused_at_once(dem2d, tmp_path):
    fifo(tmp_path / "pipe")
    (tmp_path / "c.ini").write_text(MELT.format(steps=10, particles="from = pipe"))
    res = run(dem2d, ["c.ini", "-o", "out"], tmp_path)
    assert res.returncode == 2, res.stderr
    assert "c.ini:" in res.stderr and "[particles] from" in res.stderr
    assert "neither a run directory nor a regular file" in res.stderr
    assert not (tmp_path / "out").exists()


def test_a_fifo_under_the_newest_checkpoints_name_is_passed_over(dem2d, tmp_path):
    (tmp_path / "p.csv").write_text(ROWS)
    (tmp_path / "c.ini").write_text(MELT.format(steps=30, particles="file = p.csv"))
    assert run(dem2d, ["c.ini", "-o", "full", "--quiet"], tmp_path).returncode == 0
    (tmp_path / "c.ini").write_text(MELT.format(steps=20, particles="file = p.csv"))
    assert run(dem2d, ["c.ini", "-o", "part", "--quiet"], tmp_path).returncode == 0
    newest = sorted((tmp_path / "part" / "checkpoints").glob("ckpt_*.h5"))[-1]
    newest.unlink()
    fifo(newest)
    res = run(dem2d, ["--resume", "part", "--set", "run.steps=30"], tmp_path)
    assert res.returncode == 0, res.stderr
    assert f"{newest.name} is damaged or incomplete: it is not a regular file" in res.stderr
    # it went on from the checkpoint before, to the same end as the run that was not stopped
    assert (tmp_path / "part" / "energy.csv").read_text() == (tmp_path / "full" / "energy.csv").read_text()


def test_a_fifo_as_the_log_of_a_run_to_resume_is_refused(dem2d, tmp_path):
    (tmp_path / "p.csv").write_text(ROWS)
    (tmp_path / "c.ini").write_text(MELT.format(steps=20, particles="file = p.csv"))
    assert run(dem2d, ["c.ini", "-o", "part", "--quiet"], tmp_path).returncode == 0
    (tmp_path / "part" / "energy.csv").unlink()
    fifo(tmp_path / "part" / "energy.csv")
    res = run(dem2d, ["--resume", "part", "--set", "run.steps=30"], tmp_path)
    assert res.returncode != 0
    assert "energy.csv" in res.stderr and "not a regular file" in res.stderr


@pytest.mark.parametrize("source", ["stage", "stage/snapshots/snap_0000000010.h5", "./stage/../stage"])
def test_a_run_from_its_own_output_directory_is_refused_naming_both(dem2d, tmp_path, source):
    """5. from = runA with -o runA --force would clear its own source: refused
    (exit 2, the config's line and key, both paths), the first stage intact."""
    (tmp_path / "p.csv").write_text(ROWS)
    (tmp_path / "a.ini").write_text(MELT.format(steps=10, particles="file = p.csv").replace(
        "snapshot_every = 0", "snapshot_every = 10"))
    assert run(dem2d, ["a.ini", "-o", "stage", "--quiet"], tmp_path).returncode == 0
    before = {p.name: p.read_bytes() for p in (tmp_path / "stage").rglob("*") if p.is_file()}
    (tmp_path / "b.ini").write_text(MELT.format(steps=20, particles=f"from = {source}"))
    res = run(dem2d, ["b.ini", "-o", "stage", "--force"], tmp_path)
    assert res.returncode == 2, res.stderr
    assert "b.ini:" in res.stderr and "[particles] from" in res.stderr
    assert str((tmp_path / "stage").resolve()) in res.stderr and "inside the output directory" in res.stderr
    after = {p.name: p.read_bytes() for p in (tmp_path / "stage").rglob("*") if p.is_file()}
    assert after == before


def test_a_crafted_name_with_a_newline_stays_on_its_line(dem2d, tmp_path):
    """8. A snapshot whose material name holds a newline and an escape
    sequence, as [particles] from: the refusal is one line, the
    characters shown as \\xNN."""
    import numpy as np

    import sumblock

    (tmp_path / "p.csv").write_text(ROWS)
    (tmp_path / "a.ini").write_text(MELT.format(steps=10, particles="file = p.csv").replace(
        "snapshot_every = 0", "snapshot_every = 10"))
    assert run(dem2d, ["a.ini", "-o", "a", "--quiet"], tmp_path).returncode == 0
    snap = tmp_path / "a" / "snapshots" / "snap_0000000010.h5"
    with sumblock.edit(snap) as h:
        del h["materials/name"]
        h["materials/name"] = np.array([b"flu\nid\x1b[2J"])
    (tmp_path / "b.ini").write_text(MELT.format(steps=20, particles=f"from = {snap}"))
    res = run(dem2d, ["b.ini", "-o", "b"], tmp_path)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 2, res.stderr  # the problem, and the count
    assert "flu\\x0aid\\x1b[2J" in lines[0] and "\x1b" not in res.stderr


def test_a_killed_resume_of_a_finished_run_is_not_called_complete(dem2d, tmp_path):
    """2. A finished run extended with --resume, then SIGKILLed: its
    summary.json says "running", from the step the resume started at,
    with the SHA-256 of the config.ini the resume wrote; dem2d-run then
    takes it for a stopped run."""
    import hashlib
    import json
    import signal
    import time

    (tmp_path / "p.csv").write_text(ROWS)
    (tmp_path / "c.ini").write_text(MELT.format(steps=20, particles="file = p.csv"))
    assert run(dem2d, ["c.ini", "-o", "r", "--quiet"], tmp_path).returncode == 0
    summary = tmp_path / "r" / "summary.json"
    assert json.loads(summary.read_text())["status"] == "complete"
    proc = subprocess.Popen([str(dem2d), "--resume", "r", "--set", "run.steps=100000000", "--quiet"], cwd=tmp_path,
                            stderr=subprocess.PIPE)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and json.loads(summary.read_text())["status"] != "running":
        time.sleep(0.02)
    time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=20)
    s = json.loads(summary.read_text())
    assert s["status"] == "running" and s["first_step"] == 20 and s["resumed_from_step"] == 20
    assert s["config_sha256"] == hashlib.sha256((tmp_path / "r" / "config.ini").read_bytes()).hexdigest()
    # the campaign's runner resumes it, as any stopped run
    runner = os.path.join(os.path.dirname(__file__), "..", "configs", "campaigns", "dem2d-run")
    newest = max(int(f.stem.split("_")[1]) for f in (tmp_path / "r" / "checkpoints").glob("ckpt_*.h5"))
    res = subprocess.run(["sh", runner, str(dem2d), "r", "c.ini", "--set", f"run.steps={newest + 10}"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and "a stopped run; going on from its newest checkpoint" in res.stderr, res.stderr
    assert json.loads(summary.read_text())["status"] == "complete"


def test_a_resume_with_nothing_to_do_keeps_the_runs_summary(dem2d, tmp_path):
    """2. --resume of a complete run to the step it ended at: nothing is
    run, and its summary.json (its timings) stands, byte for byte."""
    (tmp_path / "p.csv").write_text(ROWS)
    (tmp_path / "c.ini").write_text(MELT.format(steps=20, particles="file = p.csv"))
    assert run(dem2d, ["c.ini", "-o", "r", "--quiet"], tmp_path).returncode == 0
    before = (tmp_path / "r" / "summary.json").read_bytes()
    res = run(dem2d, ["--resume", "r"], tmp_path)
    assert res.returncode == 0, res.stderr
    assert "nothing to do; its summary.json stands" in res.stderr
    assert (tmp_path / "r" / "summary.json").read_bytes() == before


THERMO = MELT.replace("[particles]", "[material.rock]\ndensity = 2650\nattraction = false\nkn = 1e4\n{thermo}\n[particles]")


@pytest.mark.parametrize("thermo, message", [
    ("[thermostat.t]\nmethod = kick\nmaterial = rock\nkinetic_energy = 1e-3\n",
     "c.ini:21: [thermostat.t] material: acts on no free disk (none of its disks moves freely)"),
    ("[thermostat.a]\nmethod = kick\nkinetic_energy = 1e-3\n"
     "[thermostat.b]\nmethod = langevin\nmaterial = fluid\nkinetic_energy = 1e-3\ndamping = 1\n",
     "c.ini:23: [thermostat.b] method: acts on disks that [thermostat.a] (line 19) also acts on at the same steps"),
])
def test_a_thermostat_that_could_not_hold_its_target_is_refused(dem2d, tmp_path, thermo, message):
    """7. A thermostat on no free disk never acts; two on the same disks at
    the same steps hold neither target: both refused, naming the section."""
    rows = ROWS + "12,12,0.5,rock,0,0,0,fixed\n"
    (tmp_path / "p.csv").write_text(rows.replace("x,y,radius,material", "x,y,radius,material,vx,vy,omega,motion")
                                    .replace(",fluid\n", ",fluid,0,0,0,free\n"))
    (tmp_path / "c.ini").write_text(THERMO.format(steps=10, particles="file = p.csv", thermo=thermo))
    res = run(dem2d, ["c.ini", "-o", "out"], tmp_path)
    assert res.returncode == 2, res.stderr
    assert message in res.stderr, res.stderr
    assert not (tmp_path / "out").exists()


@plain_only
def test_the_analysis_refuses_a_bit_flipped_snapshot_by_name(dem2d, tmp_path):
    """10. A snapshot with one bit flipped: dem2d-analysis checks the sum
    block as dem2d does and refuses it, naming the file, in one line with
    exit 1, where it read wrong numbers with exit 0."""
    import sys

    (tmp_path / "p.csv").write_text(ROWS)
    (tmp_path / "a.ini").write_text(MELT.format(steps=10, particles="file = p.csv").replace(
        "snapshot_every = 0", "snapshot_every = 10"))
    assert run(dem2d, ["a.ini", "-o", "a", "--quiet"], tmp_path).returncode == 0
    snap = tmp_path / "a" / "snapshots" / "snap_0000000010.h5"
    data = bytearray(snap.read_bytes())
    data[-100] ^= 0x10
    snap.write_bytes(bytes(data))
    res = subprocess.run([sys.executable, "-m", "dem2d_analysis", "distributions", "a"], cwd=tmp_path,
                         capture_output=True, text=True)
    assert res.returncode == 1
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr, res.stderr
    assert str(snap) in res.stderr or "snap_0000000010.h5" in res.stderr
    assert "do not match their CRC-32C" in res.stderr


@plain_only
def test_a_campaign_out_with_a_space_is_refused_before_anything_runs(tmp_path):
    """15. make cannot name targets with spaces: OUT='.../sp ace' made ./sp
    and configs/campaigns/ace/ in the checkout and ran another rule. It is
    refused at once, naming the Snakefile, which takes any path; nothing is
    made anywhere."""
    from conftest import REPO

    campaigns = REPO / "configs" / "campaigns"
    before = set(os.listdir(campaigns))
    out = tmp_path / "sp ace" / "runs"
    res = subprocess.run(["make", "-C", str(campaigns), "shells", f"OUT={out}"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=60)
    assert res.returncode != 0
    assert "holds a space" in res.stderr and "Snakefile" in res.stderr, res.stderr
    assert set(os.listdir(campaigns)) == before
    assert os.listdir(tmp_path) == []


@plain_only
def test_report_into_a_folder_is_refused_leaving_nothing(dem2d, tmp_path):
    """14. report -o an existing folder left a 355 kB temporary file: refused
    in one line, and no file is left beside it."""
    import sys

    (tmp_path / "p.csv").write_text(ROWS)
    (tmp_path / "a.ini").write_text(MELT.format(steps=10, particles="file = p.csv"))
    assert run(dem2d, ["a.ini", "-o", "a", "--quiet"], tmp_path).returncode == 0
    (tmp_path / "dest").mkdir()
    res = subprocess.run([sys.executable, "-m", "dem2d_analysis", "report", "a", "-o", "dest"], cwd=tmp_path,
                         capture_output=True, text=True)
    assert res.returncode == 1 and "is a folder" in res.stderr and "Traceback" not in res.stderr, res.stderr
    assert sorted(os.listdir(tmp_path)) == ["a", "a.ini", "dest", "p.csv"]
    assert os.listdir(tmp_path / "dest") == []


@plain_only
def test_a_cut_last_row_of_energy_csv_is_left_out_and_the_campaign_keeps_its_runs(dem2d, tmp_path):
    """11. One cut row in energy.csv: the complete rows are read with a
    warning naming the file and line, and a campaign table of three runs
    keeps all three."""
    import sys

    import numpy as np

    from dem2d_analysis import io

    (tmp_path / "p.csv").write_text(ROWS)
    for k in range(3):
        (tmp_path / "a.ini").write_text(MELT.format(steps=30, particles="file = p.csv").replace("seed = 1",
                                                                                              f"seed = {k + 1}"))
        assert run(dem2d, ["a.ini", "-o", f"c/r{k}", "--quiet"], tmp_path).returncode == 0
    log = tmp_path / "c" / "r1" / "energy.csv"
    whole = io.read_energy(tmp_path / "c" / "r1")
    text = log.read_text()
    log.write_text(text[:text.rstrip("\n").rfind("\n") + 1] + text.rstrip("\n").splitlines()[-1][:25])
    res = subprocess.run([sys.executable, "-c", "from dem2d_analysis import io; import sys; "
                          "e = io.read_energy(sys.argv[1]); print(len(e))", str(tmp_path / "c" / "r1")],
                         capture_output=True, text=True)
    assert res.returncode == 0 and int(res.stdout) == len(whole) - 1, res.stderr
    assert f"{log}:{len(whole) + 1}: the last row is cut short" in res.stderr
    cut = io.read_energy(tmp_path / "c" / "r1")
    np.testing.assert_array_equal(cut, whole[:-1])
    res = subprocess.run([sys.executable, "-m", "dem2d_analysis", "campaign", "c", "--json"], cwd=tmp_path,
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    import json
    rows = json.loads(res.stdout)["runs"] if isinstance(json.loads(res.stdout), dict) else json.loads(res.stdout)
    assert len(rows) == 3
    # a bad row before the last is damage, named by its line
    lines = text.splitlines()
    lines[2] = lines[2].replace(",", ";", 1)
    log.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"energy.csv:3: not a row of the log"):
        io.read_energy(tmp_path / "c" / "r1")


# ---------------------------------------------------------------- dem2d-analysis on bad inputs

COMMANDS = [
    ["extraction", "{d}"], ["distributions", "{d}"], ["slab-tension", "{d}"], ["capillary-waves", "{d}"],
    ["surface-energy", "{d}"], ["pore-sample", "{d}", "-o", "{t}/s.csv"], ["hydrate-texture", "{d}"],
    ["pore-stress", "{d}"], ["laplace", "{d}"], ["texture-map", "{d}"], ["render", "{d}", "-o", "{t}/r.png"],
    ["movie", "{d}", "-o", "{t}/m.gif"], ["report", "{d}", "-o", "{t}/r.html"], ["campaign", "{d}"],
    ["figure", "10", "{d}", "-o", "{t}/f.png"], ["layout", "{d}"], ["summary", "{d}"],
]


def _inputs(dem2d, root):
    """The classes of bad input, each a directory: missing, empty, foreign,
    looping, and a run whose files are damaged or truncated."""

    out = {"missing": root / "nosuch", "empty": root / "empty"}
    out["empty"].mkdir()
    foreign = root / "foreign"
    (foreign / "snapshots").mkdir(parents=True)
    (foreign / "config.ini").write_bytes(b"\x00\x01 not a configuration \xff")
    (foreign / "energy.csv").write_text("a;b\n1;2\n")
    (foreign / "snapshots" / "snap_0000000000.h5").write_bytes(b"GIF89a" + b"\0" * 600)
    out["foreign"] = foreign
    loop = root / "loop" / "a"
    loop.mkdir(parents=True)
    os.symlink("..", loop / "up")
    out["looping"] = root / "loop"
    (root / "p.csv").write_text(ROWS)
    (root / "a.ini").write_text(MELT.format(steps=20, particles="file = p.csv").replace(
        "snapshot_every = 0", "snapshot_every = 10"))
    assert run(dem2d, ["a.ini", "-o", "damaged", "--quiet"], root).returncode == 0
    assert run(dem2d, ["a.ini", "-o", "truncated", "--quiet"], root).returncode == 0
    for s in (root / "damaged" / "snapshots").glob("*.h5"):
        b = bytearray(s.read_bytes())
        b[len(b) // 2] ^= 1
        s.write_bytes(bytes(b))
    (root / "damaged" / "summary.json").write_text("{ not json")
    for s in (root / "truncated" / "snapshots").glob("*.h5"):
        s.write_bytes(s.read_bytes()[:700])
    (root / "truncated" / "energy.csv").write_text((root / "truncated" / "energy.csv").read_text()[:50])
    out["damaged"], out["truncated"] = root / "damaged", root / "truncated"
    return out


@plain_only
def test_every_analysis_command_refuses_every_bad_input_in_one_line(dem2d, tmp_path):
    """12, 13. Each command on each class of bad input: exit non-zero (or 0
    where it can still say something true), at most one line besides
    warnings, never a traceback, and it ends (a link back up the tree is no
    loop)."""
    import sys

    inputs = _inputs(dem2d, tmp_path)
    failures = []
    for name, d in inputs.items():
        for cmd in COMMANDS:
            args = [a.format(d=d, t=tmp_path) for a in cmd]
            res = subprocess.run([sys.executable, "-m", "dem2d_analysis", *args], cwd=tmp_path,
                                 capture_output=True, text=True, timeout=120)
            lines = [x for x in res.stderr.splitlines() if "warning:" not in x]
            if "Traceback" in res.stderr or len(lines) > 1 or (res.returncode == 0 and name != "looping"):
                failures.append(f"{cmd[0]} on {name}: exit {res.returncode}: {res.stderr.strip()[-300:]!r}")
    assert not failures, "\n".join(failures)


@plain_only
def test_the_inputs_that_gave_tracebacks_give_one_line(dem2d, tmp_path):
    """12. Each input that gave a traceback or a bare message: movie --fps 0,
    render of a snapshot with no disks, hydrate-texture of a run without
    grains, figure 7 of a run that is not of shells.ini, distributions of a
    disk too large for its periodic box."""
    import sys

    def analysis(*args):
        return subprocess.run([sys.executable, "-m", "dem2d_analysis", *map(str, args)], cwd=tmp_path,
                              capture_output=True, text=True, timeout=120)

    (tmp_path / "p.csv").write_text(ROWS)
    (tmp_path / "a.ini").write_text(MELT.format(steps=20, particles="file = p.csv").replace(
        "snapshot_every = 0", "snapshot_every = 10").replace("[particles]", "[decay]\nmaterial = fluid\nrate = 0.5\n"
                                                             "min_radius = 0.1\nstart_step = 5\n[particles]"))
    assert run(dem2d, ["a.ini", "-o", "gone", "--quiet"], tmp_path).returncode == 0
    (tmp_path / "big.csv").write_text("x,y,radius,material\n10,10,4.5,fluid\n")
    (tmp_path / "b.ini").write_text(MELT.format(steps=10, particles="file = big.csv").replace("20\n", "12\n"))
    assert run(dem2d, ["b.ini", "-o", "big", "--quiet"], tmp_path).returncode == 0
    from conftest import REPO

    assert run(dem2d, [REPO / "configs" / "paper" / "laplace.ini", "-o", "cluster", "--quiet", "--set",
                       "run.steps=300"], tmp_path).returncode == 0
    cases = [
        (analysis("hydrate-texture", "cluster"), "a pore is bounded by three grains at least"),
        (analysis("movie", "gone", "--fps", "0", "-o", "m.gif"), "--fps: '0' is not a number > 0"),
        (analysis("render", "gone", "--color", "speed", "-o", "r.png"), "no disks to draw"),
        (analysis("hydrate-texture", "gone"), "the configuration has no [growth]"),
        (analysis("figure", "7", "gone", "-o", "f.png"), "not a run of configs/paper/shells.ini"),
        (analysis("distributions", "big"), "does not fit the periodic box"),
    ]
    for res, message in cases:
        assert res.returncode != 0 and "Traceback" not in res.stderr, res.stderr
        assert message in res.stderr, (message, res.stderr)


def test_an_impossible_expand_fraction_is_refused_at_once(dem2d, tmp_path):
    """9. 0.95 for 10^5 disks of a size ratio 0.77 ran for 15 s and more:
    no packing of such disks passes pi / sqrt 12, so it is refused at once,
    naming the key and the bound."""
    import time

    from conftest import REPO

    start = time.monotonic()
    res = run(dem2d, [REPO / "configs" / "paper" / "pore_packing.ini", "-o", "out", "--set",
                      "particles.grains.area_fraction=0.95", "--set", "particles.grains.count=100000"], tmp_path)
    assert time.monotonic() - start < 5
    assert res.returncode == 2 and "[particles.grains] area_fraction: 0.95 cannot be packed" in res.stderr
    assert "pi / sqrt(12) = 0.9069" in res.stderr


def test_out_of_memory_while_writing_is_an_error_that_names_memory(dem2d, tmp_path, asan):
    """3. Under an address-space limit anywhere between start-up and the
    run's peak, a growing run (hydrate_silt.ini to just past its growth)
    ends with exit 0, or exit 1 and a message that names memory, never a
    signal from inside libhdf5; the newest checkpoint it left resumes to
    the bits of the run without a limit."""
    import resource

    from conftest import REPO

    if asan:
        pytest.skip("AddressSanitizer cannot run under RLIMIT_AS")
    ini = REPO / "configs" / "paper" / "hydrate_silt.ini"
    args = ["--quiet", "--set", "run.steps=13000", "--set", "output.checkpoint_every=500"]
    assert run(dem2d, [ini, "-o", "free", *args], tmp_path, timeout=300).returncode == 0
    outcomes = []
    for mb in (28, 29, 30, 31, 32, 33, 34, 36, 40, 45, 50):
        def limit(mb=mb):
            resource.setrlimit(resource.RLIMIT_AS, (mb << 20, mb << 20))
            resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
        d = f"lim{mb}"
        res = subprocess.run([str(dem2d), ini, "-o", d, *args], cwd=tmp_path, capture_output=True, text=True,
                             timeout=300, preexec_fn=limit)
        outcomes.append((mb, res.returncode))
        if "error while loading shared libraries" in res.stderr:
            continue  # below what the loader needs: dem2d never ran
        assert res.returncode in (0, 1), (mb, res.returncode, res.stderr[-500:])
        if res.returncode == 1:
            assert "memory" in res.stderr, (mb, res.stderr[-500:])
            if (tmp_path / d / "checkpoints").is_dir() and any((tmp_path / d / "checkpoints").glob("ckpt_*.h5")):
                back = run(dem2d, ["--resume", d, "--quiet"], tmp_path, timeout=300)
                assert back.returncode == 0, back.stderr
                assert (tmp_path / d / "energy.csv").read_text() == (tmp_path / "free" / "energy.csv").read_text()
    assert any(rc == 1 for _, rc in outcomes) and any(rc == 0 for _, rc in outcomes), outcomes


@plain_only
def test_a_stop_at_any_step_resumes_to_the_bits_and_its_snapshot_is_the_steps(dem2d, tmp_path):
    """1. Stops (as SIGTERM would, DEM2D_STOP_AFTER_STEP) at 20 steps of the
    silt pore's growth, snapshot steps and split steps among them, with
    normal contact damping and a Langevin thermostat on the grains: each
    stopped run resumes to the bits of the uninterrupted run (energy.csv,
    the last snapshot), and the snapshot its stop wrote equals, field for
    field, the uninterrupted run's snapshot of that step."""
    import numpy as np

    from conftest import REPO
    from dem2d_analysis import io

    ini = REPO / "configs" / "paper" / "hydrate_silt.ini"
    common = ["--quiet", "--set", "material.quartz.normal_damping=0.3", "--set", "growth.start_step=200",
              "--set", "output.log_every=10", "--set", "output.checkpoint_every=100"]
    text = ini.read_text() + ("\n[thermostat.grains]\nmethod = langevin\nmaterial = quartz\n"
                              "kinetic_energy = 1e-15\ndamping = 1e6\n")
    (tmp_path / "c.ini").write_text(text.replace("file = hydrate_silt.csv", f"file = {ini.parent}/hydrate_silt.csv"))
    end = 520
    full = run(dem2d, ["c.ini", "-o", "full", *common, "--set", f"run.steps={end}", "--set",
                       "output.snapshot_every=10"], tmp_path, timeout=300)
    assert full.returncode == 0, full.stderr
    every = run(dem2d, ["c.ini", "-o", "every", *common, "--set", f"run.steps={end}", "--set",
                        "output.snapshot_every=1"], tmp_path, timeout=300)
    assert every.returncode == 0, every.stderr
    e = io.read_energy(tmp_path / "full")
    assert e["n_splits"][-1] > 0
    stops = [205, 209, 219, 229, 239, 249, 259, 269, 279, 289, 299, 309, 339, 369, 399, 429, 459, 489, 499, 509]
    import os
    for at in stops:
        d = f"stop{at}"
        env = dict(os.environ, DEM2D_STOP_AFTER_STEP=str(at))
        res = subprocess.run([str(dem2d), "c.ini", "-o", d, *common, "--set", f"run.steps={end}", "--set",
                              "output.snapshot_every=10"], cwd=tmp_path, capture_output=True, text=True, env=env,
                             timeout=300)
        assert res.returncode == 143, (at, res.stderr)
        stopped_at = at + 1
        mine = io.read_snapshot(tmp_path / d / "snapshots" / f"snap_{stopped_at:010d}.h5")
        ref = io.read_snapshot(tmp_path / "every" / "snapshots" / f"snap_{stopped_at:010d}.h5")
        for k in ref.particles:
            np.testing.assert_array_equal(mine.particles[k], ref.particles[k], err_msg=f"stop at {at}: {k}")
        back = run(dem2d, ["--resume", d, "--quiet"], tmp_path, timeout=300)
        assert back.returncode == 0, back.stderr
        assert (tmp_path / d / "energy.csv").read_text() == (tmp_path / "full" / "energy.csv").read_text(), at
        last = f"snapshots/snap_{end:010d}.h5"
        a, b = io.read_snapshot(tmp_path / d / last), io.read_snapshot(tmp_path / "full" / last)
        for k in b.particles:
            np.testing.assert_array_equal(a.particles[k], b.particles[k], err_msg=f"stop at {at}: final {k}")


@plain_only
def test_an_expand_that_cannot_finish_is_bounded_in_time(dem2d, tmp_path):
    """9. Below the provable bound, a fraction the disks cannot reach ends at
    [particles.NAME] max_seconds (default 600 s) with an error naming it."""
    import time

    from conftest import REPO

    start = time.monotonic()
    res = run(dem2d, [REPO / "configs" / "paper" / "pore_packing.ini", "-o", "out", "--set",
                      "particles.grains.area_fraction=0.9", "--set", "particles.grains.count=20000", "--set",
                      "particles.grains.max_seconds=2"], tmp_path, timeout=120)
    assert time.monotonic() - start < 30
    assert res.returncode == 2 and "[particles.grains] max_seconds: 2 s passed" in res.stderr, res.stderr


@plain_only
@pytest.mark.parametrize("at", [1499, 1503, 1550])
def test_a_stop_with_a_layered_probe_and_a_thermostat_resumes_to_the_bits(dem2d, tmp_path, at):
    """1. The Du Nouy run (a melted fluid under Langevin, gravity, walls and
    a rigid probe pulled with 24 measured layers, probes.h5) stopped as by
    SIGTERM, on and off its snapshot steps: the resumed run's energy.csv,
    probes.h5 layers and last snapshot are those of the run not stopped."""
    import os

    import numpy as np

    from conftest import REPO
    from dem2d_analysis import io
    from dem2d_analysis.run import read_probes

    ini = REPO / "configs" / "paper" / "du_nouy.ini"
    common = ["--quiet", "--set", "run.steps=1600", "--set", "output.snapshot_every=100", "--set",
              "output.checkpoint_every=400", "--set", "output.log_every=10"]
    if not (tmp_path / "full").exists():
        assert run(dem2d, [ini, "-o", "full", *common], tmp_path, timeout=600).returncode == 0
    env = dict(os.environ, DEM2D_STOP_AFTER_STEP=str(at))
    res = subprocess.run([str(dem2d), ini, "-o", "stop", *common], cwd=tmp_path, capture_output=True, text=True,
                         env=env, timeout=600)
    assert res.returncode == 143, res.stderr
    back = run(dem2d, ["--resume", "stop", "--quiet"], tmp_path, timeout=600)
    assert back.returncode == 0, back.stderr
    assert (tmp_path / "stop" / "energy.csv").read_text() == (tmp_path / "full" / "energy.csv").read_text()
    a, b = read_probes(tmp_path / "stop"), read_probes(tmp_path / "full")
    assert a.keys() == b.keys() and a
    for g in b:
        for k in b[g]:
            np.testing.assert_array_equal(a[g][k], b[g][k], err_msg=f"{g}/{k}")
    last = "snapshots/snap_0000001600.h5"
    sa, sb = io.read_snapshot(tmp_path / "stop" / last), io.read_snapshot(tmp_path / "full" / last)
    for k in sb.particles:
        np.testing.assert_array_equal(sa.particles[k], sb.particles[k], err_msg=k)
