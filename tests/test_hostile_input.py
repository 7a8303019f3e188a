"""Hostile input (issue 12): a configuration or a command line that is
extreme or crafted is refused with exit 2, a message naming FILE:LINE (or
the option), and no output directory. By the items of the issue:

3. A subnormal number is named as one (it once read "not a finite number").
4. Text values that config.ini could not hold and read back (a comment
   start after a space, a newline, a space at an end, ...) are refused
   naming the character.
6. An empty output directory is refused.
"""

import numpy as np
import pytest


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


def assert_refused(res, out, *lines):
    got = res.stderr.splitlines()
    for want in lines:
        assert any(want in g for g in got), f"no line with {want!r} in:\n{res.stderr}"
    assert res.returncode == 2, res.stderr
    assert got[-1].startswith("dem2d: ") and "nothing was run" in got[-1], res.stderr
    assert not out.exists(), "an output directory was created for bad input"


# ------------------------------------------------------- 3. not text, no end

GOOD = BOX.format(lo=0, hi=10) + "\n[particles]\nfile = p.csv\n"


@pytest.mark.parametrize("name, value, message", [
    ("run.dt", "1e-320", "--set:1: [run] dt: '1e-320' is below the smallest normal double 2.2250738585072014e-308 "
     "(give 0 or a larger value; allowed: a number > 0, in s, or auto)"),
    ("material.grain.kn", "1e-400", "--set:1: [material.grain] kn: '1e-400' is below the smallest normal double"),
    ("domain.gravity_y", "-4.9e-324", "--set:1: [domain] gravity_y: '-4.9e-324' is below the smallest normal double"),
])
def test_subnormal_numbers_are_named(run_dem2d, tmp_path, name, value, message):
    """Finite, but no physical value in SI units: once "not a finite number"."""
    (tmp_path / "c.ini").write_text(GOOD)
    (tmp_path / "p.csv").write_text("x,y,radius,material\n5,5,0.5,fluid\n")
    res = run_dem2d(["c.ini", "-o", "out", "--set", f"{name}={value}"], cwd=tmp_path, timeout=20)
    assert_refused(res, tmp_path / "out", message)


# ------------------------------------------------------------ 4. read back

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
