"""``aerowarp structure`` and ``aerowarp analyze`` through ``aerowarp.cli.main``."""

import json

import numpy as np
import pytest

from aerowarp.cli import main
from aerowarp.structure import load_structure

SUMMARY_KEYS = {"n", "box_m", "porosity", "fractal_dimension", "mean_coordination", "dead_end_fraction", "clusters",
                "seconds", "dangling_fraction", "dead_ends", "volume_fraction", "g_r_first_peak_m", "out", "seed"}

TINY_SCENE = """name = "tiny"
[structure]
particles = 60
box_m = [5.0e-8, 5.0e-8, 5.0e-8]
radius_mean_m = 3.75e-9
radius_std_m = 1.25e-9
step_length_m = 3.0e-9
seed = 3
"""


@pytest.fixture()
def scene(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY_SCENE)
    return path


def run(argv, capsys):
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.fixture()
def made(scene, tmp_path, capsys):
    out = tmp_path / "tiny.npz"
    code, stdout, _ = run(["structure", scene, "--out", out, "--quiet"], capsys)
    assert code == 0
    return out, json.loads(stdout)


def test_structure_writes_the_file_and_prints_the_summary(made):
    out, summary = made
    assert SUMMARY_KEYS <= set(summary)
    structure = load_structure(out)
    assert summary["n"] == structure.n == 60
    assert summary["box_m"] == pytest.approx([5e-8] * 3)
    assert 0 < summary["porosity"] < 1 and summary["seconds"] > 0
    assert summary["fractal_dimension"]["correlation"]["estimator"]
    assert summary["fractal_dimension"]["gyration"]["estimator"]
    assert 0 <= summary["dead_end_fraction"] <= 1 and summary["clusters"] >= 1
    assert summary["mean_coordination"] == pytest.approx(2 * summary["contacts"] / 60)


def test_structure_flags_override_the_scene(scene, tmp_path, capsys):
    out = tmp_path / "small.npz"
    code, stdout, _ = run(["structure", scene, "--out", out, "--particles", 40, "--seed", 9, "--quiet"], capsys)
    assert code == 0
    summary = json.loads(stdout)
    assert summary["n"] == 40 and summary["seed"] == 9


def test_structure_is_deterministic(scene, tmp_path, capsys, made):
    out, _ = made
    again = tmp_path / "again.npz"
    assert run(["structure", scene, "--out", again, "--quiet"], capsys)[0] == 0
    np.testing.assert_array_equal(load_structure(out).positions, load_structure(again).positions)


def test_structure_refuses_to_overwrite(scene, made, capsys):
    out, _ = made
    before = out.read_bytes()
    code, stdout, err = run(["structure", scene, "--out", out, "--seed", 5, "--quiet"], capsys)
    assert code == 2 and "--overwrite" in err and stdout == ""
    assert out.read_bytes() == before
    code, _, _ = run(["structure", scene, "--out", out, "--seed", 5, "--quiet", "--overwrite"], capsys)
    assert code == 0 and out.read_bytes() != before


@pytest.mark.parametrize("flags, scene_text, field", [
    (["--radius-mean=-1e-9"], TINY_SCENE, "structure.radius_mean_m"),
    (["--particles", "4000", "--box", "2e-8", "2e-8", "2e-8"], TINY_SCENE, "structure"),
    ([], TINY_SCENE + "colour = 3\n", "structure.colour"),
    ([], TINY_SCENE.replace("particles = 60", 'particles = "many"'), "structure.particles"),
    ([], TINY_SCENE + "[furnace]\nheat = 1\n", "furnace"),
])
def test_structure_bad_input_exits_2_and_writes_nothing(flags, scene_text, field, tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(scene_text)
    out = tmp_path / "bad.npz"
    code, stdout, err = run(["structure", path, "--out", out, "--quiet", *flags], capsys)
    assert code == 2 and stdout == ""
    assert field in err and "Fix:" in err
    assert not out.exists() and list(tmp_path.glob("*.npz*")) == []


def test_structure_missing_scene_exits_2(tmp_path, capsys):
    out = tmp_path / "x.npz"
    code, _, err = run(["structure", tmp_path / "nowhere.toml", "--out", out], capsys)
    assert code == 2 and "not found" in err and not out.exists()


def test_structure_missing_output_folder_exits_2(scene, tmp_path, capsys):
    code, _, err = run(["structure", scene, "--out", tmp_path / "no" / "x.npz", "--quiet"], capsys)
    assert code == 2 and "does not exist" in err


def test_analyze_the_generated_file(made, capsys):
    out, summary = made
    code, stdout, _ = run(["analyze", out, "--json"], capsys)
    assert code == 0
    report = json.loads(stdout)
    assert report["periodic"] == [True, True, True] and report["periodic_from"] == "file"
    for key in ("n", "porosity", "mean_coordination", "dead_end_fraction", "clusters", "contacts"):
        assert report[key] == summary[key]
    code, table, _ = run(["analyze", out], capsys)
    assert code == 0 and "porosity" in table and f"{summary['porosity']:.4g}" in table


def yade_like_file(path):
    """A file as the YADE peer writes it: positions, radii, box only (spheres inside 0..box, touching chain)."""
    radius = 2.0e-9
    positions = np.array([[4e-9 + 2 * radius * k, 1e-8, 1e-8] for k in range(6)])
    np.savez(path, positions=positions, radii=np.full(6, radius), box=np.array([3e-8, 2e-8, 2e-8]))


def test_analyze_a_yade_file_is_not_periodic_by_default(tmp_path, capsys):
    path = tmp_path / "yade.npz"
    yade_like_file(path)
    code, stdout, _ = run(["analyze", path, "--json"], capsys)
    assert code == 0
    report = json.loads(stdout)
    assert report["periodic"] == [False, False, False] and report["periodic_from"].startswith("assumed")
    assert report["contacts"] == 5 and report["dangling_fraction"] == 1.0
    expected = 1 - 6 * 4 / 3 * np.pi * 2e-9 ** 3 / (3e-8 * 2e-8 * 2e-8)
    assert report["porosity"] == pytest.approx(expected, rel=1e-12)
    # the chain is 24 nm long in a 30 nm box: wrapped it still does not close, but the flag is honoured
    code, stdout, _ = run(["analyze", path, "--json", "--periodic"], capsys)
    assert json.loads(stdout)["periodic"] == [True, True, True]
    code, table, _ = run(["analyze", path], capsys)
    assert code == 0 and "assumed" in table


def test_analyze_bad_input_exits_2(tmp_path, capsys):
    assert run(["analyze", tmp_path / "none.npz"], capsys)[0] == 2
    bad = tmp_path / "neg.npz"
    np.savez(bad, positions=np.zeros((2, 3)), radii=np.array([1e-9, -1e-9]), box=np.ones(3))
    code, _, err = run(["analyze", bad], capsys)
    assert code == 2 and "radii" in err
    path = tmp_path / "ok.npz"
    yade_like_file(path)
    assert run(["analyze", path, "--gap-fraction", "-0.5"], capsys)[0] == 2
