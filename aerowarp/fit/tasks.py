"""The task that executors run: one simulation of a scene, as a picklable top-level function.

A job's payload is the raw scene table (after overrides) and its source name, so that it travels to
a Dask worker as plain data; the worker validates it again and calls :func:`aerowarp.api.simulate`.
The record that comes back is compact JSON: the run's summary and its stress-strain curve.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping

import numpy as np

from ..config import to_table
from ..jsonable import jsonable
from ..scene import Scene, parse_scene
from .cache import run_key
from .executor import Job

NOT_SIMULATED = frozenset({"sweep"})
"""Scene sections that describe a study, not a run: they take no part in a run's key."""

CURVE_COLUMNS = ("strain", "stress_pa")


def resolved_table(scene: Scene) -> dict[str, Any]:
    """Every simulated section of ``scene`` with every default filled in: what decides the run."""
    return {name: section.to_table() if hasattr(section, "to_table") else to_table(section)
            for name, section in scene.sections.items() if name not in NOT_SIMULATED}


def task_name(task: Callable) -> str:
    """The name a task is keyed by: ``module.qualname``."""
    return f"{task.__module__}.{task.__qualname__}"


def simulation_job(scene: Scene, label: str = "", task: Callable | None = None) -> Job:
    """The job that runs ``scene`` through ``task`` (default :func:`simulate_run`), keyed by the hash of
    the task's name, the scene's resolved table and its structure seed."""
    raw = {k: v for k, v in scene.raw.items() if k not in NOT_SIMULATED}
    key = run_key(task_name(task or simulate_run), resolved_table(scene), scene.structure.seed)
    return Job(key=key, payload={"scene": raw, "source": scene.source}, label=label)


def simulate_run(payload: Mapping[str, Any]) -> dict[str, Any]:
    """Simulate one scene: ``{"summary": {...}, "curve": {"strain": [...], "stress_pa": [...]}}``.

    ``payload``: ``{"scene": raw scene table, "source": name for messages}``. The summary holds the
    run's scalar results (``modulus_pa`` [Pa], ``stress_at_40_pa`` [Pa], ``stress_at_77_pa`` [Pa],
    ``strength_pa`` [Pa], ...); the curve is engineering strain [1] and stress [Pa], compression positive.
    """
    from ..api import simulate

    scene = parse_scene(payload["scene"], payload["source"])
    result = simulate(scene, progress=False)
    curve = {name: np.asarray(result.curve[name], dtype=float).tolist() for name in CURVE_COLUMNS}
    return {"summary": jsonable(result.summary, keep_nan=True), "curve": curve}
