"""Benchmark of the DLCA generator (aerowarp.structure.dlca.generate_dlca).

Cases: the Table 6 scene (1200 spheres, 100 nm box), the thesis compression structure (2400 in
100 x 100 x 200 nm), the Fig. 10 scale (13,800 in a 400 nm box, with peak memory), a dilute 1 %
run, and the scaling with N at the Fig. 10 density. Each case runs ``--repeats`` times (default 3)
after one warm-up (kernel compilation) and prints medians: wall and CPU seconds, the share spent
in the walk, sweeps per second and moved particle-steps per second. Peak memory is the resident
set high-water mark (getrusage maxrss) of a fresh process that generates the structure once,
minus that of a process that only compiles the kernels.

    python benchmarks/bench_dlca.py                 # all cases, 3 repeats
    python benchmarks/bench_dlca.py --quick         # skip the 13,800-particle cases
    python benchmarks/bench_dlca.py --json out.json
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import warp as wp  # noqa: E402

wp.config.quiet = True

from aerowarp.scene import load_scene  # noqa: E402
from aerowarp.structure import dlca  # noqa: E402
from aerowarp.structure.params import DLCAParams  # noqa: E402

FIG10_DENSITY = 13_800 / (400e-9) ** 3  # particles per m^3


def cube(particles: int, edge_m: float, **changes) -> DLCAParams:
    return DLCAParams(particles=particles, box_m=(edge_m,) * 3, **changes)


def at_fraction(particles: int, fraction: float, **changes) -> DLCAParams:
    p = DLCAParams()
    e_r3 = p.radius_mean_m ** 3 + 3 * p.radius_mean_m * p.radius_std_m ** 2
    return cube(particles, (particles * 4 / 3 * math.pi * e_r3 / fraction) ** (1 / 3), **changes)


def cases(quick: bool) -> list[tuple[str, DLCAParams]]:
    out = [
        ("Table 6 scene (1200, 100 nm)", load_scene(ROOT / "scenes" / "table6_dlca.toml").get("structure")),
        ("thesis compression (2400, 100x100x200 nm)", load_scene(ROOT / "scenes" / "thesis_compression.toml").get("structure")),
        ("dilute 1 % (2000, Delta = r_mean)", at_fraction(2000, 0.01, seed=3, step_length_m=3.75e-9)),
    ]
    for n in (1500, 4600) + (() if quick else (13_800,)):
        edge = (n / FIG10_DENSITY) ** (1 / 3)
        label = "Fig. 10 scale (13800, 400 nm)" if n == 13_800 else f"Fig. 10 density, N = {n}"
        out.append((label, cube(n, edge)))
    return out


def measure(params: DLCAParams) -> dict:
    """One generation: wall and CPU seconds, and the walk's share of them."""
    walk_time = {}
    run = dlca._run

    def timed_run(walk, progress):
        t0, c0 = time.perf_counter(), time.process_time()
        reason = run(walk, progress)
        walk_time.update(wall=time.perf_counter() - t0, cpu=time.process_time() - c0)
        return reason

    dlca._run = timed_run
    try:
        t0, c0 = time.perf_counter(), time.process_time()
        structure = dlca.generate_dlca(params)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    finally:
        dlca._run = run
    m = structure.metadata
    return dict(wall_s=wall, cpu_s=cpu, walk_wall_s=walk_time["wall"], walk_cpu_s=walk_time["cpu"],
                sweeps=m["sweeps"], rounds=m["rounds"], moved=m["moved_particle_steps"],
                porosity=m["porosity"], stop=m["stop_reason"], min_gap=m["min_gap_fraction"])


def host_peak_mib(params: DLCAParams) -> float:
    """tracemalloc peak [MiB] of the Python/numpy allocations of one generation (warp arrays excluded)."""
    tracemalloc.start()
    try:
        dlca.generate_dlca(params)
        return tracemalloc.get_traced_memory()[1] / 2 ** 20
    finally:
        tracemalloc.stop()


