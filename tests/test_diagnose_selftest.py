"""The hidden-effect self-test end to end, CI size: data made with the simulator, diagnose, add-effect.

It checks the machinery (a report with a verdict for every case, add-effect lowering the error of the
effect it fitted, model runs shared between cases through the cache). The accuracy figures over >= 20
cases are in benchmarks/README.md (benchmarks/hidden_effects.py).
"""

import dataclasses
import pickle
from pathlib import Path

import numpy as np
import pytest

from aerowarp.cli import selftest_cmd
from aerowarp.effects.base import REGIMES, list_effects
from aerowarp.errors import InputError
from aerowarp.fit import selftest
from aerowarp.fit.cache import RunCache
from aerowarp.fit.compare import model_seeds_of
from aerowarp.fit.diagnose import LEFTOVER_SEED_FACTOR, SIGNATURE_SEED_FACTOR, extension_seeds_of, signature_seeds_of
from aerowarp.fit.signatures import RELIABILITY_TARGET
from aerowarp.fit.executor import Executor
from aerowarp.fit.selftest import (LUBRICATED_PLATENS, OUTSIDE, SHEAR_WEAK_BONDS, UNIFORM_PARTICLES, hidden_overrides,
                                   make_cases, model_scene, model_table, outside_signature, outside_registered, right_regimes,
                                   relative_drop, run_selftest, summarize)
from aerowarp.scene import read_scene_table


@pytest.mark.slow
def test_selftest_runs_end_to_end_and_add_effect_lowers_the_error(tmp_path):
    out = run_selftest(n_per_effect=1, n_null=1, outside=0, effects=["densification_stiffening"], backend="serial",
                       model_seeds=2, signature_seeds=2, replicates=3,
                       cache_folder=tmp_path / "cache", folder=tmp_path / "cases", progress=False)
    cases = out["cases"]
    assert [c["hidden"] for c in cases] == ["densification_stiffening", None]
    for case in cases:
        assert case["verdict"] in ("effect", "none", "unexplained")
        assert set(case["not_resolvable"]) <= {"rate_dependent_bonds", "cryogenic_bonds", "bond_plasticity", "granular_hardening",
                                               "rolling_resistance", "densification_stiffening", "prune_dead_ends", "close_dead_ends"}
        if "error_after" in case:
            assert case["error_after"] <= case["error_before"]
    assert (tmp_path / "cases" / "case_00" / "dataset.toml").is_file()
    assert all(c["hidden"] is None or "best_candidate_correct" in c for c in cases)
    most = SIGNATURE_SEED_FACTOR * 2   # a noisy signature (R below the target) is measured on up to 6 x its 2 seeds
    for case in cases:
        again = case["leftover_measured_again"].get("effect")   # step 9's leftover: on up to 3 times its seeds
        assert all(2 <= count <= most for name, count in case["signature_seeds"].items() if name != again)
        assert again is None or 2 < case["signature_seeds"][again] <= LEFTOVER_SEED_FACTOR * most
        assert all(case["signature_reliability"][name] >= RELIABILITY_TARGET
                   for name, count in case["signature_seeds"].items() if count == 2)
        check = case["fitted_model_check"]   # step 10: the fitted model simulated where a residual was left after it
        assert not check or check["effect"] == case["partial"] and check["verdict_on_fitted_model"]
    summary = summarize(cases)
    assert set(summary) >= {"top1_accuracy", "top1_accuracy_resolvable", "median_error_drop",
                            "median_error_drop_with_observables", "median_systematic_error_drop",
                            "median_systematic_error_drop_with_observables", "median_model_error_drop",
                            "median_error_drop_at_hidden_strength", "within_noise_after_add_effect",
                            "within_noise_at_hidden_strength",
                            "false_positive_rate", "outside"}
    assert all(c["noise_level"] > 0 for c in cases if "error_after" in c)
    assert all(c["systematic_error_after"] <= c["error_after"] for c in cases if "error_after" in c)
    assert all(c["model_error_before"] > 0 and c["model_error_after"] >= 0 and c["error_at_hidden_strength"] > 0
               for c in cases if "error_after" in c and c["hidden"])


