"""The README's tutorial loop on the shipped mystery dataset (scenes/data/mystery): compare shows where the model
fails, diagnose names the hidden effect, add-effect makes the error fall, and diagnose then finds nothing missing."""

import importlib.util
import json
import re
from pathlib import Path

import pytest

from aerowarp.cli import main
from aerowarp.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
FOLDER = ROOT / "scenes" / "data" / "mystery"
MODEL = ROOT / "scenes" / "hidden_effects_ci.toml"
DATA = FOLDER / "dataset.toml"


def _maker():
    spec = importlib.util.spec_from_file_location("make_mystery", FOLDER / "make_mystery.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


DRIFT = 0.01
"""Largest difference [1 of a column's scale] between the shipped curves and those written now: half the data's 2 %
noise. Another numpy or warp release rounds a sum differently in its last bit, and the DEM's chaos grows that over a
run (0.4 % of a column's scale at most, numpy 2.4 and warp 1.20 against the releases that wrote the files); the same
seed on the same installation gives the same bits."""


@pytest.mark.slow
def test_shipped_mystery_dataset_is_what_its_generator_writes(tmp_path):
    import numpy as np
    _maker().write(tmp_path, workers=2)
    shipped = sorted(p.name for p in FOLDER.glob("*.csv"))
    assert shipped == sorted(p.name for p in tmp_path.glob("*.csv")) and len(shipped) == 30
    assert (tmp_path / "dataset.toml").read_text() == DATA.read_text()
    for name in shipped:
        assert (tmp_path / name).read_text().splitlines()[0] == (FOLDER / name).read_text().splitlines()[0], name
        made, kept = (np.loadtxt(folder / name, delimiter=",", skiprows=1) for folder in (tmp_path, FOLDER))
        assert made.shape == kept.shape, name
        scale = np.max(np.abs(kept), axis=0)
        assert np.all(np.abs(made - kept) <= DRIFT * scale), name


@pytest.mark.slow
def test_the_readme_loop_finds_the_hidden_effect_and_the_error_falls(tmp_path, capsys):
    runs = ["--cache", str(tmp_path / "cache"), "--executor", "local", "--workers", "2", "--quiet"]
    assert main(["compare", str(MODEL), "--data", str(DATA), "--out", str(tmp_path / "cmp"), *runs]) == 0
    by_test = json.loads((tmp_path / "cmp" / "compare.json").read_text())["by_test"]
    assert max(by_test, key=lambda t: by_test[t]["relative_rms"]) == "cryo_r0"       # it fails at -196 °C

    assert main(["diagnose", str(MODEL), "--data", str(DATA), "--out", str(tmp_path / "diag"), *runs]) == 0
    verdict = json.loads((tmp_path / "diag" / "diagnosis.json").read_text())["verdict"]
    assert verdict["kind"] == "effect" and verdict["effect"] == "cryogenic_bonds"

    fitted = tmp_path / "with_cryo.toml"
    assert main(["add-effect", str(MODEL), "cryogenic_bonds", "--data", str(DATA), "--out", str(fitted), *runs]) == 0
    before, after = map(float, re.search(r"error fell from ([0-9.]+) to ([0-9.]+)", fitted.read_text()).groups())
    noise_level = float(re.search(r"to [0-9.]+ \(mean relative RMS over tests; noise level ([0-9.]+)", capsys.readouterr().out).group(1))
    assert after < 0.6 * before and after <= noise_level   # what is left is the measured scatter's
    assert 1.5 <= load_scene(fitted).get("effects")["cryogenic_bonds"].stiffening <= 3.5   # hidden: 2.5

    assert main(["diagnose", str(fitted), "--data", str(DATA), "--out", str(tmp_path / "diag2"), *runs]) == 0
    assert json.loads((tmp_path / "diag2" / "diagnosis.json").read_text())["verdict"]["kind"] == "none"
