"""A rerun recording (``.rrd`` file) and/or a live rerun stream of a run.

Entity paths (documented in the README; :data:`ENTITY_PATHS` is the list the tests check):

=============================  =====================================================================
``specimen``                   static: view coordinates (z up, the loading axis)
``specimen/particles``         Points3D every K steps: positions and radii [nm], class id = state
                               (0 backbone, 1 dead end, 2 detached, 3 unbonded; legend in the viewer)
``specimen/bonds``             LineStrips3D every K steps: intact bonds, coloured by stress/strength
``specimen/platens``           Boxes3D every K steps: the bottom and top platens [nm] (Cylinders3D: the rollers of a bend)
``specimen/broken_bonds``      Points3D every K steps: every bond broken so far, at the current
                               midpoint of its two particles, coloured by mode
``events/bond_breaks``         Points3D at the step of each break: bond centre [nm], class id = mode
                               (0 tension, 1 shear), with ``i``, ``j``, ``mode``, ``event_strain`` values
``events/detachments``         Points3D at the step of each detachment: centroid [nm], with
                               ``size`` [particles] and ``event_strain``
``events/log``                 TextLog: one line per break and detachment, and the run's summary
``events/count/bond_breaks``   Scalars: cumulative broken bonds
``events/count/detachments``   Scalars: cumulative detachments
``curve/<name>``               Scalars every K steps: the frame's logged quantities in SI
                               (``stress_pa``, ``strain``, ``intact_bonds``, ``contacts``,
                               ``kinetic_energy_j``, ...), the same row as ``curve.csv``
=============================  =====================================================================

Timelines: ``step`` (solver step) and ``strain`` (nominal strain in micro-strain, 1e-6, because a
rerun sequence timeline is an integer). The 3D entities are in nanometres: rerun draws in float32 and
its camera cannot work at 1e-9 scene units; every scalar stays SI.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import rerun as rr

from . import colors
from .base import PARTICLE_STATE_NAMES, BondBreak, Detachment, Frame, Recorder
from .blueprint import recording_blueprint
from .scene_geometry import fixture_corners_m, platen_boxes_m, roller_cylinders_m

NM_PER_M = 1e9
STRAIN_TIMELINE_PER_UNIT = 1_000_000  # the ``strain`` timeline counts micro-strain
APPLICATION_ID = "aerowarp"
TIMELINE_COLUMNS = ("step", "time_s")  # curve columns that are timelines, not plotted scalars

ENTITY_PATHS = (
    "specimen", "specimen/particles", "specimen/bonds", "specimen/platens", "specimen/broken_bonds",
    "events/bond_breaks", "events/detachments", "events/log",
    "events/count/bond_breaks", "events/count/detachments",
    "curve/stress_pa", "curve/strain", "curve/intact_bonds", "curve/contacts", "curve/kinetic_energy_j",
)


def strain_time(strain: float) -> int:
    """Nominal strain [1] -> the integer ``strain`` timeline value [micro-strain]."""
    return int(round(float(strain) * STRAIN_TIMELINE_PER_UNIT))


class RerunRecorder(Recorder):
    """Logs a run to rerun: a ``.rrd`` file at ``path`` (written to a hidden temporary name and
    moved into place by ``finish``), a viewer spawned now (``spawn``), and/or a running viewer at
    ``connect`` (a ``rerun+http://...`` address). Particle frames every ``every_steps`` [steps];
    events always."""

    def __init__(self, path: Path | None = None, every_steps: int = 100, spawn: bool = False,
                 connect: str | None = None, recording_name: str | None = None):
        super().__init__(every_steps=every_steps)
        if path is None and not spawn and not connect:
            raise ValueError("RerunRecorder needs a path, spawn=True or a connect address")
        self.path = Path(path) if path is not None else None
        self._partial = self.path.with_name(f".{self.path.name}.partial") if self.path is not None else None
        self.spawn = spawn
        self.connect = connect
        self.recording_name = recording_name
        self.stream: rr.RecordingStream | None = None
        self._broken_pairs: list[tuple[int, int]] = []
        self._broken_modes: list[int] = []
        self._n_breaks = 0
        self._n_detachments = 0
        self._last_frame_step: int | None = None

    # -- lifecycle ---------------------------------------------------------------------------------
    def start(self, frame: Frame) -> None:
        stream = rr.RecordingStream(APPLICATION_ID)
        blueprint = recording_blueprint(specimen_bounds_nm(frame))
        sinks = []
        if self._partial is not None:
            sinks.append(rr.FileSink(str(self._partial)))
        if self.connect:
            sinks.append(rr.GrpcSink(self.connect))
        if sinks:
            stream.set_sinks(*sinks, default_blueprint=blueprint)
        if self.spawn:
            if self.connect:
                raise ValueError("give either spawn or connect, not both")
            stream.spawn(connect=True, default_blueprint=blueprint)
        if self.recording_name:
            stream.send_recording_name(self.recording_name)
        self.stream = stream
        self._log_static()
        self.frame(frame)

    def finish(self, frame: Frame, summary: Mapping) -> None:
        if self.stream is None:
            return
        self.frame(frame)
        self._time(frame.step, frame.strain)
        lines = [f"{key} = {value}" for key, value in summary.items() if isinstance(value, (int, float, str))]
        self.stream.log("events/log", rr.TextLog("run finished: " + "; ".join(lines), level=rr.TextLogLevel.INFO))
        self.stream.flush()
        self.stream.disconnect()
        self.stream = None
        if self._partial is not None:
            os.replace(self._partial, self.path)

    # -- logging -----------------------------------------------------------------------------------
    def _time(self, step: int, strain: float) -> None:
        self.stream.set_time("step", sequence=int(step))
        self.stream.set_time("strain", sequence=strain_time(strain))

    def _log_static(self) -> None:
        log = self.stream.log
        log("specimen", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        log("specimen/particles", rr.AnnotationContext(
            [(code, name, colors.STATE_RGB[code]) for code, name in enumerate(PARTICLE_STATE_NAMES)]), static=True)
        modes = [(code, mode, colors.MODE_RGB[mode]) for mode, code in colors.MODE_IDS.items()]
        log("specimen/broken_bonds", rr.AnnotationContext(modes), static=True)
        log("events/bond_breaks", rr.AnnotationContext(modes), static=True)
        log("events/count/bond_breaks", rr.SeriesLines(names="broken bonds", colors=colors.MODE_RGB["tension"]), static=True)
        log("events/count/detachments", rr.SeriesLines(names="detachments", colors=colors.DETACHMENT_RGB), static=True)
        log("curve/stress_pa", rr.SeriesLines(names="stress [Pa]", colors=(255, 190, 60), widths=2.0), static=True)

    def frame(self, frame: Frame) -> None:
        if frame.step == self._last_frame_step:
            return
        self._last_frame_step = frame.step
        self._time(frame.step, frame.strain)
        log = self.stream.log
        positions = np.asarray(frame.positions_m, dtype=np.float64) * NM_PER_M
        log("specimen/particles", rr.Points3D(positions, radii=np.asarray(frame.radii_m) * NM_PER_M,
                                              class_ids=np.asarray(frame.particle_state, dtype=np.uint16)))
        bonds = np.asarray(frame.bonds, dtype=np.int64).reshape(-1, 2)
        log("specimen/bonds", rr.LineStrips3D(positions[bonds], radii=0.25 * float(np.min(frame.radii_m)) * NM_PER_M,
                                              colors=colors.stress_ratio_colors(frame.bond_stress_ratio)))
        if frame.rollers_m is not None:
            centres, radii, length = roller_cylinders_m(frame)
            log("specimen/platens", rr.Cylinders3D(lengths=[length * NM_PER_M] * len(radii), radii=radii * NM_PER_M,
                                                   centers=centres * NM_PER_M, colors=[colors.PLATEN_RGB] * len(radii),
                                                   rotation_axis_angles=[rr.RotationAxisAngle(axis=(1, 0, 0), degrees=90)] * len(radii),
                                                   fill_mode=rr.components.FillMode.Solid))
        else:
            log("specimen/platens", rr.Boxes3D(**platen_boxes_nm(frame)))
        if self._broken_pairs:
            pairs = np.array(self._broken_pairs, dtype=np.int64)
            midpoints = 0.5 * (positions[pairs[:, 0]] + positions[pairs[:, 1]])
            log("specimen/broken_bonds", rr.Points3D(midpoints,
                                                     radii=0.35 * float(np.median(frame.radii_m)) * NM_PER_M,
                                                     class_ids=np.array(self._broken_modes, dtype=np.uint16)))
        for name, value in frame.scalars.items():   # a column not measured on this row (NaN) is left out of its plot
            if name not in TIMELINE_COLUMNS and np.isfinite(value):
                log(f"curve/{name}", rr.Scalars(float(value)))
        if "strain" not in frame.scalars:
            log("curve/strain", rr.Scalars(float(frame.strain)))

    def events(self, step: int, strain: float, breaks: Sequence[BondBreak], detachments: Sequence[Detachment]) -> None:
        if not breaks and not detachments:
            return
        self._time(step, strain)
        log = self.stream.log
        if breaks:
            positions = np.array([b.position_m for b in breaks], dtype=np.float64).reshape(-1, 3)
            modes = [b.mode for b in breaks]
            log("events/bond_breaks",
                rr.Points3D(positions * NM_PER_M, class_ids=[colors.MODE_IDS.get(m, 0) for m in modes]),
                rr.AnyValues(i=[b.i for b in breaks], j=[b.j for b in breaks], mode=modes,
                             event_strain=[float(b.strain) for b in breaks]))
            self._broken_pairs.extend((b.i, b.j) for b in breaks)
            self._broken_modes.extend(colors.MODE_IDS.get(m, 0) for m in modes)
            self._n_breaks += len(breaks)
            log("events/count/bond_breaks", rr.Scalars(float(self._n_breaks)))
            for b in breaks:
                log("events/log", rr.TextLog(f"bond {b.i}-{b.j} broke in {b.mode} at strain {b.strain:.4f}",
                                             level=rr.TextLogLevel.WARN))
        if detachments:
            centres = np.array([d.position_m for d in detachments], dtype=np.float64).reshape(-1, 3)
            log("events/detachments",
                rr.Points3D(centres * NM_PER_M, colors=colors.DETACHMENT_RGB,
                            labels=[f"{d.size} detached" for d in detachments]),
                rr.AnyValues(size=[int(d.size) for d in detachments], event_strain=[float(d.strain) for d in detachments]))
            self._n_detachments += len(detachments)
            log("events/count/detachments", rr.Scalars(float(self._n_detachments)))
            for d in detachments:
                log("events/log", rr.TextLog(f"{d.size} particle(s) detached from the backbone at strain {d.strain:.4f}",
                                             level=rr.TextLogLevel.ERROR))


def specimen_bounds_nm(frame: Frame) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) [nm] of the particles and the fixture of a frame: where the 3D camera looks."""
    points = np.vstack([np.asarray(frame.positions_m).reshape(-1, 3), fixture_corners_m(frame)]) * NM_PER_M
    return points.min(axis=0), points.max(axis=0)


def platen_boxes_nm(frame: Frame) -> dict:
    """The two platens as Boxes3D arguments [nm] (see :func:`scene_geometry.platen_boxes_m`)."""
    centres, half_sizes = platen_boxes_m(frame)
    return {"centers": centres * NM_PER_M, "half_sizes": half_sizes * NM_PER_M,
            "colors": [colors.PLATEN_RGB] * 2, "fill_mode": rr.components.FillMode.Solid}
