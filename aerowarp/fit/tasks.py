"""The tasks that executors run: one simulation of a scene, as picklable top-level functions.

A job's payload is the raw scene table (after overrides) and its source name, so that it travels to
a Dask worker as plain data; the worker validates it again and calls :func:`aerowarp.api.simulate`.
The record that comes back is compact JSON: :func:`simulate_run` returns the run's summary and its
stress-strain curve (sweeps, calibration), :func:`simulate_record` every curve column and the event
counts too (compare, diagnose, add-effect).
"""

from __future__ import annotations

import hashlib
import inspect
from collections import Counter
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from ..config import to_table
from ..jsonable import jsonable
from ..scene import Scene, parse_scene
from .cache import SIMULATION_CODE, run_key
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


def effect_sources(scene: Scene) -> list[Path]:
    """The source files defining the scene's effects (their ``apply`` and ``acts_at``), in path order."""
    from ..effects.base import get_effect
    files = set()
    for name in scene.sections.get("effects", {}):
        effect = get_effect(name, scene.source)
        files.update(Path(inspect.getsourcefile(function)).resolve() for function in (effect.apply, effect.acts_at))
    return sorted(files)


def scene_code(scene: Scene) -> str:
    """Digest of the source that decides a run of ``scene``: :data:`~aerowarp.fit.cache.SIMULATION_CODE` and
    the files defining its effects, so that editing a plug-in effect (or an effect registered only to
    generate data) re-runs the scenes that use it instead of answering them from the cache."""
    digest = hashlib.sha256(SIMULATION_CODE.encode("ascii"))
    for source in effect_sources(scene):
        digest.update(source.read_bytes() + b"\0")
    return digest.hexdigest()


def simulation_job(scene: Scene, label: str = "", task: Callable | None = None) -> Job:
    """The job that runs ``scene`` through ``task`` (default :func:`simulate_run`), keyed by the hash of
    the task's name, the scene's resolved table, its structure seed and the source that simulates it."""
    raw = {k: v for k, v in scene.raw.items() if k not in NOT_SIMULATED}
    key = run_key(task_name(task or simulate_run), resolved_table(scene), scene.structure.seed, code=scene_code(scene))
    return Job(key=key, payload={"scene": raw, "source": scene.source}, label=label)


def simulated(payload: Mapping[str, Any]):
    """The :class:`~aerowarp.result.Result` of the payload's scene, validated again where it runs."""
    from ..api import simulate
    return simulate(parse_scene(payload["scene"], payload["source"]), progress=False)


def simulate_run(payload: Mapping[str, Any]) -> dict[str, Any]:
    """Simulate one scene: ``{"summary": {...}, "curve": {"strain": [...], "stress_pa": [...]}}``.

    ``payload``: ``{"scene": raw scene table, "source": name for messages}``. The summary holds the
    run's scalar results (``modulus_pa`` [Pa], ``stress_at_40_pa`` [Pa], ``stress_at_77_pa`` [Pa],
    ``strength_pa`` [Pa], ...); the curve is engineering strain [1] and stress [Pa], compression positive.
    """
    result = simulated(payload)
    curve = {name: np.asarray(result.curve[name], dtype=float).tolist() for name in CURVE_COLUMNS}
    return {"summary": jsonable(result.summary, keep_nan=True), "curve": curve}


def simulate_record(payload: Mapping[str, Any]) -> dict[str, Any]:
    """One simulation as a JSON-ready record: every curve column, the summary and the event counts
    ``{"curve": {column: [...]}, "summary": {...}, "event_counts": {kind: count}}`` (payload as
    :func:`simulate_run`'s)."""
    result = simulated(payload)
    curve = {name: np.asarray(values, dtype=float).tolist() for name, values in result.curve.items()}
    counts = Counter(str(event.get("kind")) for event in result.events)
    return {"curve": curve, "summary": jsonable(result.summary, keep_nan=True), "event_counts": dict(counts)}
