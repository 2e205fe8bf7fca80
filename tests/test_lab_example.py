"""A user's load-displacement CSVs (the synthetic example) give back the laws they were written from."""

import importlib.util
from pathlib import Path

import pytest

from aerowarp.lab import analyse_dataset, load_dataset

FOLDER = Path(__file__).resolve().parents[1] / "scenes" / "data" / "example_user"


def _maker():
    spec = importlib.util.spec_from_file_location("make_example", FOLDER / "make_example.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_shipped_csvs_are_what_the_generator_writes(tmp_path):
    maker = _maker()
    maker.write_compression(tmp_path / "c.csv")
    maker.write_flexure(tmp_path / "f.csv")
    maker.write_cyclic(tmp_path / "k.csv")
    assert (tmp_path / "c.csv").read_text() == (FOLDER / "compression_c1.csv").read_text()
    assert (tmp_path / "f.csv").read_text() == (FOLDER / "flexure_f1.csv").read_text()
    assert (tmp_path / "k.csv").read_text() == (FOLDER / "cyclic_k1.csv").read_text()


def test_example_gives_modulus_strength_failure_strain_and_flexure():
    maker = _maker()
    results = {t.id: t.values for t in analyse_dataset(load_dataset(FOLDER / "dataset.toml")).tests}
    c1 = results["c1"]
    assert c1["modulus_pa"].value == pytest.approx(maker.MODULUS_PA, rel=1e-6)
    assert c1["modulus_auto_pa"].value == pytest.approx(maker.MODULUS_PA, rel=1e-6)
    assert c1["strength_pa"].value == pytest.approx(float(maker.compression_stress(maker.FAILURE_STRAIN)), rel=1e-6)
    assert c1["failure_strain"].value == pytest.approx(maker.FAILURE_STRAIN, rel=1e-6)
    f1 = results["f1"]
    assert f1["flexural_modulus_pa"].value == pytest.approx(maker.FLEX_MODULUS_PA, rel=1e-6)
    expected = 3 * maker.FLEX_FAILURE_LOAD_N * maker.SPAN_M / (2 * maker.WIDTH_M * maker.THICKNESS_M ** 2)
    assert f1["flexural_strength_pa"].value == pytest.approx(expected, rel=1e-9)
