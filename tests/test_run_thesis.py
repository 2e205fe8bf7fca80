"""The thesis scene, small (CI): a DLCA specimen compressed to 77 %, end to end through the API."""

import numpy as np
import pytest

from aerowarp.api import simulate
from aerowarp.scene import load_scene
from aerowarp.structure.dlca import generate_dlca

SCENE = "scenes/thesis_compression.toml"
SMALL = {"structure.particles": 300, "structure.box_m": [5e-8, 5e-8, 1e-7], "protocol.platen_speed_m_s": 50.0,
         "protocol.log_rows": 300}


@pytest.fixture(scope="module")
def small_scene():
    return load_scene(SCENE, SMALL)


@pytest.fixture(scope="module")
def structure(small_scene):
    return generate_dlca(small_scene.structure, "cpu")


@pytest.fixture(scope="module")
def result(small_scene, structure):
    # The scene's calibrated bond strength (1.85 MPa; Table 7's 190 MPa never breaks) breaks bonds here too.
    return simulate(small_scene, structure)


def test_reaches_77_percent_with_rising_stress(result):
    curve = result.curve
    assert curve["strain"][-1] == pytest.approx(0.77, abs=2e-3)
    s = result.summary
    assert s["stress_at_77_pa"] > s["stress_at_40_pa"] > 0
    assert np.isfinite(s["modulus_pa"]) and s["modulus_pa"] > 0
    assert np.all(np.isfinite(curve["stress_pa"]))


def test_bonds_break_and_are_logged_as_events(result):
    s = result.summary
    breaks = [e for e in result.events if e["kind"] == "bond_break"]
    assert s["bonds_broken"] == len(breaks) > 0
    assert result.curve["intact_bonds"][-1] == s["bonds_initial"] - s["bonds_broken"]
    for e in breaks[:20]:
        assert e["mode"] in ("tension", "shear") and 0 <= e["strain"] <= 0.78 and e["i"] < e["j"]
    steps = [e["step"] for e in breaks]
    assert steps == sorted(steps)
    assert any(e["kind"] == "detachment" and e["size"] >= 1 for e in result.events)
    # the curve's fractions count the same breaks: all of them, and the shear ones apart (the AE shear cracks)
    shear = sum(e["mode"] == "shear" for e in breaks)
    assert 0 < shear < len(breaks)
    assert result.curve["broken_bond_fraction"][-1] == pytest.approx(len(breaks) / s["bonds_initial"])
    assert result.curve["shear_broken_bond_fraction"][-1] == pytest.approx(shear / s["bonds_initial"])
    assert np.all(np.diff(result.curve["shear_broken_bond_fraction"]) >= 0)


def test_summary_has_the_contract_keys(result, small_scene):
    keys = ("modulus_pa", "stress_at_40_pa", "stress_at_77_pa", "strength_pa", "bonds_initial", "bonds_broken",
            "poisson_ratio", "particle_steps_per_s", "steps", "dt_s", "seconds", "n", "seed", "strain_rate_per_s",
            "temperature_c", "scene")
    assert all(k in result.summary for k in keys)
    assert result.summary["n"] == 300 and result.summary["strain_rate_per_s"] == 0.0035
    assert result.summary["scene"]["material"]["bond_tensile_strength_pa"] == 1.85e6


def test_same_seed_gives_the_same_curve(small_scene):
    scene = small_scene.with_overrides({"protocol.target_strain": 0.1})
    first = simulate(scene, generate_dlca(scene.structure, "cpu"))
    second = simulate(scene, generate_dlca(scene.structure, "cpu"))
    for column in first.curve:   # NaN where a column is not measured (surface area between its rows)
        assert np.array_equal(first.curve[column], second.curve[column], equal_nan=True), column


def test_cyclic_protocol_follows_the_strain_targets(small_scene, structure):
    scene = small_scene.with_overrides({"protocol.kind": "cyclic", "protocol.cyclic_strains": [0.06, 0.02, 0.1]})
    result = simulate(scene, structure)
    strain = result.curve["strain"]
    turn = int(np.argmax(strain > 0.0599))
    assert strain.max() == pytest.approx(0.1, abs=2e-3)
    assert np.min(strain[turn:]) == pytest.approx(0.02, abs=2e-3)      # unloaded back to 2 %
    assert strain[-1] == pytest.approx(0.1, abs=2e-3)
