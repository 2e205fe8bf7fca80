"""The scene loader: validation names the file, the field and the fix."""

from pathlib import Path

import pytest

from aerowarp.errors import InputError
from aerowarp.scene import load_scene


def write(tmp_path, text):
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


def test_thesis_scene_loads_with_table6_values():
    scene = load_scene("scenes/thesis_compression.toml")
    s = scene.structure
    assert s.particles == 2400
    assert s.box_m == (1.0e-7, 1.0e-7, 2.0e-7)
    assert s.radius_mean_m == pytest.approx(3.75e-9)
    assert s.mobility_exponent == pytest.approx(-0.55)
    assert s.step_length_m == pytest.approx(3.0e-9)


@pytest.mark.parametrize("text, field", [
    ("[structure]\nparticles = 10\ncolour = 'red'\n", "structure.colour"),
    ("[structure]\nparticles = 'many'\n", "structure.particles"),
    ("[structure]\nradius_mean_m = -1e-9\n", "structure.radius_mean_m"),
    ("[structure]\nbox_m = [1e-7, 1e-7]\n", "structure.box_m"),
    ("[structure]\nstop = 'never'\n", "structure.stop"),
    ("[strcture]\nparticles = 10\n", "strcture"),
])
def test_bad_scene_names_file_and_field(tmp_path, text, field):
    path = write(tmp_path, text)
    with pytest.raises(InputError) as info:
        load_scene(path)
    assert info.value.field == field
    assert str(path) in str(info.value)
    assert "Fix:" in str(info.value)


def test_overrides_are_validated_like_the_file(tmp_path):
    path = write(tmp_path, "[structure]\nparticles = 10\n")
    scene = load_scene(path, overrides={"structure.particles": 20, "structure.seed": 7})
    assert scene.structure.particles == 20 and scene.structure.seed == 7
    with pytest.raises(InputError) as info:
        scene.with_overrides({"structure.particles": -3})
    assert info.value.field == "structure.particles"


def test_invalid_toml_is_an_input_error(tmp_path):
    path = write(tmp_path, "[structure\nparticles = 10\n")
    with pytest.raises(InputError):
        load_scene(path)


def test_base_scene_is_inherited_and_overridden(tmp_path):
    (tmp_path / "base.toml").write_text('name = "base"\n[structure]\nparticles = 10\nseed = 3\n')
    path = write(tmp_path, 'base = "base.toml"\n[structure]\nparticles = 20\n')
    scene = load_scene(path)
    assert scene.structure.particles == 20 and scene.structure.seed == 3
    assert scene.name == "scene"          # names are not inherited
    assert "base" not in scene.raw


def test_circular_base_is_refused(tmp_path):
    (tmp_path / "a.toml").write_text('base = "b.toml"\n')
    (tmp_path / "b.toml").write_text('base = "a.toml"\n')
    with pytest.raises(InputError) as info:
        load_scene(tmp_path / "a.toml")
    assert info.value.field == "base"


def test_presets_inherit_the_thesis_scene():
    thesis = load_scene("scenes/thesis_compression.toml")
    friction = load_scene("scenes/sensitivity_friction.toml")
    assert friction.get("material") == thesis.get("material")
    assert load_scene("scenes/sensitivity_kn.toml").get("material").ks_n_per_m == 140.0
    small = load_scene("scenes/thesis_compression_small.toml")
    assert small.structure.particles == 300 and small.get("material") == thesis.get("material")


@pytest.mark.parametrize("path", sorted(Path("scenes").glob("*.toml")), ids=lambda p: p.name)
def test_every_shipped_scene_loads(path):
    scene = load_scene(path)
    assert scene.name and scene.structure.particles > 0
