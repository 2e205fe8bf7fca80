"""Recorders: observers of a run (rerun streams, snapshots, VTK). The solver never imports them."""

from .base import BondBreak, Detachment, Frame, NullRecorder, Recorder

__all__ = ["BondBreak", "Detachment", "Frame", "NullRecorder", "Recorder"]
