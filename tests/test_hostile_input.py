"""Hostile input (issue 12): a configuration, a particle CSV or a command
line that is extreme, crafted or not text at all is refused with exit 2, a
message naming FILE:LINE (or the option), and no output directory, in
bounded time and memory; what is accepted runs again as it was resolved.
By the items of the issue:

1. Disks off any physical scale (radius 1e300 or 1e-300 m, density 1e300,
   a stiffness whose contact of two overflows, a box of 1e300 m over disks
   of 1e-150 m) are refused at the set-up, naming the CSV row or block.
2. Near-coincident disks that act on each other (centres closer than 1e-6
   of the smaller radius) are refused at the set-up, naming the first two,
   in O(N): a million of them under a 1 GB address-space limit.
3. Files that are not text or never end (/dev/zero, a binary file, a
   directory, an endless pipe, a 1 MiB row, a huge file), a key before the
   first section, a section name longer than inih keeps, a subnormal
   number, a CSV with a byte order mark, messages of long or binary fields.
4. Every key of `dem2d --reference` set to hostile or extreme values either
   is refused or gives a resolved configuration that reads back to the same
   text; text values that config.ini could not hold are refused naming the
   character; lines and paths longer than inih's 200-byte line work.
5. The resolved configuration holds absolute paths: RUN/config.ini runs
   again from another folder with the same result.
6. An empty output directory is refused.

Big inputs are generated on the fly. The address-space limits apply to the
plain build only (AddressSanitizer cannot run under RLIMIT_AS).
"""
import concurrent.futures
import os
import re
import resource
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from dem2d_analysis import io

BOX = """[run]
steps = 3
dt = 0.01

[domain]
xmin = {lo}
xmax = {hi}
ymin = {lo}
ymax = {hi}
wall_stiffness = 100

[material.fluid]
density = 1000
gamma = 0.078

[material.grain]
density = 2650
attraction = false
kn = 1e5
"""


@pytest.fixture(scope="module")
def asan(dem2d):
    """Whether the binary under test is built with AddressSanitizer."""
    return b"__asan_init" in Path(dem2d).read_bytes()


def write_case(d, csv_rows, lo=0, hi=10, extra=""):
    d.mkdir(parents=True, exist_ok=True)
    (d / "p.csv").write_text("x,y,radius,material\n" + csv_rows)
    (d / "c.ini").write_text(BOX.format(lo=lo, hi=hi) + extra + "\n[particles]\nfile = p.csv\n")


def assert_refused(res, out, *lines):
    got = res.stderr.splitlines()
    for want in lines:
        assert any(want in g for g in got), f"no line with {want!r} in:\n{res.stderr}"
    assert res.returncode == 2, res.stderr
    assert got[-1].startswith("dem2d: ") and "nothing was run" in got[-1], res.stderr
    assert not out.exists(), "an output directory was created for bad input"


# ------------------------------------------------------------ 1. scales

HUGE = dict(lo=-1e300, hi=1e300)


@pytest.mark.parametrize("mode", ["run", "check"])
@pytest.mark.parametrize("rows, box, extra, message", [
    ("0,0,1e300,fluid\n", HUGE, "", "p.csv:2: the disk of radius 1e+300 m (material fluid) has a mass of inf kg"),
    ("5,5,1e-300,fluid\n", {}, "", "p.csv:2: the disk of radius 1e-300 m (material fluid) has a mass of 0 kg"),
    ("0,0,1000,fluid\n", HUGE, "[material.fluid]\n", "has a moment of inertia of inf kg m^2"),
    ("5,5,0.5,grain\n", {}, "", "has a normal stiffness of 1e+200 N/m (kn), beyond what a contact of two computes"),
    ("5,5,0.5,fluid\n", {}, "", "has a normal stiffness of 1.68e+302 N/m (stiffness_factor * 42 gamma"),
    ("0,0,1e-150,fluid\n3,3,1e-150,fluid\n", HUGE, "",
     "p.csv:2: the domain (2e+300 x 2e+300 m) over the diameter of this disk (2e-150 m) is more cells than a double"),
])
def test_disks_off_scale_are_refused_at_their_row(run_dem2d, tmp_path, mode, rows, box, extra, message):
    write_case(tmp_path, rows, **box)
    sets = {"inertia": ["--set", "material.fluid.density=1e300"],
            "1e+200": ["--set", "material.grain.kn=1e200"],
            "1.68e+302": ["--set", "material.fluid.gamma=1e300"],
            "cells": ["--set", "material.fluid.density=1e300"]}
    args = next((v for k, v in sets.items() if k in message), [])
    res = run_dem2d(["c.ini", "-o", "out", *args] + (["--check"] if mode == "check" else []), cwd=tmp_path,
                    timeout=20)
    assert_refused(res, tmp_path / "out", message)


