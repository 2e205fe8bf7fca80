"""plan-test: the separation statistic on analytic cases, the planned designs, the pairs read from a diagnosis, and
the CLI on a small scene (bad input refused before anything is written)."""

import json
import math

import numpy as np
import pytest
import tomli_w

from aerowarp.cli import main
from aerowarp.errors import InputError
from aerowarp.fit.test_plan import (PLANNED_DESIGNS, SURFACE_AREA_STRAINS, EffectAt, judge, measurement_covariance, observed,
                                    pairs_from_diagnosis, planned_overrides, separation_t)
from aerowarp.scene import parse_scene

SCENE = {"structure": {"particles": 150, "box_m": [6.0e-8, 6.0e-8, 6.0e-8], "seed": 2},
         "material": {"bond_tensile_strength_pa": 5.0e6, "bond_shear_strength_pa": 5.0e6},
         "protocol": {"kind": "compression", "target_strain": 0.3, "log_rows": 120, "platen_step_m": 2.0e-11}}


def _specimens(k: int = 6, n: int = 3) -> np.ndarray:
    """(k, n) seed values of mean 10 whose sample covariance over the seeds is exactly the identity."""
    raw = np.random.default_rng(0).normal(size=(k, n))
    orthonormal, _ = np.linalg.qr(raw - raw.mean(axis=0))
    return 10.0 + math.sqrt(k - 1) * orthonormal


def test_a_difference_at_one_point_is_its_size_over_the_specimen_scatter_times_root_replicates():
    """A changes point 0 by c, B point 1 by c, the same on every seed, no stated noise: the difference has length
    c sqrt(2) in units of the scatter (1), and its projection scatters with variance 1 per specimen: t = c sqrt(2 R)."""
    base = _specimens()
    c = 0.5
    a, b = base.copy(), base.copy()
    a[:, 0] += c
    b[:, 1] += c
    for replicates in (1, 4, 10):
        assert separation_t(base, a, b, replicates, np.zeros((3, 3))) == pytest.approx((c * math.sqrt(2 * replicates),) * 2)


def test_effects_that_change_the_test_alike_are_not_separated_and_units_do_not_matter():
    base = _specimens()
    a = base + np.array([0.3, 0.2, 0.1])
    assert separation_t(base, a, a.copy(), 10, np.zeros((3, 3))) == (0.0, 0.0)
    b = base + np.array([0.1, 0.4, 0.0])
    t = separation_t(base, a, b, 10, 0.01 * np.eye(3))
    assert separation_t(1e6 * base, 1e6 * a, 1e6 * b, 10, 1e10 * np.eye(3)) == pytest.approx(t)


def test_an_effect_absent_from_the_test_is_told_from_one_that_shows():
    """Only A changes the test (B does not act at its conditions, e.g. a rate effect at -196 °C): they separate."""
    base = _specimens()
    a = base + np.array([1.0, 1.0, 1.0])
    assert separation_t(base, a, base.copy(), 10, np.zeros((3, 3))) == pytest.approx((math.sqrt(30),) * 2)


def test_strength_uncertainty_and_stated_noise_lower_t():
    """Parallel changes of different sizes separate only as far as the diagnosis pins the strengths; stated noise
    adds to the scatter."""
    base = _specimens()
    a, b = base + 1.2 * np.array([1.0, 0.0, 0.0]), base + np.array([1.0, 0.0, 0.0])
    exact = separation_t(base, a, b, 10, np.zeros((3, 3)))
    assert exact == pytest.approx((0.2 * math.sqrt(10),) * 2)
    # strength t's of 4: A true, B's prediction is uncertain by 1/4; B true, A's by 1.2/4
    assert separation_t(base, a, b, 10, np.zeros((3, 3)), (4.0, 4.0)) == pytest.approx(
        (0.2 / math.sqrt(0.1 + 0.0625), 0.2 / math.sqrt(0.1 + 0.09)))
    assert separation_t(base, a, b, 10, np.eye(3))[0] < exact[0]