def peak_memory_mib(params: DLCAParams) -> tuple[float, float]:
    """maxrss [MiB] of a fresh process generating ``params``, and of one that only compiles the kernels."""
    def child(generate: bool) -> float:
        code = ("import sys, json, resource; sys.path.insert(0, %r)\n"
                "import warp as wp; wp.config.quiet = True\n"
                "from aerowarp.structure import dlca\nfrom aerowarp.structure.params import DLCAParams\n"
                "dlca.generate_dlca(DLCAParams(particles=60, box_m=(1e-7,)*3))\n"
                "if %r: dlca.generate_dlca(DLCAParams(**json.loads(%r)))\n"
                "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)\n") % (
            str(ROOT), generate, json.dumps({k: (list(v) if isinstance(v, tuple) else v)
                                             for k, v in params.__dict__.items()}))
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        return int(out.stdout.strip().splitlines()[-1]) / 1024.0  # Linux reports KiB

    return child(True), child(False)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="measurements per case (median reported)")
    parser.add_argument("--quick", action="store_true", help="skip the 13,800-particle case")
    parser.add_argument("--json", type=Path, help="also write the results as JSON")
    args = parser.parse_args(argv)

    dlca.generate_dlca(DLCAParams(particles=60, box_m=(1e-7,) * 3))  # compile the kernels once
    rows, memory = [], []
    header = (f"{'case':44s} {'wall s':>8s} {'cpu s':>8s} {'walk %':>7s} {'sweeps':>7s} {'sweeps/s':>9s} "
              f"{'moves/s':>9s} {'porosity':>8s} {'stop':>11s} {'RSS MiB':>8s}")
    print(header)
    print("-" * len(header))
    for label, params in cases(args.quick):
        runs = [measure(params) for _ in range(args.repeats)]
        med = {k: statistics.median(r[k] for r in runs) for k in ("wall_s", "cpu_s", "walk_wall_s", "walk_cpu_s")}
        first = runs[0]
        assert all(r["sweeps"] == first["sweeps"] for r in runs), "the same seed must give the same walk"
        if params.particles >= 13_800:
            rss, rss_base = peak_memory_mib(params)
            memory.append((label, rss, rss_base, host_peak_mib(params), params.particles))
        peak = memory[-1][1] if memory and memory[-1][0] == label else float("nan")
        row = dict(case=label, particles=params.particles, box_m=list(params.box_m), repeats=args.repeats,
                   **{f"median_{k}": v for k, v in med.items()}, sweeps=first["sweeps"], rounds=first["rounds"],
                   moved_particle_steps=first["moved"], porosity=first["porosity"], stop=first["stop"],
                   min_gap_fraction=first["min_gap"], sweeps_per_s=first["sweeps"] / med["walk_wall_s"],
                   moves_per_s=first["moved"] / med["walk_wall_s"], peak_mib=peak,
                   wall_s_all=[r["wall_s"] for r in runs])
        rows.append(row)
        print(f"{label:44s} {med['wall_s']:8.2f} {med['cpu_s']:8.2f} {100 * med['walk_wall_s'] / med['wall_s']:7.0f} "
              f"{first['sweeps']:7d} {row['sweeps_per_s']:9.0f} {row['moves_per_s']:9.2e} {first['porosity']:8.4f} "
              f"{first['stop']:>11s} {peak:8.0f}")
    for label, rss, base, host, n in memory:
        print(f"\npeak memory, {label}: RSS {rss:.0f} MiB in a fresh process ({base:.0f} MiB with warp "
              f"initialised and the kernels loaded, so {rss - base:.0f} MiB for the run); host (numpy) "
              f"allocations peak at {host:.1f} MiB (tracemalloc) = {host * 2 ** 20 / n:.0f} B per particle")
    scaling = [r for r in rows if r["case"].startswith("Fig. 10")]
    if len(scaling) >= 2:
        n = np.log([r["particles"] for r in scaling])
        t = np.log([r["median_cpu_s"] for r in scaling])
        print(f"\nscaling at the Fig. 10 density: CPU time ~ N^{np.polyfit(n, t, 1)[0]:.2f} "
              f"over N = {', '.join(str(r['particles']) for r in scaling)}")
    print(f"device: {wp.get_device()}, warp {wp.__version__}; medians of {args.repeats} runs; "
          f"load average at the end {', '.join(f'{x:.1f}' for x in __import__('os').getloadavg())}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