def test_an_error_drop_is_the_share_removed_and_none_where_nothing_was_left_to_remove():
    """The error beyond the noise can be 0 before add-effect (a bond plasticity whose evidence lies in the broken
    bonds, its stress error already within the noise): no share of it can be removed, so the median skips it. The
    shares within the noise count only the cases that have the error (one from before the error at the hidden
    strength was recorded has none)."""
    assert relative_drop(0.2, 0.05) == pytest.approx(0.75)
    assert relative_drop(0.02, 0.05) == pytest.approx(-1.5)
    assert relative_drop(0.0, 0.04) is None
    cases = [{"hidden": "cryogenic_bonds", "correct": True, "error_drop": 0.5, "error_drop_with_observables": 0.4,
              "systematic_error_drop": 0.9, "systematic_error_drop_with_observables": 0.8, "error_after": 0.03,
              "noise_level": 0.04, "error_at_hidden_strength": 0.05},
             {"hidden": "bond_plasticity", "correct": True, "error_drop": -0.8, "error_drop_with_observables": 0.1,
              "systematic_error_drop": None, "systematic_error_drop_with_observables": 0.6, "error_after": 0.05,
              "noise_level": 0.03, "error_at_hidden_strength": 0.02},
             {"hidden": "rolling_resistance", "correct": True, "error_drop": 0.2, "error_drop_with_observables": 0.2,
              "systematic_error_drop": 0.3, "systematic_error_drop_with_observables": 0.3, "error_after": 0.02,
              "noise_level": 0.03}]   # from before the error at the hidden strength was recorded
    summary = summarize(cases)
    assert summary["median_systematic_error_drop"] == pytest.approx(0.6)
    assert summary["median_systematic_error_drop_with_observables"] == pytest.approx(0.6)
    assert summary["median_error_drop"] == pytest.approx(0.2)
    # within the noise: the fitted model in 2 of 3 cases, the model at the hidden strength in 1 of the 2 that have it
    assert summary["within_noise_after_add_effect"] == pytest.approx(2 / 3)
    assert summary["within_noise_at_hidden_strength"] == pytest.approx(0.5)


def test_the_model_error_drop_over_every_case_counts_a_wrong_name_and_a_miss():
    """A user who does not know the hidden effect adds what diagnose names: a wrong name's drop is what it removes,
    and a case with nothing named has nothing added (0). With verdicts only, add-effect never ran: no drop at all."""
    cases = [{"hidden": "cryogenic_bonds", "correct": True, "error_drop": 0.5, "model_error_drop": 0.9},
             {"hidden": "close_dead_ends", "correct": False, "error_drop": 0.2, "model_error_drop": 0.3},
             {"hidden": "rolling_resistance", "correct": False, "verdict": "none"},
             {"hidden": None, "correct": True, "verdict": "none"}]   # a null case is no library effect's
    summary = summarize(cases)
    assert summary["median_model_error_drop"] == pytest.approx(0.9)
    assert summary["median_model_error_drop_every_case"] == pytest.approx(0.3)
    verdicts_only = [{k: v for k, v in case.items() if "drop" not in k} for case in cases]
    assert summarize(verdicts_only)["median_model_error_drop_every_case"] is None


@pytest.mark.slow
def test_the_outside_effects_right_regimes_are_the_designs_regimes(tmp_path):
    """The regimes the benchmark accepts the outside effect to be reported in: those with a significant segment of its
    noise-free signature under the design's noise (here 2 model seeds, 3 replicates)."""
    with outside_registered(), Executor(backend="serial", cache=RunCache(tmp_path / "cache"), progress=False) as executor:
        signature = outside_signature(model_scene(), executor, tmp_path, hidden_overrides(model_scene(), OUTSIDE, 0.9),
                                      model_seeds=2, signature_seeds=2, replicates=3)
    places = set(REGIMES) | {f"feature:{name}" for name in selftest.AS_MADE_FEATURES}   # a feature is its own segment
    assert signature and len({row["regime"] for row in signature}) == len(signature) <= len(places)
    assert [row["p_corrected"] for row in signature] == sorted(row["p_corrected"] for row in signature)
    assert set(right_regimes(signature)) <= places
    assert OUTSIDE not in [e.name for e in list_effects()]   # registered only while the self-test runs


def test_the_seeds_a_noisy_signature_is_measured_again_on_are_new_to_the_diagnosis_and_the_data():
    scene = model_scene()
    for model_count, signature_count in ((8, None), (selftest.MODEL_SEEDS, selftest.SIGNATURE_SEEDS)):
        model = set(model_seeds_of(scene, model_count))
        signature = set(signature_seeds_of(scene, model_count, signature_count))
        more = extension_seeds_of(scene, model_count, 3 * 16, signature_count)   # step 2's, then step 9's at most
        assert len(model) == model_count and len(signature) == (signature_count or model_count)
        assert len(set(more)) == 48 and not set(more) & (model | signature) and not model & signature
        assert max(more) < selftest.REFERENCE_DATA_SEED and extension_seeds_of(scene, model_count, 0) == []
    with pytest.raises(InputError, match="extra-signature-seeds"):
        extension_seeds_of(scene, 8, -1)


