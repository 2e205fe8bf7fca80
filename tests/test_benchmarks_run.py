"""Every benchmark script still starts against the current API (the benchmarks themselves are not timed here)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPTS = sorted(Path("benchmarks").glob("*.py"))


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.name for s in SCRIPTS])
def test_benchmark_script_starts(script):
    done = subprocess.run([sys.executable, str(script), "--help"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "usage" in done.stdout.lower()


def test_effect_signatures_reads_a_mechanism_outside_the_library_as_scene_changes(monkeypatch):
    from aerowarp.errors import InputError
    monkeypatch.syspath_prepend("benchmarks")
    from effect_signatures import vary_variant
    assert vary_variant("stiff bonds:material.bond_kn_pa_per_m=1.5e18;material.friction=0.2") == (
        "stiff bonds", {"material.bond_kn_pa_per_m": 1.5e18, "material.friction": 0.2})
    with pytest.raises(InputError):
        vary_variant("material.friction=0.2")           # no name


def test_effect_signatures_names_an_unknown_effect_and_the_ones_it_knows():
    done = subprocess.run([sys.executable, "benchmarks/effect_signatures.py", "--effects", "rate_dependent_bonds,no_such_effect"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert "--effects: no_such_effect names no registered effect" in done.stderr
    assert "rolling_resistance" in done.stderr


def test_effect_signatures_splits_the_detectability_into_its_signature_and_the_seed_scatter(monkeypatch):
    """A column shifted by 0.1 of its scale on every seed, over seeds that scatter by a known standard deviation."""
    monkeypatch.syspath_prepend("benchmarks")
    from effect_signatures import signature_parts
    base = np.array([[1.0, 2.0], [3.0, 4.0]])          # per point: sd sqrt(2), scale (seed mean's largest) 3
    parts = signature_parts(base, base + 0.3, "broken_bonds")
    assert parts["signature"] == pytest.approx(0.1)
    assert parts["scatter"] == pytest.approx(np.sqrt(2.0) / 3.0)
    assert parts["detectability"] == pytest.approx(0.1 / (np.sqrt(2.0) / 3.0))


def test_only_the_structural_mechanisms_move_the_as_made_surface_area_the_uniform_particles_most(monkeypatch):
    """benchmarks/as_made_surface_area.py on the CI model: closing dead ends adds bonds, not area; pruning moves the
    area a little; more uniform particles (area per mass ~ <R^2>/<R^3>) raise it by several per cent."""
    from aerowarp.fit.selftest import UNIFORM_PARTICLES, model_scene
    monkeypatch.syspath_prepend("benchmarks")
    from as_made_surface_area import area_changes
    areas, changes = area_changes(model_scene(), seeds=2)
    assert all(a > 0 for a in areas)
    assert changes["close_dead_ends"] == [0.0, 0.0]
    assert all(abs(c) < 0.03 for c in changes["prune_dead_ends"])
    assert all(c > 0.05 for c in changes[UNIFORM_PARTICLES])


def test_pool_draws_summarises_every_draws_cases_together_and_keeps_their_outside_outcomes(tmp_path, monkeypatch):
    """benchmarks/pool_draws.py: the pooled summary is the summary of all draws' library and null cases at once; each
    draw's outside outcomes (judged against its own signatures) are carried over; an existing --out is refused."""
    import json
    from aerowarp.fit.selftest import summarize
    effect = {"case": 0, "hidden": "rate_dependent_bonds", "strength": 0.1, "verdict": "effect", "named": "rate_dependent_bonds",
              "correct": True, "trace_t": 5.0, "detectable": True, "paired_null": {"verdict": "none"}}
    weak = effect | {"case": 1, "strength": 0.03, "verdict": "none", "named": None, "correct": False, "trace_t": 1.0,
                     "detectable": False}
    null = {"case": 2, "hidden": None, "strength": 0.0, "verdict": "unexplained", "named": None, "correct": False}
    draws = [{"cases": [effect, null], "summary": {"outside": [{"case": 3, "correct": True}]}},
             {"cases": [weak, null | {"verdict": "none", "correct": True}], "summary": {"outside": []}}]
    paths = []
    for k, draw in enumerate(draws):
        paths.append(tmp_path / f"draw{k}.json")
        paths[-1].write_text(json.dumps(draw))
    out = tmp_path / "pooled.json"
    done = subprocess.run([sys.executable, "benchmarks/pool_draws.py", *map(str, paths), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "draw0.json: 1/1 named, 1/1 null datasets with a verdict" in done.stdout
    pooled = json.loads(out.read_text())
    expected = summarize([effect, null, weak, null | {"verdict": "none", "correct": True}])
    assert pooled["top1_accuracy"] == expected["top1_accuracy"] == 0.5
    assert pooled["top1_accuracy_detectable"] == 1.0 and pooled["false_positive_rate"] == 0.5
    assert pooled["detection_limits"] == pytest.approx(expected["detection_limits"])
    assert pooled["outside"] == [{"case": 3, "correct": True}]
    again = subprocess.run([sys.executable, "benchmarks/pool_draws.py", str(paths[0]), "--out", str(out)],
                           capture_output=True, text=True, timeout=120)
    assert again.returncode != 0 and "exists" in again.stderr
