"""Every benchmark script still starts against the current API (the benchmarks themselves are not timed here)."""

import subprocess
import sys
from pathlib import Path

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
