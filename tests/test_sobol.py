"""Global sensitivity (Sobol indices): known indices of an analytic model, the design, the command."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from aerowarp.cli import main
from aerowarp.errors import InputError
from aerowarp.fit.executor import Executor
from aerowarp.fit.sobol import factors_of, run_sobol, saltelli_design, write_sobol_outputs
from aerowarp.fit.sweep import parse_vary
from aerowarp.scene import parse_scene

BASE = {"name": "tiny", "structure": {"particles": 100, "box_m": [5e-8, 5e-8, 5e-8], "seed": 3}}


def additive_task(payload: dict) -> dict:
    """Y = kn + 10 friction for the stress at 77 % (kn in [10, 20] and 10 friction in [0, 10]: equal variances,
    S = 1/2 each); the modulus follows kn alone (S_kn = 1, S_friction = 0); nothing else is reported."""
    material = payload["scene"]["material"]
    kn, friction = material["kn_n_per_m"], material["friction"]
    return {"summary": {"modulus_pa": kn * 1e6, "stress_at_77_pa": (kn + 10.0 * friction) * 1e6}, "curve": {}}


def test_indices_of_an_additive_model_are_recovered(tmp_path):
    scene = parse_scene(BASE, "tiny.toml")
    varies = [parse_vary("kn=10,20", scene), parse_vary("friction=0,1", scene)]
    with Executor("serial", cache=None, progress=False) as executor:
        outcome = run_sobol(scene, varies, executor, samples=256, task=additive_task, bootstrap=99)
    assert len(outcome.records) == 256 * 4 and not any(f.log for f in outcome.factors)
    got = {(r["feature"], r["parameter"]): r for r in outcome.indices}
    assert got["modulus_pa", "kn"]["first_order"] == pytest.approx(1.0, abs=0.03)
    assert got["modulus_pa", "friction"]["total_order"] == pytest.approx(0.0, abs=0.03)
    for name in ("kn", "friction"):
        row = got["stress_at_77_pa", name]
        assert row["first_order"] == pytest.approx(0.5, abs=0.08) and row["total_order"] == pytest.approx(0.5, abs=0.08)
        assert row["first_order_low"] <= row["first_order"] <= row["first_order_high"]
    assert set(outcome.skipped) >= {"stress_at_40_pa", "strength_pa"}       # the task reports no value for them
    assert [p.name for p in write_sobol_outputs(outcome, tmp_path)] == ["sobol.png"]
    assert (tmp_path / "sobol.csv").read_text().count("\n") == 1 + 4


def test_design_and_bounds():
    a, b, ab = saltelli_design(3, 8, seed=1)
    assert a.shape == b.shape == (8, 3) and ab.shape == (3, 8, 3)
    assert np.array_equal(ab[1][:, [0, 2]], a[:, [0, 2]]) and np.array_equal(ab[1][:, 1], b[:, 1])
    with pytest.raises(InputError, match="power of two"):
        saltelli_design(2, 12, seed=0)
    scene = parse_scene(BASE, "tiny.toml")
    [kn] = factors_of([parse_vary("kn=50:500:50", scene)])
    assert (kn.low, kn.high, kn.log) == (50.0, 500.0, True)          # a decade: log-uniform
    assert kn.values(np.array([0.0, 0.5]))[1] == pytest.approx(np.sqrt(50.0 * 500.0))
    with pytest.raises(InputError, match="two different values"):
        factors_of([parse_vary("friction=0.5", scene)])


def test_whole_number_parameters_are_sampled_as_whole_numbers():
    scene = parse_scene(BASE, "tiny.toml")
    seen = []

    def task(payload):
        seen.append(payload["scene"]["structure"]["particles"])
        return {"summary": {"modulus_pa": float(seen[-1])}, "curve": {}}

    with Executor("serial", cache=None, progress=False) as executor:
        outcome = run_sobol(scene, [parse_vary("particles=100,140", scene), parse_vary("friction=0,1", scene)],
                            executor, samples=8, task=task, bootstrap=9)
    assert all(isinstance(p, int) and 100 <= p <= 140 for p in seen) and len(seen) == 8 * 4
    assert any(r["feature"] == "modulus_pa" and r["parameter"] == "particles" for r in outcome.indices)


def test_sobol_command_runs_simulations_and_refuses_bad_input(tmp_path, capsys):
    preset = str(Path(__file__).parent.parent / "scenes" / "sensitivity_friction.toml")
    shrink = ["--set", "structure.particles=100", "--set", "structure.box_m=[5e-8,5e-8,5e-8]",
              "--set", "protocol.target_strain=0.3"]
    base = ["sweep", preset, *shrink, "--vary", "friction=0.1,1.0", "--vary", "kn=50,250", "--executor", "serial",
            "--quiet", "--cache", str(tmp_path / "cache")]
    assert main(base + ["--sobol", "6", "--out", str(tmp_path / "bad")]) == 2
    assert "power of two" in capsys.readouterr().err and not (tmp_path / "bad").exists()
    assert main(base + ["--sobol", "2", "--out", str(tmp_path / "s")]) == 0
    assert "8 runs: 8 simulated" in capsys.readouterr().err
    report = json.loads((tmp_path / "s" / "sobol.json").read_text())
    assert report["runs"] == 8 and {p["name"] for p in report["parameters"]} == {"friction", "kn"}
    assert {"sobol.csv", "sobol_runs.csv", "sobol.json"} <= {p.name for p in (tmp_path / "s").iterdir()}
