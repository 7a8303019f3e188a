"""Every configuration shipped in configs/ is valid, so a user can start from
any of them. (The numbers they promise are checked where their physics is:
melt.ini in test_energy_conservation, servo_box.ini and probe_pull.ini in
test_walls_probes.)"""
from pathlib import Path

import pytest


CONFIGS = Path(__file__).resolve().parent.parent / "configs"


@pytest.mark.parametrize("name", sorted(p.name for p in CONFIGS.glob("*.ini") if p.name != "reference.ini"))
def test_config_is_valid(name, run_dem2d, tmp_path):
    res = run_dem2d([CONFIGS / name, "--check"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