def test_a_block_off_scale_is_named_by_its_section(run_dem2d, tmp_path):
    write_case(tmp_path, "5,5,0.5,fluid\n", extra="[particles.dust]\ngenerator = random\nmaterial = fluid\n"
               "radius_min = 1e-200\nradius_max = 1e-200\ncount = 2\n")
    res = run_dem2d(["c.ini", "-o", "out"], cwd=tmp_path, timeout=20)
    assert_refused(res, tmp_path / "out", "c.ini:20: [particles.dust] the disk of radius 1e-200 m (material fluid) "
                   "has a mass of 0 kg")


def test_a_disk_whose_kinetic_energy_overflows_is_refused(run_dem2d, tmp_path):
    write_case(tmp_path, "")
    (tmp_path / "p.csv").write_text("x,y,radius,material,vx\n5,5,0.5,fluid,1e300\n")
    res = run_dem2d(["c.ini", "-o", "out"], cwd=tmp_path, timeout=20)
    assert_refused(res, tmp_path / "out", "p.csv:2: the disk of radius 0.5 m (material fluid) has a kinetic energy "
                   "that is not finite (velocity (1e+300, 0) m/s, spin 0 1/s)")


def test_physical_extremes_still_run(run_dem2d, tmp_path):
    """A 1 um disk and a 1 km disk, a stiff grain, a box a million disks
    wide: on scale, so they run."""
    write_case(tmp_path, "5,5,1e-6,grain\n5e5,5e5,1000,grain\n", hi=1e6)
    res = run_dem2d(["c.ini", "-o", "out", "--quiet", "--set", "material.grain.kn=1e12"], cwd=tmp_path,
                    timeout=20)
    assert res.returncode == 0, res.stderr


# ------------------------------------------------------ 2. near-coincident

def test_a_million_near_coincident_rows_are_refused_fast_in_bounded_memory(dem2d, tmp_path, asan):
    """10^6 disks 1e-12 m apart (each within 1e-6 radii of the next) were
    4 GB of neighbour list before "out of memory"; the set-up's grid check
    names the first pair, under 1 GB of address space, in seconds."""
    with open(tmp_path / "p.csv", "w") as f:
        f.write("x,y,radius,material\n")
        f.writelines(f"{5 + i * 1e-12!r},5,0.5,fluid\n" for i in range(1_000_000))
    (tmp_path / "c.ini").write_text(BOX.format(lo=0, hi=10000) + "[particles]\nfile = p.csv\n")

    def limited():
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))

    start = time.monotonic()
    res = subprocess.run([str(dem2d), "c.ini", "-o", "out"], cwd=tmp_path, capture_output=True, text=True,
                         timeout=60, preexec_fn=None if asan else limited)
    assert time.monotonic() - start < (20 if asan else 5)
    assert_refused(res, tmp_path / "out", "p.csv:3: the disk at (5.0000000000010001, 5) is 1e-12 m from the centre "
                   "of the disk of line 2, less than 1e-06 of the smaller radius (0.5 m): two disks that act on each "
                   "other need a distance between them that sets the direction of their force")
    assert res.stderr.splitlines()[-1] == "dem2d: 1 error in the input; nothing was run"


@pytest.mark.parametrize("rows, periodic, message", [
    # a small disk near the centre of a large one: the pair's smaller radius sets the distance
    ("5,5,1,fluid\n2,2,0.01,fluid\n5.000000005,5,0.01,fluid\n", False,
     "p.csv:4: the disk at (5.0000000050000004, 5) is 5e-09 m from the centre of the disk of line 2, less than "
     "1e-06 of the smaller radius (0.01 m)"),
    # across a periodic edge
    ("1e-9,5,0.5,fluid\n19.9999999999,5,0.5,fluid\n", True, "p.csv:3: the disk at (19.999999999900002, 5) is 1.1e-09 m "
     "from the centre of the disk of line 2"),
])
def test_near_coincident_pairs_are_found_across_sizes_and_edges(run_dem2d, tmp_path, rows, periodic, message):
    write_case(tmp_path, rows, hi=20)
    sets = ["--set", "domain.periodic_x=true"] if periodic else []
    res = run_dem2d(["c.ini", "-o", "out", "--check", *sets], cwd=tmp_path, timeout=20)
    assert_refused(res, tmp_path / "out", message)


