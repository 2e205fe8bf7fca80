"""Sweep specs, points, the analysis (slopes, exponents) and the outputs, on a cheap analytic task."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from aerowarp.errors import InputError
from aerowarp.fit.cache import RunCache
from aerowarp.fit.executor import Executor
from aerowarp.fit.sweep import (VOLUME_FRACTION, parse_values, parse_vary, run_sweep, sweep_points,
                                valid_names, write_sweep_outputs)
from aerowarp.lab.compression import initial_modulus, stress_at
from aerowarp.scene import parse_scene

BASE = {"name": "tiny", "structure": {"particles": 100, "box_m": [5e-8, 5e-8, 5e-8], "seed": 3}}


def analytic_task(payload: dict) -> dict:
    """Stands in for a simulation: stress = A·N^3·(1 + 0.01·seed)·strain, N the particles, A = 1 Pa; damage from 5 %."""
    structure = payload["scene"]["structure"]
    strain = np.linspace(0.0, 0.8, 81)
    stress = structure["particles"] ** 3 * (1.0 + 0.01 * structure["seed"]) * strain
    s05, s40, s77 = stress_at(strain, stress, [0.05, 0.40, 0.77])
    return {"summary": {"modulus_pa": initial_modulus(strain, stress), "stress_at_40_pa": float(s40),
                        "stress_at_77_pa": float(s77), "strength_pa": float(stress.max()),
                        "damage_onset_stress_pa": float(s05), "inertial_number_elastic": 1e-4},
            "curve": {"strain": strain.tolist(), "stress_pa": stress.tolist()}}


@pytest.fixture
def scene():
    return parse_scene(BASE, "tiny.toml")


def test_value_specs():
    assert parse_values("50:250:50", "--vary", "kn") == (50.0, 100.0, 150.0, 200.0, 250.0)
    assert parse_values("0.1:0.3:0.1", "--vary", "x") == (0.1, 0.2, 0.3)   # float steps land on the end
    assert parse_values("0:1:0.4", "--vary", "x") == (0.0, 0.4, 0.8)       # b off the grid is not added
    assert parse_values("0.01,0.1, 0.6,1.0", "--vary", "friction") == (0.01, 0.1, 0.6, 1.0)
    assert parse_values("1e-9:3e-9:1e-9", "--vary", "r") == (1e-9, 2e-9, 3e-9)
    for bad in ("5:1:1", "1:5:0", "1:5:-1", "a,b", "1:2", "1,,2", "nan"):
        with pytest.raises(InputError):
            parse_values(bad, "--vary", "x")


def test_vary_names_and_values_are_checked(scene):
    vary = parse_vary("particles=100:300:100", scene)
    assert vary.paths == ("structure.particles",) and vary.values == (100.0, 200.0, 300.0)
    assert parse_vary("structure.mobility_exponent=-1,-0.55", scene).paths == ("structure.mobility_exponent",)
    with pytest.raises(InputError, match="is not a parameter that can be varied.*structure.particles"):
        parse_vary("particle_count=1,2", scene)
    with pytest.raises(InputError, match="not a sweep spec"):
        parse_vary("particles", scene)
    with pytest.raises(InputError, match="value 0 is refused"):
        parse_vary("particles=0,10", scene)          # out of the field's bounds (particles > 0)
    with pytest.raises(InputError, match="whole numbers"):
        parse_vary("particles=10.5,20", scene)
    with pytest.raises(InputError, match="repeats"):
        parse_vary("particles=10,10", scene)
    assert "particles" in valid_names() and VOLUME_FRACTION in valid_names()


def test_volume_fraction_sets_the_particle_count(scene):
    vary = parse_vary("volume_fraction=0.1,0.2", scene)
    per_particle = scene.structure.volume_fraction_expected / scene.structure.particles
    for phi in vary.values:
        s = scene.with_overrides(vary.overrides(scene, phi))
        assert abs(s.structure.volume_fraction_expected - phi) <= 0.5 * per_particle   # nearest whole N


def test_points_one_at_a_time_grid_and_seeds(scene):
    a, b = parse_vary("particles=100,200", scene), parse_vary("structure.step_length_m=1e-9,2e-9,3e-9", scene)
    assert len(sweep_points(scene, [a, b])) == 5
    grid = sweep_points(scene, [a, b], grid=True, seeds=2)
    assert len(grid) == 12
    assert sorted({p.scene.structure.seed for p in grid}) == [3, 4]
    with pytest.raises(InputError, match="varied twice"):
        sweep_points(scene, [a, a])
    with pytest.raises(InputError, match="nothing to vary"):
        sweep_points(scene, [])


def test_sweep_slopes_exponents_spread_and_outputs(scene, tmp_path):
    vary = parse_vary("particles=100:400:100", scene)
    cache = RunCache(tmp_path / "cache")
    with Executor("serial", cache=cache, progress=False) as executor:
        outcome = run_sweep(scene, [vary], executor, seeds=2, task=analytic_task)
        assert (outcome.stats.executed, outcome.stats.cached) == (8, 0)
        again = run_sweep(scene, [vary], executor, seeds=2, task=analytic_task)
        assert (again.stats.executed, again.stats.cached) == (0, 8)
    assert again.runs == outcome.runs
    by_feature = {row["feature"]: row for row in outcome.slopes}
    # modulus = N^3 (1 + 0.01 seed): the log-log slope is exactly 3 for both seeds.
    assert by_feature["modulus_pa"]["exponent"] == pytest.approx(3.0, abs=1e-9)
    assert by_feature["stress_at_77_pa"]["exponent"] == pytest.approx(3.0, abs=1e-9)
    # The linear slope is the least-squares line through N^3 at the mean seed factor 1.035.
    n = np.repeat([100.0, 200.0, 300.0, 400.0], 2)
    y = n ** 3 * np.tile([1.03, 1.04], 4)
    assert by_feature["modulus_pa"]["slope"] == pytest.approx(np.polyfit(n, y, 1)[0], rel=1e-9)
    row = outcome.means[0]
    assert row["seeds"] == 2
    assert row["modulus_pa_std"] == pytest.approx(np.std([100 ** 3 * 1.03, 100 ** 3 * 1.04], ddof=1), rel=1e-9)
    out = tmp_path / "out"
    out.mkdir()
    figures = write_sweep_outputs(outcome, out)
    assert {p.name for p in figures} == {"overlay_particles.png", "features_particles.png"}
    assert len(list((out / "curves").glob("*.csv"))) == 8
    summary = json.loads((out / "sweep.json").read_text())
    assert summary["runs"] == 8 and summary["executor"]["executed"] == 8
    header = (out / "points.csv").read_text().splitlines()[0].split(",")
    assert {"particles", "seeds", "modulus_pa_mean", "stress_at_40_pa_std", "stress_at_77_pa_mean"} <= set(header)


def test_scaling_study_exponents(scene, tmp_path):
    vary = parse_vary("volume_fraction=0.1,0.15,0.2", scene)
    with Executor("serial", cache=None, progress=False) as executor:
        outcome = run_sweep(scene, [vary], executor, task=analytic_task)
    out = tmp_path / "scaling"
    out.mkdir()
    figures = write_sweep_outputs(outcome, out)
    assert "scaling.png" in {p.name for p in figures}
    scaling = {row["feature"]: row for row in json.loads((out / "sweep.json").read_text())["scaling"]}
    # modulus ∝ N^3, and the realised solid fraction (of the rounded N) ∝ N.
    assert scaling["modulus_pa"]["exponent"] == pytest.approx(3.0, abs=1e-9)
    assert scaling["strength_pa"]["reference_low"] == 4.14
    assert math.isfinite(scaling["strength_pa"]["r_squared"])


SHRINK = ["--set", "structure.particles=100", "--set", "structure.box_m=[5e-8, 5e-8, 5e-8]",
          "--set", "protocol.target_strain=0.3", "--set", "protocol.log_rows=50"]


@pytest.mark.parametrize("preset", ["sensitivity_stiffness", "sensitivity_kn", "sensitivity_ks",
                                    "sensitivity_friction", "sensitivity_density", "scaling_density"])
def test_presets_are_valid_sweeps(preset):
    from pathlib import Path

    from aerowarp.scene import load_scene

    scene = load_scene(Path(__file__).parent.parent / "scenes" / f"{preset}.toml")
    varies = [parse_vary(spec, scene, "[sweep] vary") for spec in scene.get("sweep").vary]
    assert len(sweep_points(scene, varies, scene.get("sweep").grid, scene.get("sweep").seeds)) >= 4


@pytest.mark.slow
def test_sweep_command_end_to_end_and_rerun_costs_nothing(tmp_path, capsys):
    from pathlib import Path

    from aerowarp.cli import main

    preset = str(Path(__file__).parent.parent / "scenes" / "sensitivity_friction.toml")
    args = ["sweep", preset, *SHRINK, "--vary", "friction=0.1,1.0", "--executor", "serial", "--quiet",
            "--cache", str(tmp_path / "cache")]
    assert main(args + ["--out", str(tmp_path / "a")]) == 0
    assert "2 runs: 2 simulated" in capsys.readouterr().err
    assert {"runs.csv", "points.csv", "slopes.csv", "sweep.json", "overlay_friction.png"} <= \
        {p.name for p in (tmp_path / "a").iterdir()}
    assert main(args + ["--out", str(tmp_path / "b")]) == 0
    out = capsys.readouterr()
    assert "2 runs: 0 simulated" in out.err and f"results: {tmp_path / 'b'}" in out.out
    assert (tmp_path / "a" / "runs.csv").read_text() == (tmp_path / "b" / "runs.csv").read_text()


def test_sweep_command_refuses_bad_input_without_writing(tmp_path, capsys):
    from pathlib import Path

    from aerowarp.cli import main

    preset = str(Path(__file__).parent.parent / "scenes" / "sensitivity_friction.toml")
    cache = tmp_path / "cache"
    base = ["sweep", preset, "--out", str(tmp_path / "out"), "--cache", str(cache), "--quiet"]
    assert main(base + ["--vary", "frict=0.1,1"]) == 2
    assert "is not a parameter that can be varied" in capsys.readouterr().err
    assert main(base + ["--vary", "friction=1:0:0.1"]) == 2
    assert main(base + ["--vary", "friction=-1,0.5"]) == 2          # friction >= 0
    assert main(base + ["--scheduler", "tcp://127.0.0.1:1"] + SHRINK) == 2
    assert "cannot reach the Dask scheduler" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
    assert not cache.exists() or RunCache(cache).keys() == []
