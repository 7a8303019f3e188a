"""A checkpoint is verified whole, or not used (issue 12).

Fletcher-32 covered the chunks of data, not HDF5's metadata, so one bit
flipped elsewhere passed: the chunk index of particles/vx lost its entry and
vx was resumed as zeros; the root step attribute said 88 instead of 600 and
the resume deleted snapshots and log rows; the stored configuration changed
and the user was told the configuration differs; a chunk length grew by 2^28
and the reader allocated gigabytes. Now every HDF5 file dem2d writes starts
with a sum block (its length and the CRC-32C of its bytes, tests/sumblock.py)
that is checked before HDF5 reads it, and every size is checked against the
file's length before anything is allocated.

Each case damages a real checkpoint of a small run (40 grains, walls, a
layered probe group) at a place found with h5py, then resumes. The outcome
must be one of two: the damaged file is passed over with a warning naming it
and what is wrong, the run goes on from the checkpoint before it (exit 0) and
ends with the bits of an uninterrupted run, no snapshot or log row before
that checkpoint touched; or a refusal with exit 2. Never exit 0 with wrong
results. The same for snapshots and checkpoints used by [particles] from.

Where a test recomputes the sum block after its change (sumblock.reseal: the
file then passes the checksum, as a crafted file would), the size checks
behind it must refuse it, fast and in little memory.
"""
import random
import resource
import shutil
import struct
import subprocess
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

import sumblock
from conftest import SANITIZED
from dem2d_analysis import io

RUN = """[run]
steps = {steps}
dt = auto
seed = 3
[domain]
xmin = 0
xmax = 1
ymin = 0
ymax = 2
wall_stiffness = 1e6
gravity_y = -9.81
[material.quartz]
density = 2650
attraction = false
kn = 1e6
ks = 5e5
friction = 0.5
local_damping = 0.7
normal_damping = 0.3
[wall.floor]
x1 = 0
y1 = 0.05
x2 = 1
y2 = 0.05
kn = 1e6
ks = 5e5
friction = 0.5
[group.probe]
motion = prescribed
vy = -0.1
layers = 2
[particles.g]
generator = random
material = quartz
radius_min = 0.03
radius_max = 0.05
count = 40
ymin = 0.06
[particles.p]
generator = hex
material = quartz
radius = 0.03
xmin = 0.4
xmax = 0.5
ymin = 1.8
ymax = 1.9
group = probe
[output]
log_every = 50
snapshot_every = 100
checkpoint_every = 100
"""
FROM = RUN.format(steps=100).split("[particles.g]")[0] + "[particles]\nfrom = {source}\n[output]\nlog_every = 50\n"
NEWEST, BEFORE, END = 600, 500, 700
FLIPS = 150  # random single-bit flips of the sweep


@pytest.fixture(scope="module")
def runs(tmp_path_factory, dem2d):
    """'full': 700 steps uninterrupted; 'part': the same run stopped at 600,
    with checkpoints at 500 and 600."""
    d = tmp_path_factory.mktemp("integrity")
    for name, steps in (("full", END), ("part", NEWEST)):
        (d / f"{name}.ini").write_text(RUN.format(steps=steps))
        res = subprocess.run([str(dem2d), f"{name}.ini", "-o", name, "--quiet"], cwd=d, capture_output=True,
                             text=True, timeout=60)
        assert res.returncode == 0, res.stderr
    return d


def is_asan(dem2d):
    """A sanitizer build (DEM2D_SANITIZED, or found in the binary): no
    address-space limit there (ASan maps terabytes of shadow memory), and no
    timing; the refusal itself is still checked."""
    return SANITIZED or b"__asan_init" in Path(dem2d).read_bytes()


def copy_part(runs, tmp_path):
    shutil.copytree(runs / "part", tmp_path / "part")
    return tmp_path / "part"


def ckpt(run, step=NEWEST):
    return run / "checkpoints" / f"ckpt_{step:010d}.h5"


def flip(path, offset, bit):
    with open(path, "r+b") as f:
        f.seek(offset)
        byte = f.read(1)[0]
        f.seek(offset)
        f.write(bytes([byte ^ (1 << bit)]))


