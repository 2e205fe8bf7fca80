"""compare: a scene against data it made itself has zero error; alignment of monotonic and cyclic curves; the CLI."""

import dataclasses
import json

import numpy as np
import pytest

from aerowarp.cli import main
from aerowarp.fit.add_effect import AddEffectOutcome, expected_error_drop
from aerowarp.fit.compare import Comparison, align_curve, compare, condition_overrides, load_targets, run_scenes
from aerowarp.fit.residuals import Block
from aerowarp.fit.selftest import DESIGN, _test_overrides
from aerowarp.scene import parse_scene

SCENE = {"structure": {"particles": 150, "box_m": [6.0e-8, 6.0e-8, 6.0e-8], "seed": 2},
         "material": {"bond_tensile_strength_pa": 5.0e6, "bond_shear_strength_pa": 5.0e6},
         "protocol": {"kind": "compression", "target_strain": 0.3, "log_rows": 120, "platen_step_m": 2.0e-11}}


def test_align_curve_monotonic_and_cyclic():
    e = np.linspace(0, 1, 11)
    assert np.allclose(align_curve(e, 2 * e, [0.25, 0.5], cyclic=False), [0.5, 1.0])
    path = np.concatenate([np.linspace(0, 0.5, 6), np.linspace(0.5, 0.2, 4), np.linspace(0.2, 0.8, 7)])
    values = np.concatenate([np.linspace(0, 5, 6), np.linspace(5, 0, 4), np.linspace(0, 8, 7)])
    # the point at strain 0.3 on the unloading branch and on the reloading branch get each branch's value
    measured = np.array([0.0, 0.5, 0.3, 0.2, 0.3, 0.8])
    out = align_curve(path, values, measured, cyclic=True)
    assert out[2] == pytest.approx(5 * (0.3 - 0.2) / 0.3) and out[4] == pytest.approx(8 * (0.3 - 0.2) / 0.6)



def test_a_cyclic_curve_sampled_along_its_path_is_reproduced_right_after_each_reversal():
    """A measurement sampled along the path between a turning point and the record's next row lies on the new
    branch: the model's branch must be interpolated from the turning point on, not held at its next row."""
    from aerowarp.fit.residuals import path_coordinate
    from aerowarp.lab.cyclic import turning_points
    strain = np.concatenate([np.linspace(0, 0.3, 16), np.linspace(0.3, 0.1, 11)[1:], np.linspace(0.1, 0.5, 21)[1:],
                             np.linspace(0.5, 0.0, 26)[1:]])
    stress = np.exp(-(np.arange(strain.size) % 7) / 3.0) + strain ** 2   # a sharp drop after every reversal
    x = path_coordinate(strain)
    grid = np.union1d(np.linspace(x[0], x[-1], 100), x[turning_points(strain)])   # finer than the record
    measured_strain, measured_stress = np.interp(grid, x, strain), np.interp(grid, x, stress)
    assert np.allclose(align_curve(strain, stress, measured_strain, cyclic=True), measured_stress, rtol=0, atol=1e-12)