def test_disks_just_beyond_the_threshold_or_not_interacting_are_accepted(run_dem2d, tmp_path):
    """2e-6 radii apart is far for the check (max_overlap 0 lets the
    overlap be); two fixed disks on one centre do not act on each other."""
    write_case(tmp_path, "5,5,0.5,fluid\n5.000001,5,0.5,fluid\n")
    res = run_dem2d(["c.ini", "--check", "--set", "run.max_overlap=0"], cwd=tmp_path, timeout=20)
    assert res.returncode == 0, res.stderr
    (tmp_path / "p.csv").write_text("x,y,radius,material,motion\n5,5,0.5,fluid,fixed\n5,5,0.5,fluid,fixed\n"
                                    "2,2,0.5,fluid,free\n")
    res = run_dem2d(["c.ini", "--check"], cwd=tmp_path, timeout=20)
    assert res.returncode == 0, res.stderr


# ------------------------------------------------------- 3. not text, no end

GOOD = BOX.format(lo=0, hi=10) + "\n[particles]\nfile = p.csv\n"


def run_fed(dem2d, args, cwd, feed, timeout=30, preexec_fn=None):
    """Run dem2d with its stdin fed by feed(pipe) in a thread, until dem2d
    stops reading (a broken pipe ends the feeding); stdout is dropped."""
    proc = subprocess.Popen([str(dem2d), *args], cwd=cwd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, preexec_fn=preexec_fn)

    def feeder():
        try:
            feed(proc.stdin)
            proc.stdin.close()
        except (BrokenPipeError, ValueError, OSError):
            pass

    threading.Thread(target=feeder, daemon=True).start()
    watchdog = threading.Timer(timeout, proc.kill)
    watchdog.start()
    err = proc.stderr.read()
    proc.wait()
    watchdog.cancel()
    assert proc.returncode != -9, f"killed after {timeout} s"
    return subprocess.CompletedProcess(proc.args, proc.returncode, "", err.decode("utf-8", "replace"))


def endless(chunk):
    def feed(pipe):
        while True:
            pipe.write(chunk)
    return feed


@pytest.mark.parametrize("name, value, message", [
    ("run.dt", "1e-320", "--set:1: [run] dt: '1e-320' is below the smallest normal double 2.2250738585072014e-308 "
     "(give 0 or a larger value; allowed: a number > 0 and <= 1e+300, in s, or auto)"),
    ("material.grain.kn", "1e-400", "--set:1: [material.grain] kn: '1e-400' is below the smallest normal double"),
    ("domain.gravity_y", "-4.9e-324", "--set:1: [domain] gravity_y: '-4.9e-324' is below the smallest normal double"),
])
def test_subnormal_numbers_are_named(run_dem2d, tmp_path, name, value, message):
    """Finite, but no physical value in SI units: once "not a finite number"."""
    (tmp_path / "c.ini").write_text(GOOD)
    (tmp_path / "p.csv").write_text("x,y,radius,material\n5,5,0.5,fluid\n")
    res = run_dem2d(["c.ini", "-o", "out", "--set", f"{name}={value}"], cwd=tmp_path, timeout=20)
    assert_refused(res, tmp_path / "out", message)


def refused_in_time(run_dem2d, tmp_path, args, message):
    start = time.monotonic()
    res = run_dem2d([*args, "-o", "out"], cwd=tmp_path, timeout=20)
    assert time.monotonic() - start < 10
    assert_refused(res, tmp_path / "out", message)
    assert len(res.stderr.splitlines()) <= 202   # at most 200 problems shown, then the count


