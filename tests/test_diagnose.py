"""Diagnosis statistics on a synthetic linear model where the truth is known, and regime detection."""

import math

import numpy as np
import pytest
from scipy import stats

from aerowarp.fit.diagnose import (LEFTOVER_RELIABILITY_TARGET, REFINE_MIN_RELIABILITY, NoiseEstimate, bounded_coefficient, extension_counts,
                                   check_on_fitted_model, complete_first, drop_p_value, encompassing_first, format_report,
                                   linear_diagnosis, measure_leftover_again, needs_refinement, noise_terms, orthonormal_basis,
                                   project_out, refine_best_candidate)
from aerowarp.fit.error_measures import overall_error, regime_errors
from aerowarp.fit.regimes import densification_onset, detect_regimes
from aerowarp.fit.residuals import Block, Whitener, correlation_length_from_deviations, mean_deviation_term
from aerowarp.fit.signatures import (MIN_SIGNATURE_RELIABILITY, RELIABILITY_TARGET, Candidate, block_shrinkage,
                                     fitted_signature_term, seeds_for_reliability, shrunk, signature_alignment,
                                     signature_reliability)
from aerowarp.fit.verdict import (ambiguity_groups, complete_note, decide, drop_difference_sd, encompassing_note,
                                  leftover_after_more, loading_note, missing_designs, reach_note, same_effect_leftover,
                                  segment_fit, sizing_note, unresolvable_advice)

X = np.linspace(0.0, 0.8, 120)
LABELS = np.where(X < 0.04, "elastic", np.where(X < 0.6, "plateau", "densification"))
BASE = {"stiffness": [X, X], "strength": [np.minimum(X, 0.3)] * 2}
CANDIDATES = [Candidate("densify", [60 * np.clip(X - 0.6, 0, None) ** 2] * 2, shows_in=("densification",)),
              Candidate("rate", [3 * X, 0 * X], shows_in=("rate_sweep",)),
              Candidate("hump", [3 * np.exp(-((X - 0.3) / 0.05) ** 2)] * 2, shows_in=("unloading",)),
              Candidate("densify_too", [70 * np.clip(X - 0.6, 0, None) ** 2.2] * 2, shows_in=("surface_area",))]


def blocks():
    return [Block(t, "stress_pa", "curve", X, X, np.ones_like(X), np.ones_like(X), 0.05, LABELS, 10.0) for t in ("a", "b")]


def noise(rng):
    cov = np.exp(-np.abs(X[:, None] - X[None, :]) / 0.05)
    return np.linalg.cholesky(cov + 1e-9 * np.eye(X.size)) @ rng.normal(size=X.size)


def test_whitening_turns_correlated_noise_into_unit_chi2():
    rng = np.random.default_rng(0)
    w = Whitener(blocks())
    chi2 = [float(np.sum(w([noise(rng), noise(rng)]) ** 2)) for _ in range(300)]
    assert np.mean(chi2) == pytest.approx(2 * X.size, rel=0.05)


def test_correlation_length_is_recovered_from_replicates():
    rng = np.random.default_rng(1)
    deviations = np.vstack([noise(rng) for _ in range(40)])
    assert correlation_length_from_deviations(X, deviations) == pytest.approx(0.05, rel=0.2)


def test_the_replicate_noise_of_one_tests_quantities_is_one_term_with_their_covariance():
    """A test's quantities (stress, lateral strain) come from the same replicate specimens, so their scatter is
    correlated: the variance of a statistic weighing both alike is their joint term's, which on average matches the
    statistic's actual scatter over repeated experiments; a term per quantity would give half of it here."""
    rng = np.random.default_rng(4)
    n, repeats = 5, 600
    w = np.concatenate([np.ones(X.size), 0.5 * np.ones(X.size), np.ones(X.size)]) / X.size   # stress, lateral, other test
    statistics, estimates = [], []
    for _ in range(repeats):
        specimens = np.vstack([noise(rng) for _ in range(n)])          # one specimen's scatter, shared by its quantities
        other = np.vstack([noise(rng) for _ in range(n)])              # the other test's own specimens
        quantity = [specimens, 0.5 * specimens, other]
        means = [q.mean(axis=0) for q in quantity]
        test_blocks = [Block(t, name, "curve", X, X, m, np.ones_like(X), 0.05, LABELS, 1.0, replicate_deviations=q - m)
                       for t, name, m, q in zip(("a", "a", "b"), ("stress_pa", "lateral_strain", "stress_pa"), means, quantity)]
        terms = noise_terms(test_blocks, [[np.zeros(X.size)] * 3] * 2)
        statistics.append(float(w @ np.concatenate(means)))
        estimates.append(sum(float(np.sum((term.rows @ w) ** 2)) for term in terms))
        assert [term.dof for term in terms] == [n - 1, n - 1, 1.0]
    assert np.mean(estimates) == pytest.approx(np.var(statistics), rel=0.15)


def test_the_model_seeds_share_of_a_statistics_noise_is_their_variance_over_the_whole():
    """5 replicate specimens against a model of 4 seeds, all with one scatter: the model mean carries 1/4 of a
    specimen's variance and the data mean 1/5, so the model seeds make 5/9 of any statistic's noise, on average over
    the estimates; a chance offset of that share is common to every dataset compared with that model."""
    rng = np.random.default_rng(12)
    u = np.concatenate([np.ones(X.size), np.zeros(X.size)]) / X.size
    shares = []
    for _ in range(300):
        specimens = np.vstack([noise(rng) for _ in range(5)])
        seeds = [[noise(rng), 0 * X] for _ in range(4)]
        test_blocks = [Block("a", "stress_pa", "curve", X, X, np.ones_like(X), np.ones_like(X), 0.05, LABELS, 1.0,
                             replicate_deviations=specimens - specimens.mean(axis=0)),
                       Block("b", "stress_pa", "curve", X, X, np.ones_like(X), np.ones_like(X), 0.05, LABELS, 1.0,
                             replicate_deviations=np.zeros((5, X.size)))]
        noise_estimate = NoiseEstimate(lambda blocks_of: np.concatenate(blocks_of), test_blocks, noise_terms(test_blocks, seeds))
        parts = noise_estimate.parts(u)
        assert noise_estimate.model_share(u) == pytest.approx(parts[-1] / parts.sum())
        shares.append(noise_estimate.model_share(u))
    assert np.mean(shares) == pytest.approx(5 / 9, abs=0.04)
    assert NoiseEstimate(lambda blocks_of: np.concatenate(blocks_of), test_blocks, None).model_share(u) == 0.0


def test_segment_t_on_gaussian_replicates_keeps_the_student_spread_with_a_working_sigma_trend_per_regime(monkeypatch, tmp_path):
    """150 datasets of 10 Gaussian cyclic replicates (benchmarks/segment_calibration.py), each segment t-tested against
    the noise-free curve with the working covariance estimated from the same replicates: the spread of t is the
    Student law's (9 dof) to 5 % with the working sigma a log-linear trend per regime. With it point by point (the
    replicates' smoothed profile) it is 8 % wider here: the directions follow the chance dips of the very scatter
    they are tested against."""
    from scipy import stats
    from aerowarp.fit import log_scale
    from aerowarp.fit.compare import load_targets
    monkeypatch.syspath_prepend("benchmarks")
    import segment_calibration

    def spread(folder) -> float:
        rng, ts = np.random.default_rng(0), []
        for k in range(150):
            targets = load_targets(segment_calibration.write_replicates(folder / str(k), rng, 10))
            block = next(b for t in targets for b in t.blocks if b.quantity == "stress_pa")
            ts += segment_calibration.segment_t(block, block)
        return float(np.sqrt(np.mean(np.square(ts))) / stats.t(9).std())

    assert spread(tmp_path / "per_regime") == pytest.approx(1.0, abs=0.05)
    monkeypatch.setattr(log_scale, "per_regime_log_linear", lambda values, labels: np.asarray(values, float))
    assert spread(tmp_path / "point_by_point") > 1.06


