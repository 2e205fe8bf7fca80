"""The recording flags of ``aerowarp run`` and the recorders they build.

``add_recording_arguments(parser)`` adds ``--record FILE.rrd``, ``--record-every K``, ``--spawn``,
``--connect ADDR``, ``--snapshots 0.40,0.77`` and ``--vtk DIR``; ``build_recorders(args, out_dir)``
checks them (strains in (0, 1], writable paths, no silent overwrite) and returns the recorders.
Concrete recorders are imported only when asked for, so a run without flags never loads rerun,
pyvista or VTK.

Where files go: a bare file name (``--record run.rrd``, ``--vtk frames``) and any path inside the
run's ``--out`` folder are written into the result folder (which is assembled in a temporary folder
and moved into place at the end); any other path is written where it says.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import Sequence

from ..errors import InputError
from .base import Recorder

DEFAULT_RECORD_EVERY = 100  # [steps] between logged particle frames in the rerun recording


def add_recording_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the recording flags to a sub-command's parser (``aerowarp run``)."""
    group = parser.add_argument_group("recording (rerun, snapshots, VTK)")
    group.add_argument("--record", metavar="FILE.rrd", type=Path, default=None,
                       help="write a rerun recording (open it with 'aerowarp view FILE.rrd')")
    group.add_argument("--record-every", metavar="K", type=int, default=DEFAULT_RECORD_EVERY,
                       help=f"log particle states every K steps [steps] (default {DEFAULT_RECORD_EVERY}); "
                            "events and scalars are always logged")
    group.add_argument("--spawn", action="store_true",
                       help="stream live to a rerun viewer started now (needs a display)")
    group.add_argument("--connect", metavar="ADDR", default=None,
                       help="stream live to a running rerun viewer, e.g. rerun+http://127.0.0.1:9876/proxy")
    group.add_argument("--snapshots", metavar="STRAINS", default=None,
                       help="comma-separated strains [1] in (0, 1] for off-screen PNG snapshots, "
                            "e.g. 0.40,0.77 writes snapshot_040.png and snapshot_077.png")
    group.add_argument("--vtk", metavar="DIR", type=Path, default=None,
                       help="write ParaView .vtp files (particles, bonds) for every recorded frame")


def parse_strains(text: str, source: str = "--snapshots") -> tuple[float, ...]:
    """Parse ``"0.40,0.77"`` into strains [1], each in (0, 1], distinct snapshot names."""
    strains = []
    for item in str(text).split(","):
        item = item.strip()
        try:
            value = float(item)
        except ValueError:
            raise InputError(source, None, f"'{item}' is not a number",
                             "give comma-separated strains such as 0.40,0.77") from None
        if not 0.0 < value <= 1.0:
            raise InputError(source, None, f"strain {value} is outside (0, 1]",
                             "give nominal strains as fractions, e.g. 0.40 for 40 %")
        strains.append(value)
    names = [snapshot_name(s) for s in strains]
    if len(set(names)) != len(names):
        raise InputError(source, None, f"two strains give the same file name ({', '.join(names)})",
                         "give strains at least 0.01 apart")
    return tuple(strains)


def snapshot_name(strain: float) -> str:
    """``0.40 -> 'snapshot_040.png'``: the strain in per cent, three digits."""
    return f"snapshot_{round(strain * 100):03d}.png"


def check_strains_in_range(strains: Sequence[float], max_strain: float, source: str = "--snapshots") -> None:
    """Refuse snapshot strains [1] that the run never reaches (its final strain ``max_strain`` [1])."""
    beyond = [s for s in strains if s > max_strain + 1e-12]
    if beyond:
        raise InputError(source, None, f"strain {beyond[0]} is beyond the run's final strain {max_strain:g}",
                         f"give strains up to {max_strain:g}, or load the specimen further")


def place_output(path: Path, args: argparse.Namespace, out_dir: Path, flag: str) -> Path:
    """Where an output named on the command line is written (see the module docstring), checked
    for a writable folder and for overwriting."""
    path = Path(path)
    final_out = getattr(args, "out", None)
    if not path.is_absolute() and len(path.parts) == 1:
        return Path(out_dir) / path
    if final_out is not None:
        try:
            return Path(out_dir) / path.resolve().relative_to(Path(final_out).resolve())
        except ValueError:
            pass
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(flag, None, f"folder {parent} does not exist", f"create it first, or give another path for {flag}")
    if not os.access(parent, os.W_OK):
        raise InputError(flag, None, f"folder {parent} is not writable", f"give a writable path for {flag}")
    if path.exists() and not getattr(args, "overwrite", False):
        raise InputError(flag, None, f"{path} already exists", "choose another path, or pass --overwrite")
    return path


def build_recorders(args: argparse.Namespace, out_dir: Path, max_strain: float | None = None) -> list[Recorder]:
    """The recorders asked for by the flags of :func:`add_recording_arguments`.

    ``out_dir`` is the folder the result is being written into; ``max_strain`` [1], where known,
    is the run's final strain, against which ``--snapshots`` are checked. Raises ``InputError``.
    """
    out_dir = Path(out_dir)
    recorders: list[Recorder] = []
    every = int(getattr(args, "record_every", DEFAULT_RECORD_EVERY) or 0)
    if every < 1:
        raise InputError("--record-every", None, f"{every} is not a positive number of steps", "give K >= 1")
    record = getattr(args, "record", None)
    spawn = bool(getattr(args, "spawn", False))
    connect = getattr(args, "connect", None)
    if record is not None and Path(record).suffix != ".rrd":
        raise InputError("--record", None, f"{record} does not end in .rrd", "name the recording FILE.rrd")
    if record is not None or spawn or connect:
        from .rerun_recorder import RerunRecorder

        path = place_output(record, args, out_dir, "--record") if record is not None else None
        recorders.append(RerunRecorder(path, every_steps=every, spawn=spawn, connect=connect))
    snapshots = getattr(args, "snapshots", None)
    if snapshots:
        strains = parse_strains(snapshots)
        if max_strain is not None:
            check_strains_in_range(strains, max_strain)
        from .snapshots import SnapshotRecorder

        recorders.append(SnapshotRecorder(out_dir, strains))
    vtk = getattr(args, "vtk", None)
    if vtk is not None:
        from .vtk_export import VTKRecorder

        recorders.append(VTKRecorder(place_output(vtk, args, out_dir, "--vtk"), every_steps=every))
    return recorders