@pytest.mark.parametrize("what, message", [
    ("/dev/zero", "/dev/zero:1: a NUL byte: this is not a text file (reading stopped)"),
    (".", ".: is a directory, not a configuration file"),
    ("nul.ini", "nul.ini:3: a NUL byte: this is not a text file (reading stopped)"),
    ("ctl.ini", "ctl.ini:3: the control character 0x01 (character 5): a configuration is text"),
    ("first.ini", "first.ini:1: steps: a key before the first [section] header"),
    ("sec.ini", "sec.ini:12: a section name of 59 characters (at most 49)"),
    ("huge.ini", "huge.ini:8388516: the file is larger than 16 MiB, which no configuration is (reading stopped)"),
    ("bin.ini", "bin.ini:1: "),
])
def test_configurations_that_are_not_text_are_refused_at_their_line(run_dem2d, tmp_path, what, message):
    (tmp_path / "p.csv").write_text("x,y,radius,material\n5,5,0.5,fluid\n")
    (tmp_path / "nul.ini").write_text(GOOD.replace("dt = 0.01", "dt = 0.01\0"))
    (tmp_path / "ctl.ini").write_text(GOOD.replace("dt = 0.01", "dt =\x01 0.01"))
    (tmp_path / "first.ini").write_text("steps = 3\n" + GOOD)
    (tmp_path / "sec.ini").write_text(GOOD.replace("[material.fluid]", "[material." + "f" * 50 + "]"))
    if what == "huge.ini":
        with open(tmp_path / "huge.ini", "w") as f:
            f.write(GOOD + ";\n" * (8 << 20) + "[run]\n")
    (tmp_path / "bin.ini").write_bytes(np.random.default_rng(12).integers(0, 256, 1 << 16, dtype=np.uint8).tobytes())
    refused_in_time(run_dem2d, tmp_path, [what], message)


@pytest.mark.parametrize("what, message", [
    ("/dev/zero", "/dev/zero:1: a NUL byte: this is not a text file (reading stopped)"),
    ("/", "/: is a directory, not a particle file"),
    ("long.csv", "long.csv:2: line longer than 1 MiB, which no row is (reading stopped)"),
])
def test_particle_files_that_are_not_text_are_refused_at_their_line(run_dem2d, tmp_path, what, message):
    (tmp_path / "c.ini").write_text(GOOD)
    (tmp_path / "long.csv").write_text("x,y,radius,material\n5,5,0.5," + " " * (1 << 20) + "fluid\n")
    refused_in_time(run_dem2d, tmp_path, ["c.ini", "--set", f"particles.file={what}"], message)


def test_an_endless_configuration_stops_at_16_mib(dem2d, tmp_path):
    """A configuration from a pipe is fine (dem2d <(generate)); one that never
    ends stops at 16 MiB."""
    (tmp_path / "p.csv").write_text("x,y,radius,material\n5,5,0.5,fluid\n")
    res = run_fed(dem2d, ["/dev/stdin", "-o", "out", "--check"], tmp_path,
                  lambda pipe: pipe.write(GOOD.replace("p.csv", str(tmp_path / "p.csv")).encode()))
    assert res.returncode == 0, res.stderr
    res = run_fed(dem2d, ["/dev/stdin", "-o", "out"], tmp_path, endless(b"; a comment\n" * 1000))
    assert_refused(res, tmp_path / "out", "/dev/stdin:1398102: the file is larger than 16 MiB")


def test_endless_particle_streams_stop_in_bounded_time(dem2d, tmp_path):
    """A particle file that streams bad rows stops after 100000 of them; a
    row that never ends at 1 MiB."""
    (tmp_path / "c.ini").write_text(GOOD)

    def bad_rows(pipe):
        pipe.write(b"x,y,radius,material\n")
        endless(b"5,5,-1,fluid\n" * 1000)(pipe)
    res = run_fed(dem2d, ["c.ini", "-o", "out", "--set", "particles.file=/dev/stdin"], tmp_path, bad_rows)
    assert_refused(res, tmp_path / "out", "/dev/stdin:2: radius: -1 is not positive",
                   "/dev/stdin:100002: 100000 bad rows (reading stopped)",
                   "/dev/stdin: ... and 99980 more bad rows not shown")
    res = run_fed(dem2d, ["c.ini", "-o", "out", "--set", "particles.file=/dev/stdin"], tmp_path,
                  lambda pipe: (pipe.write(b"x,y,radius,material\n5,5,0.5,"), endless(b" " * 65536)(pipe)))
    assert_refused(res, tmp_path / "out", "/dev/stdin:2: line longer than 1 MiB, which no row is (reading stopped)")


