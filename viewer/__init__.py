"""Interactive replay of aerowarp runs: the rerun viewer on a recording, with the recording's own
layout (``python -m viewer FILE.rrd``, ``aerowarp view FILE.rrd``), off-screen screenshots of it
under Xvfb (``--screenshot PNG``), and a pyvista browser with a strain slider for a structure or a
result's VTK frames (``python -m viewer STRUCTURE.npz | RESULT_DIR``)."""

from .rerun_viewer import ViewerUnavailable, open_recording, screenshot_recording

__all__ = ["ViewerUnavailable", "open_recording", "screenshot_recording"]
