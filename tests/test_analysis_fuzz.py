"""dem2d-analysis's readers under random damage (tests/fuzz/fuzz_analysis.py,
Hypothesis): a snapshot, energy.csv, summary.json and config.ini of a
real run with bytes flipped, inserted or cut; each read either returns or
raises the ValueError its command prints as one line. A few hundred
inputs each here; `python tests/fuzz/fuzz_analysis.py all --seconds 600`
is the long run."""
import os
import subprocess
import sys

import pytest

pytest.importorskip("hypothesis")

FUZZ = os.path.join(os.path.dirname(__file__), "fuzz", "fuzz_analysis.py")


@pytest.mark.parametrize("reader", ["snapshot", "energy", "summary", "config"])
def test_a_damaged_input_is_a_one_line_error_or_a_read(dem2d, reader):
    res = subprocess.run([sys.executable, FUZZ, reader, "--seconds", "1", "--examples", "150", "--dem2d",
                          str(dem2d)], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0 and "nothing found" in res.stdout, res.stdout + res.stderr