def test_an_endless_stream_of_rows_stops_at_the_memory_limit(dem2d, tmp_path, asan):
    if asan:
        pytest.skip("AddressSanitizer cannot run under RLIMIT_AS")
    (tmp_path / "c.ini").write_text(BOX.format(lo=0, hi=1e9) + "[particles]\nfile = /dev/stdin\n")

    def feed(pipe):
        pipe.write(b"x,y,radius,material\n")
        i = 0
        while True:
            pipe.write("".join(f"{i + k + 1},5,0.5,fluid\n" for k in range(10000)).encode())
            i += 10000

    def limited():
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))

    res = run_fed(dem2d, ["c.ini", "-o", "out"], tmp_path, feed, timeout=60, preexec_fn=limited)
    assert_refused(res, tmp_path / "out", "more rows than the memory available (1 GiB) holds as particles "
                   "(reading stopped)")


def test_a_csv_with_a_byte_order_mark_is_read(run_dem2d, tmp_path):
    (tmp_path / "c.ini").write_text(GOOD)
    (tmp_path / "p.csv").write_bytes("\ufeffx,y,radius,material\n5,5,0.5,fluid\n".encode())
    res = run_dem2d(["c.ini", "--check"], cwd=tmp_path, timeout=20)
    assert res.returncode == 0, res.stderr


def test_messages_cut_long_input_short(run_dem2d, tmp_path):
    """A field of almost 1 MiB in a message is cut (the message formatter
    once met a 2^31-character row), and control bytes are shown escaped."""
    (tmp_path / "c.ini").write_text(GOOD)
    (tmp_path / "p.csv").write_text("x,y,radius,material\n5,5,0.5," + "f" * 1_000_000 + "\n"
                                    "6,6,0.5,flu\x02id\n")
    res = run_dem2d(["c.ini", "-o", "out"], cwd=tmp_path, timeout=20)
    assert_refused(res, tmp_path / "out", "p.csv:2: material: unknown material 'fffff", "...'",
                   r"p.csv:3: material: unknown material 'flu\x02id'")
    assert max(len(line) for line in res.stderr.splitlines()) < 200


# ------------------------------------------------------------ 4. read back

BASE = """[run]
steps = 2
dt = 0.001

[domain]
xmin = 0
xmax = 10
ymin = 0
ymax = 10
wall_stiffness = 1e5

[output]
dir = out

[particles]
file = p.csv

[material.fluid]
density = 1000
gamma = 0.039

[material.grain]
density = 2650
attraction = false
kn = 1e5

[pair.fluid.grain]
law = repulsive

[wall.servo]
x1 = 0
y1 = 9
x2 = 10
y2 = 9
kn = 1e5
motion = servo
target_stress = 10

[wall.mover]
x1 = 10
y1 = 1
x2 = 0
y2 = 1
kn = 1e5
motion = velocity

[group.g]
motion = prescribed

[particles.hex]
generator = hex
material = fluid
radius = 0.2
xmin = 1
xmax = 3
ymin = 2
ymax = 4
group = g

[particles.rnd]
generator = random
material = grain
radius_min = 0.1
radius_max = 0.2
count = 3
xmin = 5
xmax = 8
ymin = 5
ymax = 8

[particles.csv]
generator = file
file = q.csv

[particles.dense]
generator = expand
material = grain
radius_min = 0.1
radius_max = 0.13
count = 10
area_fraction = 0.5
xmin = 1
xmax = 4
ymin = 6
ymax = 9

[material.ice]
density = 900
gamma = 0.05

[growth]
material = ice
rule = capillary
area_rate = 1
crystallisation_pressure = 100
max_radius = 0.1

[thermostat.t]
material = ice
method = langevin
reduced_temperature = 0.4
damping = 1
"""

# which section of BASE each key of a [kind.NAME] pattern is tried on: the
# one that uses it (a key the section does not use is refused, which says nothing)
TARGETS = {"material.NAME": lambda k: "material.fluid", "pair.NAME1.NAME2": lambda k: "pair.fluid.grain",
           "group.NAME": lambda k: "group.g", "thermostat.NAME": lambda k: "thermostat.t",
           "wall.NAME": lambda k: "wall.mover" if k in ("vx", "vy") else "wall.servo",
           "particles.NAME": lambda k: ("particles.csv" if k == "file" else
                                        "particles.rnd" if k in ("radius_min", "radius_max", "count", "max_attempts")
                                        else "particles.dense" if k in ("area_fraction", "overlap_tolerance",
                                                                        "max_iterations")
                                        else "particles.hex")}

