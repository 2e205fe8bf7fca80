"""The layout a recording opens with: the specimen in 3D on the left; on the right the stress
against strain, the cumulative event counts and the event log. The time panel is on the
``strain`` timeline and follows the data, so a finished recording opens at its last frame and the
plots read as stress-strain curves."""

from __future__ import annotations

import numpy as np
import rerun.blueprint as rrb

EYE_DIRECTION = np.array([1.0, -1.6, 0.45]) / np.linalg.norm([1.0, -1.6, 0.45])  # oblique, from the front


def specimen_eye(lo_nm, hi_nm) -> rrb.EyeControls3D:
    """An orbital camera that frames the box ``lo_nm``..``hi_nm`` [nm] from the front, z up."""
    lo, hi = np.asarray(lo_nm, float), np.asarray(hi_nm, float)
    centre = 0.5 * (lo + hi)
    size = float(np.linalg.norm(hi - lo))
    return rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=centre + 1.1 * size * EYE_DIRECTION,
                             look_target=centre, eye_up=(0.0, 0.0, 1.0))


def recording_blueprint(bounds_nm: tuple | None = None) -> rrb.Blueprint:
    """The rerun blueprint of an aerowarp recording (entity paths: ``rerun_recorder``).
    ``bounds_nm`` (lo, hi) [nm], where given, places the 3D camera around the specimen."""
    specimen = rrb.Spatial3DView(
        name="specimen [nm]", origin="/",
        contents=["+ /specimen/**", "+ /events/detachments"],
        background=(255, 255, 255),
        eye_controls=specimen_eye(*bounds_nm) if bounds_nm is not None else None,
    )
    whole_run = rrb.TimeAxis(view_range=rrb.TimeRange(start=rrb.TimeRangeBoundary.infinite(),
                                                       end=rrb.TimeRangeBoundary.infinite()))
    stress = rrb.TimeSeriesView(name="stress [Pa] against strain [1e-6]", origin="/curve/stress_pa",
                                plot_legend=rrb.PlotLegend(visible=False), axis_x=whole_run)
    counts = rrb.TimeSeriesView(name="events (cumulative)", origin="/events/count",
                                plot_legend=rrb.Corner2D.LeftTop, axis_x=whole_run)
    log = rrb.TextLogView(name="event log", origin="/events/log")
    return rrb.Blueprint(
        rrb.Horizontal(
            specimen,
            rrb.Vertical(stress, counts, log, row_shares=[2, 2, 1]),
            column_shares=[1, 1],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline="strain"),
        collapse_panels=False,
    )
