"""An on-disk cache of finished runs, keyed by a content hash of everything that decides a run.

A run's key is the SHA-256 of the canonical JSON (sorted keys, no whitespace, floats written so
that they read back exactly) of: the task's name, its full resolved parameter table, the structure
seed, the aerowarp version and a digest of the simulation's source (:data:`SIMULATION_CODE`, with the
files of any plug-in effect the scene uses: :func:`aerowarp.fit.tasks.scene_code`). Changing any parameter,
the seed, a default in the code's parameter tables (they are resolved into the table), the package
version or any file of the simulation's packages or of a plug-in effect in use gives a new key: a refactor of a kernel
that moves the last bit of a chaotic trajectory must not be answered from runs made before it.

Entries are JSON files ``<folder>/<key[:2]>/<key>.json``, written to a temporary file in the same
folder, flushed to disk and moved into place with ``os.replace``: a run killed at any moment leaves
either the whole entry or none. An entry that cannot be read (truncated by a crashed disk, edited by
hand) counts as missing and is rewritten by the next run; it never stops a sweep.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .. import __version__

CACHE_ENV = "AEROWARP_CACHE"
"""Environment variable naming the default cache folder."""


def default_cache_folder() -> Path:
    """``$AEROWARP_CACHE``, else ``~/.cache/aerowarp/runs``."""
    env = os.environ.get(CACHE_ENV)
    return Path(env) if env else Path.home() / ".cache" / "aerowarp" / "runs"


def _canonical(value: Any) -> Any:
    """Plain JSON types, with tuples as lists and numpy scalars as Python numbers."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return _canonical(dataclasses.asdict(value))
    if isinstance(value, Mapping):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    if isinstance(value, np.generic):
        return _canonical(value.item())
    if isinstance(value, np.ndarray):
        return _canonical(value.tolist())
    if isinstance(value, float):
        if math.isnan(value):
            return "NaN"
        if math.isinf(value):
            return "Infinity" if value > 0 else "-Infinity"
        if value == 0.0:
            return 0.0            # -0.0 and 0.0 are the same parameter
    return value


def canonical_json(value: Any) -> str:
    """Deterministic JSON text of ``value``: sorted keys, compact separators, exact float repr."""
    return json.dumps(_canonical(value), sort_keys=True, separators=(",", ":"), allow_nan=False)


SIMULATED_BY = ("dem", "protocols", "structure", "effects", "record", "lab", "api.py", "scene.py", "config.py",
                "warp_setup.py", "jsonable.py", "fit/tasks.py")
"""The parts of the package (folders and files under aerowarp/) whose source decides what a run returns: a run goes
from fit/tasks.py through api.simulate to the protocols (which use lab's formulas and record's events); the fitting
and diagnosis code is left out, so changing a verdict rule re-runs nothing. An effect defined outside these (a
plug-in) adds its own file to its scenes' keys (:func:`aerowarp.fit.tasks.scene_code`). A test checks that every
module fit/tasks.py imports is here or is named as deciding nothing about a run's result."""


def code_digest(root: Path, parts: tuple[str, ...] = SIMULATED_BY) -> str:
    """SHA-256 hex digest of the ``*.py`` files of ``parts`` under ``root`` (their paths and bytes, in path order)."""
    digest = hashlib.sha256()
    for part in parts:
        path = root / part
        for source in sorted(path.rglob("*.py")) if path.is_dir() else [path]:
            digest.update(source.relative_to(root).as_posix().encode("utf-8") + b"\0" + source.read_bytes() + b"\0")
    return digest.hexdigest()


SIMULATION_CODE = code_digest(Path(__file__).resolve().parents[1])
"""Digest of the installed simulation source (:func:`code_digest`), part of every run key."""


def run_key(task: str, params: Mapping[str, Any], seed: int, version: str = __version__, code: str = SIMULATION_CODE) -> str:
    """SHA-256 hex digest identifying one run: task name, full parameter table, seed, package version, simulation source."""
    text = canonical_json({"task": task, "params": params, "seed": int(seed), "version": version, "code": code})
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


class RunCache:
    """Finished runs on disk, one JSON file per key (see the module docstring)."""

    def __init__(self, folder: Path | str):
        self.folder = Path(folder)

    def path(self, key: str) -> Path:
        """Where the entry of ``key`` lives."""
        return self.folder / key[:2] / f"{key}.json"

    def get(self, key: str) -> dict | None:
        """The cached record of ``key``, or None where there is none or it cannot be read."""
        path = self.path(key)
        try:
            with open(path, encoding="utf-8") as handle:
                entry = json.load(handle)
        except (OSError, ValueError):
            return None
        if not isinstance(entry, dict) or entry.get("key") != key or "record" not in entry:
            return None
        return entry["record"]

    def __contains__(self, key: str) -> bool:
        return self.get(key) is not None

    def put(self, key: str, record: Mapping[str, Any]) -> Path:
        """Store ``record`` (JSON-ready) under ``key`` atomically; returns the entry's path."""
        path = self.path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        text = json.dumps({"key": key, "record": record}, separators=(",", ":"))
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{key}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as handle:
                handle.write(text)
                handle.flush()
                os.fsync(handle.fileno())
            os.replace(tmp, path)
        except BaseException:
            try:
                os.remove(tmp)
            except FileNotFoundError:
                pass
            raise
        return path

    def keys(self) -> list[str]:
        """Keys of every complete entry (temporary files of killed writes are skipped)."""
        return sorted(p.stem for p in self.folder.glob("??/*.json") if not p.name.startswith("."))