def test_projection_removes_what_base_parameters_absorb():
    basis = orthonormal_basis(np.column_stack([X, X ** 2]))
    assert np.allclose(project_out(basis, 2 * X - 3 * X ** 2), 0.0, atol=1e-12)
    a, drop = bounded_coefficient(np.array([1.0, 0.0]), np.array([-2.0, 0.0]), (0.0, np.inf))
    assert (a, drop) == (0.0, 0.0)                      # wrong sign: the physical bound forbids it
    a, drop = bounded_coefficient(np.array([1.0, 0.0]), np.array([2.0, 1.0]), (0.0, np.inf))
    assert (a, drop) == (2.0, 4.0)
    assert drop_p_value(4.0, (0.0, np.inf)) == pytest.approx(0.5 * 0.0455, rel=0.01)


def test_false_positive_rate_on_pure_noise_is_below_alpha_scale():
    rng = np.random.default_rng(2)
    verdicts = [linear_diagnosis(blocks(), [noise(rng), noise(rng)], BASE, CANDIDATES)["verdict"]["kind"] for _ in range(100)]
    assert np.mean([v != "none" for v in verdicts]) <= 0.06


@pytest.mark.parametrize("index,amplitude", [(0, 3.0), (1, 2.0), (2, 2.0)])
def test_hidden_signature_is_named_despite_a_base_shift(index, amplitude):
    rng = np.random.default_rng(10 + index)
    truth = CANDIDATES[index]
    hits = 0
    for _ in range(20):
        residual = [noise(rng) + amplitude * truth.signature[i] + 0.5 * BASE["stiffness"][i] for i in range(2)]
        report = linear_diagnosis(blocks(), residual, BASE, CANDIDATES)
        hits += truth.name in report["verdict"].get("ambiguity_group", [])
    assert hits >= 18


def test_near_collinear_candidates_form_an_ambiguity_group_with_a_separating_test():
    rng = np.random.default_rng(5)
    residual = [noise(rng) + 3.0 * CANDIDATES[0].signature[i] for i in range(2)]
    report = linear_diagnosis(blocks(), residual, BASE, CANDIDATES)
    group = report["ambiguity_groups"][0]
    assert set(group["effects"]) == {"densify", "densify_too"}
    assert "densification" in group["separations"][0]["separating_tests"][0] or "surface_area" in group["separations"][0]["separating_tests"][0]
    report["scene"] = "model.toml"
    assert "aerowarp plan-test model.toml --diagnosis diagnosis.json" in format_report(report)   # to simulate it first


def test_a_residual_no_candidate_explains_is_reported_unexplained_in_its_regime():
    rng = np.random.default_rng(6)
    # A bump no candidate has. It must stand out in a fixed segment shape (level or Legendre slope,
    # curvature, cubic of the plateau) after the best candidate ("hump", which absorbs part of it) is
    # fitted, Bonferroni over all segments: about 20 noise units (sigma = 1) make that certain.
    bump = np.where((X > 0.1) & (X < 0.25), -20 * np.sin((X - 0.1) / 0.15 * np.pi), 0.0)
    report = linear_diagnosis(blocks(), [noise(rng) + bump, noise(rng) + bump], BASE, CANDIDATES)
    assert report["verdict"]["kind"] == "unexplained"
    assert report["verdict"]["regime"] == "plateau"
    assert set(report["verdict"]["candidates_on_segment"]) == {c.name for c in CANDIDATES}


def test_an_unexplained_verdict_says_whether_any_candidate_could_reach_the_failing_segment():
    residual = np.array([-1.0, -1.0, -1.0])
    wrong_way = segment_fit(residual, np.array([0.01, 0.01, 0.01]), (0.0, np.inf))
    assert wrong_way["coefficient"] == 0.0 and wrong_way["explained_fraction"] == 0.0
    assert wrong_way["probe_ratio"] == pytest.approx(0.01)
    too_small = segment_fit(residual, np.array([-0.05, -0.05, -0.05]), (0.0, np.inf))
    assert too_small["coefficient"] == 4.0 and too_small["explained_fraction"] == pytest.approx(1 - 0.8 ** 2)
    verdict = {"kind": "unexplained", "quantity": "bet_surface_area_m2_per_kg"}
    note = reach_note(verdict, {"a": wrong_way, "b": too_small})
    assert "no candidate explains half of it" in note and "the largest, b, moves it by 5.0%" in note
    assert "acts on bet_surface_area_m2_per_kg there" in note
    reaching = segment_fit(residual, np.array([-0.5, -0.5, -0.5]), (0.0, np.inf))
    assert "a2 would explain 100% of it at 2 probe strengths" in reach_note(verdict, {"a2": reaching})
    left_after_a2 = dict(verdict, partial_candidate="a2", leftover_after_more={"t": 8.36})
    assert reach_note(left_after_a2, {"a2": reaching}).endswith("(more of it there leaves t = 8.4)")
    assert reach_note({"kind": "none"}, {"a": reaching}) == ""


def test_a_leftover_the_best_candidate_alone_explains_at_about_its_size_names_that_candidate():
    segment = {"test": "cryo", "quantity": "stress_pa", "regime": "plateau", "shape": "level", "t": 6.6, "dof": 20.0,
               "p": 2e-6, "p_corrected": 1e-4}   # 50 segments
    row = {"effect": "cryo", "significant": True, "resolvable": True, "t": 26.0, "coefficient": 1.2, "p_value_corrected": 1e-9}
    unexplained = decide([row], [{"effects": ["cryo"], "separations": []}], [segment], [segment], 0.01)
    assert unexplained["kind"] == "unexplained" and unexplained["partial_candidate"] == "cryo"
    residual = np.array([-1.0, -1.1, -0.9])
    fits = {"cryo": segment_fit(residual, np.array([-0.77, -0.8, -0.74]), (0.0, np.inf)),
            "rate": segment_fit(residual, np.array([-0.5, 0.0, 0.3]), (0.0, np.inf))}
    named = same_effect_leftover(unexplained, fits, row, None)
    assert named["kind"] == "effect" and named["effect"] == "cryo" and named["partial_candidate"] == "cryo"
    assert named["text"].startswith("missing effect: cryo; it leaves a residual in regime plateau (cryo, level, t = 6.6)")
    assert "which cryo alone explains 100% of at 1.3 probe strengths against 1.2 over all the data" in named["text"]
    assert same_effect_leftover(unexplained, fits, dict(row, coefficient=0.5), None) == unexplained   # 2.6x its global size
    assert same_effect_leftover(unexplained, {"cryo": fits["rate"], "rate": fits["cryo"]}, row, None) == unexplained
    # what cryo leaves there at its size over all the data: more of the same (69 % of it: t 6.6 -> 3.7, corrected p
    # 0.07), or mostly another shape (1 %: t stays 6.6)
    leftover = np.array([0.08, 0.1, 0.0])
    same = leftover_after_more(segment, segment_fit(leftover, np.array([0.077, 0.08, 0.074]), (-1.2, np.inf)), 0.01)
    other = leftover_after_more(segment, segment_fit(leftover, np.array([0.08, -0.077, 0.0]), (-1.2, np.inf)), 0.01)
    assert not same["significant"] and other["significant"]
    more_of_it = same_effect_leftover(unexplained, fits, row, same)
    assert more_of_it["kind"] == "effect" and "(more of it there leaves t = 3.7)" in more_of_it["text"]
    assert same_effect_leftover(unexplained, fits, row, other) == unexplained
    weak = dict(row, significant=False, p_value_corrected=0.033)
    no_candidate = decide([weak], [], [segment], None, 0.01)
    assert no_candidate["kind"] == "unexplained" and no_candidate["partial_candidate"] is None
    named_weak = same_effect_leftover(no_candidate, fits, weak, None)   # the top-ranked candidate, not significant alone
    assert named_weak["kind"] == "effect" and named_weak["effect"] == "cryo" and named_weak["ambiguity_group"] == ["cryo"]
    assert named_weak["text"].startswith("missing effect: cryo; over all the data it is not significant (corrected p "
                                         "0.033), but the residual in regime plateau (cryo, level, t = 6.6) is")


