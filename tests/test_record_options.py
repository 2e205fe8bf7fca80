"""The recording flags of 'aerowarp run': what they build, and bad input refused clearly."""

from __future__ import annotations

import argparse
import os

import pytest

from aerowarp.errors import InputError
from aerowarp.record.options import add_recording_arguments, build_recorders, parse_strains, snapshot_name


def parse(*argv, out=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", default=out)
    parser.add_argument("--overwrite", action="store_true")
    add_recording_arguments(parser)
    return parser.parse_args(list(argv))


def test_no_flags_no_recorders(tmp_path):
    assert build_recorders(parse(), tmp_path) == []


def test_flags_build_the_recorders(tmp_path):
    from aerowarp.record.rerun_recorder import RerunRecorder
    from aerowarp.record.snapshots import SnapshotRecorder
    from aerowarp.record.vtk_export import VTKRecorder

    args = parse("--record", "run.rrd", "--record-every", "7", "--snapshots", "0.40,0.77", "--vtk", "frames")
    rerun, snaps, vtk = build_recorders(args, tmp_path)
    assert isinstance(rerun, RerunRecorder) and rerun.path == tmp_path / "run.rrd" and rerun.every_steps == 7
    assert isinstance(snaps, SnapshotRecorder) and snaps.at_strains == (0.40, 0.77)
    assert isinstance(vtk, VTKRecorder) and vtk.out_dir == tmp_path / "frames"


def test_paths_inside_the_result_folder_go_to_the_folder_being_written(tmp_path):
    staging = tmp_path / ".res.partial"
    staging.mkdir()
    args = parse("--record", str(tmp_path / "res" / "rec.rrd"), out=str(tmp_path / "res"))
    (rerun,) = build_recorders(args, staging)
    assert rerun.path == staging / "rec.rrd"


def test_snapshot_names():
    assert snapshot_name(0.40) == "snapshot_040.png"
    assert snapshot_name(0.77) == "snapshot_077.png"
    assert snapshot_name(1.0) == "snapshot_100.png"


@pytest.mark.parametrize("text, problem", [
    ("0.4,1.2", r"outside \(0, 1\]"),
    ("0,0.5", r"outside \(0, 1\]"),
    ("-0.1", r"outside \(0, 1\]"),
    ("0.4,abc", "not a number"),
    ("0.401,0.404", "same file name"),
])
def test_bad_strains_are_refused(text, problem):
    with pytest.raises(InputError, match=problem):
        parse_strains(text)


def test_strain_beyond_the_run_is_refused(tmp_path):
    with pytest.raises(InputError, match="beyond the run's final strain 0.5"):
        build_recorders(parse("--snapshots", "0.4,0.77"), tmp_path, max_strain=0.5)


def test_bad_paths_are_refused(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        build_recorders(parse("--record", str(tmp_path / "no" / "such" / "x.rrd")), tmp_path)
    with pytest.raises(InputError, match="does not end in .rrd"):
        build_recorders(parse("--record", "x.txt"), tmp_path)
    existing = tmp_path / "old.rrd"
    existing.write_bytes(b"")
    with pytest.raises(InputError, match="already exists"):
        build_recorders(parse("--record", str(existing)), tmp_path / "elsewhere")
    with pytest.raises(InputError, match="positive number of steps"):
        build_recorders(parse("--record", "a.rrd", "--record-every", "0"), tmp_path)


def test_unwritable_paths_are_refused(tmp_path, monkeypatch):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    with pytest.raises(InputError, match="does not exist"):
        build_recorders(parse("--record", str(a_file / "x.rrd")), tmp_path)
    locked = tmp_path / "locked"
    locked.mkdir()
    real_access = os.access
    monkeypatch.setattr(os, "access", lambda path, mode: False if str(path) == str(locked) else real_access(path, mode))
    with pytest.raises(InputError, match="not writable"):
        build_recorders(parse("--record", str(locked / "x.rrd")), tmp_path)