TEXTS = ["p ;1.csv", "p #1.csv", "p\t;1.csv", ";p.csv", "#p.csv", " p.csv", "p.csv ", "p\n.csv", "p\r.csv",
         "p\t.csv", "p\x01.csv", "p\x7f.csv", "p\udcff.csv", "\u00fc.csv", "p=1.csv", "[p].csv", "p\".csv",
         "p;1.csv", "p:1.csv", "d/" * 100 + "q.csv"]
# names of materials and groups: a few, all refused (no such section)
NAMES = ["fluid ;x", "fl\nuid", "fluid ", "\u00fc"]
NUMBERS = {"number": ["1e-300", "-2.2250738585072014e-308", "-0", "1e-320", "123456789.123456789",
                      "1.7976931348623157e308"],
           "integer": ["9223372036854775807", "-9223372036854775808", "-0", "4294967295", "1e15"],
           "boolean": ["yes", "off", "1"]}


def reference_keys(dem2d):
    """(section pattern, key, type, choices) of every key, from --doc-config."""
    text = subprocess.run([str(dem2d), "--doc-config"], capture_output=True, text=True, check=True).stdout
    keys, section = [], None
    for line in text.splitlines():
        m = re.match(r"## `\[(.+)\]`", line)
        if m:
            section = m[1]
        m = re.match(r"\| `(\w+)` \| (\w+) \| [^|]* \| [^|]* \| ([^|]*) \|", line)
        if m and section:
            allowed = m[3].split("a comma-separated list of ")[-1]
            keys.append((section, m[1], m[2], [c.strip() for c in allowed.split(",")]
                         if m[2] in ("choice", "list") else []))
    return keys


def list_values(choices):
    """Lists of choices, well and badly formed."""
    return [", ".join(choices), ",".join(reversed(choices)), f" {choices[0]} ,\t{choices[-1]} ", choices[0],
            f"{choices[0]},", f",{choices[0]}", f"{choices[0]},{choices[0]}", f"{choices[0]};{choices[-1]}",
            f"{choices[0]} {choices[-1]}"]


def test_every_key_refuses_or_reads_back_what_it_takes(dem2d, tmp_path):
    """For every key and hostile or extreme values: exit 2, or a resolved
    configuration (--check) that, saved and checked again, prints the same
    text byte for byte. Files named like the hostile texts exist, so a path
    is refused for its name, not for being missing."""
    keys = reference_keys(dem2d)
    assert len(keys) > 70 and {s for s, *_ in keys} >= {"run", "domain", "output", "particles", "material.NAME",
                                                        "pair.NAME1.NAME2", "particles.NAME", "wall.NAME",
                                                        "group.NAME"}
    d = tmp_path / "cfg"
    d.mkdir()
    (d / "c.ini").write_text(BASE)
    (d / "p.csv").write_text("x,y,radius,material\n6,3,0.2,fluid\n")
    (d / "q.csv").write_text("x,y,radius,material\n8,3,0.2,grain\n9.5,4.5,0.05,ice\n")
    (d / ("d/" * 100)).mkdir(parents=True)
    for t in TEXTS:
        (d / t).write_text("x,y,radius,material\n6,6,0.2,fluid\n")
    cases = []
    for section, key, kind, choices in keys:
        concrete = TARGETS.get(section, lambda k: section)(key)
        values = (NAMES if key in ("material", "group") else TEXTS) if kind == "text" else \
            choices if kind == "choice" else list_values(choices) if kind == "list" else NUMBERS[kind]
        cases += [(concrete, key, v) for v in values]

    def one(case):
        concrete, key, value = case
        arg = os.fsencode(f"{concrete}.{key}={value}")
        first = subprocess.run([str(dem2d), "c.ini", "--check", "--set", arg], cwd=d, capture_output=True,
                               timeout=60)
        if first.returncode == 2:
            return None
        if first.returncode != 0:
            return f"{case}: exit {first.returncode}: {first.stderr.decode(errors='replace')}"
        saved = d / f"saved_{abs(hash(case))}.ini"
        saved.write_bytes(first.stdout)
        again = subprocess.run([str(dem2d), saved.name, "--check"], cwd=d, capture_output=True, timeout=60)
        saved.unlink()
        if again.returncode != 0 or again.stdout != first.stdout:
            return f"{case}: does not read back: exit {again.returncode}, {again.stderr.decode(errors='replace')}"
        return "ok"

    with concurrent.futures.ThreadPoolExecutor(4) as pool:
        results = list(pool.map(one, cases))
    bad = [r for r in results if r not in (None, "ok")]
    assert not bad, "\n".join(bad[:10])
    accepted = sum(r == "ok" for r in results)
    assert accepted > len(cases) // 4, accepted   # the test reads back a good share, not only refusals