def test_each_draw_has_its_own_model_seeds_and_specimens_and_draw_0_is_the_scenes():
    """A draw's null datasets share its model mean, so pooled draws are independent model draws only if each draw's
    model, signature, extension, reference and data seeds are its own."""
    scene = model_scene()
    assert selftest.draw_model_scene(scene, 0).structure.seed == scene.structure.seed

    def seeds_of(draw: int) -> set[int]:
        model = selftest.draw_model_scene(scene, draw)
        count = selftest.MODEL_SEEDS
        shared = [*model_seeds_of(model, count), *signature_seeds_of(model, count), *extension_seeds_of(model, count, 3 * 16)]
        data = [case.data_seed + j for case in make_cases(1, 2, 1, seed=draw) for j in range(selftest.DATA_SEEDS_PER_CASE)]
        reference = selftest.REFERENCE_DATA_SEED + selftest.SEEDS_PER_DRAW * draw
        everything = [*shared, *range(reference, reference + selftest.DATA_SEEDS_PER_CASE), *data]
        assert len(everything) == len(set(everything)) and max(shared) < reference
        assert all(selftest.SEEDS_PER_DRAW * draw <= s < selftest.SEEDS_PER_DRAW * (draw + 1) for s in everything)
        return set(everything)

    assert not seeds_of(0) & seeds_of(1) and not seeds_of(1) & seeds_of(7)


def test_each_test_of_a_synthetic_case_has_its_own_specimens(tmp_path, monkeypatch):
    """Every test's replicates are other structures than every other test's, the reference's and every case's."""
    from aerowarp.fit import compare as compare_module
    design = selftest.benchmark_design(densification=True)
    seen = []

    def recorded(scenes, executor=None, desc="", labels=None):
        seen.extend(int(scene.structure.seed) for scene in scenes)
        raise StopIteration

    monkeypatch.setattr(compare_module, "run_scenes", recorded)
    for case in [*make_cases(0, 2, 0, seed=3), selftest.Case(-1, None, 0.0, data_seed=selftest.REFERENCE_DATA_SEED)]:
        with pytest.raises(StopIteration):
            selftest.write_dataset(tmp_path / str(case.index), case, model_scene(), None,
                                   replicates=selftest.DATA_SEEDS_PER_TEST, design=design)
    assert len(seen) == len(set(seen)) == 3 * len(design) * selftest.DATA_SEEDS_PER_TEST


def test_a_synthetic_bond_fraction_is_unbiased_and_zero_where_nothing_breaks():
    """A fraction's noise is relative to it: its mean over many draws is the simulated value, 0 stays 0, and it stays
    in [0, 1]; another column's noise is added at its largest value's scale."""
    rng = np.random.default_rng(2)
    x = np.linspace(0.0, 0.3, 60)
    fraction = np.where(x < 0.05, 0.0, 0.4 * (x - 0.05))
    draws = np.array([selftest.measured("broken_bond_fraction", fraction, selftest.correlated_noise(rng, x, 0.02, 0.03))
                      for _ in range(400)])
    assert np.all(draws[:, x < 0.05] == 0.0) and draws.min() >= 0.0 and draws.max() <= 1.0
    assert np.abs(draws.mean(axis=0) - fraction).max() < 4 * 0.02 * fraction.max() / np.sqrt(400)
    stress = selftest.measured("stress_pa", 1e6 * x, np.ones_like(x))
    assert np.allclose(stress, 1e6 * x + 1e6 * 0.3)


def test_the_cli_defaults_are_the_designs():
    assert selftest_cmd.DEFAULT_REPLICATES == selftest.REPLICATES
    assert selftest_cmd.DEFAULT_MODEL_SEEDS == selftest.MODEL_SEEDS
    assert selftest_cmd.DEFAULT_SIGNATURE_SEEDS == selftest.SIGNATURE_SEEDS
    assert selftest_cmd.DEFAULT_OBSERVED.split(",") == list(selftest.OBSERVED)


