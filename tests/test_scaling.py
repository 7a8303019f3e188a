"""docs/model.md §15: with kn and sigma' fixed, a grain size is a gamma.
Halving every length of the silt pore is the run of doubling its
hydrate's gamma, in units of half the length and half the time, to the
last bit."""
import os
import re
import subprocess
from pathlib import Path

import h5py
import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent
SILT = REPO / "configs" / "paper" / "hydrate_silt.ini"
SANITIZED = bool(os.environ.get("DEM2D_SANITIZED"))
plain_only = pytest.mark.skipif(SANITIZED, reason="long: run on the plain build")


def run(dem2d, args, cwd, timeout=300):
    return subprocess.run([str(dem2d), *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=timeout)


def _halved(src, dst):
    """The silt pore with every length halved: box, lid, grains, seed, and the
    target area by four."""
    text = src.read_text()
    for key in ("xmax", "ymax", "x1", "y1", "x2", "y2"):
        text = re.sub(rf"^({key} = )(\S+)$", lambda m: f"{m.group(1)}{float(m.group(2)) / 2!r}", text, flags=re.M)
    text = re.sub(r"^(target_area = )(\S+)$", lambda m: f"{m.group(1)}{float(m.group(2)) / 4!r}", text, flags=re.M)
    text = text.replace("file = hydrate_silt.csv", "file = halved.csv")
    (dst / "halved.ini").write_text(text)
    rows = src.with_suffix(".csv").read_text().splitlines()
    out = [rows[0]]
    for row in rows[1:]:
        x, y, r, m = row.split(",")
        out.append(",".join([repr(float(x) / 2), repr(float(y) / 2), repr(float(r) / 2), m]))
    (dst / "halved.csv").write_text("\n".join(out) + "\n")
    return dst / "halved.ini"


@plain_only
def test_half_the_size_is_twice_gamma(dem2d, tmp_path):
    """docs/model.md §15: with kn and sigma' fixed, halving every length is
    the run of doubling gamma, in units of half the length and half the
    time, to the last bit, through settling under the servo lid, growth
    and splits."""
    steps = ["--set", "run.steps=1500", "--set", "growth.start_step=300", "--set", "output.snapshot_every=1500",
             "--set", "output.log_every=100", "--quiet"]
    a, b = tmp_path / "twice_gamma", tmp_path / "half_size"
    assert run(dem2d, [SILT, "-o", a, "--set", "material.hydrate.gamma=0.156", *steps], tmp_path).returncode == 0
    assert run(dem2d, [_halved(SILT, tmp_path), "-o", b, *steps], tmp_path).returncode == 0
    fa = h5py.File(sorted((a / "snapshots").glob("*.h5"))[-1])
    fb = h5py.File(sorted((b / "snapshots").glob("*.h5"))[-1])
    pa, pb = fa["particles"], fb["particles"]
    assert len(pa["x"]) == len(pb["x"]) > 103                  # the hydrate grew and split alike
    assert fa.attrs["time"] == 2 * fb.attrs["time"]
    for name, scale in (("x", 2), ("y", 2), ("radius", 2), ("vx", 1), ("vy", 1), ("fx", 2), ("fy", 2),
                        ("omega", 0.5), ("pe", 4)):
        assert np.array_equal(pa[name][...], scale * pb[name][...]), name
    ea = np.genfromtxt(a / "energy.csv", delimiter=",", names=True)
    eb = np.genfromtxt(b / "energy.csv", delimiter=",", names=True)
    assert np.array_equal(ea["kinetic"], 4 * eb["kinetic"]) and np.array_equal(ea["potential"], 4 * eb["potential"])