@pytest.mark.slow
def test_a_scene_compared_with_its_own_simulation_has_zero_error(tmp_path):
    scene = parse_scene(SCENE, "self.toml")
    tests = []
    designs = [DESIGN[0] | {"path": (0.15, 0.08, 0.3)}, DESIGN[1] | {"path": (0.2,)}]
    records = run_scenes([scene.with_overrides(_test_overrides(t)) for t in designs])
    for test, record in zip(designs, records):
        csv = tmp_path / f"{test['id']}.csv"
        names = ("strain", "stress_pa", "lateral_strain", "broken_bond_fraction", "shear_broken_bond_fraction")   # and observables
        csv.write_text(",".join(names) + "\n" + "".join(",".join(repr(float(v)) for v in row) + "\n"
                                                       for row in zip(*(record["curve"][n] for n in names))))
        tests.append(f'[[test]]\nid = "{test["id"]}"\nkind = "{test["kind"]}"\nstrain_rate_per_s = {test["strain_rate_per_s"]}\n'
                     f'temperature_c = {test["temperature_c"]}\ncurve = "{csv.name}"\n')
    (tmp_path / "dataset.toml").write_text('name = "self"\n' + "\n".join(tests))
    targets = load_targets(tmp_path / "dataset.toml")
    assert [b.quantity for b in targets[0].blocks] == ["stress_pa", "lateral_strain", "broken_bond_fraction",
                                                       "shear_broken_bond_fraction"]
    assert all(np.array_equal(b.labels, targets[0].blocks[0].labels) for b in targets[0].blocks)   # the stress's regimes
    comparison = compare(scene, targets)
    for block, residual in zip(comparison.blocks, comparison.residuals):
        relative = float(np.sqrt(np.mean(residual ** 2)) / block.scale)
        # only the resampling to 120 points remains (more of it on the step-like observables)
        assert relative < (1e-3 if block.quantity == "stress_pa" else 0.05), (block.test_id, block.quantity, relative)
    assert {"elastic", "unloading"} <= set(comparison.errors()["regimes"])
    scene_file = tmp_path / "scene.toml"
    import tomli_w
    scene_file.write_text(tomli_w.dumps(SCENE))
    assert main(["compare", str(scene_file), "--data", str(tmp_path / "dataset.toml"), "--out", str(tmp_path / "cmp"),
                 "--executor", "serial", "--no-cache", "--quiet"]) == 0
    report = json.loads((tmp_path / "cmp" / "compare.json").read_text())
    assert report["error"] == pytest.approx(comparison.error()) and (tmp_path / "cmp" / "cyclic_rt.png").is_file()
    assert main(["compare", str(scene_file), "--data", str(tmp_path / "dataset.toml"), "--out", str(tmp_path / "cmp"),
                 "--executor", "serial", "--no-cache", "--quiet"]) == 2     # refuses to overwrite


def test_an_observable_that_stays_zero_keeps_a_finite_noise(tmp_path):
    """No acoustic event in any replicate (a fraction of 0 throughout) is data, not a division by zero."""
    strain = np.linspace(0.0, 0.3, 40)
    for r, gain in enumerate((1.0, 1.1)):
        rows = "".join(f"{e!r},{gain * 1e7 * e!r},0.0\n" for e in strain.tolist())
        (tmp_path / f"r{r}.csv").write_text("strain,stress_pa,broken_bond_fraction\n" + rows)
    (tmp_path / "dataset.toml").write_text(
        'name = "zero"\n' + "".join(f'[[test]]\nid = "r{r}"\nkind = "compression"\ncurve = "r{r}.csv"\n'
                                    + ('same_as = "r0"\n' if r else "") for r in range(2)))
    block = next(b for b in load_targets(tmp_path / "dataset.toml")[0].blocks if b.quantity == "broken_bond_fraction")
    assert np.all(np.isfinite(block.sigma)) and np.all(block.sigma > 0) and block.scale > 0


@pytest.mark.slow
def test_a_flexure_test_is_simulated_on_a_beam_and_its_own_features_give_zero_error(tmp_path):
    scene = parse_scene(SCENE, "self.toml")
    (tmp_path / "dataset.toml").write_text(
        'name = "self"\n[[test]]\nid = "bend"\nkind = "flexure"\ntemperature_c = 21\nwidth_m = 0.0139\n'
        'thickness_m = 0.0139\nspan_m = 0.05\npoisson_ratio = 0.18\n'
        'features = { flexural_modulus_pa = 1.0e8, flexural_strength_pa = 1.0e7 }\n')
    targets = load_targets(tmp_path / "dataset.toml")
    assert targets[0].span_to_thickness == pytest.approx(3.6)
    [beam] = [scene.with_overrides(condition_overrides(scene, t)) for t in targets]
    # A square section of 13 mean diameters (the scene's 60 nm cell is thinner), span / thickness 3.6, same density.
    side = 13 * 2 * 3.75e-9
    assert beam.structure.box_m == pytest.approx((3.6 * side / 0.8, side, side))
    assert beam.structure.particles == round(150 * (3.6 * side / 0.8) * side ** 2 / 6e-8 ** 3)
    assert beam.get("protocol").kind == "flexure" and beam.get("protocol").target_strain == pytest.approx(0.09)
    [record] = run_scenes([beam])
    summary = record["summary"]
    (tmp_path / "dataset.toml").write_text((tmp_path / "dataset.toml").read_text().replace(
        "flexural_modulus_pa = 1.0e8, flexural_strength_pa = 1.0e7",
        f"flexural_modulus_pa = {summary['flexural_modulus_pa']!r}, flexural_strength_pa = {summary['flexural_strength_pa']!r}"))
    comparison = compare(scene, load_targets(tmp_path / "dataset.toml"))
    assert [b.quantity for b in comparison.blocks] == ["flexural_modulus_pa", "flexural_strength_pa"]
    assert np.allclose(comparison.residuals, 0.0, atol=1e-6 * summary["flexural_strength_pa"])