def resume(dem2d, cwd, run="part", steps=END, limit_as=None, timeout=60):
    def limited():
        resource.setrlimit(resource.RLIMIT_AS, (limit_as, limit_as))

    return subprocess.run([str(dem2d), "--resume", run, "--set", f"run.steps={steps}", "--quiet"], cwd=cwd,
                          capture_output=True, text=True, errors="replace", timeout=timeout,
                          preexec_fn=limited if limit_as else None)


def same_run(a, b):
    """Same bytes in energy.csv, same bits in the final snapshot and probes.h5;
    '' or what differs."""
    if (a / "energy.csv").read_bytes() != (b / "energy.csv").read_bytes():
        return "energy.csv differs"
    with h5py.File(a / "probes.h5", "r") as ha, h5py.File(b / "probes.h5", "r") as hb:
        for g in ha:
            for k in ha[g]:
                if not np.array_equal(ha[g][k][()], hb[g][k][()]):
                    return f"probes.h5 {g}/{k} differs"
    sa, sb = Path(io.list_snapshots(a)[-1]), Path(io.list_snapshots(b)[-1])
    if sa.name != sb.name:
        return f"final snapshots {sa.name}, {sb.name}"
    with h5py.File(sa, "r") as ha, h5py.File(sb, "r") as hb:
        for k in ha["particles"]:
            if not np.array_equal(ha["particles"][k][()], hb["particles"][k][()]):
                return f"final snapshot's particles/{k} differs"
    return ""


def assert_fell_back(res, runs, run, damaged, why=""):
    """Passed over with a warning naming the file (and why), resumed from the
    checkpoint before it, the bits of the uninterrupted run, and nothing
    written before that checkpoint removed or changed."""
    assert res.returncode == 0, res.stderr
    assert f"{damaged.name} is damaged or incomplete" in res.stderr, res.stderr
    assert why in res.stderr, res.stderr
    assert "configuration differs" not in res.stderr
    assert same_run(runs / "full", run) == "", res.stderr
    for s in io.list_snapshots(runs / "part"):
        if io.snapshot_step(s) <= BEFORE:
            assert (run / "snapshots" / Path(s).name).read_bytes() == Path(s).read_bytes(), s
    rows = [r for r in (runs / "part" / "energy.csv").read_text().splitlines(True)]
    head = "".join(r for r in rows if not r[0].isdigit() or int(r.split(",")[0]) <= BEFORE)
    assert (run / "energy.csv").read_text().startswith(head)


# ------------------------------------------------------- locating bytes


def chunk_index_entries(path, name):
    """Offset of the 'entries used' count of the B-tree node indexing the
    (one) chunk of dataset name: a bit of it lost, HDF5 reads the dataset
    as fill values."""
    with h5py.File(path, "r") as h:
        info, base = h[name].id.get_chunk_info(0), h.userblock_size
    data = Path(path).read_bytes()
    # the index holds addresses from HDF5's base, after the user block
    key = struct.pack("<IIQQQ", info.size, info.filter_mask, 0, 0, info.byte_offset - base)
    at = data.find(key) - 24  # the node header: 'TREE', type, level, entries used, two siblings
    assert data.count(key) == 1 and data[at:at + 4] == b"TREE", name
    return at + 6


def confirmed(path, tmp_path, candidates, bit, changed):
    """The first offset of candidates whose bit, flipped in a copy, makes
    changed(h5py file) true."""
    probe = tmp_path / "probe.h5"
    data = Path(path).read_bytes()
    for at in candidates:
        probe.write_bytes(data)
        flip(probe, at, bit)
        try:
            with h5py.File(probe, "r") as h:
                if changed(h):
                    return at
        except (OSError, KeyError, ValueError):
            pass
    pytest.fail(f"{path}: no place found")


def chunk_length(path, tmp_path, name):
    """Offset of the byte with bit 28 of the chunk length (4 bytes) in the
    layout message of name."""
    with h5py.File(path, "r") as h:
        d = h[name]
        start, chunk, size = h5py.h5o.get_info(d.id).addr, d.chunks[0], d.dtype.itemsize
    data = Path(path).read_bytes()
    pattern = struct.pack("<II", chunk, size)
    hits = [k for k in range(start, start + 2048) if data[k:k + 8] == pattern]
    return confirmed(path, tmp_path, [k + 3 for k in hits], 28 % 8, lambda h: h[name].chunks[0] == chunk + 2**28)