def test_what_more_of_a_candidate_leaves_of_a_segment_scales_its_t_and_keeps_its_multiplicity():
    segment = {"t": -8.0, "dof": math.inf, "p": 1.2e-15, "p_corrected": 1.2e-13}   # 100 segments
    quarter_left = leftover_after_more(segment, {"explained_fraction": 0.75}, 0.01)
    assert quarter_left["t"] == pytest.approx(-4.0) and quarter_left["explained_fraction"] == 0.75
    assert quarter_left["p_corrected"] == pytest.approx(100 * 2 * stats.norm.sf(4.0))
    assert quarter_left["significant"]   # 100 x 6.3e-5 = 6.3e-3 < 0.01
    assert not leftover_after_more(segment, {"explained_fraction": 0.8}, 0.01)["significant"]   # t 3.6: 0.035
    assert leftover_after_more(segment, {"explained_fraction": 1.2}, 0.01)["t"] == 0.0   # a share is at most 1


def test_a_leftover_names_its_candidate_only_where_its_signature_is_trusted_to_size_it():
    """The same data and the same noisy signature (a level over the plateau, fitted at about 1.3 of it over both
    tests and needed at 1.6 in test b): a law whose signature the residual follows is named with its leftover; a
    structural candidate with that partly seed-noise signature (reliability < 10) stays "unexplained", and one with a
    reliable signature is named again."""
    level = np.where(LABELS == "plateau", 1.0, 0.0)
    weighted = [Block(t, "stress_pa", "curve", X, X, np.ones_like(X), s * np.ones_like(X), 0.05, LABELS, 10.0)
                for t, s in (("a", 0.3), ("b", 1.0))]

    def verdicts(seed, scale):
        rng = np.random.default_rng(seed)
        residual = [0.06 * noise(rng) + 3.0 * level, 0.2 * noise(rng) + 4.8 * level]
        mean, deviations = _seed_signature(rng, [3.0 * level, 3.0 * level], scale=scale)
        out = {}
        for structural in (False, True):
            candidate = Candidate("level", mean, seed_deviations=deviations, structural=structural)
            report = linear_diagnosis(weighted, residual, BASE, [candidate, CANDIDATES[0]])
            out[structural] = (report["verdict"], report["candidates"][0]["signature_reliability"])
        return out

    noisy = verdicts(94, 1.5)
    law, structural = noisy[False][0], noisy[True][0]
    assert noisy[True][1] < REFINE_MIN_RELIABILITY
    assert law["kind"] == "effect" and law["effect"] == "level" and "it leaves a residual in regime plateau (b" in law["text"]
    assert structural["kind"] == "unexplained" and structural["partial_candidate"] == "level"
    assert "level alone would explain" in structural["text"] and "it changes the structure): diagnose with more --signature-seeds" in structural["text"]
    assert "not together with the rest of the data" not in structural["text"]
    reliable = verdicts(91, 1.0)
    assert reliable[True][1] >= REFINE_MIN_RELIABILITY and reliable[True][0]["kind"] == "effect"
    assert "it leaves a residual" in reliable[True][0]["text"]


def test_a_significant_candidate_that_explains_what_the_first_does_and_more_is_named_first():
    """Ranked alone, rolling resistance came before the hidden granular hardening (t = 7.1 against 6.7); fitted after
    it, rolling resistance adds nothing (t = -0.5) while granular hardening stays significant after rolling resistance
    (t = 6.0): granular hardening is named, and the verdict says why. Where each stays significant after the other,
    or the first is not significant, the order stands."""
    def rows():
        return [{"effect": "rolling", "t": 7.1, "significant": True}, {"effect": "granular", "t": 6.7, "significant": True},
                {"effect": "rate", "t": 5.0, "significant": False}]

    def tests(p_granular_given_rolling, p_rolling_given_granular):
        table = {("granular", "rolling"): {"t": 6.0, "p": p_granular_given_rolling},
                 ("rolling", "granular"): {"t": -0.5, "p": p_rolling_given_granular}}
        return lambda row, fitted: table.get((row["effect"], fitted["effect"]), {"t": 0.0, "p": 1.0})

    swapped = encompassing_first(rows(), tests(1e-4, 0.7), 0.025)
    assert [row["effect"] for row in swapped] == ["granular", "rolling", "rate"]
    assert swapped[0]["given"] == {"effect": "rolling", "t": 6.0, "p": 1e-4} and swapped[0]["encompasses"] == "rolling"
    assert encompassing_note({"kind": "effect", "effect": "rolling"}, swapped) == ""   # moved back first by another rule
    verdict = {"kind": "effect", "effect": "granular"}
    assert encompassing_note(verdict, swapped) == ("; rolling ranks first alone (t = 7.1) but adds nothing once granular "
                                                   "is fitted (t = -0.5, p = 0.7), while granular stays significant "
                                                   "after it (t = 6.0, p = 0.0001)")
    for p_after, p_before in ((1e-4, 0.01), (0.03, 0.7)):   # both needed; or the second not significant after the first
        kept = encompassing_first(rows(), tests(p_after, p_before), 0.025)
        assert [row["effect"] for row in kept] == ["rolling", "granular", "rate"] and "given" not in kept[1]
        assert encompassing_note({"kind": "effect", "effect": "rolling"}, kept) == ""
    weak = [dict(row, significant=False) if row["effect"] == "rolling" else row for row in rows()]
    assert encompassing_first(weak, tests(1e-4, 0.7), 0.025)[0]["effect"] == "rolling"


def test_a_significant_candidate_that_leaves_no_residual_comes_before_one_that_leaves_one():
    """Seed 10's densification stiffening: rolling resistance ranks first (t = 5.7) and leaves a densification level at
    corrected p 1e-9; densification stiffening (t = 5.5) leaves nothing at the guard level, and is named, saying why.
    Where every significant candidate leaves a residual, or the first leaves none, the order stands; and where the
    first stays significant once the quiet one is fitted (seed 25's shear-weak bonds: bond plasticity, t = 18.2,
    against a rolling resistance of t = 4.1 whose fit leaves no one segment significant), the quiet one has not
    explained the data, and the order stands too."""
    left = {"regime": "densification", "test": "cyclic_rt_r0", "quantity": "stress_pa", "shape": "level", "t": 7.0,
            "p_corrected": 1e-9}
    quiet = dict(left, t=2.0, p_corrected=0.4)

    def rows():
        return [{"effect": "rolling", "t": 5.7, "significant": True}, {"effect": "rate", "t": 5.6, "significant": False},
                {"effect": "densify", "t": 5.5, "significant": True}]

    def after(table):
        return lambda row: table[row["effect"]]

    def given(p):   # the test of the first-ranked once the other is fitted; any other pair is not significant
        return lambda row, fitted: {"t": 3.0, "p": p if (row["effect"], fitted["effect"]) == ("rolling", "densify") else 0.5}

    absorbed = given(0.3)
    ranked, segments = complete_first(rows(), after({"rolling": [left], "rate": [], "densify": [quiet]}), absorbed, 0.01)
    assert [row["effect"] for row in ranked] == ["densify", "rolling", "rate"] and segments == [quiet]
    assert ranked[0]["complete_over"] == {"effect": "rolling", "t": 5.7, "segment": left}
    assert complete_note({"kind": "effect", "effect": "densify"}, ranked) == (
        "; rolling ranks first (t = 5.7) but leaves a residual in regime densification (cyclic_rt_r0, level, t = 7.0), "
        "and densify (t = 5.5) leaves none")
    for table in ({"rolling": [left], "rate": [], "densify": [left]}, {"rolling": [quiet], "rate": [], "densify": []}):
        kept, segments = complete_first(rows(), after(table), absorbed, 0.01)
        assert [row["effect"] for row in kept] == ["rolling", "rate", "densify"] and segments == table["rolling"]
        assert complete_note({"kind": "effect", "effect": "rolling"}, kept) == ""
    kept, segments = complete_first(rows(), after({"rolling": [left], "rate": [], "densify": [quiet]}), given(1e-4), 0.01)
    assert [row["effect"] for row in kept] == ["rolling", "rate", "densify"] and segments == [left]
    assert "complete_over" not in kept[2]
    assert complete_first([dict(row, significant=False) for row in rows()], after({}), absorbed, 0.01)[1] is None


