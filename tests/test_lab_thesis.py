"""The thesis's own numbers: Table 1/2 averages and standard deviations, α = 4.14, Table 3, Table 5."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from aerowarp.cli import main
from aerowarp.lab import analyse_dataset, load_dataset
from aerowarp.lab.convert import STANDARD_GRAVITY_M_S2

THESIS = Path(__file__).resolve().parents[1] / "scenes" / "data" / "thesis" / "dataset.toml"


@pytest.fixture(scope="module")
def analysis():
    return analyse_dataset(load_dataset(THESIS))


def checks(analysis, where, quantity, statistic=None, basis=None):
    return [c for c in analysis.checks if c.where == where and c.quantity == quantity
            and (statistic is None or c.statistic == statistic) and (basis is None or c.basis == basis)]


def test_ships_features_only_never_a_curve():
    dataset = load_dataset(THESIS)
    assert all(t.curve is None for t in dataset.tests)
    assert all(f.source for t in dataset.tests for f in t.features.values())


@pytest.mark.parametrize("test_id, name, mean, std", [
    ("table1_crosslinked", "strength_pa", 185.58e6, 22.02e6),
    ("table1_crosslinked", "modulus_pa", 128.58e6, 8.23e6),
    ("table1_crosslinked", "failure_strain", 0.7718, 0.0078),
    ("table2_plain", "modulus_pa", 91.8e6, 6.9e6),
    ("table2_plain", "failure_strain", 0.0566, 0.0049),
    ("table2_plain", "density_kg_m3", 190.0, 14.0),
])
def test_table_averages_and_sample_stds_are_reproduced(analysis, test_id, name, mean, std):
    value = next(t for t in analysis.tests if t.id == test_id).values[name]
    assert value.value == pytest.approx(mean, rel=2e-3)
    assert value.std == pytest.approx(std, rel=0.03)   # Table 1's failure strain std: 0.7995 % vs 0.78 %


def test_table2_strength_average_is_the_rounded_mean(analysis):
    (check,) = checks(analysis, "table2_plain", "strength_pa", "mean")
    assert check.recomputed == pytest.approx(4.05e6) and check.stated == 4.1e6 and not check.flagged


def test_scaling_exponent_from_tables_1_and_2(analysis):
    found = {c.basis: c.recomputed for c in checks(analysis, "strength_density_exponent",
                                                     "strength_pa ∝ density_kg_m3^α")}
    expected = math.log(np.mean([190.33, 222.08, 168.55, 173.72, 173.20]) / 4.05) / math.log(0.478 / 0.19)
    assert found["test means"] == pytest.approx(expected, rel=1e-9)
    assert found["test means"] == pytest.approx(4.14, rel=0.01)
    assert found["stated averages"] == pytest.approx(math.log(185.58 / 4.1) / math.log(0.478 / 0.19), rel=1e-9)


def test_table3_specific_strengths(analysis):
    table3 = [c for c in analysis.checks if c.where.startswith("table3_") and c.quantity.startswith("specific")]
    assert len(table3) == 10   # nine rows, and the CSA row recomputed from Table 1's replicates
    assert all(abs(c.relative_difference) < 0.01 for c in table3)


def test_table5_moduli_by_eq5_and_strengths_from_raw_loads(analysis):
    flex1 = next(t for t in analysis.tests if t.id == "flex_1").values
    p, a, delta, span, nu = 21.93 * STANDARD_GRAVITY_M_S2, 0.0139, 1.90e-3, 0.05, 0.18
    i = a ** 4 / 12
    e = p * span ** 3 / (48 * i * delta) * (1 + 48 * (1 + nu) / 5 * (a / span) ** 2)
    assert flex1["flexural_modulus_pa"].value == pytest.approx(e, rel=1e-12)
    assert flex1["flexural_strength_pa"].value == pytest.approx(3 * p * span / (2 * a ** 3), rel=1e-12)
    # what the numbers give: the 21 °C moduli agree within 5 %, the stated strengths are twice σ = M c / I
    for test_id in ("flex_1", "flex_2", "flex_3"):
        (modulus,) = checks(analysis, test_id, "flexural_modulus_pa")
        (strength,) = checks(analysis, test_id, "flexural_strength_pa")
        assert not modulus.flagged
        assert strength.stated / strength.recomputed == pytest.approx(2.0, rel=0.01)


def test_cli_prints_recomputed_numbers_and_consistency_report(capsys):
    assert main(["lab", str(THESIS)]) == 0
    out = capsys.readouterr().out
    assert "Consistency report" in out and "FLAG" in out and "4.146" in out
    assert main(["lab", str(THESIS), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["summary"]["checks"] == len(data["checks"]) > 50
    assert any(c["flagged"] for c in data["checks"])


def test_cli_out_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "report.json"
    assert main(["lab", str(THESIS), "--json", "--out", str(out)]) == 0
    first = out.read_text()
    assert main(["lab", str(THESIS), "--out", str(out)]) == 2
    assert out.read_text() == first