def test_the_model_table_resizes_and_reloads_any_model_scene():
    bonded = read_scene_table(Path(__file__).parents[1] / "scenes" / "hidden_effects_bonded.toml")
    table = model_table(300, 20.0, raw=bonded)
    assert bonded["structure"]["particles"] == 800 and bonded["protocol"]["platen_speed_m_s"] == 50.0   # not mutated
    assert table["structure"]["particles"] == 300
    assert table["structure"]["box_m"] == pytest.approx(list(selftest.CI_SCENE["structure"]["box_m"]), rel=1e-4)
    assert table["protocol"]["platen_speed_m_s"] == 20.0 and table["material"]["bond_radius_m"] == 3.5e-8
    ci = model_table(mass_scaling=True)
    assert ci["material"]["mass_scaling"] and "mass_scaling" not in selftest.CI_SCENE["material"]
    assert model_scene(table).get("material").mass_scaling


def test_the_outside_mechanisms_alternate_and_change_what_they_name():
    cases = make_cases(n_per_effect=0, n_null=1, outside=5)
    assert [c.effect for c in cases] == [None, OUTSIDE, UNIFORM_PARTICLES, SHEAR_WEAK_BONDS, LUBRICATED_PLATENS, OUTSIDE]
    assert all(0.0 < c.strength <= 1.0 for c in cases[1:])
    scene = model_scene()
    assert hidden_overrides(scene, None, 0.0) == {}
    assert hidden_overrides(scene, OUTSIDE, 0.5) == {f"effects.{OUTSIDE}.softening": 0.5}
    narrowed = hidden_overrides(scene, UNIFORM_PARTICLES, 0.6)["structure.radius_std_m"]
    assert narrowed == pytest.approx(0.4 * scene.structure.radius_std_m)


@pytest.mark.parametrize("name, field", [(OUTSIDE, "ks_n_per_m"), (SHEAR_WEAK_BONDS, "bond_shear_strength_pa"),
                                         (LUBRICATED_PLATENS, "wall_friction")])
def test_each_outside_effect_scales_its_one_material_value_and_is_never_a_candidate(name, field):
    """An outside effect at strength s multiplies one material value by (1 - s) and leaves the rest; at null it changes
    nothing; it is registered only inside the self-test and never among the diagnosis's candidates."""
    scene = model_scene()
    material, protocol, structure = scene.get("material"), scene.get("protocol"), None
    with outside_registered():
        effect = selftest.outside_effects()[name]
        assert name in [e.name for e in list_effects()] and name not in selftest.library_effects()
        assert effect.applied(material, protocol, structure, effect.default_params())[0] is material
        params = dataclasses.replace(effect.default_params(), **{effect.strength: 0.25})
        changed = effect.applied(material, protocol, structure, params)[0]
        assert pickle.loads(pickle.dumps(params)) == params   # scenes carrying it go to Dask workers
    assert getattr(changed, field) == pytest.approx(0.75 * getattr(material, field))
    others = [f.name for f in dataclasses.fields(material) if f.name != field]
    assert all(getattr(changed, f) == getattr(material, f) for f in others)
    assert name not in [e.name for e in list_effects()]


def test_the_right_regimes_are_those_an_outside_mechanism_breaks_and_one_that_breaks_none_is_judged_as_null():
    rows = [{"regime": "plateau", "p_corrected": 1e-9}, {"regime": "yield", "p_corrected": 0.002},
            {"regime": "elastic", "p_corrected": 0.4}]
    unseen = [dict(row, p_corrected=0.5) for row in rows]
    assert right_regimes(rows) == ["plateau", "yield"]
    assert right_regimes(unseen) == []
    results = [{"case": 7, "hidden": OUTSIDE, "verdict": "unexplained", "regime": "yield"},
               {"case": 8, "hidden": UNIFORM_PARTICLES, "verdict": "unexplained", "regime": "elastic"},
               {"case": 9, "hidden": OUTSIDE, "verdict": "none", "regime": None},
               {"case": 10, "hidden": OUTSIDE, "verdict": "unexplained", "regime": "plateau"},
               {"case": 11, "hidden": OUTSIDE, "verdict": "none", "regime": None}]
    outcome = summarize(results, {7: rows, 8: rows, 9: unseen, 10: unseen, 11: rows})["outside"]
    assert [o["correct"] for o in outcome] == [True, False, True, False, False]
    assert [o["detectable"] for o in outcome] == [True, True, False, False, True]
    assert all(o["loop"] is None for o in outcome)


