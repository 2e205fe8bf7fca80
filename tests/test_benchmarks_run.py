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
