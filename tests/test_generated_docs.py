"""configs/reference.ini and docs/config.md are generated from the one
descriptor table in src/io/params.c (`make docs`); they must match the
program, so a key added to the table cannot be missing from the docs."""
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("option, path", [("--reference", "configs/reference.ini"),
                                          ("--doc-config", "docs/config.md")])
def test_generated_file_matches_program(option, path, run_dem2d, tmp_path):
    res = run_dem2d([option], cwd=tmp_path)
    assert res.returncode == 0
    assert res.stdout == (REPO / path).read_text(), f"{path} is stale: run `make docs`"


def test_every_key_is_documented(run_dem2d, tmp_path):
    """Each key of the resolved echo of the headline config appears in the table."""
    res = run_dem2d([REPO / "configs" / "melt.ini", "--check"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    doc = (REPO / "docs" / "config.md").read_text()
    keys = [line.split(" = ")[0] for line in res.stdout.splitlines() if " = " in line and not line.startswith(";")]
    assert len(keys) > 20
    for key in keys:
        assert f"| `{key}` |" in doc