def test_the_loops_next_turn_is_judged_like_the_first_and_adding_anything_for_an_unseen_mechanism_stays_wrong():
    """A first verdict that blamed a library effect is followed by the diagnosis of the scene with it added: right if
    that turn reports the mechanism's residual in a regime it breaks; where the design cannot see the mechanism,
    adding anything was already wrong."""
    breaks = [{"regime": "plateau", "p_corrected": 1e-9}]
    unseen = [dict(breaks[0], p_corrected=0.5)]
    named = {"hidden": SHEAR_WEAK_BONDS, "verdict": "effect", "regime": None}
    results = [named | {"case": 1, "loop": {"added": "bond_plasticity", "verdict": "unexplained", "regime": "plateau"}},
               named | {"case": 2, "loop": {"added": "bond_plasticity", "verdict": "none", "regime": None}},
               named | {"case": 3, "loop": {"added": "bond_plasticity", "verdict": "unexplained", "regime": "elastic"}},
               named | {"case": 4, "loop": {"added": "bond_plasticity", "verdict": "none", "regime": None}}]
    outcome = summarize(results, {1: breaks, 2: breaks, 3: breaks, 4: unseen})["outside"]
    assert [o["correct"] for o in outcome] == [False] * 4
    assert [o["loop"]["correct"] for o in outcome] == [True, False, False, False]
    assert outcome[0]["loop"]["added"] == "bond_plasticity"


def test_an_outside_case_that_names_a_library_effect_adds_it_and_diagnoses_the_new_scene(tmp_path, monkeypatch):
    """run_case's next turn of the loop, with the simulations stubbed: the named effect is fitted from the diagnosis's
    expected strength and expected drop, and the scene add-effect returns is the one diagnosed next, with the same
    candidates; a library case's first verdict is the end of it, and its model error is measured against the model
    with the hidden effect at its hidden strength."""
    from aerowarp.fit import add_effect as add_effect_module
    from aerowarp.fit import compare as compare_module
    from aerowarp.fit import diagnose as diagnose_module
    row = {"effect": "bond_plasticity", "t": 9.4, "significant": True, "resolvable": True, "signature_reliability": 1.6,
           "signature_alignment_t": 3.0, "signature_seeds": 16, "expected_strength": 0.45, "expected_error_before": 0.05,
           "expected_error_after": 0.04}
    first = {"verdict": {"kind": "effect", "effect": "bond_plasticity", "text": "missing effect: bond_plasticity"},
             "candidates": [row]}
    second = {"verdict": {"kind": "unexplained", "regime": "yield", "text": "unexplained residual in regime yield"},
              "candidates": []}
    diagnosed, fitted, truths = [], [], []

    def fake_diagnose(scene, targets, candidates=None, **options):
        diagnosed.append((scene, list(candidates)))
        return first if len(diagnosed) == 1 else second

    class Compared:
        def error(self, observables=False):
            return 0.05 if self is before else 0.045

        def noise_level(self):
            return 0.03

        def systematic_error(self, observables=False):
            return 0.04

        def error_against(self, truth):
            truths.append(truth.overrides)
            return 0.04 if self is before else 0.01

    class Truth:   # the model with the hidden effect at its hidden strength
        def __init__(self, overrides):
            self.overrides = overrides

        def error(self):
            return 0.04

    before, after = Compared(), Compared()

    def fake_add_effect(scene, name, targets, executor, start=None, model_seeds=1, expected_error_drop=None):
        fitted.append((name, start, expected_error_drop))
        return add_effect_module.AddEffectOutcome(name, "yield_fraction", 0.44, {}, before, after, [], "scene with it",
                                                  expected_error_drop)

    monkeypatch.setattr(selftest, "write_dataset", lambda folder, case, *args, **kwargs: folder / "dataset.toml")
    monkeypatch.setattr(compare_module, "load_targets", lambda path: [])
    monkeypatch.setattr(compare_module, "compare", lambda scene, targets, executor, overrides, model_seeds: Truth(overrides))
    monkeypatch.setattr(diagnose_module, "diagnose", fake_diagnose)
    monkeypatch.setattr(add_effect_module, "add_effect", fake_add_effect)
    case = selftest.Case(3, SHEAR_WEAK_BONDS, 0.44, data_seed=selftest.DATA_SEED_BASE)
    out = selftest.run_case(case, "the model", None, tmp_path)
    assert fitted == [("bond_plasticity", 0.45, pytest.approx(0.2))]
    assert [scene for scene, _ in diagnosed] == ["the model", "scene with it"]
    assert diagnosed[0][1] == diagnosed[1][1] == selftest.library_effects()
    assert out["loop"] == {"added": "bond_plasticity", "verdict": "unexplained", "named": None, "regime": "yield",
                           "verdict_text": "unexplained residual in regime yield"}
    assert out["expected_error_drop"] == pytest.approx(0.2) and out["error_drop"] == pytest.approx(0.1)
    diagnosed.clear()
    library = selftest.run_case(selftest.Case(4, "bond_plasticity", 0.44, data_seed=selftest.DATA_SEED_BASE), "the model",
                                None, tmp_path)
    assert "loop" not in library and len(diagnosed) == 1 and library["correct"]
    assert library["model_error_drop"] == pytest.approx(0.75)   # against the model with the hidden effect: 0.04 -> 0.01
    assert library["error_drop_at_hidden_strength"] == pytest.approx(0.2)   # the data against that model: 0.05 -> 0.04
    # an outside case: how much of the mechanism's own change the library effect added in its place reproduces
    assert out["model_error_drop"] == pytest.approx(0.75) and out["error_drop_at_hidden_strength"] == pytest.approx(0.2)
    assert out["fitted_at_bound"] is False                         # 0.44, inside the yield ratio's range
    assert truths == [{"effects.outside_shear_weak_bonds.weakening": 0.44}] * 2 + [{"effects.bond_plasticity.yield_ratio": 0.44}] * 2


