"""Run many independent simulations: in-process, on a Dask ``LocalCluster``, or on a Dask cluster.

Every multi-run job (sweeps, calibration) goes through :class:`Executor`:

- ``backend="serial"``: one run after another in this process;
- ``backend="local"``: a ``distributed.LocalCluster`` with one single-threaded worker process per
  core (a warp CPU launch runs on one thread, so one simulation per core is the fastest use);
- a scheduler address (``scheduler="tcp://HOST:PORT"`` or ``$AEROWARP_SCHEDULER``): a running Dask
  distributed cluster, whose workers must have aerowarp installed;
- ``backend="auto"`` (default): the scheduler when one is given, else the local cluster when there
  is more than one run to do and more than one core, else in-process.

Each job carries its content-hash key (:func:`aerowarp.fit.cache.run_key`). A job whose key is in
the cache is not run. Finished runs are written to the cache by this (the client) process as soon as
each one arrives, so a sweep killed at any point resumes with only the missing runs, and a repeated
sweep runs nothing (and starts no cluster). A progress bar on stderr counts runs done, runs cached
and the time left.

The local cluster starts its workers with ``spawn``: a script that uses it must guard its entry
point with ``if __name__ == "__main__":`` (the ``aerowarp`` command does).
"""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import logging
import os
import re
import sys
import time
from typing import Any, Callable, Sequence

from tqdm import tqdm

from ..errors import InputError
from .cache import RunCache

SCHEDULER_ENV = "AEROWARP_SCHEDULER"
"""Environment variable with the address of a Dask scheduler, e.g. ``tcp://10.0.0.5:8786``."""

BACKENDS = ("auto", "serial", "local")

_ADDRESS = re.compile(r"^(?:(tcp|tls|inproc|ucx|ws|wss)://)?[^\s:/]+(?::\d{1,5})?$")


@dataclasses.dataclass(frozen=True)
class Job:
    """One run: its cache ``key``, the ``payload`` given to the task, and a ``label`` for messages."""

    key: str
    payload: Any
    label: str = ""


@dataclasses.dataclass(frozen=True)
class RunStats:
    """What one :meth:`Executor.run` did: counts of runs [1] and the wall time [s]."""

    total: int
    cached: int
    executed: int
    backend: str
    wall_s: float


class RunsFailed(RuntimeError):
    """Some runs raised. The others are cached; re-running does only the failed ones."""

    def __init__(self, failures: list[tuple[Job, BaseException]], stats: RunStats):
        self.failures = failures
        self.stats = stats
        first_job, first_error = failures[0]
        super().__init__(
            f"{len(failures)} of {stats.total} runs failed; first: {first_job.label or first_job.key[:12]}: "
            f"{type(first_error).__name__}: {first_error}. The {stats.executed} finished runs are cached; "
            "fix the cause and run the same command again to do only the missing runs")


def available_cores() -> int:
    """Cores this process may use [1]."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def check_scheduler_address(address: str, source: str = "--scheduler") -> str:
    """The address if it looks like ``tcp://HOST:PORT`` (or ``HOST:PORT``); else an InputError."""
    if not isinstance(address, str) or not _ADDRESS.match(address.strip()):
        raise InputError(source, None, f"{address!r} is not a Dask scheduler address",
                         "write it as tcp://HOST:PORT, e.g. tcp://127.0.0.1:8786")
    return address.strip()


def _json_roundtrip(record: Any) -> Any:
    """The record as the cache gives it back, so a fresh run and a cached one compare equal."""
    return json.loads(json.dumps(record))