def test_candidates_are_corrected_for_their_number_by_min_p_between_the_raw_p_value_and_bonferroni():
    rng = np.random.default_rng(4)
    residual = [noise(rng) + 0.6 * CANDIDATES[0].signature[i] for i in range(2)]
    rows = linear_diagnosis(blocks(), residual, BASE, CANDIDATES)["candidates"]
    for row in rows:
        assert row["p_value"] <= row["p_value_corrected"] <= min(1.0, len(rows) * row["p_value"])
    # densify and densify_too point the same way: the best of them is corrected for fewer than four chances
    best = rows[0]
    assert best["effect"].startswith("densify") and best["p_value_corrected"] < 0.9 * len(rows) * best["p_value"]


def test_a_feature_has_its_own_error_table_row_and_its_own_words_in_a_verdict():
    name = "bet_surface_area_m2_per_kg"
    feature = Block("a", name, "feature", np.zeros(1), np.zeros(1), np.array([6e5]), np.array([1.2e4]), 0.0,
                    np.array([f"feature:{name}"]), 6e5)
    errors = regime_errors([blocks()[0], feature], [0 * X, np.array([1.2e5])])
    assert list(errors["features"]) == [name] and errors["features"][name]["relative_rms"] == pytest.approx(0.2)
    assert set(errors["regimes"]) == {"elastic", "plateau", "densification"}     # the stress curve's regimes only
    assert errors["tests"]["a"]["points"] == X.size + 1                         # a test's error covers its features
    segment = {"test": "a", "quantity": name, "regime": f"feature:{name}", "shape": "level", "t": 17.0, "p_corrected": 1e-9}
    verdict = decide([], [], [segment], None, 0.01)
    assert verdict["regime"] == f"feature:{name}" and verdict["text"].startswith(f"unexplained residual in feature {name} (a, t = 17.0)")
    curve_segment = segment | {"regime": "plateau", "quantity": "stress_pa"}
    assert decide([], [], [curve_segment], None, 0.01)["text"].startswith("unexplained residual in regime plateau (a, level, t = 17.0)")


def test_regimes_of_a_thesis_like_curve():
    """Fig. 15 shape: linear to 4 % (~5 MPa), plateau, densification past ~60 %."""
    strain = np.linspace(0, 0.77, 400)
    stress = np.where(strain < 0.04, 128e6 * strain, 5.12e6 + 10e6 * (strain - 0.04)) + 2e9 * np.clip(strain - 0.6, 0, None) ** 2.2
    regimes = detect_regimes(strain, stress)
    assert regimes.names() == ["elastic", "yield", "plateau", "densification"]
    assert regimes.bounds["elastic"][1] == pytest.approx(0.04, abs=0.003)
    assert 0.55 < regimes.bounds["densification"][0] < 0.66
    assert densification_onset(strain[:200], 128e6 * strain[:200]) is None


def test_regimes_of_a_cyclic_and_a_brittle_curve():
    strain = np.concatenate([np.linspace(0, 0.3, 100), np.linspace(0.3, 0.25, 20), np.linspace(0.25, 0.5, 80)])
    envelope = lambda e: np.where(e < 0.04, 128e6 * e, 5.12e6 + 10e6 * (e - 0.04))
    stress = envelope(strain)
    stress[100:120] = np.linspace(stress[99], 0.0, 20)
    regimes = detect_regimes(strain, stress)
    assert "unloading" in regimes.names() and (regimes.labels[100:120] == "unloading").all()
    brittle = np.linspace(0, 0.1, 100)
    assert "softening" in detect_regimes(brittle, np.where(brittle < 0.05, 450e6 * brittle, 22.5e6 * (1 - 10 * (brittle - 0.05)))).names()


def _specimens(rng, count, scale=3.0):
    """Specimen-to-specimen deviations 3x the working sigma, half of their variance one level shift of the curve."""
    return [[scale * (0.7 * noise(rng) + 0.7 * rng.normal()) for _ in range(2)] for _ in range(count)]


def _estimated_noise_case(rng, amplitude=0.0, truth=None):
    data, model = _specimens(rng, 5), _specimens(rng, 4)
    mean = lambda group, i: np.mean([s[i] for s in group], axis=0)
    signal = [amplitude * truth.signature[i] if truth else 0.0 * X for i in range(2)]
    residual = [mean(data, i) - mean(model, i) + signal[i] for i in range(2)]
    stacked = lambda group: np.vstack([np.concatenate([s[0] - mean(group, 0), s[1] - mean(group, 1)]) for s in group])
    terms = [mean_deviation_term(stacked(data), "data"), mean_deviation_term(stacked(model), "model seeds")]
    return residual, terms


def test_noise_measured_from_replicates_and_model_seeds_controls_false_positives():
    """The working covariance is 3x too optimistic and misses the level shifts: taking it as known floods the
    verdicts with false effects, while the variance measured from 5 replicates and 4 model seeds (t-tests with
    Welch-Satterthwaite dof, Bonferroni) keeps them near alpha."""
    rng = np.random.default_rng(7)
    measured, trusted = [], []
    for _ in range(100):
        residual, terms = _estimated_noise_case(rng)
        measured.append(linear_diagnosis(blocks(), residual, BASE, CANDIDATES, variance_terms=terms)["verdict"]["kind"] != "none")
        trusted.append(linear_diagnosis(blocks(), residual, BASE, CANDIDATES)["verdict"]["kind"] != "none")
    assert np.mean(measured) <= 0.06
    assert np.mean(trusted) >= 0.3


def test_strong_hidden_signature_is_named_with_measured_noise():
    rng = np.random.default_rng(8)
    hits = 0
    for _ in range(20):
        residual, terms = _estimated_noise_case(rng, 12.0, CANDIDATES[1])
        hits += CANDIDATES[1].name in linear_diagnosis(blocks(), residual, BASE, CANDIDATES, variance_terms=terms)["verdict"].get("ambiguity_group", [])
    assert hits >= 16


def test_log_block_makes_multiplicative_scatter_additive_and_keeps_raw_error_tables(monkeypatch):
    """Specimens s_i = m * exp(e_i) (a seed 2-4x stiffer than another): in g = asinh(v / 2 s0) their deviations are
    e_i - mean(e) wherever m >> s0, the block's mean is the geometric mean, and sigma maps to sigma / m, then to a
    log-linear trend in each regime (shown at a floor of 2 % of the scale, where the curve spans 1.5 decades above it)."""
    from aerowarp.fit import log_scale
    from aerowarp.fit.diagnose import RawView
    from aerowarp.fit.log_scale import log_block, log_floor, log_transform, per_regime_log_linear
    monkeypatch.setattr(log_scale, "LOG_FLOOR_FRACTION", 0.02)
    rng = np.random.default_rng(9)
    m = 1e5 * (1 + 20 * X)                       # Pa, max 1.7e6: s0 = 2 % of it
    e = rng.normal(0.0, 0.4, size=(10, 1))       # one multiplicative factor per specimen
    specimens = m * np.exp(e)
    mean = specimens.mean(axis=0)
    raw = Block("a", "stress_pa", "curve", X, X, mean, 0.1 * mean, 0.05, LABELS, float(mean.max()),
                replicate_deviations=specimens - mean)
    logged = log_block(raw)
    floor = log_floor(raw)
    assert floor == pytest.approx(0.02 * mean.max())
    assert log_transform(0.0, floor) == 0.0 and log_transform(-1.0, floor) == -log_transform(1.0, floor)
    far = specimens.min(axis=0) > 10 * floor     # where g ~ ln(v / s0) to 1 %
    assert far.sum() > 60
    assert np.allclose(logged.replicate_deviations[:, far], (e - e.mean()) * np.ones(far.sum()), atol=0.015)
    assert np.allclose(logged.measured[far], np.log(m[far] / floor) + e.mean(), atol=0.015)
    assert np.allclose(logged.sigma, per_regime_log_linear(0.1 * mean / np.sqrt(mean ** 2 + 4 * floor ** 2), LABELS))
    for label in np.unique(LABELS):   # ln sigma a straight line along each regime
        assert np.allclose(np.diff(np.log(logged.sigma[LABELS == label]), 2), 0.0, atol=1e-9)
    # the statistics in g, the error tables in Pa: the same report as the raw diagnosis there
    base = {"stiffness": [X]}
    cand = [Candidate("rate", [3 * X])]
    residual = [noise(rng)]
    report = linear_diagnosis([blocks()[0]], [noise(rng)], base, cand, raw=RawView([raw], residual, base, {"rate": [3 * X]}))
    assert report["errors"] == linear_diagnosis([raw], residual, base, cand)["errors"]