def test_a_different_draw_seed_draws_disjoint_specimens_and_too_many_replicates_are_refused(tmp_path):
    """More null data sets for the false-positive rate must not repeat a main run's: with another ``seed`` no specimen
    structure seed is shared; within a draw the cases' specimens are disjoint as long as a case has its own seeds."""
    def specimens(cases):
        return [set(range(c.data_seed, c.data_seed + selftest.REPLICATES)) for c in cases]
    main, more = specimens(make_cases(2, 3, 2, seed=0)), specimens(make_cases(0, 20, 0, seed=1))
    assert not set().union(*main) & set().union(*more)
    for draw in (main, more):
        assert sum(map(len, draw)) == len(set().union(*draw))
    with pytest.raises(InputError, match="replicates"):
        selftest.write_dataset(tmp_path, make_cases(0, 1, 0)[0], model_scene(), None, replicates=selftest.DATA_SEEDS_PER_CASE + 1)
    assert not any(tmp_path.iterdir())


def test_the_synthetic_data_measure_the_as_made_surface_area_which_only_a_structure_change_moves(tmp_path):
    """Each synthetic dataset carries the BET surface area of its specimens before the test (thesis Table 4, 0 %): a
    bond law leaves it as it is (the same noise draw gives the same values), more uniform particles raise it (area
    per mass ~ <R^2>/<R^3>), and the diagnosis compares it with the model's first row."""
    from aerowarp.fit.compare import load_targets
    scene = model_scene()

    def as_made(effect, strength):
        case = selftest.Case(0, effect, strength, data_seed=selftest.DATA_SEED_BASE)
        dataset = selftest.write_dataset(tmp_path / str(effect), case, scene, executor, replicates=2)
        lead = load_targets(dataset)[0]
        block = next(b for b in lead.blocks if b.quantity == "bet_surface_area_m2_per_kg")
        assert block.kind == "feature" and block.strain.tolist() == [0.0]
        return float(block.measured[0])

    with outside_registered(), Executor(backend="serial", cache=RunCache(tmp_path / "cache"), progress=False) as executor:
        null, bond_law, uniform = as_made(None, 0.0), as_made("rolling_resistance", 0.5), as_made(UNIFORM_PARTICLES, 0.6)
    assert bond_law == null
    assert uniform > 1.05 * null
    with pytest.raises(InputError, match="observables"):
        selftest.write_dataset(tmp_path / "bad", make_cases(0, 1, 0)[0], scene, None, observed=("bet_area",))
    assert not (tmp_path / "bad").exists()