def test_table4_surface_areas_and_the_poisson_ratio_are_compared_with_the_simulation():
    """The thesis's BET surface areas (Table 4, features at an applied strain, measured after unloading) and
    its Poisson ratio (§6.1) are read from the simulation's surface-area column and summary, not dropped."""
    from pathlib import Path
    dataset = Path(__file__).parent.parent / "scenes/data/thesis/dataset.toml"
    targets = load_targets(dataset, tests=["bet_0", "bet_30", "poisson_fig16"])
    assert {t.test_id: t.max_strain for t in targets} == pytest.approx({"bet_0": 0.0, "bet_30": 0.30, "poisson_fig16": 0.08})
    scene = parse_scene(SCENE | {"protocol": SCENE["protocol"] | {"surface_area_rows": 10}}, "thesis-like.toml")
    by_id = {t.test_id: t for t in targets}
    # Table 4's specimens were loaded to the strain and unloaded before the BET measurement; so is the model
    assert condition_overrides(scene, by_id["bet_30"])["protocol.cyclic_strains"] == [0.31, 0.0]
    assert condition_overrides(scene, by_id["poisson_fig16"])["protocol.kind"] == "compression"
    comparison = compare(scene, targets)
    assert not comparison.missing
    simulated = {b.test_id: float(p[0]) for b, p in zip(comparison.blocks, comparison.predicted)}
    radius = 3.75e-9   # the default mean radius: free spheres of silica would have 3 / (2200 kg/m^3 R) = 364 m^2/g
    assert 0.6 * 3.0 / (2200.0 * radius) < simulated["bet_0"] < 3.0 / (2200.0 * 1e-9)
    assert simulated["bet_30"] < simulated["bet_0"]              # compaction buries surface
    assert -0.5 < simulated["poisson_fig16"] < 0.5


def test_add_effect_cli_writes_scene_and_fit_and_never_overwrites(tmp_path, capsys):
    """add-effect writes NEW.toml and NEW.json (strict JSON), and refuses, before simulating anything, when
    either exists already."""
    import tomllib
    from pathlib import Path

    import tomli_w
    scene_file = tmp_path / "scene.toml"
    scene_file.write_text(tomli_w.dumps(SCENE | {"protocol": SCENE["protocol"] | {"target_strain": 0.1}}))
    dataset = Path(__file__).parent.parent / "scenes/data/thesis/dataset.toml"
    out = tmp_path / "with_rate.toml"
    command = ["add-effect", str(scene_file), "rate_dependent_bonds", "--data", str(dataset), "--tests", "rate_0p35",
               "--out", str(out), "--model-seeds", "1", "--executor", "serial", "--no-cache", "--quiet"]
    out.with_suffix(".json").write_text("my own notes\n")
    assert main(command) == 2 and not out.exists()
    assert out.with_suffix(".json").read_text() == "my own notes\n"
    out.with_suffix(".json").unlink()
    diagnosis = tmp_path / "diagnosis.json"
    for text, field in (("not json", None), ('{"candidates": [{"effect": "bond_plasticity"}]}', "candidates")):
        diagnosis.write_text(text)
        assert main(command + ["--diagnosis", str(diagnosis)]) == 2
        assert f"{diagnosis}: {'field ' + repr(field) + ': has no row' if field else 'cannot be read'}" in capsys.readouterr().err
        assert not out.exists() and not out.with_suffix(".json").exists()
    diagnosis.write_text(json.dumps({"candidates": [{"effect": "rate_dependent_bonds", "expected_strength": 0.1,
                                                     "expected_error_before": 0.2, "expected_error_after": 0.05}]}))
    assert main(command + ["--diagnosis", str(diagnosis)]) == 0
    fit = json.loads(out.with_suffix(".json").read_text())
    assert fit["effect"] == "rate_dependent_bonds" and fit["strength"] >= 0.0 and fit["error_after"] <= fit["error_before"]
    assert fit["expected_error_drop"] == pytest.approx(0.75)
    assert 0.1 in [e["strength"] for e in fit["evaluations"]]     # the diagnosis's expected strength is tried
    assert out.read_text().startswith("# Written by 'aerowarp add-effect rate_dependent_bonds'")
    parse_scene(tomllib.loads(out.read_text()), str(out))     # a valid scene
    assert main(command) == 2     # both exist now: refused again


