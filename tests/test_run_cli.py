"""``aerowarp run``: end to end on a small packing, flag overrides, and bad input (clear error,
exit status 2, no result folder)."""

import numpy as np
import pytest

from aerowarp.cli import main
from aerowarp.result import read_result

SCENE = "scenes/thesis_compression.toml"


@pytest.fixture(scope="module")
def packing(tmp_path_factory):
    """A small chain-and-branch packing in the YADE peer's format (positions, radii, box; no 'periodic')."""
    rng = np.random.default_rng(7)
    radii = rng.uniform(2.5e-9, 4.5e-9, 80)
    positions = [np.array([2.5e-8, 2.5e-8, 5e-9])]
    for k in range(1, 80):
        for _ in range(200):
            j = rng.integers(len(positions))
            direction = rng.normal(size=3)
            direction /= np.linalg.norm(direction)
            candidate = positions[j] + direction * (radii[j] + radii[k])
            gaps = np.linalg.norm(np.array(positions) - candidate, axis=1) - radii[:len(positions)] - radii[k]
            if gaps.min() > -1e-12 and np.all((candidate > radii[k]) & (candidate < np.array([5e-8, 5e-8, 8e-8]) - radii[k])):
                positions.append(candidate)
                break
    n = len(positions)
    path = tmp_path_factory.mktemp("packing") / "packing.npz"
    np.savez(path, positions=np.array(positions), radii=radii[:n], box=np.array([5e-8, 5e-8, 8e-8]))
    return path


def run(args):
    return main(["run", SCENE, *args, "--quiet"])


def test_run_writes_the_result_folder(tmp_path, packing):
    out = tmp_path / "result"
    assert run(["--structure", str(packing), "--out", str(out), "--speed", "50", "--strain", "0.3", "--kn", "150"]) == 0
    result = read_result(out)
    assert {"strain", "stress_pa", "intact_bonds", "contacts", "kinetic_energy_j", "lateral_strain"} <= set(result.curve)
    assert result.summary["final_strain"] == pytest.approx(0.3, abs=2e-3)
    assert result.summary["scene"]["material"]["kn_n_per_m"] == 150
    assert result.summary["scene"]["protocol"]["platen_speed_m_s"] == 50
    assert result.summary["bonds_initial"] > 0
    assert (out / "events.csv").is_file()
    # an existing folder is not replaced without --overwrite
    assert run(["--structure", str(packing), "--out", str(out), "--speed", "50", "--strain", "0.05"]) == 2
    assert read_result(out).summary["final_strain"] == pytest.approx(0.3, abs=2e-3)


def bad_scene(tmp_path, line):
    """The thesis scene with one [material] line set to ``line`` (replacing the key if present)."""
    key = line.split("=")[0].strip()
    kept = [row for row in open(SCENE).read().splitlines() if not row.startswith(key + " ")]
    text = "\n".join(kept).replace("[material]", "[material]\n" + line, 1)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("lines,word", [('bond_model = "hertz"', "bond_model"), ("kn_n_per_m = -5.0", "kn_n_per_m"),
                                        ("stiffness = 3.0", "stiffness")])
def test_bad_scene_values_fail_clearly_without_a_folder(tmp_path, packing, capsys, lines, word):
    scene = bad_scene(tmp_path, lines)
    out = tmp_path / "out"
    assert main(["run", str(scene), "--structure", str(packing), "--out", str(out), "--quiet"]) == 2
    assert word in capsys.readouterr().err
    assert not out.exists()


def test_negative_flag_fails_clearly(tmp_path, packing, capsys):
    out = tmp_path / "out"
    assert run(["--structure", str(packing), "--out", str(out), "--ks", "-1"]) == 2
    assert "ks_n_per_m" in capsys.readouterr().err and not out.exists()


def test_structure_without_radii_fails_clearly(tmp_path, capsys):
    broken = tmp_path / "broken.npz"
    np.savez(broken, positions=np.zeros((3, 3)), box=np.ones(3))
    out = tmp_path / "out"
    assert run(["--structure", str(broken), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "radii" in err and not out.exists()


def test_blow_up_names_what_to_change(tmp_path, packing, capsys):
    out = tmp_path / "out"
    scene = bad_scene(tmp_path, "timestep_s = 1e-11")          # ~100x the critical step
    assert main(["run", str(scene), "--structure", str(packing), "--out", str(out), "--speed", "50", "--strain", "0.2",
                 "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "blew up" in err and "dt_safety" in err
    assert not out.exists()
