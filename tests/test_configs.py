"""Every configuration shipped in configs/ is valid, so a user can start from
any of them (configs/paper/ too). (The numbers they promise are checked where their physics is:
melt.ini in test_energy_conservation, servo_box.ini and probe_pull.ini in
test_walls_probes, hydrate_pressed.ini in test_hydrate_contact.) Each keeps
the blow-up check on, and one that mixes hydrate with grains gives their
pair its own kn (docs/model.md, "Hydrate against grains")."""
import configparser
from pathlib import Path

import pytest


CONFIGS = Path(__file__).resolve().parent.parent / "configs"
# the shipped ones: not what a campaign wrote into configs/campaigns/runs (make paper)
NAMES = sorted(str(p.relative_to(CONFIGS)) for p in CONFIGS.rglob("*.ini")
               if p.name != "reference.ini" and "runs" not in p.relative_to(CONFIGS).parts[:2])


def resolved(name, run_dem2d, tmp_path):
    res = run_dem2d([CONFIGS / name, "--check"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    cfg = configparser.ConfigParser(interpolation=None)
    cfg.read_string(res.stdout)
    return cfg


@pytest.mark.parametrize("name", NAMES)
def test_config_is_valid(name, run_dem2d, tmp_path):
    res = run_dem2d([CONFIGS / name, "--check"], cwd=tmp_path)
    assert res.returncode == 0, res.stderr


@pytest.mark.parametrize("name", NAMES)
def test_config_keeps_the_blowup_check_and_sets_hydrate_grain_pairs(name, run_dem2d, tmp_path):
    cfg = resolved(name, run_dem2d, tmp_path)
    assert float(cfg["run"]["max_overlap"]) > 0, f"{name} turns the blow-up check off"
    materials = {s.split(".", 1)[1]: cfg[s]["attraction"] == "true" for s in cfg.sections()
                 if s.startswith("material.")}
    for a, a_attracts in materials.items():
        for b, b_attracts in materials.items():
            if not (a_attracts and not b_attracts):
                continue
            pair = cfg[f"pair.{a}.{b}"] if cfg.has_section(f"pair.{a}.{b}") else \
                cfg[f"pair.{b}.{a}"] if cfg.has_section(f"pair.{b}.{a}") else {}
            assert "kn" in pair or pair.get("law") in ("none", "mie"), \
                f"{name}: [pair.{a}.{b}] needs its kn (the series with the hydrate's spring is crushed through)"