def test_add_effect_says_how_much_of_the_expected_drop_it_achieved_and_warns_when_far_short():
    outcome = AddEffectOutcome("bond_plasticity", "yield_fraction", 0.3, {}, None, None, [], None, expected_error_drop=0.8)
    assert outcome.shortfall_lines(0.2, 0.06) == ["error change: -80% expected by the diagnosis, -70% achieved"]
    short = outcome.shortfall_lines(0.2, 0.186)
    assert short[0].endswith("-7% achieved") and "acts like bond_plasticity without being it" in short[1]
    assert dataclasses.replace(outcome, expected_error_drop=None).shortfall_lines(0.2, 0.186) == []
    assert len(dataclasses.replace(outcome, expected_error_drop=-0.01).shortfall_lines(0.2, 0.186)) == 1   # nothing to fall short of
    assert expected_error_drop({"expected_error_before": 0.2, "expected_error_after": 0.05}) == pytest.approx(0.75)
    assert expected_error_drop({"expected_error_before": 0.0, "expected_error_after": 0.0}) is None


def test_the_noise_level_is_the_error_the_measured_scatter_alone_gives():
    """Four replicates scattering by +-1 Pa about a 10 Pa curve (variance of their mean: 4/3/4 = 1/3 Pa^2) and a model
    seed mean of variance 2/3 Pa^2: a residual of the noise RMS (1 Pa) is a relative error of 0.1."""
    x = np.linspace(0.0, 0.3, 5)
    deviations = np.array([[1.0] * 5, [-1.0] * 5, [1.0] * 5, [-1.0] * 5])
    block = Block("t", "stress_pa", "curve", x, x, np.full(5, 10.0), np.full(5, 3.0), 0.0, np.array(["yield"] * 5), 10.0,
                  replicate_deviations=deviations)
    assert block.data_variance() == pytest.approx(np.full(5, 1.0 / 3.0))
    measured = Comparison(None, [], [block], [np.full(5, 10.0)], [], [], {}, model_variance=[np.full(5, 2.0 / 3.0)])
    assert measured.noise_level() == pytest.approx(0.1)
    assumed = Comparison(None, [], [block], [np.full(5, 10.0)], [], [], {})      # one model seed: sigma = 3 Pa in all
    assert assumed.noise_level() == pytest.approx(0.3)



def test_the_systematic_error_is_what_the_error_has_beyond_the_noise():
    """The same block with noise RMS 1 Pa (relative 0.1): a model 2 Pa off everywhere has an error of 0.2 and 0.3 off
    together, sqrt(0.2^2 - 0.1^2) beyond the noise; a model within the noise has no systematic error."""
    x = np.linspace(0.0, 0.3, 5)
    deviations = np.array([[1.0] * 5, [-1.0] * 5, [1.0] * 5, [-1.0] * 5])
    block = Block("t", "stress_pa", "curve", x, x, np.full(5, 10.0), np.full(5, 3.0), 0.0, np.array(["yield"] * 5), 10.0,
                  replicate_deviations=deviations)
    off = Comparison(None, [], [block], [np.full(5, 8.0)], [], [], {}, model_variance=[np.full(5, 2.0 / 3.0)])
    assert off.error() == pytest.approx(0.2)
    assert off.systematic_error() == pytest.approx(np.sqrt(0.2 ** 2 - 0.1 ** 2))
    close = Comparison(None, [], [block], [np.full(5, 10.05)], [], [], {}, model_variance=[np.full(5, 2.0 / 3.0)])
    assert close.systematic_error() == 0.0 < close.error()


