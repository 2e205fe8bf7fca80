"""The thesis's figures drawn from result folders."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from record_synthetic import SyntheticRun

from aerowarp.errors import InputError
from aerowarp.record import figures


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    out = []
    for seed in (0, 1, 2):
        folder = tmp_path_factory.mktemp(f"result{seed}")
        SyntheticRun(steps=80, seed=seed, shape=(3, 3, 5)).drive([]).result().write(folder)
        out.append(folder)
    return out


def not_blank(path):
    image = np.asarray(Image.open(path).convert("L"), float)
    return image.std() > 10 and (image < 200).mean() > 0.01


def test_stress_at_interpolates_the_curve(folders):
    result = figures.as_result(folders[0])
    eps, sigma = result.curve["strain"], result.curve["stress_pa"]
    k = 30
    mid = 0.5 * (eps[k] + eps[k + 1])
    assert figures.stress_at(result, mid) == pytest.approx(0.5 * (sigma[k] + sigma[k + 1]))
    assert figures.feature_value(result, "stress_at_40") == pytest.approx(figures.stress_at(result, 0.40))
    with pytest.raises(InputError, match="does not reach strain 0.95"):
        figures.stress_at(result, 0.95)
    with pytest.raises(InputError, match="not a number"):
        figures.feature_value(result, "no_such_key")


def test_event_strains_count_events_csv(folders):
    result = figures.as_result(folders[0])
    breaks = figures.event_strains(folders[0], "bond_break")
    assert len(breaks) == sum(e["kind"] == "bond_break" for e in result.events)
    assert np.all(np.diff(breaks) >= 0)


def test_figures_are_written(folders, tmp_path):
    measured = {"crosslinked aerogel": (np.linspace(0, 0.8, 20), 2e5 * np.sin(np.linspace(0, 3, 20)))}
    written = [
        figures.stress_strain_figure(folders[:1], tmp_path / "fig26.png", labels=["model"], measured=measured, svg=True),
        figures.calibration_figure(folders, [100.0, 135.0, 170.0], tmp_path / "fig24.png", feature="modulus_pa"),
        figures.calibration_figure(folders, [100.0, 135.0, 170.0], tmp_path / "fig25.png", feature="stress_at_77"),
        figures.sensitivity_figure(folders, ["k_n = 100", "k_n = 135", "k_n = 170"], tmp_path / "fig29.png"),
        figures.bond_breaks_figure(folders[0], tmp_path / "breaks.png"),
    ]
    for path in written:
        assert not_blank(path), path
    assert (tmp_path / "fig26.svg").read_text().lstrip().startswith("<?xml")


def test_figure_outputs_are_checked(folders, tmp_path):
    (tmp_path / "exists.png").write_bytes(b"x")
    with pytest.raises(InputError, match="already exists"):
        figures.bond_breaks_figure(folders[0], tmp_path / "exists.png")
    with pytest.raises(InputError, match="does not end in .png"):
        figures.bond_breaks_figure(folders[0], tmp_path / "f.jpg")
    with pytest.raises(InputError, match="is missing from the result folder"):
        figures.bond_breaks_figure(tmp_path / "nothing", tmp_path / "g.png")
