"""Fuzz the readers of dem2d-analysis with Hypothesis: a snapshot, energy.csv,
summary.json and config.ini of a real run, changed at random (bytes
flipped, inserted, cut), and for the snapshot also resealed (its sum block
recomputed, so that HDF5's own parser meets the change). A reader must
return, or raise the ValueError its command prints as one line; any other
exception is a finding, and so is a crash of the process (each batch runs
in a child process).

    python tests/fuzz/fuzz_analysis.py READER [--seconds S] [--dem2d BIN]

READER: snapshot, energy, summary, config (all: these four), or
snapshot-resealed: a forged file whose sum block matches its changed bytes
(libhdf5 1.10 can loop for ever in the global heap of a snapshot's
variable-length string attributes; a finding not yet fixed: the snapshot
would need fixed-length strings, as checkpoints have).
Exit 0 when nothing was found in S seconds (default 60) per reader, 1
otherwise, with the input that failed saved under build-fuzz/analysis/.
tests/test_analysis_fuzz.py runs each for a few hundred inputs.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
READERS = ("snapshot", "snapshot-resealed", "energy", "summary", "config")

sys.path.insert(0, os.path.join(REPO, "tests"))
from cases import SMALL_FLUID_ROWS, small_fluid  # noqa: E402

SEED_CONFIG = small_fluid(steps=20, particles="file = p.csv") + """[output]
log_every = 5
snapshot_every = 10
checkpoint_every = 0
"""


def make_seed_run(dem2d, where):
    """A small real run to mutate: its directory."""
    os.makedirs(where, exist_ok=True)
    with open(os.path.join(where, "p.csv"), "w") as f:
        f.write(SMALL_FLUID_ROWS)
    with open(os.path.join(where, "c.ini"), "w") as f:
        f.write(SEED_CONFIG)
    subprocess.run([dem2d, "c.ini", "-o", "run", "--quiet", "--force"], cwd=where, check=True)
    return os.path.join(where, "run")


def target_file(run, reader):
    return os.path.join(run, {"snapshot": "snapshots/snap_0000000010.h5",
                              "snapshot-resealed": "snapshots/snap_0000000010.h5",
                              "energy": "energy.csv", "summary": "summary.json",
                              "config": "config.ini"}[reader])


def read(run, reader):
    """What the command reads through, for one reader."""
    from dem2d_analysis import campaign, io
    from dem2d_analysis.run import Run

    if reader.startswith("snapshot"):
        s = io.read_snapshot(target_file(run, reader))
        _ = s.n, s.box, s.mass
    elif reader == "energy":
        io.read_energy(run)
    elif reader == "summary":
        campaign.read_summary(Run(run))
    else:
        io.config_dict(io.read_config(run))


def mutate(data, edits, cut):
    """data with the edits (position, byte) applied, then cut to cut bytes
    (or left whole when cut is None)."""
    b = bytearray(data)
    for pos, byte, insert in edits:
        if not b:
            break
        pos %= len(b)
        if insert:
            b.insert(pos, byte)
        else:
            b[pos] = byte
    if cut is not None:
        b = b[:cut % (len(b) + 1)]
    return bytes(b)


def batch(run, reader, examples, seed):
    """Hypothesis over one reader in this process: returns the findings."""
    from hypothesis import HealthCheck, given, settings, strategies as st

    import sumblock

    path = target_file(run, reader)
    original = open(path, "rb").read()
    findings = []
    lo = sumblock.SUM_BYTES if reader == "snapshot-resealed" else 0

    @settings(max_examples=examples, deadline=None, database=None, derandomize=False,
              suppress_health_check=list(HealthCheck))
    @given(edits=st.lists(st.tuples(st.integers(lo, max(lo, len(original) - 1)), st.integers(0, 255),
                                    st.booleans()), max_size=8),
           cut=st.one_of(st.none(), st.integers(0, len(original))))
    def one(edits, cut):
        data = mutate(original, edits, cut)
        with open(path, "wb") as f:
            f.write(data)
        if reader == "snapshot-resealed" and data[:len(sumblock.MAGIC)] == sumblock.MAGIC and len(data) > lo:
            sumblock.seal(path)
        try:
            read(run, reader)
        except ValueError:
            pass
        except Exception as e:  # a finding: keep its input
            keep = os.path.join(REPO, "build-fuzz", "analysis", reader)
            os.makedirs(keep, exist_ok=True)
            name = os.path.join(keep, f"finding-{len(findings)}-{os.getpid()}")
            shutil.copy(path, name)
            findings.append(f"{type(e).__name__}: {e} (input: {name})")

    import random
    random.seed(seed)
    try:
        one()
    finally:
        with open(path, "wb") as f:
            f.write(original)
    return findings


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("reader", choices=READERS + ("all",))
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--examples", type=int, default=300, help="inputs per child process")
    ap.add_argument("--dem2d", default=os.path.join(REPO, "build", "dem2d"))
    ap.add_argument("--child", nargs=3, metavar=("RUN", "READER", "SEED"), help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child:
        found = batch(a.child[0], a.child[1], a.examples, int(a.child[2]))
        for f in found:
            print(f)
        return 1 if found else 0
    readers = tuple(r for r in READERS if r != "snapshot-resealed") if a.reader == "all" else (a.reader,)
    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        for reader in readers:
            run = make_seed_run(a.dem2d, os.path.join(tmp, reader))
            end, n, seed = time.monotonic() + a.seconds, 0, 0
            while True:
                seed += 1
                try:
                    res = subprocess.run([sys.executable, __file__, reader, "--examples", str(a.examples),
                                          "--child", run, reader, str(seed)], capture_output=True, text=True,
                                         timeout=max(60.0, a.seconds))
                except subprocess.TimeoutExpired:
                    bad += 1
                    print(f"{reader}: a batch did not end (a reader that waits or loops)")
                    break
                n += a.examples
                if res.returncode not in (0, 1) or res.stdout.strip():
                    bad += 1
                    print(f"{reader}: exit {res.returncode}: {res.stdout.strip()[:2000]} {res.stderr.strip()[-2000:]}")
                if time.monotonic() >= end:
                    break
            print(f"{reader}: {n} inputs in {a.seconds:g} s: "
                  f"{'nothing found' if not bad else str(bad) + ' batches with findings'}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