def test_the_model_error_against_a_truth_model_ignores_the_measurements_and_their_noise():
    """A model 2 Pa under a truth model of the same blocks is 0.2 off it (of a 10 Pa scale), whatever was measured;
    against itself it is 0; blocks that do not line up are refused."""
    x = np.linspace(0.0, 0.3, 5)
    block = Block("t", "stress_pa", "curve", x, x, np.full(5, 3.0), np.full(5, 1.0), 0.0, np.array(["yield"] * 5), 10.0)
    model = Comparison(None, [], [block], [np.full(5, 8.0)], [], [], {})
    truth = Comparison(None, [], [block], [np.full(5, 10.0)], [], [], {})
    assert model.error_against(truth) == pytest.approx(0.2) and model.error_against(model) == 0.0
    other = Comparison(None, [], [dataclasses.replace(block, test_id="u")], [np.full(5, 10.0)], [], [], {})
    with pytest.raises(ValueError, match="different blocks"):
        model.error_against(other)


@pytest.mark.parametrize("option,value,why", [("--extra-signature-seeds", "-1", "must be 0 or more"),
                                              ("--model-seeds", "0", "at least 1"), ("--signature-seeds", "0", "at least 1"),
                                              ("--alpha", "0", "between 0 and 1"), ("--guard-alpha", "1.5", "between 0 and 1")])
def test_diagnose_refuses_a_bad_count_or_level_before_writing(tmp_path, capsys, option, value, why):
    from pathlib import Path

    import tomli_w
    scene_file = tmp_path / "scene.toml"
    scene_file.write_text(tomli_w.dumps(SCENE))
    dataset = Path(__file__).parent.parent / "scenes/data/thesis/dataset.toml"
    out = tmp_path / "diag"
    assert main(["diagnose", str(scene_file), "--data", str(dataset), "--out", str(out), option, value,
                 "--executor", "serial", "--no-cache", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert option in err and why in err and not out.exists()


def test_add_effect_says_where_its_fit_stops_at_the_bound_of_the_strengths_range(monkeypatch):
    """Data that ask for ever more bond plasticity stop the fit at the yield ratio's bound, and the report says the
    data want more than the effect can give; a misfit whose least lies inside the range gets no such line."""
    from aerowarp.fit import add_effect as module

    class Compared:   # the model at one yield ratio [1]
        def __init__(self, overrides):
            self.ratio = (overrides or {}).get("effects.bond_plasticity.yield_ratio", 1.0)

        def error(self):
            return self.ratio

    class Scene:
        def with_overrides(self, overrides):
            return overrides

    monkeypatch.setattr(module, "compare", lambda scene, targets, executor, overrides=None, model_seeds=1: Compared(overrides))
    monkeypatch.setattr(module, "chi2", lambda comparison: comparison.ratio)   # the lower the ratio, the better
    outcome = module.add_effect(Scene(), "bond_plasticity", [], None)
    assert outcome.strength == outcome.bound_reached == 0.01
    assert outcome.scene == {"effects.bond_plasticity.yield_ratio": 0.01}
    (line,) = outcome.bound_lines()
    assert "yield_ratio stopped at the bound of its range (0.01)" in line and "aerowarp diagnose" in line
    monkeypatch.setattr(module, "chi2", lambda comparison: (comparison.ratio - 0.5) ** 2)
    inside = module.add_effect(Scene(), "bond_plasticity", [], None)
    assert inside.strength == pytest.approx(0.5) and inside.bound_reached is None and inside.bound_lines() == []