def test_the_flexure_design_adds_a_bending_test_of_stress_alone(tmp_path):
    """``--flexure`` adds three-point bending of a beam cut from the model's cell: a flexure test whose curve is the
    stress (the observables are compression columns), compared on a beam again."""
    from aerowarp.fit.compare import condition_overrides, load_targets
    scene = model_scene(model_table(particles=150))
    design = (selftest.DESIGN[1], selftest.FLEXURE_TEST)
    dataset = selftest.write_dataset(tmp_path, make_cases(0, 1, 0)[0], scene, None, replicates=2, design=design)
    compression, flexure = load_targets(dataset)
    assert flexure.kind == "flexure" and [b.quantity for b in flexure.blocks] == ["stress_pa"]
    assert "lateral_strain" in [b.quantity for b in compression.blocks]
    assert flexure.max_strain == pytest.approx(selftest.FLEXURE_TEST["path"][-1], rel=0.01)
    beam = scene.with_overrides(condition_overrides(scene, flexure))
    assert beam.get("protocol").kind == "flexure" and beam.structure.particles > scene.structure.particles


def test_the_densification_design_adds_a_compression_to_the_failure_strain(tmp_path):
    """``--densification`` adds a monotonic compression at the reference rate to 77 %, with every observable."""
    from aerowarp.fit.compare import load_targets
    scene = model_scene(model_table(particles=150))
    design = (selftest.DESIGN[1], selftest.DENSIFICATION_TEST)
    dataset = selftest.write_dataset(tmp_path, make_cases(0, 1, 0)[0], scene, None, replicates=2, design=design)
    fast, densification = load_targets(dataset)
    assert densification.kind == "compression" and densification.max_strain == pytest.approx(0.77, rel=0.01)
    assert densification.conditions["strain_rate_per_s"] == pytest.approx(fast.conditions["strain_rate_per_s"] / 100.0)
    assert {"stress_pa", "lateral_strain", "broken_bond_fraction"} <= {b.quantity for b in densification.blocks}


def test_synthetic_data_can_count_the_shear_cracks_and_shear_weak_bonds_break_in_shear(tmp_path):
    """Asked for, the synthetic curves carry the AE shear-crack fraction: a part of the broken-bond fraction, which
    the bonds weak in shear (outside the library) raise towards all of it."""
    from aerowarp.fit.compare import load_targets
    scene = model_scene(model_table(particles=150))
    observed = ("broken_bond_fraction", "shear_broken_bond_fraction")

    def shear_share(effect, strength):
        case = selftest.Case(0, effect, strength, data_seed=selftest.DATA_SEED_BASE)
        dataset = selftest.write_dataset(tmp_path / str(effect), case, scene, None, replicates=2, observed=observed,
                                         design=(selftest.DESIGN[2],), noise_rel=0.0)
        blocks = {b.quantity: b for b in load_targets(dataset)[0].blocks}
        assert set(observed) <= set(blocks)
        broken, shear = blocks["broken_bond_fraction"].measured, blocks["shear_broken_bond_fraction"].measured
        assert np.all(shear <= broken + 1e-12) and broken[-1] > 0
        return shear[-1] / broken[-1]

    with outside_registered():
        null, weak = shear_share(None, 0.0), shear_share(selftest.SHEAR_WEAK_BONDS, 0.6)
    assert 0.0 < null < 0.7 < weak <= 1.0      # 0.53 and 0.87 on these specimens


def test_the_selftest_cli_passes_the_design_verdicts_only_and_paired(monkeypatch, capsys):
    seen = {}

    def fake_selftest(*args, **kwargs):
        seen.update(kwargs)
        return {"cases": [], "summary": {}, "seconds": 0.0}

    monkeypatch.setattr(selftest, "run_selftest", fake_selftest)
    from aerowarp.cli import main
    assert main(["selftest-diagnosis", "--flexure", "--densification", "--verdicts-only", "--paired"]) == 0
    assert seen["flexure"] is True and seen["densification"] is True and seen["add"] is False and seen["paired"] is True
    assert main(["selftest-diagnosis"]) == 0
    assert seen["flexure"] is False and seen["densification"] is False and seen["add"] is True and seen["paired"] is False


def test_the_naming_threshold_is_the_bonferroni_bound_of_the_candidates_family_level():
    assert selftest.naming_threshold_t(1, alpha=0.025) == pytest.approx(1.95996, abs=1e-4)
    assert selftest.naming_threshold_t(8) == pytest.approx(2.7344, abs=1e-3)   # the library's 8 candidates at 0.025


