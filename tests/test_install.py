"""``meson install``: the binary, the man page and the example
configurations, into a staging folder (DESTDIR), then used from there as an
installed dem2d would be: its man page is docs/dem2d.1, an example runs
from the installed folder with its particle file beside it, the campaign
helper keeps its execute bit, and no campaign's runs are copied."""
import os
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
BUILD = REPO / "build"


@pytest.fixture(scope="module")
def staged(tmp_path_factory):
    if not (BUILD / "build.ninja").exists():
        pytest.fail("no build/ to install from: run `make` first", pytrace=False)
    dest = tmp_path_factory.mktemp("destdir")
    res = subprocess.run(["meson", "install", "-C", str(BUILD), "--no-rebuild", "--destdir", str(dest), "--quiet"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    prefix = subprocess.run(["meson", "introspect", str(BUILD), "--buildoptions"], capture_output=True, text=True,
                            check=True).stdout
    import json
    opts = {o["name"]: o["value"] for o in json.loads(prefix)}
    root = dest / opts["prefix"].lstrip("/")
    return root, opts


def test_the_binary_and_the_man_page(staged):
    root, opts = staged
    binary = root / opts["bindir"] / "dem2d"
    out = subprocess.run([str(binary), "--version"], capture_output=True, text=True, check=True).stdout
    assert out.startswith("dem2d ")
    man = root / opts["mandir"] / "man1" / "dem2d.1"
    assert man.read_bytes() == (REPO / "docs" / "dem2d.1").read_bytes()


def test_an_installed_example_runs_from_where_it_is(staged, tmp_path):
    root, opts = staged
    share = root / opts["datadir"] / "dem2d" / "configs"
    skip = (REPO / "configs" / "campaigns" / "runs", REPO / "configs" / "campaigns" / ".snakemake")
    shipped = sorted(str(p.relative_to(REPO)) for p in (REPO / "configs").rglob("*")
                     if p.is_file() and not any(d in p.parents for d in skip))
    installed = sorted(str(p.relative_to(share.parent)) for p in share.rglob("*") if p.is_file())
    assert installed == shipped              # every shipped file, and nothing a campaign ran
    assert "configs/campaigns/Snakefile" in installed and "configs/paper/hydrate_silt.csv" in installed
    assert os.access(share / "campaigns" / "dem2d-run", os.X_OK)
    binary = root / opts["bindir"] / "dem2d"
    res = subprocess.run([str(binary), str(share / "probe_pull.ini"), "-o", "pull", "--quiet",
                          "--set", "run.steps=500"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "pull" / "summary.json").exists()
    shutil.rmtree(tmp_path / "pull")
