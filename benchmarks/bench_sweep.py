"""Sweep executor benchmark: an 8-point sensitivity sweep at CI size, in-process against a Dask
LocalCluster of 2 worker processes, and the cost of the run cache.

    python benchmarks/bench_sweep.py [--repeats 3]

Prints medians over the repeats (each repeat with a fresh, empty cache) and the ratios. "cold"
includes starting the cluster, each worker's first warp launch and closing the cluster; "warm" is a
second sweep on workers that have run one already.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

from aerowarp.fit.cache import RunCache
from aerowarp.fit.executor import Executor
from aerowarp.fit.sweep import parse_vary, run_sweep
from aerowarp.scene import parse_scene

SCENE = {"name": "bench_sweep", "structure": {"particles": 200, "box_m": [6e-8, 6e-8, 6e-8], "seed": 1},
         "protocol": {"target_strain": 0.8, "platen_step_m": 1e-11, "log_rows": 200}}
VARY = "friction=0.01,0.1,0.2,0.3,0.45,0.6,0.8,1.0"


def timed_sweep(backend: str, cache_folder: str | None) -> tuple[float, object]:
    """Wall time [s] of one sweep, including starting and closing the executor."""
    scene = parse_scene(SCENE, "bench_sweep")
    vary = parse_vary(VARY, scene)
    started = time.perf_counter()
    with Executor(backend, workers=2, cache=RunCache(cache_folder) if cache_folder else None, progress=False) as ex:
        outcome = run_sweep(scene, [vary], ex)
    return time.perf_counter() - started, outcome


def warm_cluster_sweep() -> float:
    """Wall time [s] of a second sweep on a LocalCluster(2) whose workers have already run one."""
    scene = parse_scene(SCENE, "bench_sweep")
    vary = parse_vary(VARY, scene)
    with Executor("local", workers=2, cache=None, progress=False) as ex:
        run_sweep(scene, [vary], ex)
        started = time.perf_counter()
        run_sweep(scene, [vary], ex)
        return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    serial, local, warm, cached_rerun, serial_cached = [], [], [], [], []
    for _ in range(args.repeats):
        serial.append(timed_sweep("serial", None)[0])
        with tempfile.TemporaryDirectory() as folder:
            seconds, outcome = timed_sweep("serial", folder)
            serial_cached.append(seconds)
            cached_rerun.append(timed_sweep("serial", folder)[0])
        local.append(timed_sweep("local", None)[0])
        warm.append(warm_cluster_sweep())
    med = statistics.median
    runs = 8
    print(f"8-point sweep, {SCENE['structure']['particles']} particles, median of {args.repeats}:")
    print(f"  in-process, no cache          {med(serial):7.2f} s")
    print(f"  in-process, empty cache       {med(serial_cached):7.2f} s  (cache writes: "
          f"{1e3 * (med(serial_cached) - med(serial)) / runs:+.1f} ms per run)")
    print(f"  in-process, all cached        {med(cached_rerun):7.3f} s  ({1e3 * med(cached_rerun) / runs:.1f} ms per run)")
    print(f"  Dask LocalCluster(2), cold    {med(local):7.2f} s  (x{med(serial) / med(local):.2f}; includes start, "
          "worker warp start-up and close)")
    print(f"  Dask LocalCluster(2), warm    {med(warm):7.2f} s  (x{med(serial) / med(warm):.2f})")


if __name__ == "__main__":
    main()