def storage_size(path, tmp_path, name):
    """Offset of the byte with bit 28 of the storage size (8 bytes) in the
    layout message of a contiguous dataset."""
    with h5py.File(path, "r") as h:
        d = h[name]
        start, stored = h5py.h5o.get_info(d.id).addr, d.id.get_storage_size()
    data = Path(path).read_bytes()
    hits = [k for k in range(start, start + 2048) if data[k:k + 8] == struct.pack("<Q", stored)]
    return confirmed(path, tmp_path, [k + 3 for k in hits], 28 % 8,
                     lambda h: h[name].id.get_storage_size() != stored)


def root_attribute(path, tmp_path, name, value, bit):
    """Offset of the byte holding the given bit of an int64 root attribute."""
    data = Path(path).read_bytes()
    pattern = struct.pack("<q", value)
    hits = [k + bit // 8 for k in range(len(data) - 8) if data[k:k + 8] == pattern]
    return confirmed(path, tmp_path, hits, bit % 8, lambda h: int(h.attrs[name]) == value ^ (1 << bit))


# ---------------------------------------------------------------- tests


def test_every_file_carries_a_sum_block_that_matches(runs):
    files = [*(runs / "part" / "checkpoints").glob("*.h5"), *(runs / "part" / "snapshots").glob("*.h5"),
             runs / "part" / "probes.h5"]
    assert len(files) >= 9
    for f in files:
        assert sumblock.verify(f), f
        with h5py.File(f, "r") as h:
            assert h.userblock_size == sumblock.SUM_BYTES


def test_a_checkpoint_holds_nothing_of_variable_length(runs):
    """libhdf5 reads variable-length strings from its global heap with the
    lengths the file states; a checkpoint has none, so its reader never
    goes there (the configuration is the dataset config)."""
    def fixed(dtype):
        info = h5py.check_string_dtype(dtype)
        return h5py.check_vlen_dtype(dtype) is None and (info is None or info.length is not None)

    for f in (runs / "part" / "checkpoints").glob("*.h5"):
        with h5py.File(f, "r") as h:
            assert bytes(h["config"][()]).decode() == (runs / "part" / "config.ini").read_text()
            objects = [h]
            h.visititems(lambda n, o: objects.append(o))
            for o in objects:
                for k in o.attrs:
                    assert fixed(o.attrs.get_id(k).dtype), f"{f.name}: {o.name} attribute {k}"
                if isinstance(o, h5py.Dataset):
                    assert fixed(o.dtype), f"{f.name}: {o.name}"


def test_a_crafted_heap_length_is_never_read(runs, dem2d, tmp_path):
    """A variable-length config attribute added (as format 2 had one) whose
    global-heap object says it is 2^28 bytes longer, behind a matching sum:
    libhdf5 1.10 read it past its buffer (SIGSEGV). dem2d reads no such
    string, and resumes from the checkpoint as if the attribute were not
    there."""
    run = copy_part(runs, tmp_path)
    text = (run / "config.ini").read_text()
    with sumblock.edit(ckpt(run)) as h:
        h.attrs["config"] = text
    data = ckpt(run).read_bytes()
    at = data.find(b"GCOL")
    assert at > 0 and struct.unpack("<Q", data[at + 24:at + 32])[0] == len(text.encode())
    flip(ckpt(run), at + 24 + 3, 28 % 8)
    sumblock.reseal(ckpt(run))
    res = resume(dem2d, tmp_path)
    assert res.returncode == 0 and res.stderr == "", res.stderr
    assert same_run(runs / "full", run) == ""


def test_an_intact_checkpoint_resumes_to_the_bits(runs, dem2d, tmp_path):
    run = copy_part(runs, tmp_path)
    res = resume(dem2d, tmp_path)
    assert res.returncode == 0 and res.stderr == "", res.stderr
    assert same_run(runs / "full", run) == ""
    assert all(sumblock.verify(f) for f in (run / "checkpoints").glob("*.h5"))


@pytest.mark.parametrize("name", ["particles/vx", "particles/id", "clock/step", "neighbours/x0"])
def test_a_lost_chunk_index_entry_is_not_resumed_as_zeros(name, runs, dem2d, tmp_path):
    """(before: exit 0, the dataset read back as fill values)"""
    run = copy_part(runs, tmp_path)
    flip(ckpt(run), chunk_index_entries(ckpt(run), name), 0)
    assert_fell_back(resume(dem2d, tmp_path), runs, run, ckpt(run), "do not match their checksum")


def test_a_lost_chunk_index_entry_with_a_matching_checksum_is_refused(runs, dem2d, tmp_path):
    """A file whose checksum matches (crafted, or damaged before the sum was
    taken) with a chunk missing from the index: the chunk count says so."""
    run = copy_part(runs, tmp_path)
    flip(ckpt(run), chunk_index_entries(ckpt(run), "particles/vx"), 0)
    sumblock.reseal(ckpt(run))
    assert_fell_back(resume(dem2d, tmp_path), runs, run, ckpt(run), "particles/vx has 0 of its 1 chunks stored")


def test_a_flipped_step_attribute_deletes_nothing(runs, dem2d, tmp_path):
    """600 -> 88 (before: exit 0, snapshots and log rows 100 .. 600 deleted)"""
    run = copy_part(runs, tmp_path)
    flip(ckpt(run), root_attribute(ckpt(run), tmp_path, "step", NEWEST, 9), 9 % 8)
    assert_fell_back(resume(dem2d, tmp_path), runs, run, ckpt(run), "do not match their checksum")


def test_a_flipped_step_attribute_with_a_matching_checksum_is_refused(runs, dem2d, tmp_path):
    run = copy_part(runs, tmp_path)
    flip(ckpt(run), root_attribute(ckpt(run), tmp_path, "step", NEWEST, 9), 9 % 8)
    sumblock.reseal(ckpt(run))
    assert_fell_back(resume(dem2d, tmp_path), runs, run, ckpt(run), "its attribute step is 88, its name says 600")


def test_a_flipped_configuration_is_damage_not_a_changed_configuration(runs, dem2d, tmp_path):
    """seed = 3 -> 2 in the stored configuration (before: refused as 'the
    configuration differs', the intact checkpoint before it not tried)"""
    run = copy_part(runs, tmp_path)
    at = ckpt(run).read_bytes().find(b"\nseed = 3\n")
    assert at > 0
    flip(ckpt(run), at + len("\nseed = "), 0)
    assert_fell_back(resume(dem2d, tmp_path), runs, run, ckpt(run), "do not match their checksum")


def test_a_flipped_chunk_length_is_damage(runs, dem2d, tmp_path):
    """particles/vx's chunks 41 -> 41 + 2^28 values (before: exit 0 without a
    word, after allocating 2 GiB chunk buffers; 4.4 GB and 9 s under a
    memory limit for a larger run)"""
    run = copy_part(runs, tmp_path)
    flip(ckpt(run), chunk_length(ckpt(run), tmp_path, "particles/vx"), 28 % 8)
    assert_fell_back(resume(dem2d, tmp_path), runs, run, ckpt(run), "do not match their checksum")


def test_a_flipped_chunk_length_with_a_matching_checksum_is_refused_fast(runs, dem2d, tmp_path):
    """The size check, not the checksum, must stop it: under 2 s in 1 GB of
    address space (the limit only for the plain build: ASan reserves more)."""
    run = copy_part(runs, tmp_path)
    flip(ckpt(run), chunk_length(ckpt(run), tmp_path, "particles/vx"), 28 % 8)
    sumblock.reseal(ckpt(run))
    asan = is_asan(dem2d)
    start = time.monotonic()
    res = resume(dem2d, tmp_path, limit_as=None if asan else 2**30)
    elapsed = time.monotonic() - start
    assert asan or elapsed < 2.0, f"{elapsed:.2f} s (the 200 steps after it included)"
    assert_fell_back(res, runs, run, ckpt(run), "particles/vx is stored in chunks of more values than the file's")


def test_a_checkpoint_without_a_sum_block_is_not_trusted(runs, dem2d, tmp_path):
    """As a dem2d before format 3 wrote them (rewritten by h5py: the same
    datasets and attributes, no user block): passed over, and said why."""
    run = copy_part(runs, tmp_path)
    old = tmp_path / "old.h5"
    with h5py.File(ckpt(run), "r") as a, h5py.File(old, "w") as b:
        for k in a:
            a.copy(k, b)
        for k, v in a.attrs.items():
            b.attrs[k] = v
        b.attrs["format"] = "dem2d checkpoint 2"
    shutil.copy(old, ckpt(run))
    assert_fell_back(resume(dem2d, tmp_path), runs, run, ckpt(run), "no dem2d sum block")


def test_random_single_bit_flips_never_resume_wrong(runs, dem2d, tmp_path):
    """FLIPS seeded flips anywhere in the newest checkpoint, the sum block
    included. The rule of the issue: each passed over (the run then ends
    with the uninterrupted run's bits) or refused with exit 2, never exit 0
    with wrong results. Verified whole, each flip is found, wherever it is:
    the checkpoint before it is always used."""
    rng = random.Random(12)
    data = ckpt(runs / "part").read_bytes()
    seen = {"passed over": [], "refused": [], "not noticed": [], "wrong results": [], "other exit": []}
    for trial in range(FLIPS):
        run = tmp_path / f"flip{trial}"
        shutil.copytree(runs / "part", run)
        bit = rng.randrange(8 * len(data))
        flip(ckpt(run), bit // 8, bit % 8)
        res = resume(dem2d, tmp_path, run=run.name)
        what = f"byte {bit // 8} bit {bit % 8}: exit {res.returncode} {res.stderr.strip()[:160]!r}"
        if res.returncode == 2:
            seen["refused"].append(what)
        elif res.returncode != 0:
            seen["other exit"].append(what)
        elif same_run(runs / "full", run):
            seen["wrong results"].append(what + " " + same_run(runs / "full", run))
        elif "is damaged or incomplete" not in res.stderr:
            seen["not noticed"].append(what)
        else:
            seen["passed over"].append(what)
        shutil.rmtree(run)
    counts = ", ".join(f"{len(v)} {k}" for k, v in seen.items())
    assert not seen["wrong results"] and not seen["other exit"], counts + "\n" + "\n".join(
        seen["wrong results"] + seen["other exit"])
    assert len(seen["passed over"]) == FLIPS, counts + "\n" + "\n".join(seen["not noticed"] + seen["refused"])


# ------------------------------------------------------- [particles] from


def start_from(dem2d, tmp_path, source, limit_as=None):
    def limited():
        resource.setrlimit(resource.RLIMIT_AS, (limit_as, limit_as))

    (tmp_path / "from.ini").write_text(FROM.format(source=source))
    return subprocess.run([str(dem2d), "from.ini", "-o", "new", "--quiet"], cwd=tmp_path, capture_output=True,
                          text=True, errors="replace", timeout=60, preexec_fn=limited if limit_as else None)


def snap(run, step=NEWEST):
    return run / "snapshots" / f"snap_{step:010d}.h5"


def test_a_snapshot_with_a_flipped_bit_is_refused(runs, dem2d, tmp_path):
    """A bit of particles/vx (snapshots have no Fletcher-32: before, the new
    run started from the wrong velocity)"""
    run = copy_part(runs, tmp_path)
    with h5py.File(snap(run), "r") as h:
        at = h["particles/vx"].id.get_offset()
    flip(snap(run), at + 8 * 3 + 6, 2)
    res = start_from(dem2d, tmp_path, snap(run))
    assert res.returncode == 2, res.stderr
    assert "[particles] from:" in res.stderr and snap(run).name in res.stderr
    assert "do not match their checksum" in res.stderr, res.stderr
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("reseal", [False, True])
def test_a_snapshot_with_a_flipped_storage_length_is_refused(reseal, runs, dem2d, tmp_path):
    """particles/x's stored length + 2^28 bytes; with the checksum recomputed,
    the size check must refuse it, in under 2 s and 1 GB (plain build)."""
    run = copy_part(runs, tmp_path)
    flip(snap(run), storage_size(snap(run), tmp_path, "particles/x"), 28 % 8)
    if reseal:
        sumblock.reseal(snap(run))
    asan = is_asan(dem2d)
    start = time.monotonic()
    res = start_from(dem2d, tmp_path, snap(run), limit_as=None if asan else 2**30)
    elapsed = time.monotonic() - start
    assert res.returncode == 2, res.stderr
    assert "[particles] from:" in res.stderr and snap(run).name in res.stderr
    assert ("particles/x holds" if reseal else "do not match their checksum") in res.stderr, res.stderr
    assert asan or elapsed < 2.0, f"{elapsed:.2f} s"


def test_a_snapshot_without_a_sum_block_is_not_trusted(runs, dem2d, tmp_path):
    run = copy_part(runs, tmp_path)
    old = tmp_path / "old.h5"
    with h5py.File(snap(run), "r") as a, h5py.File(old, "w") as b:
        for k in a:
            a.copy(k, b)
        for k, v in a.attrs.items():
            b.attrs[k] = v
    res = start_from(dem2d, tmp_path, old)
    assert res.returncode == 2, res.stderr
    assert "no dem2d sum block" in res.stderr and "older" in res.stderr, res.stderr


def test_from_a_run_directory_passes_over_a_damaged_checkpoint(runs, dem2d, tmp_path):
    """The newest checkpoint lost a chunk index entry: the warning names it,
    and the new run is the one that starts from the checkpoint before it."""
    ref = tmp_path / "ref"
    ref.mkdir()
    shutil.copytree(runs / "part", ref / "part")
    ckpt(ref / "part").unlink()
    assert start_from(dem2d, ref, ref / "part").returncode == 0
    run = copy_part(runs, tmp_path)
    flip(ckpt(run), chunk_index_entries(ckpt(run), "particles/vx"), 0)
    res = start_from(dem2d, tmp_path, run)
    assert res.returncode == 0, res.stderr
    assert f"{ckpt(run).name} is damaged or incomplete" in res.stderr, res.stderr
    assert same_run(ref / "new", tmp_path / "new") == ""


def test_checkpoints_of_an_older_format_are_named_as_such_with_what_to_do(runs, dem2d, tmp_path):
    """Intact checkpoints of an earlier dem2d (their format attribute says
    format 4, behind a matching sum): not called damaged; the resume is
    refused with both formats named, the version in summary.json and the
    way on (a new run from the last snapshot with [particles] from)."""
    run = copy_part(runs, tmp_path)
    for f in sorted((run / "checkpoints").glob("ckpt_*.h5")):
        with sumblock.edit(f) as h:
            h.attrs.modify("format", np.bytes_("dem2d checkpoint 4"))
    res = resume(dem2d, tmp_path)
    assert res.returncode == 2, res.stderr
    assert "damaged" not in res.stderr, res.stderr
    assert "is a checkpoint of another dem2d" in res.stderr
    last = res.stderr.strip().splitlines()[-1]
    assert '"dem2d checkpoint 4"' in last and '"dem2d checkpoint 5"' in last, last
    assert "summary.json" in last and "[particles] from" in last and "snapshots/snap_" in last, last


def test_a_checkpoint_names_its_kernel_set_and_a_resume_on_another_says_so(runs, dem2d, tmp_path):
    """The checkpoint holds the pair kernels' set and the thread count that
    wrote it; a resume that takes another set warns, naming both (the
    continuation is equal only to rounding)."""
    import os

    run = copy_part(runs, tmp_path)
    with h5py.File(ckpt(run), "r") as h:
        written = h.attrs["kernels"].decode()
        assert written in ("portable", "avx2", "avx512") and int(h.attrs["threads"]) >= 1
    other = "portable" if written != "portable" else "avx2"
    env = dict(os.environ, DEM2D_SIMD=other)
    res = subprocess.run([str(dem2d), "--resume", str(run)], capture_output=True, text=True, env=env, timeout=120)
    if "cannot run" in res.stderr or "not in this build" in res.stderr:
        pytest.skip(f"this processor or build has no {other} kernels")
    assert res.returncode == 0, res.stderr
    warn = [x for x in res.stderr.splitlines() if "warning" in x and "pair kernels" in x]
    assert warn and written in warn[0] and other in warn[0] and "not bit for bit" in warn[0], res.stderr
