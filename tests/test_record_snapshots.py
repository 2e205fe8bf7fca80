"""Off-screen snapshots (pyvista, EGL): they exist, are not blank, differ, and show the states."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from record_synthetic import SyntheticRun

from aerowarp.record.base import BACKBONE, DEAD_END, UNBONDED
from aerowarp.record.colors import STATE_RGB
from aerowarp.record.snapshots import SnapshotRecorder, render_structure, structure_states
from aerowarp.structure import Structure


def pixels(path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB"), dtype=np.int16)


def near(image: np.ndarray, rgb, tolerance: int = 60) -> int:
    """Pixels whose colour is within ``tolerance`` (per channel) of ``rgb``, lit or shaded."""
    return int(np.sum(np.all(np.abs(image - np.array(rgb)) < tolerance, axis=-1)))


@pytest.fixture(scope="module")
def snapshots(tmp_path_factory):
    folder = tmp_path_factory.mktemp("snapshots")
    recorder = SnapshotRecorder(folder, (0.40, 0.77), window_size=(400, 500))
    SyntheticRun(steps=100, shape=(5, 5, 10)).drive([recorder])
    return folder


def test_snapshots_at_40_and_77_percent_exist_and_are_not_blank(snapshots):
    for name in ("snapshot_040.png", "snapshot_077.png"):
        image = pixels(snapshots / name)
        assert image.shape == (500, 400, 3)
        background = np.all(image > 245, axis=-1)
        assert 0.05 < 1.0 - background.mean() < 0.9, name
        assert image.std() > 20.0


def test_snapshots_differ_and_show_more_detached_at_77(snapshots):
    early, late = pixels(snapshots / "snapshot_040.png"), pixels(snapshots / "snapshot_077.png")
    assert np.abs(early - late).mean() > 3.0
    red = STATE_RGB[2]
    assert near(late, red) > near(early, red) > 0


def test_missing_strain_is_reported(tmp_path, capsys):
    recorder = SnapshotRecorder(tmp_path, (0.5, 0.9), window_size=(200, 200))
    SyntheticRun(steps=20, final_strain=0.6, shape=(3, 3, 4)).drive([recorder])
    assert (tmp_path / "snapshot_050.png").is_file() and not (tmp_path / "snapshot_090.png").exists()
    assert "no snapshot at strain 0.9" in capsys.readouterr().err


def chain_with_dead_end() -> Structure:
    """A ring of 8 spheres (the backbone), a 3-sphere branch hanging from it, and one loose sphere."""
    r = 1e-9
    angles = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    ring_radius = 2 * r / (2 * np.sin(np.pi / 8))
    ring = np.column_stack([ring_radius * np.cos(angles), ring_radius * np.sin(angles), np.zeros(8)]) + 10e-9
    branch = ring[0] + np.array([[2 * r * k, 0, 0] for k in (1, 2, 3)])
    loose = np.array([[2e-9, 2e-9, 18e-9]])
    positions = np.vstack([ring, branch, loose])
    contacts = [(k, (k + 1) % 8) for k in range(8)] + [(0, 8), (8, 9), (9, 10)]
    return Structure(positions=positions, radii=np.full(len(positions), r), box=np.array([20e-9] * 3),
                     contacts=np.array(contacts), periodic=(False, False, False))


def test_structure_states_mark_the_dead_end():
    state = structure_states(chain_with_dead_end())
    assert list(state) == [BACKBONE] * 8 + [DEAD_END] * 3 + [UNBONDED]


def test_render_structure(tmp_path):
    out = render_structure(chain_with_dead_end(), tmp_path / "structure.png", window_size=(300, 300))
    image = pixels(out)
    assert near(image, STATE_RGB[BACKBONE]) > 100 and near(image, STATE_RGB[DEAD_END]) > 20


def test_render_command(tmp_path, capsys):
    from aerowarp.cli import main

    chain_with_dead_end().save(tmp_path / "s.npz", overwrite=False)
    assert main(["render", str(tmp_path / "s.npz"), "--out", str(tmp_path / "s.png"), "--window-size", "300x300"]) == 0
    assert pixels(tmp_path / "s.png").std() > 10
    assert main(["render", str(tmp_path / "missing.npz"), "--out", str(tmp_path / "m.png")]) == 2
    assert main(["render", str(tmp_path / "s.npz"), "--out", str(tmp_path / "s.png")]) == 2
    assert "already exists" in capsys.readouterr().err
