"""Which effects can a test design detect at all? Signature against structure-seed scatter, per effect.

Usage:  python benchmarks/effect_signatures.py [--particles 300] [--seeds 8] [--speed M_S] [--mass-scaling]
        [--flexure | --densification] [--effects NAME,NAME] [--scene SCENE] [--set section.key=VALUE ...]
        [--vary NAME:section.key=VALUE ...] [--executor local] [--workers 2] [--cache DIR] [--json out.json]

For the hidden-effect benchmark's model and design (aerowarp/fit/selftest.py: CI_SCENE, DESIGN) it runs the
base model and every effect at its probe strength on the same ``--seeds`` structure seeds (common random
numbers), and prints, per test and observable (stress in the diagnosis's log units, lateral strain,
broken bonds, specific surface area), the ratio

    detectability = RMS over the curve of the seed-mean change / RMS of the base model's seed-to-seed scatter.

A ratio well below 1 means the effect moves one specimen's curve by less than another specimen would: it
needs many replicates to be seen, whatever the statistics. A perturbation that only decorrelates the
trajectories (DEM chaos) still shows about 1/sqrt(seeds) (the "chaos floor" printed), so read ratios near
it as no signature. ``--speed`` and ``--mass-scaling`` change the loading, to see how the signatures
depend on whether the test is quasi-static (the run summaries' inertial number is printed too).
``--set`` changes the model itself (every run); ``--vary`` adds rows for mechanisms outside the library, given as
direct changes of scene values. ``--flexure`` replaces the design by one three-point bend to 6 % bending strain of Table 5's beam cut from
the model at its density (``aerowarp.fit.compare.flexure_overrides``: ~5000 particles whatever the model's size);
``--densification`` adds the benchmark's compression to 77 % (``selftest.DENSIFICATION_TEST``). ``--effects`` measures
only the effects named (default: every registered one). The JSON holds, per effect, test and observable, the ratio and its
two parts (signature and seed scatter RMS), so that runs at different ``--particles`` show which of them the specimen size moves.
"""

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

OBSERVABLES = {"stress_pa": "stress", "lateral_strain": "lateral", "broken_bonds": "broken",
               "specific_surface_area_m2_per_kg": "surface"}
"""Curve column -> its short label in the printed table."""


def on_grid(record: dict, column: str, grid: np.ndarray) -> np.ndarray:
    """A run's curve column at ``grid`` [1] of the path coordinate (strain travelled, cyclic runs included),
    interpolated between the rows that measured it (the surface area is measured on some rows only)."""
    from aerowarp.fit.residuals import path_coordinate
    x = path_coordinate(np.asarray(record["curve"]["strain"], float))
    values = np.asarray(record["curve"][column], float)
    measured = np.isfinite(values)
    if not measured.any():           # e.g. the lateral strain of a specimen with periodic sides
        return np.full(grid.shape, np.nan)
    return np.interp(grid, x[measured], values[measured])


def _in_diagnosis_units(base: np.ndarray, changed: np.ndarray, column: str) -> tuple[np.ndarray, np.ndarray]:
    """Both curve sets (rows seeds, columns curve points) in the diagnosis's units: the stress through its log
    transform, another column over the base seed mean's largest value."""
    from aerowarp.fit.log_scale import LOG_FLOOR_FRACTION, log_transform
    scale = float(np.max(np.abs(base.mean(axis=0)))) or 1.0
    if column == "stress_pa":
        return log_transform(base, LOG_FLOOR_FRACTION * scale), log_transform(changed, LOG_FLOOR_FRACTION * scale)
    return base / scale, changed / scale


def signature_parts(base: np.ndarray, changed: np.ndarray, column: str) -> dict[str, float]:
    """The seed-mean change's RMS over the curve (``signature``), the base seed scatter's RMS (``scatter``) and their
    ratio (``detectability``) [the diagnosis's units]; rows of ``base`` and ``changed`` are the same seeds."""
    if not np.all(np.isfinite(base)):
        return {"signature": math.nan, "scatter": math.nan, "detectability": math.nan}
    base, changed = _in_diagnosis_units(base, changed, column)
    scatter = float(np.sqrt(np.mean(base.std(axis=0, ddof=1) ** 2)))
    signature = float(np.sqrt(np.mean((changed - base).mean(axis=0) ** 2)))
    return {"signature": signature, "scatter": scatter, "detectability": signature / scatter if scatter > 0 else math.nan}


def vary_variant(item: str) -> tuple[str, dict]:
    """``NAME:section.key=VALUE[;section.key=VALUE]`` -> (NAME, overrides)."""
    from aerowarp.errors import InputError
    from aerowarp.scene import parse_set
    name, sep, changes = item.partition(":")
    if not sep or not name.strip() or not changes.strip():
        raise InputError("--vary", item, "is not NAME:section.key=VALUE", "write e.g. --vary 'no friction:material.friction=0'")
    return name.strip(), parse_set([c.strip() for c in changes.split(";") if c.strip()])