class Executor:
    """Runs jobs through a task function, skipping cached ones. Use as a context manager.

    ``backend``: ``"auto"``, ``"serial"`` or ``"local"`` (ignored when a scheduler is given);
    ``scheduler``: address of a Dask scheduler (default ``$AEROWARP_SCHEDULER``);
    ``workers``: worker processes of the local cluster [1] (default: the cores);
    ``cache``: a :class:`RunCache`, or None to cache nothing;
    ``progress``: show a tqdm bar on stderr;
    ``connect_timeout_s``: how long to try to reach a scheduler [s].
    """

    def __init__(self, backend: str = "auto", scheduler: str | None = None, workers: int | None = None,
                 cache: RunCache | None = None, progress: bool = True, connect_timeout_s: float = 10.0):
        if backend not in BACKENDS:
            raise InputError("--executor", None, f"{backend!r} is not a known executor",
                             f"choose one of {list(BACKENDS)}")
        if workers is not None and workers < 1:
            raise InputError("--workers", None, f"must be at least 1, got {workers}", "give a positive number")
        self._scheduler_source = "--scheduler" if scheduler else SCHEDULER_ENV
        scheduler = scheduler or os.environ.get(SCHEDULER_ENV) or None
        self.scheduler = check_scheduler_address(scheduler, self._scheduler_source) if scheduler else None
        self.backend = backend
        self.workers = workers or available_cores()
        self.cache = cache
        self.progress = progress
        self.connect_timeout_s = connect_timeout_s
        self.last_stats: RunStats | None = None
        self._client = None
        self._cluster = None

    # -- lifetime -----------------------------------------------------------------------------
    def __enter__(self) -> "Executor":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Close the Dask client and the local cluster this executor started (if any)."""
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def describe(self) -> str:
        """Where runs go, in words."""
        if self.scheduler:
            return f"Dask cluster at {self.scheduler}"
        if self.backend == "serial":
            return "in-process"
        if self.backend == "local":
            return f"Dask LocalCluster ({self.workers} worker processes)"
        return f"auto (Dask LocalCluster of {self.workers} processes when >1 run, else in-process)"

    def _mode_for(self, n_to_run: int) -> str:
        if self.scheduler:
            return "remote"
        if self.backend == "auto":
            return "local" if n_to_run > 1 and self.workers > 1 and _have_distributed() else "serial"
        return self.backend

    def _dask_client(self, mode: str):
        if self._client is not None:
            return self._client
        try:
            import distributed
        except ImportError as error:
            raise InputError("--executor", None, "Dask distributed is not installed",
                             'pip install "aerowarp[dist]", or use --executor serial') from error
        if mode == "remote":
            try:
                self._client = distributed.Client(self.scheduler, timeout=self.connect_timeout_s)
            except (OSError, TimeoutError) as error:
                raise InputError(self._scheduler_source, None, f"cannot reach the Dask scheduler at {self.scheduler} "
                                 f"within {self.connect_timeout_s:g} s ({type(error).__name__}: {error})",
                                 "start it (dask scheduler; dask worker ADDRESS) or check the address; "
                                 "leave --scheduler out to run on this machine") from error
        else:
            self._cluster = distributed.LocalCluster(
                n_workers=self.workers, threads_per_worker=1, processes=True,
                dashboard_address=":0", silence_logs=logging.ERROR)
            self._client = distributed.Client(self._cluster)
        return self._client

    # -- running ------------------------------------------------------------------------------
    def run(self, task: Callable[[Any], Any], jobs: Sequence[Job], desc: str = "runs") -> list[Any]:
        """Results of ``task(job.payload)`` for each job, in order; cached ones are read back.

        ``task`` must be a picklable top-level function returning a JSON-ready record. Raises
        :class:`RunsFailed` after all runs have ended if any raised (the others are cached).
        """
        start = time.perf_counter()
        results: list[Any] = [None] * len(jobs)
        todo: dict[str, list[int]] = {}
        cached = 0
        for index, job in enumerate(jobs):
            record = self.cache.get(job.key) if self.cache is not None else None
            if record is not None:
                results[index] = record
                cached += 1
            else:
                todo.setdefault(job.key, []).append(index)
        mode = self._mode_for(len(todo))
        failures: list[tuple[Job, BaseException]] = []
        bar = tqdm(total=len(jobs), initial=cached, desc=desc, unit="run", file=sys.stderr,
                   disable=not self.progress, dynamic_ncols=True)
        executed = 0

        def finish(key: str, record: Any) -> None:
            nonlocal executed
            record = _json_roundtrip(record)
            if self.cache is not None:
                self.cache.put(key, record)
            for index in todo[key]:
                results[index] = record
            executed += len(todo[key])
            bar.set_postfix_str(f"done={executed} cached={cached}" + (f" failed={len(failures)}" if failures else ""),
                                refresh=False)
            bar.update(len(todo[key]))

        def fail(key: str, error: BaseException) -> None:
            failures.append((jobs[todo[key][0]], error))
            bar.set_postfix_str(f"done={executed} cached={cached} failed={len(failures)}")

        bar.set_postfix_str(f"done=0 cached={cached}")
        try:
            if todo and mode == "serial":
                for key, indices in todo.items():
                    try:
                        record = task(jobs[indices[0]].payload)
                    except Exception as error:  # a failed run must not lose the others
                        fail(key, error)
                        continue
                    finish(key, record)
            elif todo:
                import distributed
                client = self._dask_client(mode)
                futures = {client.submit(task, jobs[indices[0]].payload, key=f"aerowarp-run-{key}", pure=False): key
                           for key, indices in todo.items()}
                for future in distributed.as_completed(list(futures)):
                    key = futures[future]
                    if future.status == "error":
                        fail(key, future.exception())
                    else:
                        finish(key, future.result())
                    future.release()
        finally:
            bar.close()
        backend = {"serial": "in-process", "local": "dask-local", "remote": "dask-remote"}[mode]
        self.last_stats = RunStats(total=len(jobs), cached=cached, executed=executed, backend=backend,
                                   wall_s=time.perf_counter() - start)
        if failures:
            raise RunsFailed(failures, self.last_stats)
        return results


def _have_distributed() -> bool:
    return importlib.util.find_spec("distributed") is not None