def test_the_log_floor_keeps_measurement_noise_from_biasing_the_replicates_mean():
    """Replicates of one curve v (0 .. scale) with additive measurement noise of 2 % of the scale (the hidden-effect
    benchmark's), against the noise-free model: the replicates' mean of g(v + n) is biased by ~ g''(v) sigma^2 / 2
    (Jensen). At a floor of 2 % of the scale that is over a third of the noise's standard error (10 replicates) at
    a point where v ~ 2 s0, and a segment's level or slope adds tens of such points coherently; at
    LOG_FLOOR_FRACTION (10 %) it stays near a tenth."""
    from aerowarp.fit.log_scale import LOG_FLOOR_FRACTION, log_transform
    rng = np.random.default_rng(4)
    v = np.linspace(0.0, 1.0, 200)                 # scale 1
    noise = 0.02 * rng.normal(size=(50_000, v.size))

    def worst_bias(fraction):
        g = log_transform(v + noise, fraction)
        return float(np.max(np.abs(g.mean(axis=0) - log_transform(v, fraction)) / (g.std(axis=0) / np.sqrt(10))))

    assert worst_bias(0.02) > 0.35
    assert worst_bias(LOG_FLOOR_FRACTION) < 0.12


def test_a_chaotic_signature_measured_on_the_model_seeds_fakes_a_detection_on_other_seeds_it_does_not():
    """An effect that only decorrelates the trajectory (its runs are new draws of the specimen scatter) has a
    signature mean(effect runs) - mean(base runs). On the model's own seeds that signature holds minus the
    model's seed noise, which the residual (data - model) holds too: u . z is biased upwards and nothing
    hidden is "found". With the signature's base runs on other seeds (as ``diagnose`` does) it is not."""
    rng = np.random.default_rng(11)
    mean = lambda group, i: np.mean([s[i] for s in group], axis=0)
    found = {"same seeds": [], "other seeds": []}
    for _ in range(60):
        data, model, effect_runs, other_base = (_specimens(rng, n, scale=1.0) for n in (5, 4, 4, 4))
        residual = [mean(data, i) - mean(model, i) for i in range(2)]
        stacked = lambda group: np.vstack([np.concatenate([s[0] - mean(group, 0), s[1] - mean(group, 1)]) for s in group])
        terms = [mean_deviation_term(stacked(data), "data"), mean_deviation_term(stacked(model), "model seeds")]
        for key, base_runs in (("same seeds", model), ("other seeds", other_base)):
            chaos = Candidate("chaos", [mean(effect_runs, i) - mean(base_runs, i) for i in range(2)])
            verdict = linear_diagnosis(blocks(), residual, BASE, [chaos], variance_terms=terms)["verdict"]
            found[key].append(verdict["kind"] == "effect")
    assert np.mean(found["same seeds"]) >= 0.3
    assert np.mean(found["other seeds"]) <= 0.06


def _seed_signature(rng, truth, seeds=8, scale=1.0):
    """A candidate measured on ``seeds`` seeds: each seed's change is ``truth`` (per block) plus a new specimen
    deviation (the trajectory decorrelates); the candidate holds the seed mean and each seed's deviation from it."""
    per_seed = [[t + dev for t, dev in zip(truth, specimen)] for specimen in _specimens(rng, seeds, scale)]
    mean = [np.mean([s[i] for s in per_seed], axis=0) for i in range(2)]
    return mean, [[s[i] - mean[i] for i in range(2)] for s in per_seed]


def test_signature_reliability_is_about_one_for_seed_noise_and_large_for_a_real_change():
    rng = np.random.default_rng(21)
    w = Whitener(blocks())
    ratios = {}
    for key, truth in (("chaos", [0 * X, 0 * X]), ("real", [5 * v for v in CANDIDATES[0].signature])):
        values = []
        for _ in range(30):
            mean, deviations = _seed_signature(rng, truth)
            values.append(signature_reliability(w(mean), np.vstack([w(d) for d in deviations])))
        ratios[key] = np.median(values)
    assert 0.5 < ratios["chaos"] < 1.6 < MIN_SIGNATURE_RELIABILITY < 10 * MIN_SIGNATURE_RELIABILITY < ratios["real"]
    assert signature_reliability(w(CANDIDATES[0].signature), None) == np.inf   # no seed noise measured


def test_a_candidate_whose_signature_is_seed_noise_is_never_named_even_beside_a_large_residual():
    """A large real residual matches any noise vector in part: a chaotic candidate's t can exceed the threshold
    (bond plasticity at t = 144 made rolling resistance 'significant' at t = 6 in the hidden-effect benchmark).
    An unresolvable candidate is reported, ranked after the resolvable ones, and never named."""
    rng = np.random.default_rng(22)
    named, chaos_would_be_significant = [], []
    for _ in range(20):
        residual, terms = _estimated_noise_case(rng, 60.0, CANDIDATES[2])
        mean, deviations = _seed_signature(rng, [0 * X, 0 * X], scale=3.0)
        chaos = Candidate("chaos", mean, seed_deviations=deviations)
        report = linear_diagnosis(blocks(), residual, BASE, [chaos, CANDIDATES[2]], variance_terms=terms)
        rows = {row["effect"]: row for row in report["candidates"]}
        assert not rows["chaos"]["resolvable"] and not rows["chaos"]["significant"]
        assert report["candidates"][-1]["effect"] == "chaos"
        chaos_would_be_significant.append(rows["chaos"]["p_value"] < 0.01)
        named.append(report["verdict"].get("effect"))
    assert all(name == "hump" for name in named)
    assert any(chaos_would_be_significant)   # the case the rule guards against does occur


def test_the_alignment_of_a_seed_noise_signature_with_any_residual_is_student_t():
    """Under "the signature is seed noise" m . z has mean 0 and variance z^T Cov(m) z whatever z is (the signature
    seeds are not the data's): t with K - 1 dof, so a large residual does not make the noise look aligned."""
    rng = np.random.default_rng(24)
    w = Whitener(blocks())
    residual = w([60.0 * v for v in CANDIDATES[2].signature])
    ts = []
    for _ in range(400):
        mean, deviations = _seed_signature(rng, [0 * X, 0 * X], scale=3.0)
        ts.append(signature_alignment(w(mean), residual, np.vstack([w(d) for d in deviations]))["t"])
    from scipy import stats
    assert np.mean(np.abs(ts) > stats.t(7).ppf(0.975)) == pytest.approx(0.05, abs=0.03)
    assert signature_alignment(w(mean), residual, None)["p"] == 0.0   # no seed noise measured: taken as exact


def test_a_noisy_signature_whose_signal_the_residual_follows_is_named():
    """A real effect measured with more seed noise than signal (R < 2: bond plasticity in the load-bearing model,
    its trajectories decorrelated point by point) is resolvable when the residual follows it beyond the
    signature's own noise: the hidden effect (here at its probe strength) is named."""
    rng = np.random.default_rng(25)
    named = []
    for _ in range(10):
        residual, terms = _estimated_noise_case(rng, 10.0, CANDIDATES[2])
        per_seed = [[10.0 * v + 6.0 * rng.normal(size=X.size) for v in CANDIDATES[2].signature] for _ in range(8)]
        mean = [np.mean([seed[i] for seed in per_seed], axis=0) for i in range(2)]
        deviations = [[(seed[i] - mean[i]) / 10.0 for i in range(2)] for seed in per_seed]
        report = linear_diagnosis(blocks(), residual, BASE, [Candidate("hump", [m / 10.0 for m in mean], seed_deviations=deviations)],
                                  variance_terms=terms)
        row = report["candidates"][0]
        assert row["signature_reliability"] < MIN_SIGNATURE_RELIABILITY and row["signature_aligned"]
        named.append(report["verdict"].get("effect") == "hump")
    assert np.mean(named) >= 0.8