def main() -> int:
    from aerowarp.effects.base import list_effects
    from aerowarp.fit import selftest
    from aerowarp.fit.cache import RunCache
    from aerowarp.fit.compare import flexure_overrides, run_scenes
    from aerowarp.fit.executor import Executor
    from aerowarp.fit.residuals import path_coordinate
    from aerowarp.scene import parse_set, read_scene_table

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--particles", type=int, default=None,
                        help="specimen size [balls] (default: the model scene's; the box scales to keep the solid fraction)")
    parser.add_argument("--seeds", type=int, default=8, help="structure seeds (common to base and effects)")
    parser.add_argument("--speed", type=float, default=None, help="platen speed [m/s] instead of the model scene's loading")
    parser.add_argument("--mass-scaling", action="store_true", help="PFC density scaling of the light balls")
    design_choice = parser.add_mutually_exclusive_group()
    design_choice.add_argument("--flexure", action="store_true", help="a three-point bend of Table 5's beam instead of the design")
    design_choice.add_argument("--densification", action="store_true",
                        help="add the benchmark's compression to the failure strain, 77 %% (hidden_effects.py --densification)")
    parser.add_argument("--effects", default=None, metavar="NAME,NAME", help="only these effects (default: every one)")
    parser.add_argument("--scene", type=Path, default=None,
                        help="measure this scene (e.g. scenes/thesis_compression_small.toml) instead of the CI model")
    parser.add_argument("--set", action="append", metavar="section.key=VALUE",
                        help="override a value of the model scene, e.g. --set material.bond_radius_m=3.5e-8 (repeatable)")
    parser.add_argument("--vary", action="append", metavar="NAME:section.key=VALUE[;section.key=VALUE]",
                        help="a mechanism outside the library, as a direct change of scene values, compared like the "
                             "effects (repeatable), e.g. --vary 'platen friction 0:material.wall_friction=0'")
    parser.add_argument("--executor", choices=("auto", "serial", "local"), default="auto")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--cache", type=Path, default=None, help="run-cache folder kept between invocations")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()

    with selftest.outside_registered():   # the outside effects are rows of the table too
        raw = read_scene_table(args.scene) if args.scene is not None else None
        scene = selftest.model_scene(selftest.model_table(args.particles, args.speed, args.mass_scaling, raw))
        scene = scene.with_overrides(parse_set(args.set)) if args.set else scene
        extra = [vary_variant(item) for item in args.vary or ()]
        effects = list_effects()
        if args.effects:
            known = {e.name for e in effects}
            wanted = [name.strip() for name in args.effects.split(",") if name.strip()]
            unknown = [name for name in wanted if name not in known]
            if unknown:
                parser.error(f"--effects: {', '.join(unknown)} names no registered effect; choose from {', '.join(sorted(known))}")
            effects = [e for e in effects if e.name in wanted]
        variants = ([("base", {})] + [(e.name, {f"effects.{e.name}.{e.strength}": e.probe}) for e in effects] + extra)
        names = [e.name for e in effects] + [name for name, _ in extra]
        seeds = [101 + k for k in range(args.seeds)]
        tests = selftest.benchmark_design(densification=args.densification)
        design = ([{"id": "flexure", "overrides": flexure_overrides(scene) | {"protocol.target_strain": 0.06}}]
                  if args.flexure else [dict(t, overrides=selftest._test_overrides(t)) for t in tests])
        keys, scenes = [], []
        for seed in seeds:
            for name, change in variants:
                for test in design:
                    keys.append((seed, name, test["id"]))
                    scenes.append(scene.with_overrides(change | test["overrides"] | {"structure.seed": seed}))
        with Executor(backend=args.executor, workers=args.workers, cache=RunCache(args.cache) if args.cache else None) as executor:
            records = dict(zip(keys, run_scenes(scenes, executor, desc="signatures")))

    table: dict[str, dict[str, dict[str, dict[str, float]]]] = {}
    inertial = {}
    for test in design:
        tid = test["id"]
        lead = records[(seeds[0], "base", tid)]
        grid = np.linspace(0.0, float(np.max(path_coordinate(np.asarray(lead["curve"]["strain"], float)))), 100)
        inertial[tid] = float(np.median([records[(s, "base", tid)]["summary"].get("inertial_number_elastic", np.nan) for s in seeds]))
        for column in OBSERVABLES:
            base = np.array([on_grid(records[(s, "base", tid)], column, grid) for s in seeds])
            for name in names:
                changed = np.array([on_grid(records[(s, name, tid)], column, grid) for s in seeds])
                table.setdefault(name, {}).setdefault(tid, {})[column] = signature_parts(base, changed, column)

    floor = 1.0 / np.sqrt(len(seeds))
    print(f"{args.scene or 'CI model'}, {scene.structure.particles} particles, {len(seeds)} seeds, loading: "
          f"{'speed %g m/s' % args.speed if args.speed else ('the scene' if args.scene else 'CI platen step')}"
          f"{', mass scaling' if args.mass_scaling else ''}; "
          f"median inertial number up to 4 %: " + ", ".join(f"{t} {v:.2g}" for t, v in inertial.items()))
    print(f"detectability (signature / seed scatter); chaos floor ~{floor:.2f}")
    header = f"{'effect':28s}" + "".join(f"{t['id'] + ':' + label:>20s}" for t in design for label in OBSERVABLES.values())
    print(header)
    for name, per_test in table.items():
        print(f"{name:28s}" + "".join(f"{per_test[t['id']][c]['detectability']:20.2f}" for t in design for c in OBSERVABLES))
    if args.json:
        args.json.write_text(json.dumps({"particles": scene.structure.particles, "seeds": len(seeds), "speed_m_s": args.speed,
                                         "mass_scaling": args.mass_scaling, "chaos_floor": floor,
                                         "inertial_number_elastic": inertial, "signatures": table}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