@pytest.mark.parametrize("args, message", [
    (["-o", "a ;b"], "-o: the output directory 'a ;b' holds ' ;' (character 2), which config.ini would read as the "
     "start of a comment"),
    (["--set", "particles.file=p ;1.csv"], "--set:1: [particles] file: 'p ;1.csv' holds ' ;' (character 2), which "
     "config.ini would read as the start of a comment"),
    (["--set", "output.dir=a\nb"], r"--set:1: [output] dir: 'a\x0ab' holds a newline (character 2): config.ini keeps "
     "a value on one line"),
    (["--set", "output.dir=out "], "--set:1: [output] dir: 'out ' ends with a space, which config.ini would drop"),
    (["--set", "output.dir=#out"], "--set:1: [output] dir: '#out' begins with '#', which config.ini would read as a "
     "comment"),
    (["-o", "x" * 5000], "-o: the output directory 'xxxxxxxxxx"),
])
def test_values_config_ini_cannot_hold_are_refused(run_dem2d, tmp_path, args, message):
    (tmp_path / "c.ini").write_text(GOOD)
    (tmp_path / "p.csv").write_text("x,y,radius,material\n5,5,0.5,fluid\n")
    (tmp_path / "p ;1.csv").write_text("x,y,radius,material\n5,5,0.5,fluid\n")
    res = run_dem2d(["c.ini", *args], cwd=tmp_path, timeout=20)
    assert_refused(res, tmp_path / "output", message)
    assert not (tmp_path / "a ;b").exists() and not (tmp_path / "out ").exists()


def test_a_long_key_in_set_is_an_unknown_key(run_dem2d, tmp_path):
    """A key of 300 characters once overflowed apply_set's key buffer."""
    (tmp_path / "c.ini").write_text(GOOD)
    (tmp_path / "p.csv").write_text("x,y,radius,material\n5,5,0.5,fluid\n")
    res = run_dem2d(["c.ini", "-o", "out", "--set", "run." + "k" * 300 + "=1"], cwd=tmp_path, timeout=20)
    assert_refused(res, tmp_path / "out", "--set:1: [run] " + "k" * 60)
    assert "...: unknown key (allowed: steps dt" in res.stderr


def test_long_paths_run_and_resume(run_dem2d, tmp_path):
    """A particle file 300 characters deep and an output directory as long:
    the lines are longer than inih's 200 bytes; the run resumes from its
    config.ini."""
    deep = tmp_path / ("folder_" + "x" * 90) / ("folder_" + "y" * 90) / ("folder_" + "z" * 90)
    deep.mkdir(parents=True)
    (deep / "p.csv").write_text("x,y,radius,material\n5,5,0.5,fluid\n6.2,5,0.5,fluid\n")
    assert len(str(deep / "p.csv")) > 300
    out = deep / ("run_" + "r" * 100)
    (tmp_path / "c.ini").write_text(GOOD.replace("file = p.csv", f"file = {deep / 'p.csv'}")
                                    + f"\n[output]\ncheckpoint_every = 2\ndir = {out}\n")
    res = run_dem2d(["c.ini", "--quiet", "--set", "run.steps=2"], cwd=tmp_path, timeout=60)
    assert res.returncode == 0, res.stderr
    assert f"file = {deep / 'p.csv'}" in (out / "config.ini").read_text().splitlines()
    res = run_dem2d(["--resume", out, "--quiet", "--set", "run.steps=4"], cwd=tmp_path, timeout=60)
    assert res.returncode == 0, res.stderr
    assert int(io.read_energy(out)["step"][-1]) == 4


# ------------------------------------------------- 5. absolute paths