def test_a_noisy_signature_on_twice_the_seeds_is_named_more_often_than_a_clean_look_alike():
    """The hidden effect's signature is measured with more seed noise than signal (R ~ 1.3 on 8 seeds), and a clean
    candidate points partly its way (cosine 0.65): on 8 seeds the look-alike is named about as often as the hidden
    effect; on 16 (step 2 re-measures a signature below RELIABILITY_TARGET on more seeds) the hidden one is
    named more often and the look-alike less."""
    look_alike = Candidate("broad", [3 * np.exp(-((X - 0.34) / 0.09) ** 2)] * 2)
    w = Whitener(blocks())
    hump, broad = w(CANDIDATES[2].signature), w(look_alike.signature)
    assert hump @ broad / np.linalg.norm(hump) / np.linalg.norm(broad) == pytest.approx(0.65, abs=0.01)
    named, reliability = {}, {}
    for seeds in (8, 16):
        rng = np.random.default_rng(28)
        verdicts, values = [], []
        for _ in range(40):
            residual, terms = _estimated_noise_case(rng, 4.0, CANDIDATES[2])
            mean, deviations = _seed_signature(rng, [4.0 * v for v in CANDIDATES[2].signature], seeds=seeds, scale=8.0)
            noisy = Candidate("hump", [m / 4.0 for m in mean], seed_deviations=[[d / 4.0 for d in seed] for seed in deviations])
            report = linear_diagnosis(blocks(), residual, BASE, [noisy, look_alike], variance_terms=terms)
            verdicts.append(report["verdict"].get("effect"))
            values.append(next(r["signature_reliability"] for r in report["candidates"] if r["effect"] == "hump"))
        named[seeds] = {name: verdicts.count(name) for name in ("hump", "broad")}
        reliability[seeds] = float(np.median(values))
    assert reliability[8] < 1.5 < reliability[16] < RELIABILITY_TARGET
    assert named[16]["hump"] >= named[8]["hump"] + 6 and named[16]["broad"] <= named[8]["broad"] - 3
    assert named[16]["hump"] > named[16]["broad"]


def test_a_block_of_seed_noise_is_shrunk_out_of_the_signature_and_the_signal_per_noise_rises():
    """The hidden effect moves test a only; its signature, measured on 8 seeds, carries seed noise in both tests.
    block_shrinkage gives each block 1 - tr Cov / |m|^2 (positive part): most of a, ~0 of b. b's noise leaves the
    test direction u, so u mostly carries more of the true change per unit of the data's noise (the expected t) than
    the measured signature does (not always: the base re-tune, common to both tests, mixes b's noise into a), and the
    diagnosis tests along the shrunk direction."""
    rng = np.random.default_rng(31)
    w = Whitener(blocks())
    basis = orthonormal_basis(w.matrix([BASE[name] for name in BASE]))
    hump_in_a = [3.0 * CANDIDATES[2].signature[0], 0 * X]
    expected_t = lambda u, noise: float(u @ w(hump_in_a)) / np.sqrt(noise.variance(u)[0])
    weights, gains = [], []
    for _ in range(30):
        residual, terms = _estimated_noise_case(rng, 0.7, Candidate("truth", hump_in_a))
        mean, deviations = _seed_signature(rng, hump_in_a, scale=1.5)
        measured = Candidate("hump", mean, seed_deviations=deviations)
        factors = block_shrinkage(measured, w)
        noise_a = sum(float(np.sum(w.block(0, seed[0]) ** 2)) for seed in deviations) / (8 * 7)
        assert factors[0] == pytest.approx(max(0.0, 1.0 - noise_a / float(np.sum(w.block(0, mean[0]) ** 2))))
        weights.append(factors)
        noise = NoiseEstimate(w, blocks(), terms)
        u_shrunk = project_out(basis, w(shrunk(measured, factors).signature))
        gains.append(expected_t(u_shrunk, noise) / expected_t(project_out(basis, w(mean)), noise))
        row = linear_diagnosis(blocks(), residual, BASE, [measured], variance_terms=terms)["candidates"][0]
        assert row["t"] == pytest.approx(noise.t_test(u_shrunk, w(residual), 1)["t"])
        assert row["signature_block_weights"] == {"a.stress_pa": factors[0], "b.stress_pa": factors[1]}
    weights = np.array(weights)
    assert np.median(weights[:, 0]) > 0.8 and np.median(weights[:, 1]) < 0.05
    assert np.mean(np.array(gains) > 1.0) >= 0.6 and np.median(gains) > 1.05
    assert list(block_shrinkage(CANDIDATES[0], w)) == [1.0, 1.0]   # no seed noise measured: taken as exact


def test_no_effect_verdict_names_the_candidates_the_design_cannot_resolve():
    rng = np.random.default_rng(23)
    residual, terms = _estimated_noise_case(rng)
    mean, deviations = _seed_signature(rng, [0 * X, 0 * X], scale=3.0)
    report = linear_diagnosis(blocks(), residual, BASE, [Candidate("chaos", mean, seed_deviations=deviations), CANDIDATES[1]],
                              variance_terms=terms)
    assert report["verdict"]["kind"] == "none"
    assert report["verdict"]["not_resolvable"] == ["chaos"] and "cannot resolve chaos" in report["verdict"]["text"]


def test_the_headline_error_is_a_stress_error_and_the_observables_join_it_on_request():
    stress = blocks()
    lateral = Block("a", "lateral_strain", "curve", X, X, np.ones_like(X), np.ones_like(X), 0.05, LABELS, 2.0)
    residuals = [0.5 * np.ones_like(X), 1.5 * np.ones_like(X), np.ones_like(X)]   # relative RMS 0.05, 0.15, 0.5
    assert overall_error(stress + [lateral], residuals) == pytest.approx(0.10)
    assert overall_error(stress + [lateral], residuals, observables=True) == pytest.approx((0.05 + 0.15 + 0.5) / 3)


def test_a_verdict_with_unresolvable_candidates_points_at_an_inertial_loading():
    unresolved = {"kind": "none", "not_resolvable": ["granular_hardening"]}
    assert "not quasi-static (median inertial number 0.27" in loading_note(unresolved, 0.27)
    assert loading_note(unresolved, 2e-4) == ""                          # quasi-static: the loading is not the reason
    assert loading_note(unresolved, float("nan")) == ""                  # unknown
    assert loading_note({"kind": "none", "not_resolvable": []}, 0.27) == ""


def test_the_no_effect_verdict_says_which_missing_test_would_show_an_unresolvable_candidate():
    missing = missing_designs([{"effect": "close_dead_ends", "shows_in": ["flexure", "room_temperature"]},
                               {"effect": "granular_hardening", "shows_in": ["densification"]},
                               {"effect": "user_effect", "shows_in": []}], designs_present=["densification", "room_temperature"])
    assert missing == {"close_dead_ends": ["flexure"], "granular_hardening": []}
    advice = unresolvable_advice(missing)
    assert "close_dead_ends would show in flexure, which this dataset lacks" in advice
    assert "granular_hardening shows in tests it has" in advice
    assert "a, b show in tests it has" in unresolvable_advice({"a": [], "b": []})
    assert unresolvable_advice({}) == "; more model seeds and replicates would be needed"


def test_a_verdict_whose_effect_the_first_order_model_cannot_size_says_so():
    row = {"effect": "cryogenic_bonds", "coefficient": 8.4, "expected_error_before": 0.76, "expected_error_after": 1.26}
    note = sizing_note({"kind": "unexplained", "partial_candidate": "cryogenic_bonds"}, [row])
    assert "8.4 probe strengths" in note and "calibrate the base parameters first" in note
    sized = dict(row, coefficient=1.5, expected_error_after=0.3)
    assert sizing_note({"kind": "effect", "effect": "cryogenic_bonds"}, [sized]) == ""
    assert "0.76 -> 1.3" in sizing_note({"kind": "effect", "effect": "cryogenic_bonds"}, [dict(sized, expected_error_after=1.3)])
    assert sizing_note({"kind": "none"}, [row]) == ""
    # an effect named for its observables (bond plasticity: the broken bonds) may leave the stress error as it is
    observed = dict(sized, expected_error_after=0.31, expected_error_all_before=2.0, expected_error_all_after=0.1)
    assert sizing_note({"kind": "effect", "effect": "cryogenic_bonds"}, [observed]) == ""


