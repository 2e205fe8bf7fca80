"""Calibration: the first estimates (Eqs. 1-4), the pairing and root finding on an analytic model,
and recovery of a known kn and bond strength from a target the simulator itself made."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aerowarp.errors import InputError
from aerowarp.fit.cache import RunCache
from aerowarp.fit.calibrate import Target, calibrate, pair_features, resolve_parameters, residuals
from aerowarp.fit.estimates import (ball_stiffness_from_modulus, bond_normal_strength_from_tensile, first_estimates,
                                    parallel_bond_stiffness_from_modulus, parallel_bond_strengths)
from aerowarp.fit.executor import Executor
from aerowarp.fit.tasks import simulate_run, simulation_job
from aerowarp.scene import parse_scene

# CI-size specimen: 200 particles, slow enough platens that bonds matter (checked by the tests below).
TINY = {"name": "tiny_calibration",
        "structure": {"particles": 200, "box_m": [6e-8, 6e-8, 6e-8], "seed": 1},
        "material": {"bond_kn_pa_per_m": 1e19, "bond_ks_pa_per_m": 1e19, "friction": 0.1,
                     "kn_n_per_m": 50.0, "ks_n_per_m": 14.0},
        "protocol": {"target_strain": 0.8, "platen_step_m": 0.5e-11, "log_rows": 200}}
TRUTH = {"material.kn_n_per_m": 14.0, "material.bond_tensile_strength_pa": 1e9, "material.bond_shear_strength_pa": 1e9}


def test_thesis_first_estimates():
    # §6.3: E = 128 MPa, R = 35 nm -> "18 N/m"; E_p = 128 MPa, L = 70 nm -> 1.83e15 N/m; S = 190 MPa.
    assert ball_stiffness_from_modulus(128e6, 35e-9) == pytest.approx(17.92)
    assert parallel_bond_stiffness_from_modulus(128e6, 70e-9) == pytest.approx(1.8286e15, rel=1e-4)
    assert parallel_bond_strengths(190e6) == (190e6, 190e6)
    # Eq. 2 inverts sigma_t = Sn / 4R^2; the scene default 1.07e-8 N is 190 MPa at R = 3.75 nm.
    assert bond_normal_strength_from_tensile(190e6, 3.75e-9) == pytest.approx(1.069e-8, rel=1e-3)
    rows = {e.path: e for e in first_estimates(128e6, 190e6, 35e-9)}
    assert rows["material.kn_n_per_m"].source.startswith("Eq. 1")
    assert rows["material.bond_kn_pa_per_m"].value == pytest.approx(1.8286e15, rel=1e-4)  # L = 2R = 70 nm
    assert rows["material.bond_shear_strength_pa"].source.startswith("Eq. 4")
    with pytest.raises(InputError, match="must be positive"):
        ball_stiffness_from_modulus(-1.0, 35e-9)


def analytic_task(payload: dict) -> dict:
    """A known micro-macro map: E = kn / 4R (Eq. 1) x seed factor; stress at 77 % = 0.3 S (kn/14)^0.2."""
    scene = parse_scene(payload["scene"], payload["source"])
    material = scene.get("material")
    factor = 1.0 + 0.1 * (scene.structure.seed - 1)
    modulus = material.kn_n_per_m / (4 * 3.75e-9) * factor
    s77 = 0.3 * material.bond_tensile_strength_pa * (material.kn_n_per_m / 14.0) ** 0.2
    strain = np.linspace(0, 0.8, 5)
    return {"summary": {"modulus_pa": modulus, "stress_at_77_pa": s77, "stress_at_40_pa": s77 / 2, "strength_pa": s77},
            "curve": {"strain": strain.tolist(), "stress_pa": (modulus * strain).tolist()}}


@pytest.fixture
def tiny():
    return parse_scene(TINY, "tiny_calibration.toml")


def test_analytic_calibration_recovers_the_parameters_on_each_seed(tiny):
    truth = tiny.with_overrides(TRUTH)
    record = analytic_task(simulation_job(truth).payload)
    target = Target({"modulus_pa": record["summary"]["modulus_pa"], "stress_at_77_pa": record["summary"]["stress_at_77_pa"]},
                    {}, None, "analytic")
    with Executor("serial", cache=None, progress=False) as executor:
        cal = calibrate(tiny, target, ["kn", "bond_strength"], executor, seeds=2, task=analytic_task, tolerance=0.01)
    assert cal.reached and cal.method == "brent"
    assert cal.pairing == {"kn": "modulus_pa", "bond_strength": "stress_at_77_pa"}
    assert cal.fits[0].values["kn"] == pytest.approx(14.0, rel=2e-3)
    assert cal.fits[0].values["bond_strength"] == pytest.approx(1e9, rel=2e-3)
    # Seed 2 is 10 % stiffer: kn must drop by 1/1.1 and the strength follow it through (kn/14)^0.2.
    assert cal.fits[1].values["kn"] == pytest.approx(14.0 / 1.1, rel=2e-3)
    assert cal.fits[1].values["bond_strength"] == pytest.approx(1e9 * 1.1 ** 0.2, rel=3e-3)
    assert cal.spread["kn"] == pytest.approx(np.std([14.0, 14.0 / 1.1], ddof=1), rel=5e-3)
    assert cal.calibrated_scene.get("material").kn_n_per_m == pytest.approx(cal.values["kn"])


def test_unreachable_data_is_reported_not_fitted(tiny):
    target = Target({"modulus_pa": 1e20}, {}, None, "impossible")  # needs kn far above the bounds
    with Executor("serial", cache=None, progress=False) as executor:
        cal = calibrate(tiny, target, ["kn"], executor, task=analytic_task, bounds={"kn": (1.0, 1000.0)})
    assert not cal.reached
    assert any("best reachable error" in p for p in cal.problems)
    assert any("ended on its bound" in p for p in cal.problems)
    assert cal.fits[0].values["kn"] == pytest.approx(1000.0)


def test_bad_fit_names_and_underdetermined_fits(tiny):
    with pytest.raises(InputError, match="is not a parameter that can be fitted.*bond_strength"):
        resolve_parameters(tiny, ["stifness"], [])
    target = Target({"modulus_pa": 1e8}, {}, None, "one feature")
    with Executor("serial", cache=None, progress=False) as executor:
        with pytest.raises(InputError, match="2 parameters but only 1 measured"):
            calibrate(tiny, target, ["kn", "bond_strength"], executor, task=analytic_task)


def test_pairing_leaves_out_a_spare_feature_that_follows_another_parameter():
    # Rows: modulus, damage onset, stress at 77 %; columns: kn, bond strength. The stress at 77 % moves with
    # kn a little more than the modulus does, but the modulus and the onset make the better-posed system.
    sensitivity = np.array([[0.85, 0.0], [0.318, 0.173], [0.862, 0.043]])
    assert pair_features(sensitivity, 2) == {0: 0, 1: 1}
    assert pair_features(np.array([[0.2, 1.0], [1.0, 0.0]]), 2) == {0: 1, 1: 0}


def test_residuals_are_log_ratios():
    record = {"summary": {"modulus_pa": 2e8, "stress_at_77_pa": 1e8}, "curve": {"strain": [0, 1], "stress_pa": [0, 1]}}
    res, errors = residuals(record, Target({"modulus_pa": 1e8, "stress_at_77_pa": 1e8}, {}, None, "t"))
    assert res == pytest.approx([math.log(2.0), 0.0])
    assert errors == pytest.approx({"modulus_pa": 1.0, "stress_at_77_pa": 0.0})


SIMULATED_FEATURES = ("modulus_pa", "damage_onset_stress_pa")


def _simulated_target(scene) -> Target:
    summary = simulate_run(simulation_job(scene).payload)["summary"]
    return Target({name: summary[name] for name in SIMULATED_FEATURES}, {}, None, "synthetic (aerowarp, seed 1)")


@pytest.mark.slow
def test_calibration_recovers_kn_and_bond_strength_from_the_simulator(tiny, tmp_path):
    # The modulus pins kn; the stress at the onset of damage (2 % of the bonds broken) pins the bond
    # strength: until the first bond breaks a run does not depend on the strength, so the onset is smooth
    # in it (the stress at 77 % is not: 0.75e9, 0.9e9, 1e9, 1.1e9 Pa give 274, 271, 276, 269 MPa here).
    target = _simulated_target(tiny.with_overrides(TRUTH))
    with Executor("serial", cache=RunCache(tmp_path), progress=False) as executor:
        cal = calibrate(tiny, target, ["kn", "bond_strength"], executor, task=simulate_run)
    fit = cal.fits[0].values
    print(f"same seed: kn {fit['kn']:.4g} N/m (truth 14), bond strength {fit['bond_strength']:.4g} Pa (truth 1e9); "
          f"{cal.fits[0].evaluations} runs; sensitivity {np.round(cal.sensitivity, 3).tolist()}")
    assert cal.reached, cal.problems
    assert cal.method == "brent" and cal.pairing == {"kn": "modulus_pa", "bond_strength": "damage_onset_stress_pa"}
    assert fit["kn"] == pytest.approx(14.0, rel=0.05)
    assert fit["bond_strength"] == pytest.approx(1e9, rel=0.05)


@pytest.mark.slow
def test_calibration_on_other_seeds_lands_within_the_seed_to_seed_spread(tiny, tmp_path):
    target = _simulated_target(tiny.with_overrides(TRUTH))
    with Executor("serial", cache=RunCache(tmp_path), progress=False) as executor:
        cal = calibrate(tiny.with_overrides({"structure.seed": 2}), target, ["kn", "bond_strength"], executor,
                        seeds=3, task=simulate_run)
    assert cal.reached, cal.problems
    for name, truth in (("kn", 14.0), ("bond_strength", 1e9)):
        logs = np.log([f.values[name] for f in cal.fits])
        spread = float(np.std(logs, ddof=1))
        print(f"seeds 2-4: {name} {np.round(np.exp(logs), 4).tolist()} (truth {truth:g} on seed 1): "
              f"|ln(mean / truth)| {abs(logs.mean() - math.log(truth)):.3f}, seed-to-seed spread of ln {spread:.3f}")
        assert abs(logs.mean() - math.log(truth)) <= 2.0 * spread


def test_calibrate_command_with_the_thesis_dataset_refuses_bad_fits(tmp_path, capsys):
    from pathlib import Path

    from aerowarp.cli import main

    root = Path(__file__).parent.parent
    base = ["calibrate", str(root / "scenes" / "thesis_compression.toml"), "--data",
            str(root / "scenes" / "data" / "thesis" / "dataset.toml"), "--out", str(tmp_path / "cal"), "--quiet"]
    assert main(base + ["--fit", "kn,nonsense"]) == 2
    assert "is not a parameter that can be fitted" in capsys.readouterr().err
    assert main(base + ["--fit", "kn", "--test", "no_such_test"]) == 2
    assert not (tmp_path / "cal").exists()


@pytest.mark.slow
def test_calibrate_command_writes_the_calibrated_scene(tmp_path, capsys):
    import json
    import tomllib

    import tomli_w

    from aerowarp.cli import main

    scene_path = tmp_path / "tiny.toml"
    scene_path.write_text(tomli_w.dumps(TINY))
    truth = simulate_run(simulation_job(parse_scene(TINY, "t").with_overrides(TRUTH)).payload)["summary"]
    (tmp_path / "dataset.toml").write_text(
        'name = "synthetic"\n[[test]]\nid = "s1"\nkind = "compression"\nstrain_rate_per_s = 0.0035\n'
        f'temperature_c = 21\nfeatures = {{ modulus_pa = {truth["modulus_pa"]!r} }}\n')
    code = main(["calibrate", str(scene_path), "--data", str(tmp_path / "dataset.toml"), "--fit", "kn",
                 "--out", str(tmp_path / "cal"), "--executor", "serial", "--quiet", "--cache", str(tmp_path / "cache")])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "Eq. 1: kn = 4 R E" in out
    report = json.loads((tmp_path / "cal" / "calibration.json").read_text())
    assert report["reached"] and report["values"]["kn"] == pytest.approx(14.0, rel=0.05)
    calibrated = tomllib.loads((tmp_path / "cal" / "calibrated.toml").read_text())
    assert calibrated["material"]["kn_n_per_m"] == pytest.approx(report["values"]["kn"])
    assert (tmp_path / "cal" / "calibration_curves.png").stat().st_size > 0
