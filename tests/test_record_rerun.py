"""The rerun recording, read back with rerun's own tools (``rerun rrd verify``, ``rerun rrd print``
and ``rerun.chunk.RrdReader``): entity paths, frame count, and one event per row of events.csv."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
from record_synthetic import SyntheticRun

from aerowarp.record import NullRecorder
from aerowarp.record.rerun_recorder import ENTITY_PATHS, RerunRecorder, strain_time
from aerowarp.result import read_result
from viewer.rerun_viewer import rerun_executable


def rrd_rows(path) -> dict[str, dict]:
    """entity path -> {'rows': temporal rows, 'instances': {column: total list length}} from the file."""
    from rerun.chunk import RrdReader

    found: dict[str, dict] = {}
    for chunk in RrdReader(str(path)).store().stream():
        entry = found.setdefault(chunk.entity_path.lstrip("/"), {"rows": 0, "instances": {}, "steps": set()})
        if chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        entry["rows"] += batch.num_rows
        for name in batch.schema.names:
            column = batch.column(name)
            if name == "step":
                entry["steps"].update(column.to_pylist())
            elif hasattr(column.type, "value_type"):
                entry["instances"][name] = entry["instances"].get(name, 0) + sum(
                    len(v) for v in column.to_pylist() if v is not None)
    return found


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    folder = tmp_path_factory.mktemp("rerun")
    recorder = RerunRecorder(folder / "run.rrd", every_steps=20)
    run = SyntheticRun(steps=200).drive([recorder])
    run.result().write(folder)
    return folder, run


def test_recording_is_valid_for_rerun(recorded):
    folder, _ = recorded
    rerun = rerun_executable()
    verify = subprocess.run([rerun, "rrd", "verify", str(folder / "run.rrd")], capture_output=True, text=True, timeout=60)
    assert verify.returncode == 0, verify.stderr
    printed = subprocess.run([rerun, "rrd", "print", str(folder / "run.rrd")], capture_output=True, text=True, timeout=60)
    assert printed.returncode == 0, printed.stderr
    for path in ("/specimen/particles", "/specimen/bonds", "/events/bond_breaks", "/curve/stress_pa"):
        assert path in printed.stdout


def test_entity_paths_and_frame_count(recorded):
    folder, run = recorded
    rows = rrd_rows(folder / "run.rrd")
    assert set(ENTITY_PATHS) <= set(rows)
    # start (step 0) and every 20 steps up to 200; finish repeats step 200 and is not logged twice
    assert rows["specimen/particles"]["rows"] == 11
    assert rows["specimen/particles"]["steps"] == set(range(0, 201, 20))
    assert rows["specimen/particles"]["instances"]["Points3D:positions"] == 11 * len(run.positions0)


def test_one_recorded_event_per_row_of_events_csv(recorded):
    folder, _ = recorded
    events = read_result(folder).events
    breaks = [e for e in events if e["kind"] == "bond_break"]
    detachments = [e for e in events if e["kind"] == "detachment"]
    assert breaks and detachments
    rows = rrd_rows(folder / "run.rrd")
    assert rows["events/bond_breaks"]["instances"]["Points3D:positions"] == len(breaks)
    assert rows["events/detachments"]["instances"]["Points3D:positions"] == len(detachments)
    assert rows["events/bond_breaks"]["steps"] == {e["step"] for e in breaks}
    assert rows["events/log"]["rows"] == len(events) + 1  # one line per event, and the summary


def test_strain_timeline_counts_micro_strain():
    assert strain_time(0.77) == 770_000
    assert strain_time(0.0) == 0


def test_recording_changes_no_physics(tmp_path):
    """Recorders get read-only frames: a recorder that wrote into one would raise. The curves with
    the null recorder and with the rerun recorder are identical."""
    import aerowarp.record.base as base

    class ReadOnly(SyntheticRun):
        def frame(self, *a):
            frame = super().frame(*a)
            for array in (frame.positions_m, frame.radii_m, frame.particle_state, frame.bonds, frame.bond_stress_ratio):
                array.setflags(write=False)
            return frame

    null = ReadOnly(steps=60).drive([NullRecorder(every_steps=5)])
    rec = ReadOnly(steps=60).drive([RerunRecorder(tmp_path / "a.rrd", every_steps=5), base.NullRecorder()])
    for key in null.curve:
        np.testing.assert_array_equal(null.curve[key], rec.curve[key])
    assert null.events == rec.events


def test_file_appears_only_when_the_run_finishes(tmp_path):
    run = SyntheticRun(steps=20)
    recorder = RerunRecorder(tmp_path / "late.rrd", every_steps=5)
    recorder.start(run.frame(0, np.ones(len(run.bonds), bool), np.zeros(len(run.positions0), bool)))
    assert not (tmp_path / "late.rrd").exists()
    recorder.finish(run.frame(20, np.ones(len(run.bonds), bool), np.zeros(len(run.positions0), bool)), {})
    assert (tmp_path / "late.rrd").is_file()
    assert [p.name for p in tmp_path.iterdir()] == ["late.rrd"]