def test_a_candidate_fitted_at_a_few_per_cent_of_its_probe_strength_is_not_named():
    """A residual that is 2 % of a candidate's probe signature, 30 noise units tall: detected, but only at a size the
    secant signature (null to probe) cannot vouch for, so the verdict names nothing and says why."""
    rng = np.random.default_rng(31)
    hump = 3 * np.exp(-((X - 0.3) / 0.05) ** 2)
    residual = [noise(rng) + 0.02 * 500.0 * hump for _ in range(2)]
    huge = Candidate("threshold", [500.0 * hump, 500.0 * hump])
    report = linear_diagnosis(blocks(), residual, BASE, [huge])
    row = report["candidates"][0]
    assert row["coefficient"] < 0.25 and row["below_first_order_floor"] and not row["significant"]
    assert report["verdict"]["kind"] != "effect"
    assert report["verdict"]["kind"] == "none"     # the plateau's segment shapes miss so narrow a hump at this seed
    assert report["verdict"]["below_first_order_floor"] == ["threshold"]
    assert "threshold matches the residual only at 0.021 probe strengths" in report["verdict"]["text"]


@pytest.mark.parametrize("seed", [81, 97])
def test_a_leftover_too_noisy_to_size_is_measured_on_more_seeds_and_then_named(seed):
    """The structural case above, on other draws (unexplained: its signature, R < 10 on 8 seeds, is not trusted to
    size its leftover) is measured on as many more seeds as take R to 15 by the 1 / K law, at most 3 times its
    seeds: past 10 the leftover names it. A verdict without an untrusted leftover, or a diagnosis given no more
    seeds, measures nothing again."""
    level = np.where(LABELS == "plateau", 1.0, 0.0)
    weighted = [Block(t, "stress_pa", "curve", X, X, np.ones_like(X), s * np.ones_like(X), 0.05, LABELS, 10.0)
                for t, s in (("a", 0.3), ("b", 1.0))]
    rng = np.random.default_rng(seed)
    residual = [0.06 * noise(rng) + 3.0 * level, 0.2 * noise(rng) + 4.8 * level]

    def level_on(seeds):
        mean, deviations = _seed_signature(rng, [3.0 * level, 3.0 * level], seeds=seeds, scale=1.5)
        return Candidate("level", mean, seed_deviations=deviations, structural=True)

    def linear(candidates):
        return linear_diagnosis(weighted, residual, BASE, candidates)

    def refine(report, candidates):
        return refine_best_candidate(report, candidates, linear, lambda name, a: None)

    candidates = [level_on(8), CANDIDATES[0]]
    first = linear(candidates)
    reliability = first["candidates"][0]["signature_reliability"]
    assert first["verdict"]["kind"] == "unexplained" and first["verdict"]["untrusted_leftover"] == "level"
    asked = []
    again = measure_leftover_again(first, candidates, linear, refine,
                                   lambda name, count: asked.append((name, count)) or level_on(8 + count))
    assert asked == [("level", seeds_for_reliability(8, reliability, LEFTOVER_RELIABILITY_TARGET, 16))]
    seeds = 8 + asked[0][1]
    assert again["verdict"]["kind"] == "effect" and again["verdict"]["effect"] == "level"
    assert again["candidates"][0]["signature_reliability"] >= REFINE_MIN_RELIABILITY > reliability
    assert again["leftover_measured_again"] == {"effect": "level", "signature_seeds": seeds, "verdict_before": first["verdict"]["text"]}
    assert f"level's signature measured on {seeds} seeds: on 8 it was too noisy" in again["verdict"]["text"]
    assert f"re-checked: level measured on {seeds} seeds" in format_report(again)
    assert measure_leftover_again(first, candidates, linear, refine, None)["leftover_measured_again"] == {}
    named = linear([Candidate("level", candidates[0].signature, seed_deviations=candidates[0].seed_deviations), CANDIDATES[0]])
    assert "untrusted_leftover" not in named["verdict"]
    assert measure_leftover_again(named, candidates, linear, refine, asked.append)["leftover_measured_again"] == {}
    assert len(asked) == 1


def test_the_seeds_a_signature_needs_follow_the_one_over_k_law_of_its_noise():
    """R - 1 is signal over noise power and a seed mean's noise power falls as 1 / K: R 5 on 8 seeds reaches 15 on
    8 * 14 / 4 = 28 seeds (20 more); none are needed at the target, and a signature of noise alone gets the most."""
    assert seeds_for_reliability(8, 5.0, 15.0, 100) == 20
    assert seeds_for_reliability(8, 5.0, 15.0, 16) == 16
    assert seeds_for_reliability(8, 15.0, 15.0, 16) == 0
    assert seeds_for_reliability(8, 0.9, 15.0, 16) == 16


def test_step_2_measures_each_noisy_signature_on_the_seeds_its_own_reliability_needs():
    """Below RELIABILITY_TARGET (4) a candidate gets as many more seeds as take R there by the 1 / K law, at most the
    cap; R 2.5 on 8 seeds needs 8 * 3 / 1.5 - 8 = 8 more, R 1.5 on 8 would need 40 (capped at 24), R 1.2 all 24; a
    signature at the target, or one without seed deviations (R inf), gets none."""
    rows = [{"effect": name, "signature_seeds": 8, "signature_reliability": r}
            for name, r in (("half", 2.5), ("weak", 1.5), ("noise", 1.2), ("clean", RELIABILITY_TARGET), ("exact", np.inf))]
    assert extension_counts(rows, 24) == {"half": 8, "weak": 24, "noise": 24}
    assert extension_counts(rows, 0) == {}


def test_an_unexplained_verdict_is_rechecked_with_the_signature_measured_where_the_candidate_was_fitted():
    """A candidate whose response is not linear in its strength (f(a) = a d1 + a^2 d2): its secant at the probe
    (d1 + d2) has the wrong shape for data at a = 2, so the first-order verdict leaves a residual "unexplained";
    re-measured at the fitted strength (the secant f(a) / a) it explains the data and is named."""
    ramp = np.clip(X - 0.6, 0, None)
    d1, d2 = 200 * ramp ** 2, 12 * np.exp(-((X - 0.7) / 0.04) ** 2)

    def secant(a):
        return Candidate("densify", [(a * d1 + a * a * d2) / a] * 2, shows_in=("densification",))

    before, after = [], []
    for seed in range(12):
        rng = np.random.default_rng(40 + seed)
        residual = [noise(rng) + 2.0 * d1 + 4.0 * d2 for _ in range(2)]
        candidates = [secant(1.0)] + CANDIDATES[1:3]
        first = linear_diagnosis(blocks(), residual, BASE, candidates)
        refined = refine_best_candidate(first, candidates, lambda c: linear_diagnosis(blocks(), residual, BASE, c),
                                        lambda name, a: secant(a))
        before.append(first["verdict"]["kind"])
        after.append(refined["verdict"].get("effect"))
        if refined["refinements"]:
            step = refined["refinements"][0]
            assert step["effect"] == "densify" and step["from_probe_strengths"] == 1.0 and step["to_probe_strengths"] > 3
            assert "re-checked: densify re-measured at" in format_report(refined)
    assert before.count("unexplained") == 12
    assert after.count("densify") >= 9


