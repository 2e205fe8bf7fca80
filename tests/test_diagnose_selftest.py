"""The hidden-effect self-test end to end, CI size: data made with the simulator, diagnose, add-effect.

It checks the machinery (a report with a verdict for every case, add-effect lowering the error of the
effect it fitted, model runs shared between cases through the cache). The accuracy figures over >= 20
cases are in benchmarks/README.md (benchmarks/hidden_effects.py).
"""

import pytest

from aerowarp.cli import selftest_cmd
from aerowarp.effects.base import REGIMES, list_effects
from aerowarp.fit import selftest
from aerowarp.fit.cache import RunCache
from aerowarp.fit.executor import Executor
from aerowarp.fit.selftest import OUTSIDE, model_scene, outside_regime, outside_registered, run_selftest, summarize


@pytest.mark.slow
def test_selftest_runs_end_to_end_and_add_effect_lowers_the_error(tmp_path):
    out = run_selftest(n_per_effect=1, n_null=1, outside=0, effects=["densification_stiffening"], backend="serial",
                       model_seeds=2, replicates=3,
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
    summary = summarize(cases)
    assert set(summary) >= {"top1_accuracy", "top1_accuracy_resolvable", "median_error_drop",
                            "median_error_drop_with_observables", "within_noise_after_add_effect", "false_positive_rate",
                            "outside"}
    assert all(c["noise_level"] > 0 for c in cases if "error_after" in c)


@pytest.mark.slow
def test_the_outside_effects_right_regime_is_one_of_the_designs_regimes(tmp_path):
    """The regime the benchmark expects the outside effect to be reported in: the most significant segment of its
    noise-free signature under the design's noise (here 2 model seeds and 3 replicates, CI size)."""
    with outside_registered(), Executor(backend="serial", cache=RunCache(tmp_path / "cache"), progress=False) as executor:
        regime = outside_regime(model_scene(), executor, tmp_path, 0.9, model_seeds=2, replicates=3)
    assert regime in REGIMES
    assert OUTSIDE not in [e.name for e in list_effects()]   # registered only while the self-test runs


def test_the_cli_defaults_are_the_designs():
    assert selftest_cmd.DEFAULT_REPLICATES == selftest.REPLICATES
    assert selftest_cmd.DEFAULT_MODEL_SEEDS == selftest.MODEL_SEEDS
    assert selftest_cmd.DEFAULT_OBSERVED.split(",") == list(selftest.OBSERVED)