def test_a_runs_config_runs_again_from_another_folder(run_dem2d, tmp_path):
    """[particles] file is relative to the config file; config.ini holds its
    absolute path (the realpath), so RUN/config.ini runs from anywhere."""
    (tmp_path / "case").mkdir()
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "case" / "c.ini").write_text(GOOD + "[particles.more]\ngenerator = file\nfile = more.csv\n")
    (tmp_path / "case" / "p.csv").write_text("x,y,radius,material\n5,5,0.5,fluid\n6.1,5,0.5,fluid\n")
    (tmp_path / "case" / "more.csv").write_text("x,y,radius,material\n5,7,0.5,fluid\n")
    res = run_dem2d(["case/c.ini", "-o", "run1", "--quiet"], cwd=tmp_path, timeout=60)
    assert res.returncode == 0, res.stderr
    lines = (tmp_path / "run1" / "config.ini").read_text().splitlines()
    assert f"file = {(tmp_path / 'case' / 'p.csv').resolve()}" in lines
    assert f"file = {(tmp_path / 'case' / 'more.csv').resolve()}" in lines
    res = run_dem2d(["../run1/config.ini", "-o", "../run2", "--quiet"], cwd=tmp_path / "elsewhere", timeout=60)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "run2" / "config.ini").read_text() == "\n".join(lines).replace("dir = run1", "dir = ../run2") + "\n"
    a = io.read_snapshot(io.list_snapshots(tmp_path / "run1")[-1]).particles
    b = io.read_snapshot(io.list_snapshots(tmp_path / "run2")[-1]).particles
    for field in ("id", "x", "y", "vx", "vy"):
        np.testing.assert_array_equal(a[field], b[field])


def test_a_run_with_a_relative_path_in_its_config_still_resumes(run_dem2d, tmp_path):
    """A config.ini edited by hand back to a relative particle path (or
    moved with its run): a resumed run reads its particles from the
    checkpoint, so the path may differ, and the change is reported."""
    (tmp_path / "c.ini").write_text(GOOD + "[output]\ncheckpoint_every = 2\n")
    (tmp_path / "p.csv").write_text("x,y,radius,material\n5,5,0.5,fluid\n6.1,5,0.5,fluid\n")
    res = run_dem2d(["c.ini", "-o", "run", "--quiet", "--set", "run.steps=2"], cwd=tmp_path, timeout=60)
    assert res.returncode == 0, res.stderr
    absolute = f"file = {(tmp_path / 'p.csv').resolve()}"
    text = (tmp_path / "run" / "config.ini").read_text()
    assert absolute in text.splitlines()
    (tmp_path / "run" / "config.ini").write_text(text.replace(absolute, "file = p.csv"))
    res = run_dem2d(["--resume", "run", "--set", "run.steps=4"], cwd=tmp_path, timeout=60)
    assert res.returncode == 0, res.stderr
    assert any(line.startswith(f"  particles.file ({(tmp_path / 'p.csv').resolve()} -> /")
               for line in res.stderr.splitlines()), res.stderr


# ------------------------------------------------------ 6. empty output

@pytest.mark.parametrize("args, message", [
    (["-o", ""], "-o: an empty output directory (give a path, e.g. -o results)"),
    (["--set", "output.dir="], "--set:1: [output] dir: empty value (allowed: a non-empty text)"),
    (["--set", "output.dir= "], "--set:1: [output] dir: empty value (allowed: a non-empty text)"),
])
@pytest.mark.parametrize("mode", ["run", "check"])
def test_an_empty_output_directory_is_refused(run_dem2d, tmp_path, args, message, mode):
    (tmp_path / "c.ini").write_text(GOOD)
    (tmp_path / "p.csv").write_text("x,y,radius,material\n5,5,0.5,fluid\n")
    res = run_dem2d(["c.ini", *args] + (["--check"] if mode == "check" else []), cwd=tmp_path, timeout=20)
    assert_refused(res, tmp_path / "output", message)


def test_an_empty_output_directory_in_the_file_is_refused(run_dem2d, tmp_path):
    (tmp_path / "c.ini").write_text(GOOD + "[output]\ndir =\n")
    (tmp_path / "p.csv").write_text("x,y,radius,material\n5,5,0.5,fluid\n")
    res = run_dem2d(["c.ini"], cwd=tmp_path, timeout=20)
    assert_refused(res, tmp_path / "output", "c.ini:24: [output] dir: empty value (allowed: a non-empty text)")