def test_an_unexplained_residual_is_rechecked_on_the_fitted_model_simulated():
    """Step 10. The hidden effect's response in test b has a plateau bow that its probe signature lacks (its interplay
    with the base, which a first-order model cannot hold), so the linear verdict is "unexplained" after it.
    Simulating the fitted model, whose response has the bow, leaves noise: the effect is named. A bow that the fitted
    model does not make (a mechanism outside the library) stays unexplained, and a named verdict simulates nothing."""
    bow = [0.0 * X, 10.0 * np.where(LABELS == "plateau", np.sin(np.pi * (X - 0.04) / 0.56), 0.0)]
    candidates = CANDIDATES[:2]
    named, kept = 0, 0
    for seed in range(8):
        rng = np.random.default_rng(300 + seed)
        residual = [noise(rng) + 2.0 * CANDIDATES[0].signature[i] + bow[i] for i in range(2)]
        first = linear_diagnosis(blocks(), residual, BASE, candidates)
        assert first["verdict"]["kind"] == "unexplained" and first["verdict"]["partial_candidate"] == "densify"
        assert first["verdict"]["regime"] == "plateau"

        def fitted_model(row, makes_bow):
            a = row["coefficient"]
            response = [a * CANDIDATES[0].signature[i] + (bow[i] if makes_bow else 0.0) for i in range(2)]
            shifted = [Candidate("densify", CANDIDATES[0].signature, (-a, math.inf)), CANDIDATES[1]]
            return linear_diagnosis(blocks(), [r - f for r, f in zip(residual, response)], BASE, shifted)

        checked = check_on_fitted_model(first, lambda row: fitted_model(row, True))
        named += checked["verdict"]["kind"] == "effect" and checked["verdict"]["effect"] == "densify"
        assert checked["fitted_model_check"]["effect"] == "densify"
        assert checked["fitted_model_check"]["verdict_before"] == first["verdict"]["text"]
        assert "re-checked: the model fitted with densify" in format_report(checked)
        outside = check_on_fitted_model(first, lambda row: fitted_model(row, False))
        kept += outside["verdict"]["kind"] == "unexplained"
        assert "the fitted model, simulated, leaves: unexplained residual in regime plateau" in outside["verdict"]["text"]
    assert named >= 7 and kept == 8
    calls = []
    done = check_on_fitted_model(linear_diagnosis(blocks(), [noise(rng) + 2.0 * s for s in CANDIDATES[0].signature],
                                                  BASE, candidates), calls.append)
    assert done["verdict"]["kind"] == "effect" and done["fitted_model_check"] == {} and calls == []


def test_only_a_reliable_candidate_fitted_away_from_its_secant_is_re_measured():
    row = {"coefficient": 1.5, "signature_reliability": 40.0, "signature_aligned": False, "structural": False}
    assert needs_refinement(row, 1.0)
    assert not needs_refinement(row, 1.45)                               # within 10 % of where it was measured
    assert not needs_refinement(dict(row, signature_reliability=6.0), 1.0)   # mostly seed noise: a re-draw, not a secant
    assert needs_refinement(dict(row, signature_reliability=6.0, signature_aligned=True), 1.0)   # a law that follows the data
    assert not needs_refinement(dict(row, signature_reliability=6.0, signature_aligned=True, structural=True), 1.0)
    assert not needs_refinement(dict(row, coefficient=0.1), 1.0)         # below the first-order floor: never named
    named = {"verdict": {"kind": "effect", "effect": "densify", "text": "missing effect: densify"},
             "candidates": [dict(row, effect="densify")]}
    assert refine_best_candidate(named, CANDIDATES, None, None)["refinements"] == []


def test_the_segments_after_a_fitted_candidate_count_its_signatures_seed_noise():
    """A real effect at 3x its probe, its signature measured on 8 seeds whose trajectories decorrelate: fitting the
    noisy seed mean leaves 3x its seed noise in the residual. Counted (the candidate carries its seed deviations) the
    effect is named; not counted (the same signature without them) that noise reads as an unexplained residual."""
    rng = np.random.default_rng(26)
    truth = [10.0 * v for v in CANDIDATES[2].signature]
    verdicts = {"counted": [], "ignored": []}
    for _ in range(20):
        residual, terms = _estimated_noise_case(rng)
        residual = [r + 3.0 * t for r, t in zip(residual, truth)]
        mean, deviations = _seed_signature(rng, truth, scale=8.0)
        for key, devs in (("counted", deviations), ("ignored", None)):
            report = linear_diagnosis(blocks(), residual, BASE, [Candidate("hump", mean, seed_deviations=devs), CANDIDATES[1]],
                                      variance_terms=terms)
            verdicts[key].append(report["verdict"]["kind"])
    assert np.mean([v == "effect" for v in verdicts["counted"]]) >= 0.9
    assert np.mean([v == "unexplained" for v in verdicts["ignored"]]) >= 0.5
    term = fitted_signature_term(Candidate("hump", mean, seed_deviations=deviations), 3.0)
    assert term.dof == 7 and np.allclose(term.rows[0], 3.0 * np.concatenate(deviations[0]) / np.sqrt(8 * 7))
    assert fitted_signature_term(Candidate("hump", mean), 3.0) is None


def test_the_spread_of_two_candidates_t2_drops_is_what_the_noise_gives_and_sets_the_ambiguity_margin():
    """Two unit signatures at cosine 0.8 and a residual 5 sigma along their bisector, plus unit noise: the difference
    of their t^2 drops scatters by drop_difference_sd (Monte Carlo), several times the fixed margin of 4, so the noise
    cannot tell them apart and they form a group; candidates t = 20 and 8.6 apart stay separate."""
    rng = np.random.default_rng(27)
    cos = 0.8
    a = np.array([1.0, 0.0])
    b = np.array([cos, np.sqrt(1 - cos ** 2)])
    signal = 5.0 * (a + b) / np.linalg.norm(a + b)
    draws = [signal + rng.normal(size=2) for _ in range(4000)]
    differences = [(a @ z) ** 2 - (b @ z) ** 2 for z in draws]
    t = a @ signal
    assert np.std(differences) == pytest.approx(drop_difference_sd(t, b @ signal, cos), rel=0.1)
    assert drop_difference_sd(t, b @ signal, cos) > 4.0

    def row(name, t_value, direction):
        return {"effect": name, "t": t_value, "chi2_drop": t_value ** 2, "significant": True, "_ps": direction, "shows_in": ()}
    close = [row("granular", 5.3, a), row("close_dead_ends", 4.7, b)]
    assert ambiguity_groups(close, 4.0)[0]["effects"] == ["granular", "close_dead_ends"]
    apart = [row("prune", 20.0, a), row("plasticity", 8.6, b)]
    assert [g["effects"] for g in ambiguity_groups(apart, 4.0)] == [["prune"], ["plasticity"]]


def test_two_candidates_at_an_angle_that_explain_the_same_residual_and_neither_survives_the_other_are_ambiguous():
    """Drops 5.3^2 and 4.7^2 at cosine 0.2: not the same direction, so they are grouped only where neither stays
    significant once the other is fitted; where one does, the data tell them apart."""
    a, b = np.array([1.0, 0.0]), np.array([0.2, np.sqrt(1 - 0.04)])

    def row(name, t_value, direction):
        return {"effect": name, "t": t_value, "chi2_drop": t_value ** 2, "significant": True, "_ps": direction, "shows_in": ()}
    rows = [row("rate", 5.3, a), row("close_dead_ends", 4.7, b)]
    assert [g["effects"] for g in ambiguity_groups(rows, 4.0)] == [["rate"], ["close_dead_ends"]]

    group = ambiguity_groups(rows, 4.0, survives=lambda row, fitted: False)[0]
    assert group["effects"] == ["rate", "close_dead_ends"]
    assert group["separations"][0]["why"] == "neither significant once the other is fitted"
    assert len(ambiguity_groups(rows, 4.0, survives=lambda row, fitted: row["effect"] == "close_dead_ends")) == 2


def test_the_diagnosis_groups_two_candidates_at_an_angle_only_while_neither_stays_significant_once_the_other_is_fitted():
    """Two bumps sharing a third (cosine about 0.46 once whitened and projected: not the same direction) and a
    residual along their sum: weak, each is significant alone and neither once the other is fitted, so the diagnosis
    cannot tell them apart; strong, each stays significant beside the other and the data separate them."""
    def bump(centre):
        return np.exp(-((X - centre) / 0.04) ** 2)
    one, two = bump(0.2) + 1.15 * bump(0.4), bump(0.5) + 1.15 * bump(0.4)
    candidates = [Candidate("one", [one, one], shows_in=("unloading",)), Candidate("two", [two, two], shows_in=("rate_sweep",))]

    def diagnosed(amplitude):
        return linear_diagnosis(blocks(), [amplitude * (one + two)] * 2, BASE, candidates)
    weak = diagnosed(0.85)
    assert [c["significant"] for c in weak["candidates"]] == [True, True]
    (group,) = weak["ambiguity_groups"]
    (separation,) = group["separations"]
    assert group["effects"] == ["one", "two"] and abs(separation["cosine"]) < 0.5
    assert separation["why"] == "neither significant once the other is fitted"
    assert "ambiguous with two" in weak["verdict"]["text"]
    strong = diagnosed(2.0)
    assert [g["effects"] for g in strong["ambiguity_groups"]] == [["one"], ["two"]]