def test_a_paired_case_diagnoses_the_same_specimens_without_the_effect_and_its_trace_is_the_t_difference(tmp_path, monkeypatch):
    """With ``paired`` a library case's specimens (the same data seed, so the same structures and noise draws: the as-made
    test above) are diagnosed again with nothing hidden; the effect's trace is its candidate's t with minus without, and a
    trace under the naming threshold marks the case undetectable, which the summary counts apart."""
    from aerowarp.fit import compare as compare_module
    from aerowarp.fit import diagnose as diagnose_module

    def report(kind, effect, t):
        return {"verdict": {"kind": kind, "effect": effect, "text": f"{kind} {effect}"},
                "candidates": [{"effect": "rolling_resistance", "t": t, "significant": t > 3, "resolvable": True,
                                "signature_reliability": 3.0, "signature_alignment_t": 2.0, "signature_seeds": 8,
                                "expected_error_before": 0.05}]}

    written, reports = [], []
    monkeypatch.setattr(selftest, "write_dataset", lambda folder, case, *args, **kwargs: written.append((folder.name, case)) or folder)
    monkeypatch.setattr(compare_module, "load_targets", lambda path: [])
    monkeypatch.setattr(diagnose_module, "diagnose", lambda *args, **kwargs: reports.pop(0))
    results = []
    for index, (t_with, t_without, kind) in enumerate([(6.5, 1.0, "effect"), (2.9, 1.2, "none")]):
        reports[:] = [report(kind, "rolling_resistance" if kind == "effect" else None, t_with), report("none", None, t_without)]
        case = selftest.Case(index, "rolling_resistance", 0.1, data_seed=selftest.DATA_SEED_BASE + selftest.DATA_SEEDS_PER_CASE * index)
        results.append(selftest.run_case(case, "the model", None, tmp_path, add=False, paired=True))
        twin = written[-1][1]
        assert written[-1][0] == f"case_{index:02d}_without"
        assert (twin.effect, twin.strength, twin.data_seed, twin.index) == (None, 0.0, case.data_seed, case.index)
    assert [r["trace_t"] for r in results] == [pytest.approx(5.5), pytest.approx(1.7)]
    assert [r["detectable"] for r in results] == [True, False]
    assert [r["correct"] for r in results] == [True, False]
    assert results[1]["paired_null"] == {"verdict": "none", "named": None, "verdict_text": "none None"}
    summary = summarize(results + [{"case": 2, "hidden": None, "verdict": "none"}])
    assert summary["top1_accuracy"] == 0.5 and summary["top1_accuracy_detectable"] == 1.0
    assert summary["detectable_cases"] == 1 and summary["paired_null_false_positive_rate"] == 0.0
    assert summary["undetectable"] == [{"case": 1, "hidden": "rolling_resistance", "strength": 0.1,
                                        "trace_t": pytest.approx(1.7), "verdict": "none", "named": None}]
    null, _, _, _ = selftest._strength_range("rolling_resistance")
    limits = [null + 0.1 * selftest.naming_threshold_t(8) / t for t in (5.5, 1.7)]
    assert [selftest.detection_limit("rolling_resistance", 0.1, t, selftest.naming_threshold_t(8)) for t in (5.5, 1.7)] == \
        [pytest.approx(limit) for limit in limits]
    assert summary["detection_limits"] == {"rolling_resistance": pytest.approx(np.median(limits))}
    assert selftest.detection_limit("rolling_resistance", 0.1, -0.5, 2.7) == np.inf
    assert summary["top1_accuracy_at_power"] == pytest.approx(summary["naming_rate_at_power"]["rolling_resistance"])
    plain = summarize([{k: v for k, v in results[0].items() if k not in ("detectable", "trace_t", "paired_null")}])
    assert plain["detectable_cases"] is None and plain["top1_accuracy_detectable"] is None and plain["undetectable"] == []


def test_the_naming_rate_at_a_power_falls_with_the_detection_limit_and_is_the_threshold_tail_at_zero_trace():
    """An effect whose detection limit lies far below every drawn strength is always named, one whose limit is far above
    them is named at the threshold's tail rate (t ~ N(0, 1)), and a higher limit never names more."""
    from scipy import stats
    with outside_registered():
        rates = [selftest.naming_rate_at_power({"rolling_resistance": limit}, draws=200)["rolling_resistance"]
                 for limit in (1e-4, 0.1, 0.2, 1e6)]
        assert rates[0] == pytest.approx(1.0)
        assert rates[-1] == pytest.approx(stats.norm.sf(selftest.naming_threshold_t(8)), rel=1e-3)
        assert rates == sorted(rates, reverse=True) and 0.1 < rates[1] < 0.9
