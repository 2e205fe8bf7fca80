"""``aerowarp selftest-diagnosis``: the hidden-effect proof (benchmarks/hidden_effects.py runs it at full size)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

DEFAULT_REPLICATES = 10   # aerowarp.fit.selftest.REPLICATES (kept literal: the CLI does not import the fit stack at start-up)
DEFAULT_MODEL_SEEDS = 8   # aerowarp.fit.selftest.MODEL_SEEDS
DEFAULT_SIGNATURE_SEEDS = 8   # aerowarp.fit.selftest.SIGNATURE_SEEDS
DEFAULT_OBSERVED = ("lateral_strain,broken_bond_fraction,shear_broken_bond_fraction,"   # aerowarp.fit.selftest.OBSERVED
                    "bet_surface_area_m2_per_kg")


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "selftest-diagnosis", help="prove the diagnosis on synthetic data with a hidden effect",
        description="Make synthetic measurements with the simulator, one effect switched on at a random strength on "
                    "other structure seeds, with replicates and correlated noise; diagnose and add-effect; report "
                    "top-1 accuracy, error drop, false positives and the outside-library effect.")
    parser.add_argument("--per-effect", type=int, default=1, help="cases per library effect (default 1)")
    parser.add_argument("--null", type=int, default=2, help="null cases (default 2)")
    parser.add_argument("--outside", type=int, default=1, help="outside-library cases (default 1)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the case draw: the hidden strengths, the specimens' structure seeds and the "
                             "model's (another seed: data sets and model seeds disjoint from the default draw's)")
    parser.add_argument("--effects", default=None, metavar="NAME,NAME", help="only these hidden effects")
    parser.add_argument("--replicates", type=int, default=DEFAULT_REPLICATES,
                        help=f"replicate specimens per synthetic test (default {DEFAULT_REPLICATES})")
    parser.add_argument("--model-seeds", type=int, default=DEFAULT_MODEL_SEEDS,
                        help=f"model structure seeds in the diagnosis (default {DEFAULT_MODEL_SEEDS})")
    parser.add_argument("--signature-seeds", type=int, default=DEFAULT_SIGNATURE_SEEDS,
                        help=f"structure seeds of the signatures and base sensitivities (default {DEFAULT_SIGNATURE_SEEDS})")
    parser.add_argument("--extra-signature-seeds", type=int, default=None, metavar="N",
                        help="at most this many further seeds for a candidate whose signature is noisy, as many as should "
                             "take its reliability to 4 (default: 5 times the signature seeds; 0: none)")
    parser.add_argument("--scene", type=Path, default=None,
                        help="the model scene to test the diagnosis on (default: scenes/hidden_effects_ci.toml's CI model)")
    parser.add_argument("--particles", type=int, default=None,
                        help="specimen size [balls] (default: the model scene's; the box scales to keep the solid fraction)")
    parser.add_argument("--speed", type=float, default=None, help="platen speed [m/s] instead of the model scene's loading")
    parser.add_argument("--mass-scaling", action="store_true", help="PFC density scaling of the light balls")
    parser.add_argument("--observables", default=DEFAULT_OBSERVED, metavar="NAME,NAME",
                        help="what the synthetic data measure beside the stress: curve columns (shear_broken_bond_fraction: "
                             "the AE events classed as shear cracks), and the as-made specimens' BET surface area ('' for "
                             "stress only; default %(default)s)")
    parser.add_argument("--flexure", action="store_true",
                        help="the synthetic data also bend a beam (three-point bending to past its peak load)")
    parser.add_argument("--densification", action="store_true",
                        help="the synthetic data also compress to the failure strain, 77 %% (rolling resistance shows there)")
    parser.add_argument("--verdicts-only", action="store_true",
                        help="diagnose each case but add no effect (faster; no error drops)")
    parser.add_argument("--paired", action="store_true",
                        help="also diagnose each effect case's specimens without the effect (the same noise): a paired "
                             "null case, and the effect's trace in the data (its t with minus without); the summary "
                             "counts cases whose trace is under the naming threshold apart")
    parser.add_argument("--cache", type=Path, default=None, help="run-cache folder kept between invocations")
    parser.add_argument("--json", type=Path, default=None, help="write the results here")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--executor", choices=("auto", "serial", "local"), default="auto")
    parser.set_defaults(func=run)


def run(args) -> int:
    from ..fit.selftest import model_table, run_selftest
    from ..scene import read_scene_table
    raw = read_scene_table(args.scene) if args.scene else None
    effects = [e.strip() for e in args.effects.split(",")] if args.effects else None
    out = run_selftest(args.per_effect, args.null, args.outside, args.seed, effects, args.workers, args.executor,
                       cache_folder=args.cache, model_seeds=args.model_seeds,
                       signature_seeds=args.signature_seeds, replicates=args.replicates,
                       extra_signature_seeds=args.extra_signature_seeds, flexure=args.flexure, densification=args.densification,
                       add=not args.verdicts_only,
                       paired=args.paired,
                       scene_raw=model_table(args.particles, args.speed, args.mass_scaling, raw),
                       observed=tuple(o.strip() for o in args.observables.split(",") if o.strip()))
    for r in out["cases"]:
        print(f"case {r['case']:2d} hidden={r['hidden'] or 'none':<26} strength={r['strength']:<8.3g} verdict={r['verdict']:<11} "
              f"named={r['named'] or '-':<26} {'OK ' if r['correct'] else 'BAD'} drop={_or_nan(r.get('error_drop')):.2f} "
              f"beyond-noise drop={_or_nan(r.get('systematic_error_drop')):.2f} "
              f"(with observables {_or_nan(r.get('systematic_error_drop_with_observables')):.2f}) "
              f"model-error drop={_or_nan(r.get('model_error_drop')):.2f} "
              f"(at the hidden strength: drop={_or_nan(r.get('error_drop_at_hidden_strength')):.2f}) "
              f"top={r['top_candidates'][:2]}" + (f" trace-t={r['trace_t']:.1f}" if "trace_t" in r else ""))
        if r.get("paired_null"):
            print(f"        without it: {r['paired_null']['verdict_text']}")
        if r.get("loop"):
            print(f"        then, with {r['loop']['added']} added: {r['loop']['verdict_text']}")
    print(json.dumps(out["summary"], indent=2))
    print(f"{out['seconds']:.0f} s", file=sys.stderr)
    if args.json:
        args.json.write_text(json.dumps(out, indent=2, default=str) + "\n")
    return 0


def _or_nan(value) -> float:
    return float("nan") if value is None else float(value)