def test_seed_to_seed_scatter_of_the_difference_counts_over_the_model_seeds():
    base = _specimens(k=6, n=1)
    wobble = np.array([[1.0], [-1.0], [1.0], [-1.0], [1.0], [-1.0]])
    a = base + 1.0 + wobble
    # projection's specimen variance 1/R, the difference's seed variance var(wobble) / K
    expected = 1.0 / math.sqrt(1.0 / 10 + float(np.var(wobble, ddof=1)) / 6)
    assert separation_t(base, a, base.copy(), 10, np.zeros((1, 1))) == pytest.approx((expected, expected))


def test_judgement_thresholds():
    assert (judge(3.2), judge(2.5), judge(0.4)) == ("separates", "marginal", "does not separate")


def test_measurement_covariance_is_correlated_along_a_curve_and_independent_for_features():
    x = np.array([0.0, 0.03, 0.3])
    cov = measurement_covariance(x, np.array([2.0, 2.0, 2.0]), 0.1, 0.03)
    assert cov[0, 0] == pytest.approx(0.04) and cov[0, 1] == pytest.approx(0.04 * math.exp(-1.0))
    assert np.allclose(measurement_covariance(x, np.array([1.0, 2.0, 3.0]), 0.1, 0.0), np.diag([0.01, 0.04, 0.09]))


def test_every_planned_design_is_a_valid_scene_and_an_unknown_one_is_refused():
    scene = parse_scene(SCENE, "test")
    for design in PLANNED_DESIGNS:
        protocol = scene.with_overrides(planned_overrides(scene, design)).get("protocol")
        assert protocol.kind in ("compression", "cyclic", "flexure")
    assert scene.with_overrides(planned_overrides(scene, "cryogenic")).get("protocol").temperature_c == -196.0
    assert scene.with_overrides(planned_overrides(scene, "flexure")).structure.particles > scene.structure.particles
    with pytest.raises(InputError, match="no planned test design"):
        planned_overrides(scene, "torsion")


def test_what_each_planned_test_measures_in_a_run_record():
    strain = np.linspace(0.0, 0.8, 81)
    area = np.full(81, np.nan)
    area[::10] = 600.0 - 100.0 * strain[::10]
    record = {"curve": {"strain": strain.tolist(), "stress_pa": (1e6 * strain).tolist(),
                        "specific_surface_area_m2_per_kg": area.tolist()}, "summary": {"detachments": 7}}
    x, stress = observed(record, "densification")
    assert x[-1] == pytest.approx(0.8) and np.allclose(stress, 1e6 * x)
    x, values = observed(record, "surface_area")
    assert np.allclose(x, SURFACE_AREA_STRAINS) and np.allclose(values, 600.0 - 100.0 * np.asarray(SURFACE_AREA_STRAINS))
    assert observed(record, "detachments")[1].tolist() == [7.0]


def _report(groups=True):
    rows = [{"effect": "cryogenic_bonds", "expected_strength": 2.0, "coefficient": 2.0, "t": 5.0},
            {"effect": "rate_dependent_bonds", "expected_strength": 0.0, "coefficient": 0.0, "t": 0.3}]
    separations = [{"effects": ["cryogenic_bonds", "rate_dependent_bonds"]}]
    return {"candidates": rows, "ambiguity_groups": [{"effects": [], "separations": separations}] if groups else [],
            "tests": [{"id": "t", "replicates": ["t_r0", "t_r1", "t_r2"]}], "model_seeds": [2, 3]}


def test_pairs_come_from_the_ambiguity_groups_or_the_named_effects_at_their_fitted_strengths():
    (a, b), = pairs_from_diagnosis(_report(), "d.json")
    assert a == EffectAt("cryogenic_bonds", 2.0, "fitted by the diagnosis", 5.0)
    assert b.strength == 0.1 and b.strength_t == 1.0 and "probe" in b.source    # fitted at null: its probe
    (a, b), = pairs_from_diagnosis(_report(groups=False), "d.json", ["rate_dependent_bonds", "cryogenic_bonds"])
    assert (a.name, b.name) == ("rate_dependent_bonds", "cryogenic_bonds")
    for report, effects, message in ((_report(groups=False), None, "no ambiguous pair"), (_report(), ["cryogenic_bonds"], "name two"),
                                     (_report(), ["none", "cryogenic_bonds"], "only second"),
                                     (_report(), ["cryogenic_bonds", "bond_plasticity"], "no row for bond_plasticity"),
                                     ({"candidates": None}, None, "missing")):
        with pytest.raises(InputError, match=message):
            pairs_from_diagnosis(report, "d.json", effects)


