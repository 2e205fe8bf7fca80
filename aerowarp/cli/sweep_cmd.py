"""``aerowarp sweep``: a one-at-a-time or grid sweep over scene parameters, run in parallel and cached."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..outputs import atomic_dir, refuse_overwrite
from ..scene import load_scene, parse_set


def add_executor_arguments(parser: argparse.ArgumentParser) -> None:
    """The flags that choose where runs execute and where they are cached (sweep, calibrate)."""
    group = parser.add_argument_group("where the runs execute")
    group.add_argument("--executor", choices=("auto", "serial", "local"), default="auto",
                       help="serial: in this process; local: a Dask LocalCluster, one worker process per core; "
                            "auto (default): local when there is more than one run to do, else serial")
    group.add_argument("--workers", type=int, default=None, metavar="N",
                       help="worker processes of the local cluster [1] (default: the cores)")
    group.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                       help="run on this Dask distributed cluster (default: $AEROWARP_SCHEDULER); "
                            "its workers need aerowarp installed")
    group.add_argument("--cache", type=Path, default=None, metavar="DIR",
                       help="run cache folder (default: $AEROWARP_CACHE or ~/.cache/aerowarp/runs)")
    group.add_argument("--no-cache", action="store_true", help="neither read nor write the run cache")
    group.add_argument("--quiet", action="store_true", help="no progress bar")


def executor_from_args(args: argparse.Namespace):
    """The :class:`~aerowarp.fit.executor.Executor` that the flags ask for."""
    from ..fit.cache import RunCache, default_cache_folder
    from ..fit.executor import Executor

    cache = None if args.no_cache else RunCache(args.cache or default_cache_folder())
    return Executor(backend=args.executor, scheduler=args.scheduler, workers=args.workers, cache=cache,
                    progress=not args.quiet)


def add_scene_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scene", type=Path, help="scene TOML file (it may carry a [sweep] section)")
    parser.add_argument("--set", action="append", metavar="section.key=VALUE",
                        help="override a scene value, e.g. --set structure.particles=300 (repeatable)")
    parser.add_argument("--out", type=Path, required=True, help="output folder (written whole at the end)")
    parser.add_argument("--overwrite", action="store_true", help="replace --out if it exists")


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "sweep", help="vary scene parameters one at a time (or on a grid), in parallel, cached",
        description="Run SCENE for each value of each --vary (or of the scene's [sweep] section) and write "
                    "overlay stress-strain figures (thesis Figs 29-33), a table of modulus and stress at 40 % "
                    "and 77 % per value, and the slope of each against the parameter. Runs are cached by a "
                    "hash of their full parameters: an interrupted sweep resumes, a repeated one costs nothing.")
    add_scene_arguments(parser)
    parser.add_argument("--vary", action="append", metavar="NAME=SPEC",
                        help="NAME=START:STOP:STEP or NAME=V1,V2,... (SI units). NAME: an alias (kn, ks, stiffness, "
                             "friction, density, bond_strength, volume_fraction, ...) or a dotted scene path. "
                             "Repeatable; replaces the scene's [sweep] vary")
    parser.add_argument("--grid", action="store_true", default=None,
                        help="every combination of the values (default: one parameter at a time)")
    parser.add_argument("--seeds", type=int, default=None, metavar="K",
                        help="repeat every point over K structure seeds and report the spread (default: [sweep] seeds or 1)")
    parser.add_argument("--sobol", type=int, default=None, metavar="N",
                        help="instead: a global sensitivity study, Sobol indices over the box [min, max] of each --vary "
                             "(log-uniform where it spans a decade), N (a power of two) x (parameters + 2) runs "
                             "(default: the scene's [sweep] sobol, 0 = none)")
    parser.add_argument("--sobol-seed", type=int, default=0, metavar="S", help="seed of the Sobol' sequence (default 0)")
    add_executor_arguments(parser)
    parser.set_defaults(func=run_sweep_command)


def run_sweep_command(args: argparse.Namespace) -> int:
    from ..fit.sweep import parse_vary, run_sweep, sweep_points, write_sweep_outputs

    refuse_overwrite(args.out, args.overwrite, "output folder")
    scene = load_scene(args.scene, parse_set(args.set))
    study = scene.get("sweep")
    specs = args.vary or (list(study.vary) if study else [])
    source = "--vary" if args.vary else f"{scene.source} [sweep] vary"
    varies = [parse_vary(spec, scene, source) for spec in specs]
    samples = args.sobol if args.sobol is not None else (study.sobol if study else 0)
    if samples:
        return _run_sobol(args, scene, varies, samples)
    grid = args.grid if args.grid is not None else (study.grid if study else False)
    seeds = args.seeds if args.seeds is not None else (study.seeds if study else 1)
    sweep_points(scene, varies, grid, seeds)          # refuse a bad sweep before starting any worker
    banner = (f"aerowarp sweep: {scene.name}: {', '.join(f'{v.name} ({len(v.values)} values)' for v in varies)}"
              f"{' on a grid' if grid else ', one at a time'}, {seeds} seed(s)")
    outcome, figures, cache_folder = _run_and_write(args, banner, lambda executor: run_sweep(scene, varies, executor, grid, seeds),
                                                    write_sweep_outputs)
    for row in outcome.slopes:
        if row["feature"] in ("modulus_pa", "stress_at_77_pa"):
            print(f"  d {row['feature']} / d {row['parameter']} = {row['slope']:.4g} {row['slope_unit']}"
                  f"  (log-log exponent {row['exponent']:.3g})")
    print(f"results: {args.out}/ (runs.csv, points.csv, slopes.csv, sweep.json, curves/, "
          f"{', '.join(p.name for p in figures) or 'no figures'})")
    _print_cache(cache_folder)
    return 0


def _run_sobol(args: argparse.Namespace, scene, varies, samples: int) -> int:
    from ..fit.sobol import factors_of, run_sobol, saltelli_design, write_sobol_outputs

    saltelli_design(len(factors_of(varies)), samples, args.sobol_seed)   # refuse a bad study before any worker
    banner = f"aerowarp sweep --sobol: {scene.name}: {', '.join(v.name for v in varies)}, {samples * (len(varies) + 2)} runs"
    outcome, figures, cache_folder = _run_and_write(args, banner, lambda executor: run_sobol(scene, varies, executor, samples,
                                                                                             args.sobol_seed),
                                                    write_sobol_outputs)
    for row in outcome.indices:
        if row["feature"] in ("modulus_pa", "stress_at_77_pa"):
            print(f"  {row['feature']}: {row['parameter']}: S = {row['first_order']:.2f} "
                  f"[{row['first_order_low']:.2f}, {row['first_order_high']:.2f}], "
                  f"S_T = {row['total_order']:.2f} [{row['total_order_low']:.2f}, {row['total_order_high']:.2f}]")
    for name, why in outcome.skipped.items():
        print(f"  {name}: no indices ({why})")
    print(f"results: {args.out}/ (sobol.csv, sobol_runs.csv, sobol.json, {', '.join(p.name for p in figures) or 'no figure'})")
    _print_cache(cache_folder)
    return 0


def _run_and_write(args: argparse.Namespace, banner: str, run, write):
    """Run a study (``run(executor)``) on the executor the arguments name, write its outputs (``write(outcome,
    folder)``) into ``--out`` atomically and print the run counts; (outcome, figures, cache folder or None)."""
    with executor_from_args(args) as executor:
        print(f"{banner}; executor: {executor.describe()}", file=sys.stderr)
        outcome = run(executor)
        cache_folder = executor.cache.folder if executor.cache is not None else None
    with atomic_dir(args.out, overwrite=args.overwrite) as tmp:
        figures = write(outcome, tmp)
    stats = outcome.stats
    print(f"{stats.total} runs: {stats.executed} simulated ({stats.backend}), {stats.cached} from the cache, "
          f"{stats.wall_s:.1f} s", file=sys.stderr)
    return outcome, figures, cache_folder


def _print_cache(folder) -> None:
    if folder is not None:
        print(f"run cache: {folder}")
