"""End to end: 'aerowarp run ... --record --snapshots' on a tiny scene (300 balls, weak bonds so that
many break); the recording read back against events.csv, and recording changes no physics."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from test_record_rerun import rrd_rows

from aerowarp.api import simulate
from aerowarp.cli import main
from aerowarp.record import NullRecorder
from aerowarp.record.rerun_recorder import ENTITY_PATHS, RerunRecorder
from aerowarp.result import read_result
from aerowarp.scene import load_scene

TINY_SCENE = """
name = "tiny_compression"
[structure]
particles = 300
box_m = [5.5e-8, 5.5e-8, 1.1e-7]
radius_mean_m = 3.75e-9
radius_std_m = 1.25e-9
radius_min_m = 0.5e-9
mobility_exponent = -0.55
step_length_m = 3.0e-9
seed = 1
[material]
bond_strength_scale = 0.01
[protocol]
platen_step_m = 4e-11
log_rows = 100
"""


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("scene") / "tiny.toml"
    path.write_text(TINY_SCENE)
    return path


@pytest.fixture(scope="module")
def run_folder(scene_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "tiny"
    code = main(["run", str(scene_file), "--out", str(out), "--quiet", "--record", "recording.rrd",
                 "--record-every", "25", "--snapshots", "0.40,0.77"])
    assert code == 0
    return out


def test_run_writes_recording_and_snapshots(run_folder):
    assert (run_folder / "recording.rrd").is_file()
    rows = rrd_rows(run_folder / "recording.rrd")
    assert set(ENTITY_PATHS) <= set(rows)
    steps = int(read_result(run_folder).summary["steps"])
    frame_steps = set(range(0, steps + 1, 25)) | {steps}
    assert rows["specimen/particles"]["steps"] == frame_steps
    early = np.asarray(Image.open(run_folder / "snapshot_040.png").convert("RGB"), np.int16)
    late = np.asarray(Image.open(run_folder / "snapshot_077.png").convert("RGB"), np.int16)
    for image in (early, late):
        assert image.std() > 20 and (np.all(image > 245, axis=-1)).mean() < 0.97
    assert np.abs(early - late).mean() > 2.0


def test_recorded_events_match_events_csv(run_folder):
    events = read_result(run_folder).events
    breaks = [e for e in events if e["kind"] == "bond_break"]
    detachments = [e for e in events if e["kind"] == "detachment"]
    assert len(breaks) > 20 and len(detachments) > 0
    rows = rrd_rows(run_folder / "recording.rrd")
    assert rows["events/bond_breaks"]["instances"]["Points3D:positions"] == len(breaks)
    assert rows["events/detachments"]["instances"]["Points3D:positions"] == len(detachments)
    assert rows["events/bond_breaks"]["steps"] == {e["step"] for e in breaks}


def test_snapshot_strain_beyond_the_run_is_refused(scene_file, tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["run", str(scene_file), "--out", str(out), "--quiet", "--strain", "0.5", "--snapshots", "0.4,0.77"]) == 2
    assert "beyond the run's final strain" in capsys.readouterr().err
    assert not out.exists()


def test_recording_changes_no_physics(scene_file, tmp_path):
    scene = load_scene(scene_file, {})
    plain = simulate(scene, recorders=[NullRecorder()])
    recorded = simulate(scene, recorders=[RerunRecorder(tmp_path / "r.rrd", every_steps=20)])
    assert list(plain.curve) == list(recorded.curve)
    for column in plain.curve:
        np.testing.assert_array_equal(plain.curve[column], recorded.curve[column], err_msg=column)
    assert plain.events == recorded.events