def test_plan_test_cli_ranks_the_cryogenic_test_first_for_a_cryogenic_against_a_rate_effect(tmp_path, capsys):
    """A cryogenic and a rate effect: at -196 °C only the first acts, at 100x only the second; both tests separate
    them, the room-temperature test (neither acts) does not. Bad input is refused and writes nothing; a result is
    never overwritten unasked."""
    scene_file = tmp_path / "scene.toml"
    scene_file.write_text(tomli_w.dumps(SCENE))
    diagnosis = tmp_path / "diagnosis.json"
    out = tmp_path / "plan"
    command = ["plan-test", str(scene_file), "--diagnosis", str(diagnosis), "--out", str(out), "--model-seeds", "2",
               "--designs", "room_temperature,cryogenic", "--executor", "serial", "--no-cache", "--quiet"]
    diagnosis.write_text("not json")
    assert main(command) == 2 and "cannot be read as a diagnosis report" in capsys.readouterr().err
    diagnosis.write_text(json.dumps(_report(groups=False)))
    assert main(command) == 2 and "--effects A,B" in capsys.readouterr().err
    report = _report()
    report["candidates"][1] |= {"expected_strength": 0.12, "coefficient": 1.2, "t": 5.0}
    diagnosis.write_text(json.dumps(report))
    assert main(command + ["--designs", "torsion"]) == 2 and not out.exists()
    capsys.readouterr()
    assert main(command) == 0
    plan = json.loads((out / "plan.json").read_text())
    rows = {r["design"]: r for r in plan["pairs"][0]["designs"]}
    assert plan["pairs"][0]["designs"][0]["design"] == "cryogenic" and rows["cryogenic"]["judgement"] == "separates"
    assert rows["room_temperature"]["t"] == 0.0 and rows["cryogenic"]["change_b"] == 0.0
    assert plan["replicates"] == 3 and plan["simulations"] == 6   # the rate effect does not act in either test
    assert (out / "plan_cryogenic_bonds_vs_rate_dependent_bonds.png").stat().st_size > 0
    assert "Run cryogenic" in capsys.readouterr().out
    assert main(command) == 2 and "exists" in capsys.readouterr().err


def test_a_design_whose_runs_match_an_earlier_ones_says_so():
    """Neither effect depends on the strain rate, nor does the base model: the rate test repeats the room-temperature one."""
    from aerowarp.fit.test_plan import format_plan, plan_tests
    pair = (EffectAt("cryogenic_bonds", 2.0, "fitted by the diagnosis", 5.0), EffectAt("bond_plasticity", 0.6, "fitted by the diagnosis", 5.0))
    plan, observations = plan_tests(parse_scene(SCENE, "test"), [pair], designs=("room_temperature", "rate_sweep"), model_seeds=2)
    rows = {r["design"]: r for r in plan["pairs"][0]["designs"]}
    assert rows["rate_sweep"]["same_as"] == "room_temperature" and rows["room_temperature"]["same_as"] is None
    assert "the same results as room_temperature" in format_plan(plan)
    assert set(observations) == {(d, label) for d in rows for label in ("base", "cryogenic_bonds", "bond_plasticity")}


def test_an_effect_against_none_asks_which_test_shows_it_at_all():
    from aerowarp.fit.test_plan import plan_tests
    (a, b), = pairs_from_diagnosis(_report(), "d.json", ["cryogenic_bonds", "none"])
    assert b == EffectAt("none", 0.0, "the model as it is", math.inf)
    plan, _ = plan_tests(parse_scene(SCENE, "test"), [(a, b)], designs=("room_temperature", "cryogenic"), model_seeds=2)
    rows = {r["design"]: r for r in plan["pairs"][0]["designs"]}
    assert rows["room_temperature"]["t"] == 0.0 and rows["cryogenic"]["change_b"] == 0.0
    # would the test show cryogenic_bonds at all: its own strength's uncertainty does not count
    assert rows["cryogenic"]["t"] == rows["cryogenic"]["t_a_true"] > rows["cryogenic"]["t_b_true"]
    assert rows["cryogenic"]["declared"] == "a" and plan["simulations"] == 6
